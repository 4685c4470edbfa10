"""Generated-scene suite: the default planner, OMPL and the swarms on certified, untuned scenes.

Scenes come in blocks of six, scene j of class ``CLASSES[j % 6]``: walls, forest, maze, mix, a
climb (:mod:`auvopt.planning.generate`: one full-width wall whose only door is at a depth extreme
off the line, the start at the other extreme, pitch limit drawn in 20-30°, n in {5, 6}) and walls
at tight limits (pitch limit drawn in 20-30°, n in 5-7, from the scene seed) — a third of the
suite climbs and tight walls. Difficulty ``DIFFICULTIES[(j // 6) % 3]``, scene seed
``SCENE_SEED0 + j`` (9001 ..., used nowhere else: planner runs use seeds 1-8, parameter studies
1000+). Every scene is generated on the fly and certified solvable by
:func:`auvopt.experiments.certify.generate_certified` (the generator's witness, else OMPL with the
limits and SLSQP on the exact fitness; it shares no code with the planners measured here;
certifying seeds 101-103) before any run.

On every scene and run seed, through :func:`auvopt.experiments.runner.plan` (the code of
``auvopt plan``):

- the default planner as ``auvopt plan`` runs it
  (:data:`~auvopt.benchmarks.default_planner.PLAN_BUDGET` equivalent evaluations);
- OMPL's planners (:data:`~auvopt.experiments.registry.OMPL_ALGORITHMS`) given the default
  planner's median planning time on that scene as their wall time;
- the swarms (:data:`SWARMS`) at ``n_evals`` evaluations.

Per scene class and planner: feasible runs (Wilson 95% interval,
:func:`auvopt.experiments.stats.wilson_interval`), mean fitness, mean gap of the feasible runs to
the best path found on the scene (by any run or the certificate, ``100 (F / F_best - 1)`` %) and
median planning time. ``python -m auvopt.benchmarks.generated --out DIR [--scenes N] [--seeds
1,2,3]`` runs the section alone and writes ``report.md`` and ``results.json`` into DIR.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from auvopt.benchmarks.default_planner import PLAN_BUDGET
from auvopt.experiments.certify import CertifySettings, generate_certified
from auvopt.experiments.output import AtomicOutput
from auvopt.experiments.registry import DEFAULT_ALGORITHM, OMPL_ALGORITHMS, make_algorithm
from auvopt.experiments.runner import Budget, plan
from auvopt.experiments.stats import wilson_interval
from auvopt.planning.defaults import DEFAULT_POP_SIZE
from auvopt.planning.generate import SceneOptions

__all__ = [
    "CLASSES",
    "DIFFICULTIES",
    "SCENE_SEED0",
    "SWARMS",
    "format_summary",
    "format_table",
    "run",
    "scene_specs",
]

CLASSES = ("walls", "forest", "maze", "mix", "climb", "walls-tight")
"""The six scene kinds of a block; ``walls-tight`` scenes are of kind walls and class walls."""

SWARMS = ("improved-spso", "spso2011", "pso", "de")
"""The swarms of §5 and DE (pymoo's most often feasible peer on space2), at ``n_evals``."""

SCENE_SEED0 = 9001
"""Seed of scene 0; scene j has seed ``SCENE_SEED0 + j``."""

DIFFICULTIES = (0.25, 0.5, 0.75)

TIGHT_PITCH_DEG = (20.0, 30.0)
TIGHT_WAYPOINTS = (5, 7)
"""Limits of the tight walls: pitch limit (°) and n drawn in these ranges from the scene seed."""

QUICK_PLAN_BUDGET = 5_000
QUICK_PEER_TIME_S = 0.25
"""Quick mode (a smoke run): the default planner's budget (equivalent evaluations) and the most
wall time (s) OMPL's planners are given."""

CERTIFY = CertifySettings(seeds=(101, 102, 103))
"""Certification of the suite's scenes: witness, else OMPL + SLSQP, seeds 101-103."""


def scene_specs(n_scenes: int) -> list[tuple[SceneOptions, int, str]]:
    """The suite's scenes: ``(options, scene seed, class)`` of scene 0 ... n_scenes - 1."""
    out = []
    for j in range(n_scenes):
        cls, seed = CLASSES[j % len(CLASSES)], SCENE_SEED0 + j
        d = DIFFICULTIES[(j // len(CLASSES)) % len(DIFFICULTIES)]
        if cls == "walls-tight":
            rng = np.random.default_rng([seed, 7])
            pitch = float(np.round(rng.uniform(*TIGHT_PITCH_DEG), 1))
            n = int(rng.integers(TIGHT_WAYPOINTS[0], TIGHT_WAYPOINTS[1] + 1))
            options = SceneOptions(kind="walls", difficulty=d, max_pitch_deg=pitch, waypoints=n)
        else:
            options = SceneOptions(kind=cls, difficulty=d)
        out.append((options, seed, options.kind))
    return out


def _record(run, sc_name: str, cls: str) -> dict:
    return {
        "scene": sc_name,
        "class": cls,
        "seed": run.seed,
        "feasible": bool(run.feasible),
        "fitness": float(run.fitness),
        "time_s": float(run.time_s),
    }


def run(
    quick: bool = False,
    n_scenes: int | None = None,
    seeds: Sequence[int] | None = None,
    n_evals: int | None = None,
    plan_budget: int | None = None,
    swarms: Sequence[str] = SWARMS,
    pop_size: int = DEFAULT_POP_SIZE,
    certify: CertifySettings = CERTIFY,
    log=None,
) -> dict:
    """Run the suite; returns ``{"rows": [one per planner], "classes": {class: [one per
    planner]}, "scenes": [one per scene], "runs": {planner: [one per run]}, ...}``.

    Defaults: 60 scenes x seeds 1-3, the default planner at ``PLAN_BUDGET``, swarms at 10,000
    evaluations; quick (a smoke run): 4 scenes x seed 1, the default planner at 5,000, OMPL's
    planners at most 0.25 s, swarms at 1,500.
    """
    swarms = list(swarms)
    for name in swarms:
        make_algorithm(name, pop_size=pop_size)  # a bad name fails before any run
    n_scenes = n_scenes or (4 if quick else 60)
    seeds = list(seeds or ((1,) if quick else (1, 2, 3)))
    n_evals = n_evals or (1_500 if quick else 10_000)
    plan_budget = plan_budget or (QUICK_PLAN_BUDGET if quick else PLAN_BUDGET)
    peer_cap = QUICK_PEER_TIME_S if quick else None
    algorithms = [DEFAULT_ALGORITHM, *OMPL_ALGORITHMS, *swarms]
    t0 = time.perf_counter()
    scenes, runs = [], {a: [] for a in algorithms}
    for j, (options, scene_seed, cls) in enumerate(scene_specs(n_scenes)):
        tc = time.perf_counter()
        c = generate_certified(options, scene_seed, certify)
        t_cert = time.perf_counter() - tc
        sc = c.scenario
        here = {DEFAULT_ALGORITHM: [plan(sc, budget=Budget(plan_budget), seed=s) for s in seeds]}
        wall = float(np.median([r.time_s for r in here[DEFAULT_ALGORITHM]]))
        if peer_cap is not None:
            wall = min(wall, peer_cap)
        for peer in OMPL_ALGORITHMS:
            here[peer] = [plan(sc, peer, seed=s, params={"time_limit": wall}) for s in seeds]
        for a in swarms:
            here[a] = [
                plan(sc, a, budget=Budget(n_evals=n_evals), pop_size=pop_size, seed=s)
                for s in seeds
            ]
        feasible_F = [r.fitness for rs in here.values() for r in rs if r.feasible]
        best = min([*feasible_F, c.certificate.report.F])
        for a, rs in here.items():
            for r in rs:
                rec = _record(r, sc.name, cls)
                rec["gap_pct"] = 100.0 * (r.fitness / best - 1.0) if r.feasible else None
                runs[a].append(rec)
        scenes.append(
            {
                "name": sc.name,
                "class": cls,
                "difficulty": options.difficulty,
                "scene_seed": scene_seed,
                "attempts": c.tries,
                "obstacles": sc.n_obstacles,
                "waypoints": sc.n_waypoints,
                "max_pitch_deg": float(np.degrees(sc.max_pitch)),
                "certified_by": c.certificate.method,
                "certificate_fitness": c.certificate.report.F,
                "certify_time_s": t_cert,
                "peer_wall_time_s": wall,
                "best_fitness": best,
            }
        )
        if log:
            k = sum(r.feasible for r in here[DEFAULT_ALGORITHM])
            log(f"scene {j + 1}/{n_scenes} {sc.name} ({cls}): {DEFAULT_ALGORITHM} {k}/{len(seeds)}")
    classes = sorted({s["class"] for s in scenes}, key=CLASSES.index)
    return {
        "n_scenes": len(scenes),
        "seeds": seeds,
        "n_evals": n_evals,
        "plan_budget": plan_budget,
        "peer_time_cap_s": peer_cap,
        "pop_size": pop_size,
        "algorithms": algorithms,
        "rows": [_row(a, rs) for a, rs in runs.items()],
        "classes": {
            cls: [_row(a, [r for r in rs if r["class"] == cls]) for a, rs in runs.items()]
            for cls in classes
        },
        "scenes": scenes,
        "runs": runs,
        "certify": {"seeds": list(certify.seeds), "time_limit": certify.time_limit},
        "certify_time_s": float(sum(s["certify_time_s"] for s in scenes)),
        "elapsed_s": time.perf_counter() - t0,
    }


def _row(algorithm: str, runs: list[dict]) -> dict:
    k, n = sum(r["feasible"] for r in runs), len(runs)
    low, high = wilson_interval(k, n)
    gaps = [r["gap_pct"] for r in runs if r["feasible"]]
    return {
        "algorithm": algorithm,
        "runs": n,
        "feasible": k,
        "rate": k / n if n else None,
        "rate_low": low,
        "rate_high": high,
        "mean_fitness": float(np.mean([r["fitness"] for r in runs])),
        "mean_gap_pct": float(np.mean(gaps)) if gaps else None,
        "median_time_s": float(np.median([r["time_s"] for r in runs])),
    }


def _pct(v) -> str:
    return "–" if v is None else f"{v:.2f}"


def _saved_before_classes_table(result: dict) -> str:
    """The table of a suite saved before scene classes (per algorithm, feasible runs per kind)."""
    kinds = list(result["rows"][0]["feasible_by_kind"]) if result["rows"] else []
    lines = [
        "| algorithm | feasible | rate (Wilson 95%) | "
        + " | ".join(kinds)
        + " | mean gap % | median gap % | best on scenes | mean time (s) | median time (s) |",
        "|---|---:|---|" + "---:|" * len(kinds) + "---:|---:|---:|---:|---:|",
    ]
    for r in result["rows"]:
        by_kind = " | ".join(f"{a}/{b}" for a, b in r["feasible_by_kind"].values())
        lines.append(
            f"| {r['algorithm']} | {r['feasible']}/{r['runs']} | {r['rate']:.0%} "
            f"[{r['rate_low']:.0%}, {r['rate_high']:.0%}] | {by_kind} | {_pct(r['mean_gap_pct'])} "
            f"| {_pct(r['median_gap_pct'])} | {r['best_on_scenes']}/{r['n_scenes']} "
            f"| {r['mean_time_s']:.2f} | {r['median_time_s']:.2f} |"
        )
    return "\n".join(lines)


def _saved_before_classes_summary(result: dict) -> str:
    """The summary of a suite saved before scene classes (certified by a planner run)."""
    by: dict[str, int] = {}
    for s in result["scenes"]:
        key = "witness" if s["certified_by"] == "witness" else "planner"
        by[key] = by.get(key, 0) + 1
    unsolved = sum(s["best_fitness"] is None for s in result["scenes"])
    cert = result["certify"]
    kinds = list(result["rows"][0]["feasible_by_kind"]) if result["rows"] else []
    return (
        f"{result['n_scenes']} generated scenes (kinds {', '.join(kinds)} in turn, difficulty "
        f"{', '.join(map(str, DIFFICULTIES))}; scene seeds {SCENE_SEED0}–"
        f"{SCENE_SEED0 + result['n_scenes'] - 1}), each certified solvable before the runs "
        f"({by.get('witness', 0)} by the generator's witness route, {by.get('planner', 0)} by a "
        f"{cert['algorithm']} run of {cert['n_evals']} evaluations, seeds "
        f"{', '.join(map(str, cert['seeds']))}; {result['certify_time_s']:.0f} s), x seeds "
        f"{', '.join(map(str, result['seeds']))} x {result['n_evals']} evaluations, swarm "
        f"{result['pop_size']}. *Gap*: a feasible run's fitness over the best feasible fitness "
        f"any listed algorithm found on that scene. Scenes no algorithm solved: {unsolved}. "
        f"Section time: {result['elapsed_s']:.0f} s."
    )


def format_table(result: dict) -> str:
    """Markdown: per scene class (then all scenes), one line per planner (a suite saved before
    scene classes: its own per-algorithm table, so that its report renders as it was written)."""
    if "classes" not in result:
        return _saved_before_classes_table(result)
    lines = [
        "| class | planner | feasible | rate (Wilson 95%) | mean F | mean gap % | median time s |",
        "|---|---|---:|---|---:|---:|---:|",
    ]
    groups = [*result["classes"].items(), ("all", result["rows"])]
    for cls, rows in groups:
        for r in rows:
            lines.append(
                f"| {cls} | {r['algorithm']} | {r['feasible']}/{r['runs']} | {r['rate']:.0%} "
                f"[{r['rate_low']:.0%}, {r['rate_high']:.0%}] | {r['mean_fitness']:.5g} "
                f"| {_pct(r['mean_gap_pct'])} | {r['median_time_s']:.2f} |"
            )
    return "\n".join(lines)


def format_summary(result: dict) -> str:
    """One paragraph: what was run and how the scenes were certified."""
    if "classes" not in result:
        return _saved_before_classes_summary(result)
    by: dict[str, int] = {}
    for s in result["scenes"]:
        key = "witness" if s["certified_by"] == "witness" else "OMPL + SLSQP"
        by[key] = by.get(key, 0) + 1
    n_cls = {c: sum(s["class"] == c for s in result["scenes"]) for c in result["classes"]}
    cap = result.get("peer_time_cap_s")
    cap = "" if cap is None else f" (at most {cap:g} s: quick)"
    return (
        f"{result['n_scenes']} generated scenes ("
        + ", ".join(f"{k} {c}" for c, k in n_cls.items())
        + f"; difficulty {', '.join(map(str, DIFFICULTIES))}; scene seeds {SCENE_SEED0}–"
        f"{SCENE_SEED0 + result['n_scenes'] - 1}), each certified solvable before the runs "
        f"independently of the planners ({by.get('witness', 0)} by the generator's witness "
        f"route, {by.get('OMPL + SLSQP', 0)} by OMPL with the limits then SLSQP on the exact "
        f"fitness; {result['certify_time_s']:.0f} s), x seeds "
        f"{', '.join(map(str, result['seeds']))}. {DEFAULT_ALGORITHM} as `auvopt plan` runs it "
        f"({result['plan_budget']:,} equivalent evaluations); OMPL's planners with its median "
        f"planning time on the scene as wall time{cap}; the swarms at {result['n_evals']:,} "
        f"evaluations, swarm {result['pop_size']}. *Gap*: a feasible run's fitness over the best "
        "fitness found on the scene (any run or the certificate). *walls-tight*: walls at a "
        "pitch limit of 20-30° and 5-7 waypoints. "
        f"Section time: {result['elapsed_s']:.0f} s."
    )


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", required=True, type=Path, help="folder of report.md, results.json")
    parser.add_argument("--quick", action="store_true", help="4 scenes, seed 1, small budgets")
    parser.add_argument("--scenes", type=int, help="number of scenes (60; quick 4)")
    parser.add_argument("--seeds", help="comma-separated run seeds (1,2,3; quick 1)")
    args = parser.parse_args(argv)
    seeds = [int(s) for s in args.seeds.split(",")] if args.seeds else None
    result = run(args.quick, n_scenes=args.scenes, seeds=seeds, log=print)
    text = f"# Generated scenes\n\n{format_summary(result)}\n\n{format_table(result)}\n"
    with AtomicOutput() as out:
        out.write_text(args.out / "report.md", text)
        out.write_json(args.out / "results.json", {"generated": result})
    print(text)


if __name__ == "__main__":
    main()
