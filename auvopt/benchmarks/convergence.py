"""Convergence study of the paper's claim that ImprovedSPSO converges faster.

For PSO, SPSO2011 and ImprovedSPSO (each preset and the §5 values) on space1, space2,
narrow and forest, on seeds that neither a benchmark (1-12) nor the tuning of the AUV
preset (1000-7999) used, 9000 and up: the number of evaluations to the first feasible path
and the best-so-far penalty fitness at 10, 25, 50 and 100% of the budget, with two-sided
Mann–Whitney U tests of every ImprovedSPSO setting against PSO and against SPSO2011.  Each run
is :func:`auvopt.experiments.runner.plan` (penalty form, as ``auvopt plan``), so the curves are
what a user gets.

A path is feasible when its penalty fitness is below ``w3`` (100): an infeasible path pays
``w3 (1 + V)``, a feasible one ``w1 F1 + w2 F2`` (§4), and under the penalty the first
feasible path evaluated is at once the best so far, so the generation where the best-so-far
fitness first drops below ``w3`` is the one that evaluated it (resolution: one generation, M
evaluations).  A run that never finds one counts as ``n_evals + 1`` (ranked last by the test).

``python -m auvopt.benchmarks.convergence --out docs/studies --page docs/studies/convergence.md``
writes ``convergence.json``, the figures and the page's tables (the block between
``<!-- convergence-tables:start -->`` and ``<!-- convergence-tables:end -->``, rendered from the
saved JSON); ``--from-results docs/studies/convergence.json --page ...`` rewrites the tables from
the saved run without running; ``--quick`` runs a small version.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
from scipy.stats import mannwhitneyu

from auvopt.algorithms.improved_spso import PRESETS, SPEC_DEFAULTS
from auvopt.benchmarks.pages import replace_block
from auvopt.benchmarks.panels import scene_panels
from auvopt.errors import InputError
from auvopt.experiments.output import AtomicOutput
from auvopt.experiments.runner import Budget, plan
from auvopt.planning.defaults import DEFAULT_POP_SIZE
from auvopt.planning.scenario import load_scenario

__all__ = ["FRACTIONS", "PLANNERS", "SCENARIOS", "convergence_figure", "format_tables", "run"]

SCENARIOS = ("space1", "space2", "narrow", "forest")
FRACTIONS = (0.10, 0.25, 0.50, 1.00)
PLANNERS = {
    "pso": ("pso", {}),
    "spso2011": ("spso2011", {}),
    "improved-spso (auv)": ("improved-spso", PRESETS["auv"]),
    "improved-spso (general)": ("improved-spso", PRESETS["general"]),
    "improved-spso (SPEC)": ("improved-spso", SPEC_DEFAULTS),
}
"""Label -> (registry name, parameters)."""
BASELINES = ("pso", "spso2011")


def _at(history_evals, history, n):
    """Best-so-far fitness after ``n`` evaluations (the last generation that ended by then)."""
    i = np.searchsorted(history_evals, n, side="right") - 1
    return float(history[i]) if i >= 0 else np.inf


def run(
    quick: bool = False,
    scenarios=None,
    planners=None,
    seeds=None,
    n_evals: int | None = None,
    pop_size: int = DEFAULT_POP_SIZE,
) -> dict:
    """Run the study; returns per-run values, medians and the Mann–Whitney tests."""
    scenarios = list(scenarios or (("space1", "space2") if quick else SCENARIOS))
    planners = list(planners or PLANNERS)
    seeds = list(seeds or (range(9000, 9004) if quick else range(9000, 9012)))
    n_evals = n_evals or (2_000 if quick else 10_000)
    out = {
        "seeds": seeds,
        "n_evals": n_evals,
        "pop_size": pop_size,
        "fractions": list(FRACTIONS),
        "scenarios": {},
    }
    for name in scenarios:
        sc = load_scenario(name)
        runs = {}
        for label in planners:
            algo, params = PLANNERS[label]
            first, at, curves = [], [], []
            for s in seeds:
                r = plan(sc, algo, budget=Budget(n_evals=n_evals), pop_size=pop_size, seed=s,
                         params=params)  # fmt: skip
                ev, hist = r.history_evals, r.history
                feasible = np.flatnonzero(hist < 100.0)
                first.append(int(ev[feasible[0]]) if feasible.size else n_evals + 1)
                at.append([_at(ev, hist, f * n_evals) for f in FRACTIONS])
                curves.append(hist.tolist())
            runs[label] = {
                "first_feasible": first,
                "best_at": at,
                "evals": ev.tolist(),
                "curves": curves,
            }
        out["scenarios"][name] = {"runs": runs, "tests": _tests(runs, n_evals)}
    return out


def _mw(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    if np.all(a == a[0]) and np.all(b == a[0]):
        return 1.0
    return float(mannwhitneyu(a, b, alternative="two-sided").pvalue)


def _tests(runs: dict, n_evals: int) -> list[dict]:
    """Every ImprovedSPSO setting against each baseline: medians and two-sided p-values."""
    rows = []
    for label, r in runs.items():
        if not label.startswith("improved-spso"):
            continue
        for base in BASELINES:
            if base not in runs:
                continue
            b = runs[base]
            row = {
                "algorithm": label,
                "baseline": base,
                "first_feasible_median": float(np.median(r["first_feasible"])),
                "baseline_first_feasible_median": float(np.median(b["first_feasible"])),
                "first_feasible_p": _mw(r["first_feasible"], b["first_feasible"]),
                "feasible_runs": int(np.sum(np.array(r["first_feasible"]) <= n_evals)),
                "baseline_feasible_runs": int(np.sum(np.array(b["first_feasible"]) <= n_evals)),
            }
            A, B = np.array(r["best_at"]), np.array(b["best_at"])
            for k, f in enumerate(FRACTIONS):
                row[f"F{int(f * 100)}_median"] = float(np.median(A[:, k]))
                row[f"baseline_F{int(f * 100)}_median"] = float(np.median(B[:, k]))
                row[f"F{int(f * 100)}_p"] = _mw(A[:, k], B[:, k])
            rows.append(row)
    return rows


def _verdict(ours, theirs, p):
    if p >= 0.05:
        return "no difference"
    return "faster/better" if ours < theirs else "SLOWER/WORSE"


def format_tables(result: dict) -> str:
    """Markdown: per scenario, medians of every planner, then the tests."""
    fr = [int(f * 100) for f in result["fractions"]]
    lines = []
    for name, sc in result["scenarios"].items():
        lines += [
            f"### {name}",
            "",
            "| planner | feasible runs | median evals to first feasible | "
            + " | ".join(f"median best F at {f}%" for f in fr)
            + " |",
            "|---|---:|---:|" + "---:|" * len(fr),
        ]
        for label, r in sc["runs"].items():
            first = np.array(r["first_feasible"])
            ok = int(np.sum(first <= result["n_evals"]))
            med = np.median(first)
            med_s = f"{med:,.0f}" if med <= result["n_evals"] else "never (median)"
            A = np.array(r["best_at"], dtype=float)  # a null (inf when saved) as nan
            lines.append(
                f"| {label} | {ok}/{len(first)} | {med_s} | "
                + " | ".join(f"{np.median(A[:, k]):.4g}" for k in range(len(fr)))
                + " |"
            )
        lines += [
            "",
            "| ImprovedSPSO setting | vs | first feasible (p) | "
            + " | ".join(f"F at {f}% (p)" for f in fr)
            + " |",
            "|---|---|---|" + "---|" * len(fr),
        ]
        for t in sc["tests"]:
            p = t["first_feasible_p"]
            ours, theirs = t["first_feasible_median"], t["baseline_first_feasible_median"]
            cells = [f"{_verdict(ours, theirs, p)} ({p:.2g})"]
            for f in fr:
                p = t[f"F{f}_p"]
                cells.append(
                    f"{_verdict(t[f'F{f}_median'], t[f'baseline_F{f}_median'], p)} ({p:.2g})"
                )
            lines.append(f"| {t['algorithm']} | {t['baseline']} | " + " | ".join(cells) + " |")
        lines.append("")
    return "\n".join(lines)


def convergence_figure(result: dict):
    """Median best-so-far fitness against evaluations (inter-quartile band), one panel a scene."""
    names = list(result["scenarios"])
    fig, axes = scene_panels(names, 4.6)
    for ax, name in zip(axes, names, strict=True):
        for label, r in result["scenarios"][name]["runs"].items():
            C = np.array(r["curves"])
            ev = np.array(r["evals"])
            med = np.median(C, axis=0)
            (line,) = ax.plot(ev, med, label=label)
            q1, q3 = np.percentile(C, [25, 75], axis=0)
            ax.fill_between(ev, q1, q3, color=line.get_color(), alpha=0.15)
        ax.set_yscale("log")
        ax.axhline(100.0, color="k", lw=0.8, ls=":")
        ax.set_xlabel("function evaluations")
        ax.set_ylabel("best-so-far penalty fitness (log; < 100 = feasible)")
        ax.set_title(f"{name}: median and inter-quartile range, {len(result['seeds'])} seeds")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle(
        f"Convergence, swarm {result['pop_size']}, {result['n_evals']:,} evaluations, seeds "
        f"{result['seeds'][0]}–{result['seeds'][-1]}"
    )
    return fig


def first_feasible_figure(result: dict):
    """Share of runs with a feasible path against evaluations (empirical CDF), one panel a scene."""
    names = list(result["scenarios"])
    fig, axes = scene_panels(names, 4.2)
    n = result["n_evals"]
    grid = np.linspace(0, n, 201)
    for ax, name in zip(axes, names, strict=True):
        for label, r in result["scenarios"][name]["runs"].items():
            first = np.array(r["first_feasible"])
            ax.step(grid, [(first <= g).mean() for g in grid], where="post", label=label)
        ax.set_xlabel("function evaluations")
        ax.set_ylabel("share of runs with a feasible path")
        ax.set_ylim(-0.02, 1.02)
        ax.set_title(f"{name}: first feasible path, {len(result['seeds'])} seeds")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle("Evaluations to the first feasible path (empirical CDF)")
    return fig


PAGE_BLOCK = "convergence-tables"
"""The name of the generated block of ``docs/studies/convergence.md``."""


def load_result(path: str | Path) -> dict:
    """A saved ``convergence.json``; :class:`~auvopt.errors.InputError` naming the file if its
    tables cannot be written from it."""
    path = Path(path)
    try:
        result = json.loads(path.read_text(encoding="utf-8"))
        format_tables(result)
    except (OSError, ValueError, KeyError, TypeError, IndexError) as exc:
        raise InputError(f"{path}: not a convergence.json this code can render ({exc})") from None
    return result


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="2 scenes, 4 seeds, 2,000 evaluations")
    ap.add_argument("--out", default="out/convergence", help="output folder")
    ap.add_argument("--from-results", metavar="JSON", help="render a saved convergence.json")
    ap.add_argument("--page", metavar="MD", help=f"write the tables into MD's {PAGE_BLOCK} block")
    args = ap.parse_args(argv)
    if args.from_results:
        result = load_result(args.from_results)
    else:
        result = run(args.quick)
        out_dir = Path(args.out)
        with AtomicOutput() as out:
            out.save_figure(out_dir / "convergence.png", convergence_figure(result))
            out.save_figure(out_dir / "first_feasible.png", first_feasible_figure(result))
            out.write_json(out_dir / "convergence.json", result)
        result = load_result(out_dir / "convergence.json")  # the tables of the saved form
    tables = format_tables(result)
    if args.page:
        replace_block(args.page, PAGE_BLOCK, tables)
    print(tables)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
