"""Cost growth on large scenes, 100 → 100,000 obstacles: broad phase against brute force.

On the random-sphere scenes of :mod:`auvopt.benchmarks.scenes` (2 km x 2 km x 200 m, 8
waypoints), per obstacle count, measured in one run:

- evaluation, µs per path at a batch of the default swarm size: the grid
  (``broadphase="grid"``) and the brute force (``broadphase="none"``) side by side, the best of
  ``EVAL_ROUNDS`` rounds over all the counts, and the largest difference of their terms (must be
  0);
- planning: the wall time of the default planner (``hybrid``) at a fixed budget;
- tracking: the wall time of :func:`auvopt.sim.simulate` on that plan, and the flown-path
  clearance alone, grid against the dense formula (the dense one only up to ``DENSE_MAX``);
- figures: the wall time of the plan figure (:func:`~auvopt.experiments.plan_figures.paths_figure`
  drawn to a PNG in memory).

Fitted log-log exponents for each series.  ``python -m auvopt.benchmarks.large [--quick]``.
"""

from __future__ import annotations

import argparse
import io
import math
import time

import numpy as np

from auvopt.benchmarks.evaluate import throughput
from auvopt.benchmarks.numbers import num
from auvopt.benchmarks.scenes import random_sphere_scene
from auvopt.planning.defaults import DEFAULT_POP_SIZE
from auvopt.planning.distance import sphere_signed_distance
from auvopt.planning.problem import AUVPathProblem

__all__ = ["DENSE_MAX", "EVAL_ROUNDS", "PATH_SEED", "run"]

PATH_SEED = 1
"""Seed of the evaluated paths (the scenes use seed 0)."""

EVAL_ROUNDS = 8
"""The evaluation speeds are measured in this many rounds over all the counts (the best of each
kept), so that a drift of the machine's speed during the run hits every count alike instead of
tilting the fitted exponent.  The 100,000-sphere scene's evaluation, whose obstacle rows (3.2
MB) live in the shared L3 cache, swings by up to 1.4x within minutes on this machine; eight
short rounds (3 x 0.1 s each per count) catch its quiet moments where three long ones did not."""

DENSE_MAX = 1000
"""The dense (samples x obstacles) flown-path clearance is only measured up to this count: at
10,000 obstacles its temporaries would already be several GB."""


def _fit(x, y):
    x, y = np.asarray(x, float), np.asarray(y, float)
    ok = np.isfinite(y) & (y > 0)
    if ok.sum() < 2:
        return math.nan
    return float(np.polyfit(np.log(x[ok]), np.log(y[ok]), 1)[0])


def _dense_clearance(points, scenario):
    c, r = scenario.sphere_arrays(inflated=False)
    return float(sphere_signed_distance(points, c, r).min())


def _timed(fn):
    t0 = time.perf_counter()
    value = fn()
    return time.perf_counter() - t0, value


def run(quick: bool = False) -> dict:
    """Measure every series; ``quick`` (a smoke run): 100 and 1,000 obstacles, shorter budgets,
    the figure drawn at 50 dpi (130 otherwise)."""
    from auvopt.experiments.plan_figures import paths_figure
    from auvopt.experiments.runner import Budget, plan
    from auvopt.sim import simulate
    from auvopt.sim.simulate import obstacle_clearance

    counts = (100, 1000) if quick else (100, 1000, 10000, 100000)
    t_eval = 0.02 if quick else 0.1
    n_evals = 1000 if quick else 10000
    rounds = 1 if quick else EVAL_ROUNDS
    dense_max = 100 if quick else DENSE_MAX
    dpi = 50 if quick else 130
    scenes = {n: random_sphere_scene(n) for n in counts}
    problems = {
        n: (AUVPathProblem(sc, broadphase="grid"), AUVPathProblem(sc, broadphase="none"))
        for n, sc in scenes.items()
    }
    best = {n: [0.0, 0.0] for n in counts}
    for _ in range(rounds):
        for n, pair in problems.items():
            for k, problem in enumerate(pair):
                best[n][k] = max(
                    best[n][k], throughput(problem, DEFAULT_POP_SIZE, t_eval, seed=PATH_SEED)
                )
    rows = []
    for n, sc in scenes.items():
        grid, brute = problems[n]
        # the paths' random stream must not be the scene's (seed 0): with the same stream the
        # waypoints of the first paths would be the first spheres' centres
        X = np.random.default_rng(PATH_SEED).uniform(
            grid.xl, grid.xu, (DEFAULT_POP_SIZE, grid.n_var)
        )
        a, b = grid.terms(X), brute.terms(X)
        diff = max(float(np.max(np.abs(a[k].astype(float) - b[k].astype(float)))) for k in a)
        eval_grid, eval_brute = (1e6 / v for v in best[n])
        t_plan, result = _timed(lambda sc=sc: plan(sc, "hybrid", budget=Budget(n_evals=n_evals)))
        t_track, report = _timed(lambda sc=sc, W=result.waypoints: simulate(W, sc))
        P = report.states[:, :3]
        t_clear, _ = _timed(lambda sc=sc, P=P: obstacle_clearance(P, sc))
        t_dense = math.nan
        if n <= dense_max:
            t_dense = _timed(lambda sc=sc, P=P: _dense_clearance(P, sc))[0]

        def figure(sc=sc, W=result.waypoints):
            fig = paths_figure(sc, {"hybrid": W})
            fig.savefig(io.BytesIO(), format="png", dpi=dpi)

        t_fig, _ = _timed(figure)
        rows.append(
            {
                "obstacles": n,
                "eval_grid_us": eval_grid,
                "eval_brute_us": eval_brute,
                "max_difference": diff,
                "plan_s": t_plan,
                "feasible": bool(result.report.feasible),
                "track_s": t_track,
                "track_samples": len(P),
                "clearance_grid_s": t_clear,
                "clearance_dense_s": t_dense,
                "figure_s": t_fig,
            }
        )
    x = [r["obstacles"] for r in rows]
    exponents = {
        key: _fit(x, [r[key] for r in rows])
        for key in ("eval_grid_us", "eval_brute_us", "plan_s", "track_s", "figure_s")
    }
    exponents["clearance_grid_s"] = _fit(x, [r["clearance_grid_s"] for r in rows])
    return {"rows": rows, "exponents": exponents, "n_evals": n_evals}


def report_lines(res: dict) -> list[str]:
    """The table as text lines."""
    lines = [
        f"large scenes (random spheres, 2 km x 2 km x 200 m; plan: hybrid, {res['n_evals']} evals)",
        "  obstacles  eval grid  eval brute  speed-up  max|diff|   plan s  track s  "
        "clear grid s  clear dense s  figure s",
    ]
    for r in res["rows"]:
        lines.append(
            f"  {r['obstacles']:>9,}  {r['eval_grid_us']:7.2f}µs  {r['eval_brute_us']:8.2f}µs  "
            f"{r['eval_brute_us'] / r['eval_grid_us']:7.1f}x  {r['max_difference']:9.1e}  "
            f"{r['plan_s']:7.2f}  {r['track_s']:7.2f}  {r['clearance_grid_s']:12.3f}  "
            f"{num(r['clearance_dense_s'], '13.3f')}  {r['figure_s']:8.2f}"
        )
    e = res["exponents"]
    lines.append(
        "  exponents: "
        + ", ".join(f"{k} {v:.2f}" for k, v in e.items())
        + f"; paths/s at batch {DEFAULT_POP_SIZE} (grid): "
        + ", ".join(f"{r['obstacles']:,}: {1e6 / r['eval_grid_us']:,.0f}" for r in res["rows"])
    )
    at_10k = [1e6 / r["eval_grid_us"] for r in res["rows"] if r["obstacles"] == 10000]
    if at_10k:
        met = "met" if at_10k[0] >= 100_000 else "missed"
        lines.append(f"  target 10,000 obstacles >= 100,000 paths/s: {at_10k[0]:,.0f} ({met})")
    met = "met" if e["eval_grid_us"] <= 0.3 else "missed"
    lines.append(f"  target eval exponent <= 0.3: {e['eval_grid_us']:.2f} ({met})")
    return lines


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    print("\n".join(report_lines(run(ap.parse_args(argv).quick))))


if __name__ == "__main__":
    main()
