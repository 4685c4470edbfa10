"""Tracking figures of a closed-loop verification run (the paper's Figures 6 and 7, §10).

Every function takes a :class:`~auvopt.sim.TrackingReport` (and, where obstacles are drawn, an
optional :class:`~auvopt.planning.scenario.Scenario`) and returns a matplotlib ``Figure`` built
without pyplot (no GUI backend needed; ``savefig`` renders with Agg).  NED frame: x north,
y east, z depth, drawn increasing downward.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from auvopt.experiments.scene import (
    add_lod_note,
    draw_obstacles_2d,
    draw_obstacles_3d,
    obstacle_ranking,
    setup_axes_3d,
)

__all__ = [
    "TIME_COLUMNS",
    "controls_figure",
    "errors_figure",
    "heading_pitch_figure",
    "m4_indices",
    "projections_figure",
    "save_tracking_figures",
    "tracking_figures",
    "trajectory_3d_figure",
]

PLANNED_STYLE = dict(color="tab:blue", ls="--", lw=1.4, marker="o", ms=4, label="planned path")
ACTUAL_STYLE = dict(color="tab:red", lw=1.4, label="AUV trajectory")
_AXIS = {0: "x north (m)", 1: "y east (m)", 2: "z depth (m)"}


TIME_COLUMNS = 3000
"""Time series longer than ``4 * TIME_COLUMNS`` samples are drawn through their M4 selection over
this many equal time columns: about 2.6 a pixel column of the figures' 9 in axes at 130 dpi."""


def m4_indices(t: np.ndarray, y: np.ndarray, columns: int = TIME_COLUMNS) -> np.ndarray:
    """Sample indices that draw the line of all of ``(t, y)`` at up to ``columns`` pixel columns:
    in each of ``columns`` equal intervals of ``t`` (increasing, s), its first, last, smallest and
    largest sample (M4: U. Jugel et al., *M4: a visualization-oriented time series data
    aggregation*, VLDB 2014).  Exact for lines without anti-aliasing; with it, at about 3 columns
    a pixel, under 2 % of a noisy line's pixels change by more than 96/255 (tested).  Every index
    when there are at most ``4 * columns`` samples."""
    n = len(t)
    if n <= 4 * columns:
        return np.arange(n)
    span = max(float(t[-1] - t[0]), 1e-300)
    col = np.minimum(((t - t[0]) * (columns / span)).astype(np.int64), columns - 1)
    first = np.flatnonzero(np.r_[True, col[1:] != col[:-1]])
    last = np.r_[first[1:], n] - 1
    order = np.lexsort((y, col))  # by column, then by value (NaN last)
    return np.unique(np.concatenate([first, last, order[first], order[last]]))


def _plot_series(ax, t, y, **style):
    """``ax.plot(t, y)`` through :func:`m4_indices` (long flights: a few times fewer vertices for
    Agg and for the legend's ``loc="best"`` search, the same line to the eye)."""
    k = m4_indices(t, y)
    return ax.plot(t[k], y[k], **style)


def _status(report) -> str:
    return "verified" if report.verified else "NOT verified"


def _switch_times(report) -> np.ndarray:
    seg = report.segment
    return report.t[1:][seg[1:] != seg[:-1]]


def _mark_switches(ax, report, label=True):
    for i, ts in enumerate(_switch_times(report)):
        ax.axvline(
            ts, color="0.6", lw=0.8, ls=":", label="segment switch" if label and i == 0 else None
        )


_TIGHTEST_STYLE = {
    "obstacles": dict(marker="X", color="magenta"),
    "surface": dict(marker="v", color="tab:cyan"),
    "seabed": dict(marker="P", color="saddlebrown"),
}


def _hazards(report, scenario) -> list[str]:
    """The hazards of the scenario whose tightest pass the figures mark."""
    if scenario is None or not report.margins:
        return []
    out = ["obstacles"] if scenario.n_obstacles else []
    if scenario.min_depth > 0:
        out.append("surface")
    if scenario.seabed is not None or scenario.min_altitude > 0:
        out.append("seabed")
    return out


def _mark_tightest(ax, report, scenario, axes_idx=None):
    """Mark, for every hazard, where the flight came closest to it (clearance and margin)."""
    for hazard in _hazards(report, scenario):
        m = report.margins[hazard]
        if m["tightest_point"] is None:
            continue
        p = np.array(m["tightest_point"])
        coords = p[:, None] if axes_idx is None else (p[axes_idx[0]], p[axes_idx[1]])
        ax.plot(
            *coords,
            ls="none",
            ms=11,
            mec="k",
            mew=0.8,
            zorder=5,
            label=f"tightest {hazard}: {m['clearance']:.2f} m (margin {m['margin']:g} m)",
            **_TIGHTEST_STYLE[hazard],
        )


def _seabed_profile(ax, report, scenario, i):
    """In an xz / yz view: the seabed under the AUV, its altitude margin and min_depth."""
    hazards = _hazards(report, scenario)
    X = report.states
    if "seabed" in hazards:
        from auvopt.sim.margins import seabed_clearances

        bed = seabed_clearances(X[:, :3], scenario) + X[:, 2]
        ax.plot(X[:, i], bed, color="saddlebrown", lw=1.2, label="seabed under the AUV")
        if scenario.min_altitude > 0:
            ax.plot(
                X[:, i],
                bed - scenario.min_altitude,
                color="saddlebrown",
                ls=":",
                lw=1.0,
                label=f"min_altitude {scenario.min_altitude:g} m above it",
            )
    if "surface" in hazards:
        ax.axhline(
            scenario.min_depth,
            color="tab:cyan",
            ls=":",
            lw=1.0,
            label=f"min_depth {scenario.min_depth:g} m",
        )


def _endpoints_3d(ax, W):
    kw = dict(ls="none", mec="k", mew=0.6, clip_on=False)
    ax.plot(*W[0][:, None], marker="^", color="tab:green", ms=10, label="start", **kw)
    ax.plot(*W[-1][:, None], marker="*", color="gold", ms=15, label="goal", **kw)


def trajectory_3d_figure(report, scenario=None, ranking=None) -> Figure:
    """3D view: planned polyline, tracked trajectory and (to scale) the scenario's obstacles
    (a large scene's by ``ranking``, default :func:`~auvopt.experiments.scene.obstacle_ranking`
    against the waypoints)."""
    fig = Figure(figsize=(9, 7.5))
    fig.subplots_adjust(left=0.0, right=0.95, bottom=0.03, top=0.95)
    ax = fig.add_subplot(projection="3d")
    W, X = report.waypoints, report.states
    if scenario is not None:
        if ranking is None:
            ranking = obstacle_ranking(scenario, W)
        draw_obstacles_3d(ax, scenario, alpha=0.22, ranking=ranking)
        setup_axes_3d(ax, scenario)
    else:
        pts = np.vstack([W, X[:, :3]])
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        half = max(float((hi - lo).max()) / 2, 1.0)
        mid = (lo + hi) / 2
        ax.set_xlim(mid[0] - half, mid[0] + half)
        ax.set_ylim(mid[1] - half, mid[1] + half)
        ax.set_zlim(mid[2] + half, mid[2] - half)
        ax.set_box_aspect((1, 1, 1))
        ax.set_xlabel(_AXIS[0])
        ax.set_ylabel(_AXIS[1])
        ax.set_zlabel(_AXIS[2])
    ax.plot(X[:, 0], X[:, 1], X[:, 2], **ACTUAL_STYLE)
    ax.plot(W[:, 0], W[:, 1], W[:, 2], **PLANNED_STYLE)
    _endpoints_3d(ax, W)
    _mark_tightest(ax, report, scenario)
    where = f" — {scenario.name}" if scenario is not None else ""
    ax.set_title(f"Closed-loop tracking{where} ({_status(report)})")
    ax.legend(loc="upper left", fontsize=8)
    _note(fig, scenario)
    return fig


def _note(fig, scenario) -> None:
    """The level-of-detail caption of a large scene (:func:`auvopt.experiments.scene.lod_note`)."""
    if scenario is not None:
        add_lod_note(fig, scenario)


def projections_figure(report, scenario=None, ranking=None) -> Figure:
    """xy, xz and yz projections of planned and tracked paths over the obstacles (to scale; a
    large scene's by ``ranking``, as :func:`trajectory_3d_figure`)."""
    fig = Figure(figsize=(14, 6.8), layout="constrained")
    grid = fig.add_gridspec(2, 2, width_ratios=(1.0, 1.3))
    axes = [fig.add_subplot(grid[:, 0]), fig.add_subplot(grid[0, 1]), fig.add_subplot(grid[1, 1])]
    W, X = report.waypoints, report.states
    if scenario is not None and ranking is None:
        ranking = obstacle_ranking(scenario, W)
    for ax, plane, (i, j) in zip(axes, ("xy", "xz", "yz"), ((0, 1), (0, 2), (1, 2)), strict=True):
        if scenario is not None:
            draw_obstacles_2d(ax, scenario, plane, alpha=0.3, ranking=ranking)
        else:
            ax.set_aspect("equal", adjustable="datalim")
            ax.set_xlabel(_AXIS[i])
            ax.set_ylabel(_AXIS[j])
            if j == 2:
                ax.invert_yaxis()
        ax.plot(X[:, i], X[:, j], **ACTUAL_STYLE)
        ax.plot(W[:, i], W[:, j], **PLANNED_STYLE)
        ax.plot(W[0, i], W[0, j], "^", color="tab:green", ms=8, label="start")
        ax.plot(W[-1, i], W[-1, j], "*", color="k", ms=11, label="goal")
        if j == 2:
            _seabed_profile(ax, report, scenario, i)
        _mark_tightest(ax, report, scenario, (i, j))
        ax.set_title(f"{plane} projection")
        ax.grid(alpha=0.3)
    axes[0].legend(loc="best", fontsize=8)
    handles = [h for h in axes[1].get_lines() if str(h.get_label()).startswith(("seabed", "min_"))]
    if handles:
        axes[1].legend(handles=handles, loc="lower left", fontsize=7)
    where = f" — {scenario.name}" if scenario is not None else ""
    fig.suptitle(f"Planned vs tracked path, projections{where} (obstacles not inflated)")
    _note(fig, scenario)
    return fig


def _time_axes(height: float, rows: int):
    """``(figure, axes)``: ``rows`` panels over a shared time axis, 10 in wide and ``height`` in
    high."""
    fig = Figure(figsize=(10, height), layout="constrained")
    return fig, fig.subplots(rows, 1, sharex=True)


def _finish_time_axes(report, axes) -> None:
    """The time label under the last panel; segment switches, a grid and a legend on each."""
    axes[-1].set_xlabel("time t (s)")
    for ax in axes:
        _mark_switches(ax, report)
        ax.grid(alpha=0.3)
        ax.legend(loc="best", fontsize=8)


def heading_pitch_figure(report) -> Figure:
    """Desired vs actual heading ψ and pitch θ (deg) over time, segment switches marked."""
    fig, (ax_psi, ax_th) = _time_axes(6.5, 2)
    psi = report.psi
    psi_d = psi + np.arctan2(np.sin(report.psi_d - psi), np.cos(report.psi_d - psi))
    _plot_series(
        ax_psi, report.t, np.degrees(psi_d), color="tab:blue", ls="--", label="desired ψ_d"
    )
    _plot_series(ax_psi, report.t, np.degrees(psi), color="tab:red", label="actual ψ")
    ax_psi.set_ylabel("heading ψ (deg)")
    ax_psi.set_title("Heading: desired vs actual")
    _plot_series(
        ax_th, report.t, np.degrees(report.theta_d), color="tab:blue", ls="--", label="desired θ_d"
    )
    _plot_series(ax_th, report.t, np.degrees(report.theta), color="tab:red", label="actual θ")
    ax_th.set_ylabel("pitch θ (deg, nose up +)")
    ax_th.set_title("Pitch: desired vs actual")
    _finish_time_axes(report, (ax_psi, ax_th))
    return fig


def errors_figure(report) -> Figure:
    """Tracking errors over time: offsets from the polyline and path-frame errors y_e, z_e."""
    fig, (ax_off, ax_pf) = _time_axes(6.5, 2)
    _plot_series(
        ax_off, report.t, report.cross_track, color="tab:red", label="cross-track (horizontal)"
    )
    _plot_series(ax_off, report.t, report.vertical, color="tab:purple", label="vertical")
    ax_off.set_ylabel("offset from planned path (m)")
    ax_off.set_title(
        f"Deviation from the polyline — cross-track RMS {report.cross_track_rms:.2f} m "
        f"(max {report.cross_track_max:.2f}), vertical RMS {report.vertical_rms:.2f} m "
        f"(max {report.vertical_max:.2f})"
    )
    _plot_series(
        ax_pf, report.t, report.path_errors[:, 1], color="tab:orange", label="y_e (> 0: right)"
    )
    _plot_series(
        ax_pf, report.t, report.path_errors[:, 2], color="tab:cyan", label="z_e (> 0: below)"
    )
    ax_pf.axhline(0.0, color="k", lw=0.6)
    ax_pf.set_ylabel("path-frame error (m)")
    ax_pf.set_title("Cross- and vertical-track errors in the active segment's frame")
    _finish_time_axes(report, (ax_off, ax_pf))
    return fig


def controls_figure(report) -> Figure:
    """Control inputs τ_u, τ_q, τ_r over time with the actuator limits."""
    fig, axes = _time_axes(7.5, 3)
    s = report.settings
    rows = (
        ("τ_u (N)", s["tau_u_max"], "surge force"),
        ("τ_q (N·m)", s["tau_q_max"], "pitch moment"),
        ("τ_r (N·m)", s["tau_r_max"], "yaw moment"),
    )
    for i, (ax, (label, lim, what)) in enumerate(zip(axes, rows, strict=True)):
        _plot_series(ax, report.t, report.taus[:, i], color="tab:green", label=f"applied {what}")
        peak = float(np.abs(report.taus[:, i]).max())
        top = 1.15 * max(min(lim, 4.0 * peak), peak, 1e-6)
        off = " (off scale)" if lim > top else ""
        ax.axhline(lim, color="k", ls="--", lw=0.8, label=f"actuator limit ±{lim:g}{off}")
        ax.axhline(-lim, color="k", ls="--", lw=0.8)
        ax.set_ylim(-top, top)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        _mark_switches(ax, report, label=False)
        ax.legend(loc="upper right", fontsize=8)
    axes[-1].set_xlabel("time t (s)")
    axes[0].set_title(
        f"Control inputs — effort ∫Σ(τ/τ_max)² dt = {report.control_effort:.2f} s, "
        f"saturated {100 * report.saturated.mean():.1f} % of the time"
    )
    return fig


def tracking_figures(report, scenario=None) -> dict[str, Figure]:
    """All tracking figures by name: ``trajectory_3d``, ``projections``, ``heading_pitch``,
    ``errors``, ``controls`` (the two obstacle views share one ranking of the obstacles)."""
    ranking = None if scenario is None else obstacle_ranking(scenario, report.waypoints)
    return {
        "trajectory_3d": trajectory_3d_figure(report, scenario, ranking),
        "projections": projections_figure(report, scenario, ranking),
        "heading_pitch": heading_pitch_figure(report),
        "errors": errors_figure(report),
        "controls": controls_figure(report),
    }


def save_tracking_figures(report, scenario, out_dir, dpi: int = 120) -> list[Path]:
    """Write every tracking figure as ``track_<name>.png`` into ``out_dir``; returns the paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, fig in tracking_figures(report, scenario).items():
        path = out / f"track_{name}.png"
        fig.savefig(path, dpi=dpi)
        paths.append(path)
    return paths
