"""Planning figures: best paths in 3D (paper Figure 5) and convergence (paper Figure 4)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from matplotlib.figure import Figure

from auvopt.experiments.scene import (
    add_lod_note,
    draw_obstacles_2d,
    draw_obstacles_3d,
    obstacle_ranking,
    seabed_under,
    setup_axes_3d,
)
from auvopt.experiments.styles import path_style

__all__ = ["convergence_figure", "paths_figure", "step_interp"]

COLUMN_GAP = 0.15
"""The gap between the 3D view and the top view (constrained layout's ``wspace``, a fraction
of the mean column width): the 3D view's depth label keeps clear of the top view's y label."""


def paths_figure(
    scenario,
    paths: Mapping[str, np.ndarray],
    title: str | None = None,
    feasible: Mapping[str, bool] | None = None,
):
    """The given waypoint polylines ``{label: (N, 3)}`` in 3D over the obstacles, with xy and xz
    projections.  ``feasible[label] = False`` draws that path dashed with hollow markers and adds
    "INFEASIBLE" to its label; start (green triangle) and goal (red star) as in every figure."""
    fig = Figure(figsize=(14, 9.5), layout="constrained")
    # the 3D view's depth label stands out of its cell, which the layout's padding does not
    # clear: a column gap that does (on flat and deep spaces alike)
    fig.get_layout_engine().set(wspace=COLUMN_GAP)
    gs = fig.add_gridspec(2, 2, height_ratios=[3, 1.25], width_ratios=[1.35, 1])
    ax3 = fig.add_subplot(gs[0, 0], projection="3d")
    focus = np.vstack([np.asarray(P, dtype=float) for P in paths.values()]) if paths else None
    ranking = obstacle_ranking(scenario, focus)
    draw_obstacles_3d(ax3, scenario, ranking=ranking)
    axes2 = [fig.add_subplot(gs[0, 1]), fig.add_subplot(gs[1, :])]
    for ax, plane in zip(axes2, ("xy", "xz"), strict=True):
        draw_obstacles_2d(ax, scenario, plane, inflated=True, alpha=0.12, ranking=ranking)
        draw_obstacles_2d(ax, scenario, plane, ranking=ranking)
    for k, (label, P) in enumerate(paths.items()):
        P = np.asarray(P)
        st = path_style(k)
        c = st.color
        ok = True if feasible is None else bool(feasible.get(label, True))
        style = {"ls": st.ls} if ok else {"ls": st.ls, "mfc": "none", "alpha": 0.6, "lw": 1.0}
        shown = label if ok else f"{label} — INFEASIBLE"
        kw = {"lw": 1.6, **style}
        ax3.plot(P[:, 0], P[:, 1], P[:, 2], marker="o", color=c, ms=3, label=shown, **kw)
        for ax, (i, j) in zip(axes2, ((0, 1), (0, 2)), strict=True):
            ax.plot(P[:, i], P[:, j], marker="o", color=c, ms=3, label=shown, **kw)
        if k == 0 and scenario.seabed is not None:
            d, bed = seabed_under(scenario, P)
            axes2[1].plot(d, bed, color="saddlebrown", lw=1.0, ls=(0, (1, 1)),
                          label=f"seabed under {label}")  # fmt: skip
    for ax, (i, j) in zip([ax3, *axes2], ((0, 1), (0, 1), (0, 2)), strict=True):
        s, g = np.array(scenario.start), np.array(scenario.goal)
        if ax is ax3:
            ax.scatter(*s, color="g", marker="^", s=50, label="start")
            ax.scatter(*g, color="r", marker="*", s=80, label="goal")
        else:
            ax.plot(s[i], s[j], "g^", ms=8)
            ax.plot(g[i], g[j], "r*", ms=11)
    setup_axes_3d(ax3, scenario, "3D view")
    axes2[0].set_title("top view (xy)")
    axes2[1].set_title("side view (xz), depth down")
    ax3.legend(loc="upper left", fontsize=8)
    if scenario.seabed is not None:
        seabed = [(h, t) for h, t in zip(*axes2[1].get_legend_handles_labels(), strict=True)
                  if t.startswith("seabed")]  # fmt: skip
        axes2[1].legend(*zip(*seabed, strict=True), loc="lower left", fontsize=7)
    fig.suptitle(title or f"Planned paths — {scenario.name} (obstacles: grey/brown; light: margin)")
    add_lod_note(fig, scenario, width=200)
    return fig


def convergence_figure(
    scenario_name: str,
    curves: Mapping[str, Sequence[tuple[np.ndarray, np.ndarray]]],
    title: str | None = None,
):
    """Best-so-far fitness against evaluations (the paper's Figure 4): per algorithm the median
    over runs (line) and the 25th–75th percentile band.  Left: the whole range on a log axis
    (infeasible paths score above w3 = 100); right: the feasible range, where the lengths differ.

    ``curves`` maps a label to a list of ``(history_evals, history)`` pairs, one per run; runs are
    put on a common evaluation grid step-wise (the best so far holds until improved).
    """
    fig = Figure(figsize=(13, 5), layout="constrained")
    ax_all, ax_zoom = fig.subplots(1, 2)
    finals = []
    for label, runs in curves.items():
        grid = np.unique(np.concatenate([np.asarray(e) for e, _ in runs]))
        values = np.array([step_interp(grid, np.asarray(e), np.asarray(h)) for e, h in runs])
        q25, median, q75 = np.nanpercentile(values, [25, 50, 75], axis=0)
        finals.append(np.nanmin(values[:, -1]))
        n = f"{label} (median of {len(runs)})" if len(runs) > 1 else f"{label} (1 run)"
        for ax in (ax_all, ax_zoom):
            (line,) = ax.plot(grid, median, lw=1.6, label=n)
            if len(runs) > 1:
                ax.fill_between(grid, q25, q75, color=line.get_color(), alpha=0.1, lw=0)
    ax_all.set_yscale("log")
    ax_all.set_ylabel("best-so-far fitness F (penalty form, log scale)")
    ax_all.set_title("whole range (F > 100: no feasible path yet)")
    low = min(finals)
    ax_zoom.set_ylim(low - 0.02 * abs(low), low + 0.5)
    ax_zoom.set_ylabel("best-so-far fitness F (feasible range)")
    ax_zoom.set_title("feasible range")
    for ax in (ax_all, ax_zoom):
        ax.set_xlabel("function evaluations")
        ax.grid(True, which="both", alpha=0.3)
    handles, labels = ax_zoom.get_legend_handles_labels()
    fig.legend(handles, labels, fontsize=8, loc="outside right upper")
    bands = any(len(runs) > 1 for runs in curves.values())
    what = "median over runs, band: 25th–75th percentile" if bands else "one run, no band"
    fig.suptitle(title or f"Convergence on {scenario_name} ({what})")
    return fig


def step_interp(grid, evals, values):
    """A run's best-so-far ``values`` (recorded at evaluation counts ``evals``) read at every
    count of ``grid``: the last value recorded at or before it, NaN before the first."""
    idx = np.searchsorted(evals, grid, side="right") - 1
    out = np.where(idx >= 0, values[np.clip(idx, 0, None)], np.nan)
    return out
