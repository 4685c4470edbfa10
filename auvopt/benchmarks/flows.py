"""Flow benchmark: the default planner's ``--objective time`` against the optimal time.

The cases (``flow_cases/``, :mod:`auvopt.benchmarks.flow_scenes`): dabry's catalogue of named
flows (Schnitzler et al., IEEE L-CSS 2023) with dabry's extremals refined to the exact target,
a uniform current with a closed form, and two 3D flows of our own where depth matters, their
optima by collocation (``flow_cases/reference.json``, made by ``flow_cases/make_reference.py``).

For each case and waypoint count the default planner plans with ``objective="time"`` at the
budget of ``auvopt plan``; the planned polyline's *true* travel time is integrated leg by leg
through the case's analytic field at the vehicle's time with ``scipy.integrate.solve_ivp``
(:func:`auvopt.benchmarks.zermelo.polyline_time`, not the planner's code); the row gives its
ratio to the optimum, the planner's feasibility and planned time, the planning time, and the
closed-loop flight (:func:`auvopt.sim.simulate`, as ``auvopt track``) against the plan.  Per case,
``polyline 32`` is the optimal path itself cut into 32 equal-time legs and flown the same way:
the floor that a 32-waypoint polyline can reach.

``python -m auvopt.benchmarks.flows --out DIR`` (``--quick``: :data:`QUICK_CASES` at 5 waypoints,
at :data:`QUICK_BUDGET`).
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from auvopt.benchmarks.default_planner import PLAN_BUDGET
from auvopt.benchmarks.flow_scenes import CASES_DIR, THIN_DEPTH, field_metres, scene_path
from auvopt.benchmarks.zermelo import VEHICLE_SPEED, flow, polyline_time
from auvopt.experiments.output import AtomicOutput
from auvopt.experiments.registry import DEFAULT_ALGORITHM
from auvopt.experiments.runner import Budget, plan
from auvopt.planning.scenario import load_scenario

__all__ = ["QUICK_BUDGET", "QUICK_CASES", "WAYPOINTS", "format_table", "reference", "run"]

WAYPOINTS = (5, 16, 32)
QUICK_CASES = ("uniform", "moving_vortex")
"""``--quick`` (a smoke run): one steady and one unsteady case, at 5 waypoints, tracked."""
QUICK_BUDGET = 5_000
"""``--quick``: the default planner's budget (its flow stage is unchanged)."""
"""Free waypoint counts of every case."""


def reference(base: Path = CASES_DIR) -> dict:
    """The committed reference records, by case name."""
    return json.loads((base / "reference.json").read_text(encoding="utf-8"))["cases"]


def _metres(case, scaled) -> np.ndarray:
    W = np.asarray(scaled, dtype=float) * case.metres_per_unit
    if W.shape[1] == 2:
        W = np.column_stack((W, np.full(len(W), THIN_DEPTH / 2)))
    return W


def polyline_floor(name: str, entry: dict, n_legs: int = 32) -> float | None:
    """True time of the optimal path cut into ``n_legs`` equal-time legs, over the optimum
    (``None`` where a leg of it cannot be made good: the optimum drifts in a current faster
    than the vehicle)."""
    case = flow(name)
    t = np.asarray(entry["path_times"])
    P = np.asarray(entry["path_scaled"])
    tk = np.linspace(0.0, t[-1], n_legs + 1)
    W = _metres(case, np.column_stack([np.interp(tk, t, P[:, j]) for j in range(P.shape[1])]))
    T, ok, _ = polyline_time(W, field_metres(case), VEHICLE_SPEED)
    return T / entry["t_refined_s"] if ok else None


def trajectory_truth(traj, velocity, goal) -> dict:
    """The plan's trajectory judged in the analytic field, independently of the planner.

    ``path_s``: its node polyline flown leg by leg at the vehicle's speed (:func:`polyline_time`,
    the vehicle crabbing onto each chord; ``None`` where a chord cannot be made good); ``miss_m``:
    the distance from the goal at which its controls (water velocity per interval), integrated
    open loop through the analytic field by DOP853 from the departure, end."""
    from scipy.integrate import solve_ivp

    T, ok, _ = polyline_time(traj.p, velocity, VEHICLE_SPEED, t0=traj.departure)
    W = traj.water_velocity
    p = np.asarray(traj.p[0], dtype=float)
    for k, w in enumerate(W):
        sol = solve_ivp(
            lambda t, y, w=w: w + velocity(t, y[None, :])[0],
            (traj.t[k], traj.t[k + 1]),
            p,
            method="DOP853",
            rtol=1e-9,
            atol=1e-6,
        )
        p = sol.y[:, -1]
    return {"path_s": T if ok else None, "miss_m": float(np.linalg.norm(p - np.asarray(goal)))}


def track_plan(r, scenario):
    """Fly a plan as ``auvopt track`` does: a plan with a trajectory in time from its departure
    (``guidance="trajectory"``, :mod:`auvopt.guidance.trajectory`); else its waypoints with the
    lookahead law.  ``(report, planned time)``."""
    from auvopt.sim import simulate

    if r.flow is not None:
        traj = r.flow.trajectory
        rep = simulate(
            traj.p,
            scenario,
            guidance="trajectory",
            start_time=traj.departure,
            reference=(traj.t, traj.water_velocity),
        )
        return rep, traj.duration
    return simulate(r.waypoints, scenario), r.report.time


def run(quick: bool = False, cases=None, waypoints=None, seed: int = 1, track: bool = True) -> dict:
    """``{"n_evals", "seed", "waypoints", "cases": {name: {..., "rows": [...]}}}``.

    Each plan is made as ``auvopt plan SCENE --objective time --waypoints N`` makes it
    (:func:`auvopt.experiments.runner.plan`, its budget, seed and swarm size) and flown as
    ``auvopt track`` flies it (:func:`track_plan`)."""
    refs = reference()
    names = list(cases or (QUICK_CASES if quick else refs))
    counts = list(waypoints or ((5,) if quick else WAYPOINTS))
    budget = QUICK_BUDGET if quick else PLAN_BUDGET
    out = {"n_evals": budget, "seed": seed, "waypoints": counts, "cases": {}}
    for name in names:
        entry = refs[name]
        case = flow(name)
        truth = field_metres(case)
        scenario = load_scenario(str(scene_path(name)))
        t_opt = entry["t_refined_s"]
        rows = []
        for n in counts:
            wall0, cpu0 = time.perf_counter(), time.process_time()
            r = plan(
                scenario,
                DEFAULT_ALGORITHM,
                budget=Budget(budget),
                seed=seed,
                n_waypoints=n,
                objective="time",
            )
            wall, cpu = time.perf_counter() - wall0, time.process_time() - cpu0
            traj = None if r.flow is None else r.flow.trajectory
            T, ok, leg = polyline_time(r.waypoints, truth, VEHICLE_SPEED)
            tt = None if traj is None else trajectory_truth(traj, truth, scenario.goal)
            row = {
                "waypoints": n,
                "feasible": bool(r.feasible),
                "has_trajectory": traj is not None,
                "trajectory_seed": None if r.flow is None else r.flow.seed,
                "waypoints_from_trajectory": None if r.flow is None else r.flow.resampled,
                "planned_s": traj.duration if traj is not None else r.report.time,
                "true_s": T if ok else None,
                "true_feasible": ok,
                "first_failed_leg": leg,
                "ratio": T / t_opt if ok else None,
                "trajectory_ratio": None if traj is None else traj.duration / t_opt,
                "trajectory_miss_m": None if tt is None else tt["miss_m"],
                "trajectory_path_s": None if tt is None else tt["path_s"],
                "trajectory_path_ratio": (
                    None if tt is None or tt["path_s"] is None else tt["path_s"] / t_opt
                ),
                "plan_time_s": r.time_s,
                "wall_s": wall,
                "cpu_s": cpu,
                "tracked": False,
                "flown_s": None,
                "verified": None,
                "path": np.asarray(r.waypoints).tolist(),
                "trajectory_p": None if traj is None else traj.p.tolist(),
            }
            if track and r.feasible:
                rep, planned = track_plan(r, scenario)
                row["tracked"] = True
                row["flown_s"] = rep.time_to_goal
                row["flown_over_planned"] = (
                    rep.time_to_goal / planned if rep.time_to_goal is not None and planned else None
                )
                row["verified"] = bool(rep.verified)
            rows.append(row)
        out["cases"][name] = {
            "source": entry["source"],
            "unsteady": entry["unsteady"],
            "method": entry.get("method"),
            "optimum_s": t_opt,
            "dabry_raw_s": (
                entry["dabry"]["t_raw"] * entry["scaling"]["seconds_per_unit"]
                if "dabry" in entry
                else None
            ),
            "polyline_32_ratio": polyline_floor(name, entry),
            "rows": rows,
        }
    return out


def paths_figure(result: dict):
    """Per case: the current (arrows, at t = 0, clipped at 3 U), the optimal path and the
    planned ones; a plan view, or for a 3D case a north-depth section through the track."""
    from matplotlib.figure import Figure

    refs = reference()
    names = list(result["cases"])
    cols = 3
    rows = (len(names) + cols - 1) // cols
    fig = Figure(figsize=(5.2 * cols, 4.6 * rows), layout="constrained")
    axes = fig.subplots(rows, cols, squeeze=False).ravel()
    for ax in axes[len(names) :]:
        ax.set_visible(False)
    for ax, name in zip(axes, names, strict=False):
        case, entry = flow(name), refs[name]
        sc = load_scenario(str(scene_path(name)))
        lo, hi = np.asarray(sc.lower), np.asarray(sc.upper)
        side = case.scaled_init.size == 3  # depth matters: a vertical section along the track
        h, v = (0, 2) if side else (1, 0)
        gh, gv = np.meshgrid(np.linspace(lo[h], hi[h], 19), np.linspace(lo[v], hi[v], 15))
        P = np.tile((np.asarray(sc.start) + np.asarray(sc.goal)) / 2, (gh.size, 1))
        P[:, h], P[:, v] = gh.ravel(), gv.ravel()
        V = field_metres(case)(0.0, P)
        speed = np.linalg.norm(V, axis=1)
        cap = np.minimum(speed, 3 * VEHICLE_SPEED) / np.maximum(speed, 1e-12)  # cores: clipped
        ax.quiver(P[:, h], P[:, v], cap * V[:, h], cap * V[:, v], color="0.75", width=0.003)
        opt = _metres(case, entry["path_scaled"])
        ax.plot(opt[:, h], opt[:, v], "k-", lw=2.2, label=f"optimum {entry['t_refined_s']:.0f} s")
        for r in result["cases"][name]["rows"]:
            W = np.asarray(r["path"])
            lab = f"{r['waypoints']} wp: " + (
                f"{r['ratio']:.3f}x" if r["ratio"] is not None else "infeasible"
            )
            if r.get("trajectory_ratio") is not None:
                lab += f", trajectory (dotted) {r['trajectory_ratio']:.4f}x"
            (line,) = ax.plot(W[:, h], W[:, v], ".-", lw=1, ms=3, label=lab)
            if r.get("trajectory_p") is not None:
                P = np.asarray(r["trajectory_p"])
                ax.plot(P[:, h], P[:, v], ":", color=line.get_color(), lw=1.2)
        for c in case.circles:
            cx, cy = case.scaled(c[:2]) * case.metres_per_unit
            rad = c[2] / case.length_scale * case.metres_per_unit
            t = np.linspace(0, 2 * np.pi, 60)
            ax.fill(cy + rad * np.sin(t), cx + rad * np.cos(t), color="0.4", alpha=0.5)
        for blo, bhi in case.boxes:
            ax.fill_between([blo[h], bhi[h]], blo[v], bhi[v], color="0.4", alpha=0.5)
        ax.set_xlim(lo[h], hi[h])
        ax.set_ylim(lo[v], hi[v])
        if side:
            ax.invert_yaxis()
            ax.set_xlabel("north x (m)")
            ax.set_ylabel("depth z (m)")
        else:
            ax.set_aspect("equal")
            ax.set_xlabel("east y (m)")
            ax.set_ylabel("north x (m)")
        view = "section along the track" if side else "plan view"
        when = "unsteady, field at t = 0" if case.unsteady else "steady"
        ax.set_title(f"{name} ({when}; {view})", fontsize=10)
        ax.legend(fontsize=7, loc="best")
    fig.suptitle(
        "Flow benchmark: optimal path (black) and the default planner's waypoints and "
        "trajectory, objective time"
    )
    return fig


def _f(v, fmt: str, none: str = "—") -> str:
    return none if v is None else format(v, fmt)


def format_table(result: dict) -> str:
    """The results as a Markdown table."""
    lines = [
        f"`auvopt plan --objective time` (default planner, seed {result['seed']}: the flow stage "
        f"first, the swarm on {result['n_evals']:,} evaluations only where the flow stage's "
        "trajectory is unverified or its waypoints fail §4), flown as `auvopt track` flies it "
        "(a trajectory in time, `--guidance trajectory`). *trajectory* = the plan's "
        "trajectory time over the optimum; *miss* = how far from the goal its controls end, "
        "integrated open loop through the analytic field (solve_ivp); *path* = its node polyline "
        "flown leg by leg through the analytic field, the vehicle crabbing onto each chord, over "
        "the optimum; *waypoints* = the planned waypoints flown the same way; *polyline 32* = the "
        "optimal path cut into 32 legs; *flown* = closed-loop time to goal over the planned time.",
        "",
        "| case | kind | optimum (s) | polyline 32 | waypoints | feasible | planned (s) "
        "| trajectory / opt | miss (m) | path / opt | waypoints / opt | wall (s) | CPU (s) "
        "| flown / planned | verified |",
        "|---|---|---:|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---|",
    ]
    for name, c in result["cases"].items():
        kind = "unsteady" if c["unsteady"] else "steady"
        for i, r in enumerate(c["rows"]):
            head = (
                f"| {name} | {kind} | {c['optimum_s']:.2f} "
                f"| {_f(c['polyline_32_ratio'], '.4f', 'infeasible')} "
                if i == 0
                else "| | | | "
            )
            traj = _f(r["trajectory_ratio"], ".4f")
            path = (
                "—" if not r["has_trajectory"] else _f(r["trajectory_path_ratio"], ".4f", "no leg")
            )
            flown = _f(r.get("flown_over_planned"), ".4f", "not reached" if r["tracked"] else "—")
            verified = "—" if r["verified"] is None else ("yes" if r["verified"] else "NO")
            lines.append(
                head + f"| {r['waypoints']} | {'yes' if r['feasible'] else 'NO'} "
                f"| {_f(r['planned_s'], '.1f')} | {traj} | {_f(r['trajectory_miss_m'], '.2f')} "
                f"| {path} "
                f"| {_f(r['ratio'], '.4f', 'infeasible')} | {r['wall_s']:.1f} | {r['cpu_s']:.1f} "
                f"| {flown} | {verified} |"
            )
    return "\n".join(lines)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description="The flow benchmark (time-optimal planning).")
    ap.add_argument("--out", type=Path, required=True, help="report folder")
    ap.add_argument("--quick", action="store_true", help="a smoke run: two cases, 5 waypoints")
    ap.add_argument("--cases", nargs="*", help="only these cases")
    ap.add_argument("--waypoints", nargs="*", type=int, help="waypoint counts")
    ap.add_argument("--no-track", dest="track", action="store_false", help="plan only, no flights")
    args = ap.parse_args(argv)
    result = run(args.quick, args.cases, args.waypoints, track=args.track)
    with AtomicOutput() as out:
        out.write_json(args.out / "flows.json", result)
        out.write_text(args.out / "flows.md", "# Flow benchmark\n\n" + format_table(result) + "\n")
        out.save_figure(args.out / "flows.png", paths_figure(result))
    print(format_table(result))


if __name__ == "__main__":
    main()
