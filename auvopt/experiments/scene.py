"""Drawing a scenario in matplotlib: obstacles to scale, NED axes with depth pointing down.

Shared by the planning and the tracking figures so that every 3D view looks the same.
"""

from __future__ import annotations

import numpy as np
from mpl_toolkits.mplot3d.art3d import Poly3DCollection

from auvopt.planning.scenario import Scenario

__all__ = [
    "draw_obstacles_2d",
    "draw_obstacles_3d",
    "draw_seabed_2d",
    "draw_seabed_3d",
    "setup_axes_3d",
]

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


def draw_obstacles_3d(ax, scenario: Scenario, inflated: bool = False, alpha: float = 0.25):
    """Spheres as surfaces and boxes as shaded faces, to scale (inflated by the margin or not),
    over the seabed when the scenario has one."""
    draw_seabed_3d(ax, scenario)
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


def setup_axes_3d(ax, scenario: Scenario, title: str = ""):
    """Axis labels with units, the space as limits, equal aspect, depth increasing downward."""
    lo, hi = scenario.lower_array, scenario.upper_array
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_zlim(hi[2], lo[2])  # z is depth (NED): down is down
    ax.set_box_aspect(hi - lo, zoom=1.15)
    ax.set_xlabel("x north (m)", labelpad=8)
    ax.set_ylabel("y east (m)", labelpad=8)
    ax.set_zlabel("z depth (m)", labelpad=4)
    ax.view_init(elev=28, azim=-60)
    if title:
        ax.set_title(title)


def draw_obstacles_2d(ax, scenario: Scenario, plane: str, inflated: bool = False, alpha=0.3):
    """Obstacle outlines projected on ``plane`` ("xy", "xz" or "yz"), to scale."""
    from matplotlib.patches import Circle, Rectangle

    i, j = _PLANES[plane]
    if plane == "xy" and not inflated:
        draw_seabed_2d(ax, scenario)
    centers, radii = scenario.sphere_arrays(inflated=inflated)
    for c, r in zip(centers, radii, strict=True):
        ax.add_patch(Circle((c[i], c[j]), r, color=SPHERE_COLOR, alpha=alpha, lw=0))
    lows, highs = scenario.box_arrays(inflated=inflated)
    for lo, hi in zip(lows, highs, strict=True):
        ax.add_patch(
            Rectangle((lo[i], lo[j]), hi[i] - lo[i], hi[j] - lo[j], color=BOX_COLOR, alpha=alpha)
        )
    names = {0: "x north (m)", 1: "y east (m)", 2: "z depth (m)"}
    lo, hi = scenario.lower_array, scenario.upper_array
    ax.set_xlim(lo[i], hi[i])
    ax.set_ylim((hi[j], lo[j]) if j == 2 else (lo[j], hi[j]))
    ax.set_aspect("equal")
    ax.set_xlabel(names[i])
    ax.set_ylabel(names[j])
