"""The interactive 3D view of a scenario, its planned paths and a flown trajectory (plotly).

:func:`figure` returns a ``plotly.graph_objects.Figure``; :func:`to_html` turns it into one
self-contained HTML page (plotly.js embedded, opens offline; which bundle:
:mod:`auvopt.viz.plotlyjs`).  NED frame as in the static figures: x north, y east, z depth drawn
increasing downward; everything to scale, in metres.

Traces, by name (the browser tests read them): ``space`` (the box's edges), ``spheres``,
``boxes``, ``safety margin (M m)`` (the inflated shells, hidden until toggled in the legend),
``start``, ``goal``, one trace per planned path (its label; hover a waypoint for its index,
coordinates, heading change and the pitch of the segments at it), ``smallest clearance: LABEL``
per path (shown and hidden with its path), and with a flight ``flown trajectory`` (coloured by
the cross-track error), ``smallest clearance: flown`` and ``vehicle`` (moved by the time
slider); with a robustness record ``sampled flights`` (see :mod:`auvopt.viz.inputs`).
"""

from __future__ import annotations

import html
import re
from collections.abc import Mapping, Sequence

import numpy as np
import plotly.graph_objects as go
from matplotlib.ticker import MaxNLocator

from auvopt.experiments.styles import path_style
from auvopt.planning.distance import (
    box_face_offsets,
    box_inside_length,
    box_signed_distance,
    sphere_inside_length,
    sphere_signed_distance,
)
from auvopt.planning.geometry import segment_angles, wrap_angle
from auvopt.planning.scenario import Scenario, load_scenario
from auvopt.viz.plotlyjs import plotlyjs_for

__all__ = ["figure", "nearest_obstacle_points", "sphere_mesh", "to_html", "waypoint_labels"]

SPHERE_COLOR = "#8c8c8c"
BOX_COLOR = "#a0703c"
MARGIN_COLOR = "#f2b880"
CAMERA_EYES = tuple(
    (round(float(r * np.cos(a)), 3), round(float(r * np.sin(a)), 3), z)
    for z, r in ((0.9, 1.85), (1.6, 1.2), (2.2, 0.35), (0.2, 2.05))
    for a in np.radians(np.arange(0.0, 360.0, 45.0) + 236.0)
)
"""Candidate camera eyes (plotly's scene units); the first is the classic oblique view. The view
shows the path from the candidate that hides the least of it behind obstacles
(:func:`camera_eye`)."""
CAMERA_TOLERANCE = 0.1
"""An eye earlier in :data:`CAMERA_EYES` (a more oblique, more legible view) is kept when it hides
at most this share of the path more than the best eye."""
CAMERA_SAMPLES = 120
"""Points along the paths that :func:`camera_eye` tests for being hidden."""
CAMERA_MAX_OBSTACLES = 5000
"""Above this many obstacles the view keeps the first eye (the test grows with the count)."""
MAX_TRAJECTORY_POINTS = 1000
"""The flown trajectory is drawn through at most this many samples (evenly spaced in time)."""
N_FRAMES = 60
"""Positions of the time slider (each one a labelled step that plotly lays out in SVG when the
page opens)."""
DIV_ID = "auvopt-view"
"""The id of the plotly graph ``div`` in the HTML page."""
GL_PIXEL_RATIO = "Math.min(2, Math.max(1, window.devicePixelRatio || 1))"
"""The 3D scene's WebGL canvas pixels per CSS pixel (JavaScript, evaluated in the page): the
screen's own ratio (at most 2), not plotly's default of 2 everywhere, which on a 1:1 screen
draws, antialiases and composites four times the pixels that are shown."""
COMPILE_HINT = "//# allFunctionsCalledOnLoad"
"""The first line of the embedded plotly.js: V8's *explicit compile hint* (Chromium 136 and later;
a comment to other browsers), which compiles every function of the script with the script
instead of each one on its first call.  Most of plotly.js runs while the page opens, and a
function compiled lazily is parsed twice (skimmed with the script, parsed again when first
called); with the hint the bundle evaluates faster ([the viewer load-time
study](../studies/viewer_load.md))."""


def sphere_mesh(centers, radii, n_u=20, n_v=12):
    """Vertices and triangles of UV spheres (``n_u`` meridians, ``n_v - 2`` rings of latitude
    and one vertex at each pole), all in one mesh, vectorised over the spheres.

    One vertex per pole, shared by its fan of triangles: the mesh is closed (each edge between
    two triangles), has no degenerate triangles at the poles, and plotly's averaged vertex
    normal at a pole points along the axis.  Triangles wound alike (outward normals).
    """
    u = np.linspace(0.0, 2 * np.pi, n_u, endpoint=False)
    v = np.linspace(0.0, np.pi, n_v)[1:-1]
    uu, vv = np.meshgrid(u, v, indexing="ij")
    ring = np.stack([np.cos(uu) * np.sin(vv), np.sin(uu) * np.sin(vv), np.cos(vv)], axis=-1)
    unit = np.vstack([ring.reshape(-1, 3), [[0.0, 0.0, 1.0], [0.0, 0.0, -1.0]]])
    n_r = n_v - 2
    top, bottom = n_u * n_r, n_u * n_r + 1
    i, j = np.meshgrid(np.arange(n_u), np.arange(n_r - 1), indexing="ij")
    a = i * n_r + j
    b = ((i + 1) % n_u) * n_r + j
    quads = np.stack([a, b, b + 1, a + 1], axis=-1).reshape(-1, 4)
    first = np.arange(n_u) * n_r
    last = first + n_r - 1
    tris = np.concatenate(
        [
            quads[:, [2, 1, 0]],
            quads[:, [3, 2, 0]],
            np.stack([first, np.roll(first, -1), np.full(n_u, top)], axis=-1),
            np.stack([np.full(n_u, bottom), np.roll(last, -1), last], axis=-1),
        ]
    )
    verts = centers[:, None, :] + radii[:, None, None] * unit[None]
    offset = (np.arange(len(radii)) * unit.shape[0])[:, None, None]
    return verts.reshape(-1, 3), (tris[None] + offset).reshape(-1, 3)


_BOX_TRIS = np.array(
    [
        [0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
        [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3],
    ]
)  # fmt: skip


def _box_mesh(lower, upper):
    """Vertices and triangles of axis-aligned boxes, all in one mesh."""
    bits = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], dtype=float)
    verts = lower[:, None, :] + bits[None] * (upper - lower)[:, None, :]
    tris = _BOX_TRIS[None] + (8 * np.arange(len(lower)))[:, None, None]
    return verts.reshape(-1, 3), tris.reshape(-1, 3)


def _mesh(verts, tris, name, color, opacity, visible=True):
    verts, tris = verts.astype(np.float32), tris.astype(np.int32)  # half the bytes in the page
    return go.Mesh3d(
        x=verts[:, 0],
        y=verts[:, 1],
        z=verts[:, 2],
        i=tris[:, 0],
        j=tris[:, 1],
        k=tris[:, 2],
        name=name,
        color=color,
        opacity=opacity,
        flatshading=False,
        lighting=dict(ambient=0.6, diffuse=0.7, specular=0.1, roughness=0.7),
        lightposition=dict(x=-1e4, y=-1e4, z=-1e5),
        hovertemplate="(%{x:.1f}, %{y:.1f}, %{z:.1f}) m<extra>" + name + "</extra>",
        showlegend=True,
        visible=True if visible else "legendonly",
    )


def _obstacle_traces(sc: Scenario, margin: bool) -> list:
    traces = []
    c, r = sc.sphere_arrays(inflated=False)
    if len(r):
        verts, tris = sphere_mesh(c, r)
        traces.append(_mesh(verts, tris, "spheres", SPHERE_COLOR, 1.0))
    lo, hi = sc.box_arrays(inflated=False)
    if len(lo):
        verts, tris = _box_mesh(lo, hi)
        traces.append(_mesh(verts, tris, "boxes", BOX_COLOR, 1.0))
    if margin and sc.safety_margin > 0 and sc.n_obstacles:
        parts = []
        c, r = sc.sphere_arrays(inflated=True)
        if len(r):
            parts.append(sphere_mesh(c, r))
        lo, hi = sc.box_arrays(inflated=True)
        if len(lo):
            parts.append(_box_mesh(lo, hi))
        n = 0
        verts, tris = [], []
        for v, t in parts:
            verts.append(v)
            tris.append(t + n)
            n += v.shape[0]
        name = f"safety margin ({sc.safety_margin:g} m)"
        traces.append(
            _mesh(
                np.concatenate(verts),
                np.concatenate(tris),
                name,
                MARGIN_COLOR,
                0.18,
                visible=False,
            )
        )
    return traces


def _seabed_trace(sc: Scenario, n: int = 61):
    """The ``[seabed]`` as a shaded surface (depth clipped to the space's floor), hover = depth."""
    lo, hi = sc.lower_array, sc.upper_array
    x, y = np.linspace(lo[0], hi[0], n), np.linspace(lo[1], hi[1], n)
    X, Y = np.meshgrid(x, y, indexing="ij")
    D = np.minimum(sc.seabed.depth_at(X, Y), hi[2])
    return go.Surface(
        x=x,
        y=y,
        z=D.T,
        name="seabed",
        showlegend=True,
        showscale=False,
        colorscale=[[0.0, "#e0b07a"], [1.0, "#7a4a1e"]],
        opacity=0.9,
        hovertemplate="seabed at (%{x:.0f}, %{y:.0f}) m: depth %{z:.1f} m<extra></extra>",
    )


def _space_trace(sc: Scenario):
    lo, hi = sc.lower_array, sc.upper_array
    corners = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], dtype=float)
    corners = lo + corners * (hi - lo)
    edges = [(0, 1), (2, 3), (4, 5), (6, 7), (0, 2), (1, 3), (4, 6), (5, 7)]
    edges += [(0, 4), (1, 5), (2, 6), (3, 7)]
    pts = []
    for a, b in edges:
        pts += [corners[a], corners[b], [np.nan] * 3]
    P = np.array(pts)
    return go.Scatter3d(
        x=P[:, 0],
        y=P[:, 1],
        z=P[:, 2],
        mode="lines",
        line=dict(color="#555555", width=2),
        name="space",
        hoverinfo="skip",
    )


FRAME_NOTE = "x north, y east, z depth (drawn downward), in m"
"""The axes' meaning, written above the scene (SVG text): the 3D axes' own titles are short
(``x (m)``, ...) because plotly draws them as triangulated text, costly a character when the
page opens without a GPU (``docs/studies/viewer_load.md``)."""
MAX_TICK_LABELS = 4
"""At most this many tick labels per axis: plotly's 3D axes draw each label as triangulated text
(``vectorize-text``), the largest part of building the scene in a browser without a GPU."""


def _ticks(lo: float, hi: float, short_of_end: bool = False) -> list[float]:
    """At most :data:`MAX_TICK_LABELS` round tick values in ``[lo, hi]`` (matplotlib's
    ``MaxNLocator``), none at ``hi`` with ``short_of_end``: the y axis's tick there would sit,
    in the default view, on the corner where the depth axis's deepest label is drawn, the two
    numbers printed over each other."""
    steps = [1, 2, 2.5, 5, 10]
    eps = 1e-9 * (hi - lo)
    for nbins in range(MAX_TICK_LABELS, 0, -1):
        ticks = MaxNLocator(nbins=nbins, steps=steps).tick_values(lo, hi)
        out = [
            float(t)
            for t in ticks
            if lo - eps <= t < hi - eps or (not short_of_end and abs(t - hi) <= eps)
        ]
        if len(out) <= MAX_TICK_LABELS:
            return out
    return [float(lo)]


def waypoint_labels(W: np.ndarray) -> list[str]:
    """Hover text of each waypoint: index, coordinates (m), heading change Δψ at it and the
    pitch θ of the segments that meet there (deg; θ > 0 nose up, as in
    :func:`auvopt.planning.geometry.segment_angles`)."""
    W = np.asarray(W, dtype=float)
    psi, theta = segment_angles(W[None])
    psi, theta = psi[0], theta[0]
    turn = np.degrees(wrap_angle(np.diff(psi))) + 0.0
    pitch = np.degrees(theta) + 0.0  # no "-0.0"
    n = len(W)
    out = []
    for k, (x, y, z) in enumerate(W):
        what = "start" if k == 0 else "goal" if k == n - 1 else f"waypoint {k}"
        lines = [f"<b>{what}</b> (index {k})", f"x = {x:.2f} m, y = {y:.2f} m, z = {z:.2f} m"]
        if 0 < k < n - 1:
            lines.append(f"turn Δψ = {turn[k - 1]:+.1f}°")
            lines.append(f"pitch θ in {pitch[k - 1]:+.1f}°, out {pitch[k]:+.1f}°")
        elif k == 0:
            lines.append(f"pitch θ out {pitch[0]:+.1f}°")
        else:
            lines.append(f"pitch θ in {pitch[-1]:+.1f}°")
        out.append("<br>".join(lines))
    return out


def nearest_obstacle_points(points: np.ndarray, sc: Scenario):
    """Signed distance (m) of each point ``(N, 3)`` to the nearest non-inflated obstacle
    (negative inside) and that obstacle's nearest surface point ``(N, 3)``.

    Sphere: ``‖p − c‖ − r``, surface point ``c + r (p − c)/‖p − c‖``; box: the exact signed
    distance of an axis-aligned box, surface point the clipped point (outside) or the nearest
    face (inside).  Distances ``inf`` without obstacles.
    """
    P = np.asarray(points, dtype=float)
    dist = np.full(len(P), np.inf)
    near = np.full(P.shape, np.nan)
    c, r = sc.sphere_arrays(inflated=False)
    if len(r):
        d = sphere_signed_distance(P, c, r)
        k = np.argmin(d, axis=1)
        rows = np.arange(len(P))
        D = P - c[k]
        norm = np.linalg.norm(D, axis=-1)
        unit = D / np.where(norm > 0, norm, 1.0)[:, None]
        dist = d[rows, k]
        near = c[k] + r[k][:, None] * unit
    lo, hi = sc.box_arrays(inflated=False)
    if len(lo):
        d = box_signed_distance(P, lo, hi)
        k = np.argmin(d, axis=1)
        rows = np.arange(len(P))
        db = d[rows, k]
        clipped = np.clip(P, lo[k], hi[k])
        inside = db < 0
        if inside.any():  # push the point out through the nearest face
            qk = box_face_offsets(P, lo, hi)[rows, k]
            axis = np.argmax(qk, axis=1)
            to_lo = P[rows, axis] - lo[k][rows, axis] < hi[k][rows, axis] - P[rows, axis]
            face = np.where(to_lo, lo[k][rows, axis], hi[k][rows, axis])
            clipped[inside, axis[inside]] = face[inside]
        better = db < dist
        dist = np.where(better, db, dist)
        near = np.where(better[:, None], clipped, near)
    return dist, near


def _densify(W: np.ndarray, step: float = 0.25) -> np.ndarray:
    """Points along the polyline ``W`` no more than ``step`` (m) apart, waypoints included."""
    seg = np.diff(W, axis=0)
    n = np.maximum(np.ceil(np.linalg.norm(seg, axis=1) / step).astype(int), 1)
    s = np.concatenate([np.arange(k) / k for k in n])
    idx = np.repeat(np.arange(len(seg)), n)
    return np.vstack([W[idx] + s[:, None] * seg[idx], W[-1:]])


def _clearance_trace(points, sc: Scenario, label: str, color: str, legendgroup: str):
    """The point of ``points`` closest to an obstacle, joined to that obstacle's surface by a
    dotted segment (hover either end for the clearance).  Lines only: markers would make the
    trace a second WebGL object with its own shader programs (several tenths of a second when
    the page opens without a GPU)."""
    dist, near = nearest_obstacle_points(points, sc)
    k = int(np.argmin(dist))
    p, q = points[k], near[k]
    seg = np.array([p, q])
    return go.Scatter3d(
        x=seg[:, 0],
        y=seg[:, 1],
        z=seg[:, 2],
        mode="lines",
        line=dict(color=color, width=6, dash="dot"),
        name=f"smallest clearance: {label}",
        legendgroup=legendgroup,
        showlegend=False,
        hovertext=[
            f"smallest clearance of {label}: {dist[k]:.2f} m<br>"
            f"at ({p[0]:.2f}, {p[1]:.2f}, {p[2]:.2f}) m",
            "nearest obstacle surface point",
        ],
        hoverinfo="text",
    )


def _plan_traces(label, W, k: int, sc: Scenario) -> list:
    W = np.asarray(W, dtype=float)
    style = path_style(k)
    color = style.color
    path = go.Scatter3d(
        x=W[:, 0],
        y=W[:, 1],
        z=W[:, 2],
        mode="lines+markers",
        line=dict(color=color, width=5, dash=style.dash),
        marker=dict(size=4, color=color),
        name=label,
        legendgroup=label,
        text=waypoint_labels(W),
        hovertemplate="%{text}<extra>" + label + "</extra>",
    )
    traces = [path]
    if sc.n_obstacles:
        traces.append(_clearance_trace(_densify(W), sc, label, color, label))
    return traces


def hidden_fraction(sc: Scenario, points, direction) -> float:
    """The share of ``points`` ``(N, 3)`` (NED, m) hidden behind the scenario's obstacles (not
    inflated) when seen from far away along ``direction`` (NED, from the points to the eye)."""
    P = np.asarray(points, dtype=float)
    if len(P) == 0 or sc.n_obstacles == 0:
        return 0.0
    d = np.asarray(direction, dtype=float)
    far = P + d / np.linalg.norm(d) * 2.0 * np.linalg.norm(sc.upper_array - sc.lower_array)
    centers, radii = sc.sphere_arrays(inflated=False)
    lows, highs = sc.box_arrays(inflated=False)
    blocked = np.zeros(len(P), dtype=bool)
    if len(radii):
        blocked |= (sphere_inside_length(P, far, centers, radii) > 0.0).any(axis=1)
    if len(lows):
        blocked |= (box_inside_length(P, far, lows, highs) > 0.0).any(axis=1)
    return float(blocked.mean())


def camera_eye(sc: Scenario, paths) -> tuple[float, float, float]:
    """The first eye of :data:`CAMERA_EYES` that hides at most :data:`CAMERA_TOLERANCE` more of
    the ``paths`` (polylines, NED m) behind the obstacles than the best eye does; the first eye
    when there is no path."""
    if not paths or sc.n_obstacles > CAMERA_MAX_OBSTACLES:
        return CAMERA_EYES[0]
    P = np.vstack([_densify(np.asarray(W, dtype=float)) for W in paths])
    P = P[np.linspace(0, len(P) - 1, min(len(P), CAMERA_SAMPLES)).astype(int)]
    # One box unit of the eye is ext.max() metres on every axis (ratio = ext / ext.max()), and
    # the z axis is drawn reversed (the surface on top): the eye's +z is NED's -z.
    hidden = np.array([hidden_fraction(sc, P, (e[0], e[1], -e[2])) for e in CAMERA_EYES])
    return CAMERA_EYES[int(np.argmax(hidden <= hidden.min() + CAMERA_TOLERANCE))]


def _track_arrays(track):
    """``t`` (s), positions ``(N, 3)`` and cross-track / vertical errors (m) of a
    :class:`~auvopt.sim.TrackingReport` or of its JSON (``auvopt track``) as a mapping."""
    get = track.get if isinstance(track, Mapping) else lambda k: getattr(track, k)
    t = np.asarray(get("t"), dtype=float)
    X = np.asarray(get("states"), dtype=float)[:, :3]
    ct = np.asarray(get("cross_track"), dtype=float)
    vert = np.asarray(get("vertical"), dtype=float)
    return t, X, ct, vert


def _track_traces(track, sc: Scenario, n_before: int) -> tuple[list, list, dict]:
    t, X, ct, vert = _track_arrays(track)
    take = np.unique(np.linspace(0, len(t) - 1, min(len(t), MAX_TRAJECTORY_POINTS)).astype(int))
    hover = [
        f"t = {t[k]:.1f} s<br>({X[k, 0]:.1f}, {X[k, 1]:.1f}, {X[k, 2]:.1f}) m<br>"
        f"cross-track {ct[k]:.3f} m, vertical {vert[k]:.3f} m"
        for k in take
    ]
    flown = go.Scatter3d(
        x=np.round(X[take, 0], 3),
        y=np.round(X[take, 1], 3),
        z=np.round(X[take, 2], 3),
        mode="lines",
        line=dict(
            color=np.round(ct[take], 4),
            colorscale="Plasma",
            width=7,
            cmin=0.0,
            cmax=max(float(ct.max()), 1e-3),
            colorbar=dict(title=dict(text="cross-track<br>error (m)"), x=1.0, len=0.6),
        ),
        name="flown trajectory",
        legendgroup="flown",
        text=hover,
        hovertemplate="%{text}<extra>flown</extra>",
    )
    traces = [flown]
    if sc.n_obstacles:
        traces.append(_clearance_trace(X, sc, "flown", "#000000", "flown"))
    frames_at = np.unique(np.linspace(0, len(t) - 1, min(len(t), N_FRAMES)).astype(int))

    def vehicle(k):
        return go.Scatter3d(
            x=[X[k, 0]],
            y=[X[k, 1]],
            z=[X[k, 2]],
            mode="markers",
            marker=dict(
                size=9, color="#ffdd00", symbol="diamond", line=dict(color="black", width=2)
            ),
            name="vehicle",
            legendgroup="flown",
            hovertext=[f"vehicle at t = {t[k]:.1f} s, cross-track {ct[k]:.3f} m"],
            hoverinfo="text",
        )

    traces.append(vehicle(0))
    index = n_before + len(traces) - 1
    frames = [go.Frame(data=[vehicle(k)], traces=[index], name=f"{t[k]:.3f}") for k in frames_at]
    slider = dict(
        active=0,
        currentvalue=dict(prefix="time t = ", suffix=" s"),
        pad=dict(t=40),
        steps=[
            dict(
                label=f"{t[k]:.0f}",
                method="animate",
                args=[
                    [f"{t[k]:.3f}"],
                    dict(
                        mode="immediate",
                        frame=dict(duration=0, redraw=True),
                        transition=dict(duration=0),
                    ),
                ],
            )
            for k in frames_at
        ],
    )
    return traces, frames, slider


def _robust_traces(robust: Mapping) -> list:
    paths = [np.asarray(p, dtype=float) for p in robust.get("trajectories") or []]
    pts = []
    for P in paths:
        pts += [P[:, :3], np.full((1, 3), np.nan)]
    if not pts:
        return []
    P = np.vstack(pts)
    return [
        go.Scatter3d(
            x=np.round(P[:, 0], 2),
            y=np.round(P[:, 1], 2),
            z=np.round(P[:, 2], 2),
            mode="lines",
            line=dict(color="rgba(90,90,90,0.35)", width=2),
            name=f"sampled flights ({len(paths)})",
            hoverinfo="skip",
        )
    ]


def _robust_summary(robust: Mapping) -> str:
    parts = []
    if robust.get("p_verified") is not None:
        ci = robust.get("p_verified_ci")
        ci_text = f" [{ci[0]:.2f}, {ci[1]:.2f}]" if ci else ""
        parts.append(f"P(verified) = {robust['p_verified']:.3f}{ci_text}")
    if robust.get("p_collision") is not None:
        parts.append(f"P(collision) = {robust['p_collision']:.3f}")
    if robust.get("samples") is not None:
        parts.append(f"{robust['samples']} samples, seed {robust.get('seed', '?')}")
    return ", ".join(parts)


def figure(
    scenario,
    plans: Mapping[str, np.ndarray] | Sequence[np.ndarray] = (),
    track=None,
    robust: Mapping | None = None,
    title: str | None = None,
    margin: bool = True,
) -> go.Figure:
    """The interactive 3D view (a plotly ``Figure``) of ``scenario`` (a :class:`Scenario` or a
    shipped name / TOML path).

    ``plans``: planned paths ``{label: (n, 3) waypoints}`` (or a sequence, labelled "path k"),
    each toggled from the legend.  ``track``: a :class:`~auvopt.sim.TrackingReport` or the JSON of
    ``auvopt track`` as a dict: drawn coloured by its cross-track error, with a time slider that
    moves the vehicle.  ``robust``: a robustness record (:mod:`auvopt.viz.inputs`): its sampled
    flights are drawn, its probabilities go into the title.  ``margin``: add the inflated shells
    (hidden until toggled).  Depth increases downward (NED), everything to scale.
    """
    sc = load_scenario(scenario)
    if not isinstance(plans, Mapping):
        plans = {f"path {k + 1}": W for k, W in enumerate(plans)}
    traces = [_space_trace(sc), *_obstacle_traces(sc, margin)]
    if sc.seabed is not None:
        traces.append(_seabed_trace(sc))
    s, g = sc.start_array, sc.goal_array
    for name, p, color, symbol in (
        ("start", s, "#00a000", "diamond"),
        ("goal", g, "#e00000", "square"),
    ):
        traces.append(
            go.Scatter3d(
                x=[p[0]],
                y=[p[1]],
                z=[p[2]],
                mode="markers",
                marker=dict(size=8, color=color, symbol=symbol),
                name=name,
                hovertext=[f"{name} ({p[0]:.1f}, {p[1]:.1f}, {p[2]:.1f}) m"],
                hoverinfo="text",
            )
        )
    for k, (label, W) in enumerate(plans.items()):
        traces += _plan_traces(label, W, k, sc)
    if robust is not None:
        traces += _robust_traces(robust)
    frames, sliders = [], []
    if track is not None:
        more, frames, slider = _track_traces(track, sc, len(traces))
        traces += more
        sliders = [slider]
    lo, hi = sc.lower_array, sc.upper_array
    ext = hi - lo
    ratio = ext / ext.max()
    n = sc.n_obstacles
    heading = title or (
        f"{sc.name}: {n} obstacle{'' if n == 1 else 's'}"
        + (", seabed from bathymetry" if sc.seabed is not None else "")
    )
    if robust is not None and _robust_summary(robust):
        heading += f" — {_robust_summary(robust)}"
    fig = go.Figure(data=traces, frames=frames)
    frame_note = dict(
        text=FRAME_NOTE,
        xref="paper",
        yref="paper",
        x=0.94,
        y=1.0,
        xanchor="right",
        yanchor="bottom",
        showarrow=False,
        font=dict(size=12, color="#444444"),
    )
    axis = dict(showbackground=True, backgroundcolor="#f4f7fb", gridcolor="#d0d7e2")
    fig.update_layout(
        title=dict(text=heading, x=0.02),
        scene=dict(
            xaxis=dict(
                title=dict(text="x (m)"),
                range=[lo[0], hi[0]],
                tickvals=_ticks(lo[0], hi[0]),
                **axis,
            ),
            yaxis=dict(
                title=dict(text="y (m)"),
                range=[lo[1], hi[1]],
                tickvals=_ticks(lo[1], hi[1], short_of_end=True),
                **axis,
            ),
            zaxis=dict(
                title=dict(text="z (m)"),
                range=[hi[2], lo[2]],
                tickvals=_ticks(lo[2], hi[2]),
                **axis,
            ),
            aspectmode="manual",
            aspectratio=dict(x=ratio[0], y=ratio[1], z=ratio[2]),
            camera=dict(eye=dict(zip("xyz", camera_eye(sc, list(plans.values())), strict=True))),
            domain=dict(x=[0.22, 0.94], y=[0.0, 1.0]),
        ),
        legend=dict(x=0.0, y=0.95, bgcolor="rgba(255,255,255,0.7)", groupclick="togglegroup"),
        margin=dict(l=0, r=0, t=50, b=0),
        sliders=sliders,
        annotations=[frame_note],
        hoverlabel=dict(align="left"),
    )
    return fig


def to_html(fig: go.Figure) -> str:
    """One self-contained HTML page (opens offline): plotly.js embedded in its ``<head>``
    (the gl3d partial bundle when it draws the figure, :func:`auvopt.viz.plotlyjs.plotlyjs_for`;
    compiled eagerly, :data:`COMPILE_HINT`), the WebGL canvas at the screen's pixel ratio
    (:data:`GL_PIXEL_RATIO`), the graph div ``DIV_ID`` filling the window, the page titled as
    the figure."""
    body = fig.to_html(
        include_plotlyjs=False,
        full_html=False,
        div_id=DIV_ID,
        auto_play=False,
        config=dict(displaylogo=False, responsive=True),
        default_height="100vh",
    )
    title = html.escape(re.sub(r"<[^>]+>", "", fig.layout.title.text or "auvopt view"))
    return (
        '<!doctype html>\n<html>\n<head>\n<meta charset="utf-8" />\n'
        f"<title>{title}</title>\n"
        "<style>html, body {height: 100%; margin: 0;}</style>\n"
        f"<script>{COMPILE_HINT}\n{plotlyjs_for(fig)}</script>\n"
        f"<script>Plotly.setPlotConfig({{plotGlPixelRatio: {GL_PIXEL_RATIO}}});</script>\n"
        f"</head>\n<body>\n{body}\n</body>\n</html>\n"
    )
