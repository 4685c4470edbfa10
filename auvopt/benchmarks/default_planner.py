"""The default planner at its default budget on every shipped scene, against OMPL's planners.

``auvopt plan SCENE`` runs ``hybrid`` at :data:`auvopt.cli.PLAN_EVALS` equivalent evaluations;
this section measures exactly that (through :func:`auvopt.experiments.runner.plan`, the code of
the command) on every shipped scene over 8 seeds, and OMPL's planners given the hybrid's median
planning time of the same scene as their wall time, every result judged by the exact §4
evaluation: feasible runs, mean fitness, gap of the mean to the best path known
(``best_known.json``), median planning time.  ``python -m auvopt.benchmarks.default_planner``.
"""

from __future__ import annotations

import argparse

import numpy as np

from auvopt.benchmarks.best_known import best_known
from auvopt.experiments.registry import DEFAULT_ALGORITHM, OMPL_ALGORITHMS
from auvopt.experiments.runner import Budget, plan
from auvopt.planning.scenario import shipped_scenarios

__all__ = ["PLAN_BUDGET", "format_table", "run"]

PLAN_BUDGET = 40_000
"""The budget of ``auvopt plan`` (``auvopt.cli.PLAN_EVALS``; the CLI is not imported here)."""


def run(quick: bool = False, scenarios=None, seeds=None) -> dict:
    """``{"seeds", "n_evals", "scenarios": {name: {"best_known", "rows": [...]}}}``."""
    scenarios = list(scenarios or (["space1"] if quick else shipped_scenarios()))
    seeds = list(seeds or ((1,) if quick else range(1, 9)))
    out = {"seeds": seeds, "n_evals": PLAN_BUDGET, "scenarios": {}}
    for name in scenarios:
        runs = {DEFAULT_ALGORITHM: [plan(name, budget=Budget(PLAN_BUDGET), seed=s) for s in seeds]}
        wall = float(np.median([r.time_s for r in runs[DEFAULT_ALGORITHM]]))
        for peer in OMPL_ALGORITHMS:
            runs[peer] = [
                plan(name, peer, seed=s, params={"time_limit": wall}) for s in seeds
            ]  # fmt: skip
        known = best_known(name)
        kF = known["fitness"] if known else min(r.fitness for rs in runs.values() for r in rs)
        rows = []
        for algo, rs in runs.items():
            F = np.array([r.fitness for r in rs])
            rows.append(
                {
                    "algorithm": algo,
                    "runs": len(rs),
                    "feasible": int(sum(r.feasible for r in rs)),
                    "mean_fitness": float(F.mean()),
                    "best_fitness": float(F.min()),
                    "gap_mean_pct": float(100 * (F.mean() / kF - 1)),
                    "median_time_s": float(np.median([r.time_s for r in rs])),
                }
            )
        out["scenarios"][name] = {"best_known": kF, "peer_wall_time_s": wall, "rows": rows}
    return out


def format_table(result: dict) -> str:
    """Markdown: one row per scene and planner."""
    lines = [
        f"{DEFAULT_ALGORITHM} at {result['n_evals']:,} equivalent evaluations (the `auvopt plan` "
        f"default), seeds {result['seeds'][0]}–{result['seeds'][-1]}; OMPL's planners get the "
        "hybrid's median planning time of the scene as wall time.",
        "",
        "| scene | planner | feasible | mean F | best F | gap to best-known | median time (s) |",
        "|---|---|---|---:|---:|---:|---:|",
    ]
    for name, sc in result["scenarios"].items():
        for r in sc["rows"]:
            lines.append(
                f"| {name} | {r['algorithm']} | {r['feasible']}/{r['runs']} "
                f"| {r['mean_fitness']:.5g} | {r['best_fitness']:.5g} | {r['gap_mean_pct']:+.2f}% "
                f"| {r['median_time_s']:.2f} |"
            )
    return "\n".join(lines)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    print(format_table(run(ap.parse_args(argv).quick)))


if __name__ == "__main__":
    main()
