"""Drawing a scenario in matplotlib: obstacles to scale, NED axes with depth pointing down.

Shared by the planning and the tracking figures so that every 3D view looks the same.
"""

from __future__ import annotations

import textwrap

import numpy as np
from matplotlib import colors as mpl_colors
from matplotlib.ticker import MaxNLocator
from mpl_toolkits.mplot3d.art3d import Poly3DCollection

from auvopt.planning.distance import segment_sphere_clearance
from auvopt.planning.scenario import Scenario

__all__ = [
    "MAX_SURFACES_3D",
    "SMALL_SCENE",
    "add_lod_note",
    "draw_obstacles_2d",
    "draw_obstacles_3d",
    "draw_seabed_2d",
    "draw_seabed_side",
    "draw_seabed_3d",
    "lod_note",
    "obstacle_ranking",
    "setup_axes_3d",
]

SMALL_SCENE = 200
"""Scenes with at most this many obstacles are drawn exactly as always (one surface or patch per
obstacle, 24 x 12 sphere mesh).  Larger ones use the level of detail below."""

MAX_SURFACES_3D = 300
"""Large scenes, 3D: at most this many obstacles as (coarse, 10 x 6) surfaces in one merged
collection, chosen by size and nearness to the path; every other one is a dot (one scatter)."""

MAX_DOTS_3D = 20000
"""Large scenes, 3D: at most this many further obstacles as dots (an even subsample beyond)."""

MAX_2D = 10000
"""Large scenes, 2D views: the this many obstacles nearest the path (relative to size)."""

Z_BINS_PER_ASPECT = 20
"""A 3D view whose z box is short (z extent below ``0.45`` of the largest x-y extent, as the
axes are drawn to scale) gets at most ``max(2, round(this x ratio))`` depth tick intervals, so
its labels do not overlap: a 2 km x 2 km x 200 m space gets 0, 100, 200."""

MIN_Z_ASPECT = 0.1
"""The 3D and side views draw the depth at least this fraction of the largest x-y extent: a
flatter space (a 2 km x 2 km x 60 m survey box) has its vertical exaggerated by the 1-2-5 factor
that reaches it, named in the depth label, so its depth axis has room for ticks and label and
the path's climbs show."""

AXIS_LABELS = ("x north (m)", "y east (m)", "z depth (m)")
"""The labels of the NED axes x, y, z drawn to scale."""

SPHERE_COLOR = "tab:gray"
BOX_COLOR = "tab:brown"
SEABED_COLOR = "peru"

_PLANES = {"xy": (0, 1), "xz": (0, 2), "yz": (1, 2)}


def _seabed_grid(scenario: Scenario, n: int = 41):
    """The scenario's seabed sampled on an ``n x n`` grid over the space: X, Y, depth."""
    lo, hi = scenario.lower_array, scenario.upper_array
    X, Y = np.meshgrid(np.linspace(lo[0], hi[0], n), np.linspace(lo[1], hi[1], n), indexing="ij")
    return X, Y, np.minimum(scenario.seabed.depth_at(X, Y), hi[2])


def draw_seabed_3d(ax, scenario: Scenario, alpha: float = 0.35):
    """The ``[seabed]`` as a shaded surface (clipped to the space's floor); nothing without one."""
    if scenario.seabed is None:
        return
    ax.plot_surface(*_seabed_grid(scenario), color=SEABED_COLOR, alpha=alpha, lw=0, shade=True)


def draw_seabed_2d(ax, scenario: Scenario):
    """Seabed depth contours (m) in the xy plane, labelled; nothing without ``[seabed]``."""
    if scenario.seabed is None:
        return
    X, Y, D = _seabed_grid(scenario)
    cs = ax.contour(X, Y, D, levels=10, cmap="copper_r", linewidths=0.8, alpha=0.8)
    ax.clabel(cs, fontsize=7, fmt="%.0f m")


def draw_seabed_side(ax, scenario: Scenario, plane: str, n: int = 201):
    """In a side view (``"xz"`` or ``"yz"``): the seabed seen from the side, i.e. at each
    abscissa its shallowest depth across the hidden axis, filled down to the space's floor (the
    bed a path in this projection may not go below); nothing without ``[seabed]``."""
    if scenario.seabed is None or plane == "xy":
        return
    i = _PLANES[plane][0]
    lo, hi = scenario.lower_array, scenario.upper_array
    h = 1 - i  # the horizontal axis the projection hides
    a = np.linspace(lo[i], hi[i], n)
    b = np.linspace(lo[h], hi[h], n)
    A, B = np.meshgrid(a, b, indexing="ij")
    X, Y = (A, B) if i == 0 else (B, A)
    crest = np.minimum(scenario.seabed.depth_at(X, Y), hi[2]).min(axis=1)
    across = "y" if i == 0 else "x"
    ax.fill_between(
        a, crest, hi[2], color=SEABED_COLOR, alpha=0.35, lw=0,
        label=f"seabed (shallowest across {across})",
    )  # fmt: skip


def seabed_under(scenario: Scenario, W, n: int = 400):
    """The seabed's depth under the polyline ``W`` ``(N, 3)``, sampled at ``n`` points evenly
    spaced along it: ``(x, depth)``, for a profile in the xz side view."""
    W = np.asarray(W, dtype=float)
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(W, axis=0), axis=1))])
    t = np.linspace(0.0, s[-1], n)
    P = np.stack([np.interp(t, s, W[:, k]) for k in range(3)], axis=1)
    depth = np.minimum(scenario.seabed.depth_at(P[:, 0], P[:, 1]), scenario.upper_array[2])
    return P[:, 0], depth


def obstacle_ranking(scenario: Scenario, focus=None) -> np.ndarray:
    """Obstacle indices (spheres ``0 … n_s - 1``, then boxes ``n_s …``) best first: smallest
    distance (m) from the obstacle to the ``focus`` polyline ``(N, 3)`` (default: the start-goal
    line), relative to the obstacle's size (radius, or half the box diagonal), ties by index.

    A large scene's figure ranks once and hands the ranking to each of its views
    (:func:`draw_obstacles_3d`, :func:`draw_obstacles_2d`), so a ranking is computed once and
    every view, the margin shells included, shows the same obstacles."""
    P = np.asarray(focus if focus is not None else [scenario.start, scenario.goal], dtype=float)
    P = P.reshape(-1, 3)
    c, r = scenario.sphere_arrays(inflated=False)
    lo, hi = scenario.box_arrays(inflated=False)
    centres = np.concatenate([c, (lo + hi) / 2]).reshape(-1, 3)
    size = np.concatenate([r, np.linalg.norm(hi - lo, axis=1) / 2])
    dist = np.full(len(centres), np.inf)
    for a, b in zip(P[:-1], P[1:], strict=True) if len(P) > 1 else [(P[0], P[0])]:
        dist = np.minimum(dist, segment_sphere_clearance(a, b, centres, 0.0))
    return np.argsort(np.maximum(dist - size, 0.0) / size, kind="stable")


def lod_note(scenario: Scenario) -> str:
    """The caption stating the level of detail of a large scene ("" for a small one)."""
    n = scenario.n_obstacles
    if n <= SMALL_SCENE:
        return ""
    dots = min(n - MAX_SURFACES_3D, MAX_DOTS_3D)
    return (
        f"{n:,} obstacles — 3D: the {MAX_SURFACES_3D} nearest the path (relative to size) "
        f"as surfaces, {dots:,} more as dots"
        + (f" (an even subsample of {n - MAX_SURFACES_3D:,})" if dots < n - MAX_SURFACES_3D else "")
        + (f"; 2D views: the {MAX_2D:,} nearest the path" if n > MAX_2D else "; 2D views: all")
    )


def add_lod_note(fig, scenario: Scenario, width: int = 120) -> None:
    """Put :func:`lod_note` (wrapped at ``width`` characters) at the bottom of ``fig``; under a
    constrained layout the axes make room for it (it would overprint the x labels)."""
    from matplotlib.layout_engine import ConstrainedLayoutEngine

    note = lod_note(scenario)
    if not note:
        return
    lines = textwrap.wrap(note, width)
    fig.text(0.5, 0.002, "\n".join(lines), ha="center", va="bottom", fontsize=8, style="italic")
    engine = fig.get_layout_engine()
    if isinstance(engine, ConstrainedLayoutEngine):
        bottom = (len(lines) * 8 * 1.3 + 4) / 72 / fig.get_figheight()  # 8 pt lines, in inches
        engine.set(rect=(0.0, bottom, 1.0, 1.0 - bottom))


def _sphere_quads(c, r, nu: int = 10, nv: int = 6) -> np.ndarray:
    """Quadrilaterals ``(k * nu * nv, 4, 3)`` of coarse spheres."""
    u = np.linspace(0, 2 * np.pi, nu + 1)
    v = np.linspace(0, np.pi, nv + 1)
    U, V = np.meshgrid(u, v, indexing="ij")
    unit = np.stack([np.cos(U) * np.sin(V), np.sin(U) * np.sin(V), np.cos(V)], -1)
    quad = np.stack([unit[:-1, :-1], unit[1:, :-1], unit[1:, 1:], unit[:-1, 1:]], 2)
    quad = quad.reshape(-1, 4, 3)
    return (c[:, None, None] + r[:, None, None, None] * quad[None]).reshape(-1, 4, 3)


def _box_quads(lo, hi) -> np.ndarray:
    corners = np.stack(
        [
            np.where(np.array([x, y, z]) == 1, hi, lo)
            for x in (0, 1)
            for y in (0, 1)
            for z in (0, 1)
        ],
        axis=1,
    )
    faces = np.array(
        [[0, 1, 3, 2], [4, 5, 7, 6], [0, 1, 5, 4], [2, 3, 7, 6], [0, 2, 6, 4], [1, 3, 7, 5]]
    )
    return corners[:, faces].reshape(-1, 4, 3)


def _draw_large_3d(ax, scenario, inflated, alpha, ranking):
    c, r = scenario.sphere_arrays(inflated=inflated)
    lo, hi = scenario.box_arrays(inflated=inflated)
    order = obstacle_ranking(scenario) if ranking is None else ranking
    near, rest = order[:MAX_SURFACES_3D], order[MAX_SURFACES_3D:]
    ns = len(r)
    s_idx, b_idx = near[near < ns], near[near >= ns] - ns
    light = np.array([0.4, -0.5, -0.75])
    for quads, color in ((_sphere_quads(c[s_idx], r[s_idx]), SPHERE_COLOR),
                         (_box_quads(lo[b_idx], hi[b_idx]), BOX_COLOR)):  # fmt: skip
        if not len(quads):
            continue
        normal = np.cross(quads[:, 1] - quads[:, 0], quads[:, 3] - quads[:, 0])
        normal /= np.maximum(np.linalg.norm(normal, axis=1, keepdims=True), 1e-12)
        shade = 0.55 + 0.45 * np.abs(normal @ (light / np.linalg.norm(light)))
        rgb = np.array(mpl_colors.to_rgb(color))
        ax.add_collection3d(
            Poly3DCollection(
                quads, facecolors=np.clip(shade[:, None] * rgb, 0, 1), alpha=alpha, linewidths=0
            )
        )
    if len(rest) > MAX_DOTS_3D:
        rest = rest[np.linspace(0, len(rest) - 1, MAX_DOTS_3D).astype(int)]
    centres = np.concatenate([c, (lo + hi) / 2]).reshape(-1, 3)[rest]
    colors = np.where(rest < ns, SPHERE_COLOR, BOX_COLOR)
    ax.scatter(*centres.T, s=1.5, c=list(colors), alpha=min(1.0, 2 * alpha), depthshade=False,
               linewidths=0)  # fmt: skip


def draw_obstacles_3d(
    ax, scenario: Scenario, inflated: bool = False, alpha: float = 0.25, ranking=None
):
    """Spheres as surfaces and boxes as shaded faces, to scale (inflated by the margin or not).

    Above ``SMALL_SCENE`` obstacles: the first ``MAX_SURFACES_3D`` of ``ranking``
    (:func:`obstacle_ranking`; default: ranked against the start-goal line) as coarse surfaces in
    one merged collection, the others as dots (see :func:`lod_note` for the figure's caption).
    Over the seabed when the scenario has one.
    """
    draw_seabed_3d(ax, scenario)
    if scenario.n_obstacles > SMALL_SCENE:
        _draw_large_3d(ax, scenario, inflated, alpha, ranking)
        return
    u, v = np.mgrid[0 : 2 * np.pi : 24j, 0 : np.pi : 12j]
    centers, radii = scenario.sphere_arrays(inflated=inflated)
    for c, r in zip(centers, radii, strict=True):
        ax.plot_surface(
            c[0] + r * np.cos(u) * np.sin(v),
            c[1] + r * np.sin(u) * np.sin(v),
            c[2] + r * np.cos(v),
            color=SPHERE_COLOR,
            alpha=alpha,
            linewidth=0,
            shade=True,
        )
    lows, highs = scenario.box_arrays(inflated=inflated)
    for lo, hi in zip(lows, highs, strict=True):
        corners = np.array(
            [[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])]
        )
        faces = [[0, 1, 3, 2], [4, 5, 7, 6], [0, 1, 5, 4], [2, 3, 7, 6], [0, 2, 6, 4], [1, 3, 7, 5]]
        ax.add_collection3d(
            Poly3DCollection(
                [corners[f] for f in faces],
                facecolor=BOX_COLOR,
                edgecolor="k",
                linewidths=0.3,
                alpha=alpha,
            )
        )


def vertical_exaggeration(extent) -> float:
    """The factor (1, 2, 5, 10, 20, ...) the 3D and side views stretch the depth of a space of
    ``extent`` (m, x y z) by: the least one that draws it at least :data:`MIN_Z_ASPECT` of the
    largest horizontal extent; 1 (to scale) for a space that is deep enough."""
    need = MIN_Z_ASPECT * max(extent[0], extent[1]) / extent[2]
    if need <= 1:
        return 1.0
    decade = 10.0 ** np.floor(np.log10(need))
    return float(next(k * decade for k in (1, 2, 5, 10) if k * decade >= need))


def depth_label(stretch: float = 1.0) -> str:
    """The depth axis' label, naming the vertical exaggeration ``stretch`` when there is one."""
    return AXIS_LABELS[2] if stretch == 1 else f"z depth (m, vertical ×{stretch:g})"


def setup_axes_3d(ax, scenario: Scenario, title: str = ""):
    """Axis labels with units, the space as limits, to scale (a flat space's depth stretched by
    :func:`vertical_exaggeration`, named in the z label), depth increasing downward."""
    lo, hi = scenario.lower_array, scenario.upper_array
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_zlim(hi[2], lo[2])  # z is depth (NED): down is down
    extent = hi - lo
    stretch = vertical_exaggeration(extent)
    ax.set_box_aspect((extent[0], extent[1], stretch * extent[2]), zoom=1.15)
    ratio = stretch * extent[2] / max(extent[0], extent[1])
    if ratio < 0.45:
        ax.zaxis.set_major_locator(MaxNLocator(nbins=max(2, round(Z_BINS_PER_ASPECT * ratio))))
    ax.set_xlabel(AXIS_LABELS[0], labelpad=8)
    ax.set_ylabel(AXIS_LABELS[1], labelpad=8)
    ax.set_zlabel(depth_label(stretch), labelpad=4)
    ax.view_init(elev=28, azim=-60)
    if title:
        ax.set_title(title)


def draw_obstacles_2d(
    ax, scenario: Scenario, plane: str, inflated: bool = False, alpha=0.3, ranking=None
):
    """Obstacle outlines projected on ``plane`` ("xy", "xz" or "yz"), to scale (a side view of
    a flat space with its depth stretched by :func:`vertical_exaggeration`, named in its label).

    Above ``SMALL_SCENE`` obstacles: two merged collections, of the first ``MAX_2D`` obstacles of
    ``ranking`` (:func:`obstacle_ranking`; default: ranked against the start-goal line)."""
    from matplotlib.collections import EllipseCollection, PolyCollection
    from matplotlib.patches import Circle, Rectangle

    i, j = _PLANES[plane]
    if plane == "xy" and not inflated:
        draw_seabed_2d(ax, scenario)
    elif not inflated:
        draw_seabed_side(ax, scenario, plane)
    centers, radii = scenario.sphere_arrays(inflated=inflated)
    lows, highs = scenario.box_arrays(inflated=inflated)
    if scenario.n_obstacles > SMALL_SCENE:
        keep = (obstacle_ranking(scenario) if ranking is None else ranking)[:MAX_2D]
        ns = len(radii)
        centers, radii = centers[keep[keep < ns]], radii[keep[keep < ns]]
        lows, highs = lows[keep[keep >= ns] - ns], highs[keep[keep >= ns] - ns]
        if len(radii):
            ax.add_collection(
                EllipseCollection(
                    2 * radii,
                    2 * radii,
                    0.0,
                    units="xy",
                    offsets=centers[:, [i, j]],
                    offset_transform=ax.transData,
                    facecolors=SPHERE_COLOR,
                    alpha=alpha,
                    lw=0,
                )  # fmt: skip
            )
        if len(lows):
            rect = np.stack(
                [lows[:, [i, j]], np.stack([highs[:, i], lows[:, j]], 1), highs[:, [i, j]],
                 np.stack([lows[:, i], highs[:, j]], 1)], axis=1,
            )  # fmt: skip
            ax.add_collection(PolyCollection(rect, facecolors=BOX_COLOR, alpha=alpha, lw=0))
    else:
        for c, r in zip(centers, radii, strict=True):
            ax.add_patch(Circle((c[i], c[j]), r, color=SPHERE_COLOR, alpha=alpha, lw=0))
        for lo, hi in zip(lows, highs, strict=True):
            ax.add_patch(
                Rectangle(
                    (lo[i], lo[j]), hi[i] - lo[i], hi[j] - lo[j], color=BOX_COLOR, alpha=alpha
                )
            )
    lo, hi = scenario.lower_array, scenario.upper_array
    stretch = vertical_exaggeration(hi - lo) if j == 2 else 1.0
    ax.set_xlim(lo[i], hi[i])
    ax.set_ylim((hi[j], lo[j]) if j == 2 else (lo[j], hi[j]))
    ax.set_aspect(stretch)
    ax.set_xlabel(AXIS_LABELS[i])
    ax.set_ylabel(depth_label(stretch) if j == 2 else AXIS_LABELS[j])
