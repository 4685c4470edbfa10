"""``auvopt bench``: every performance claim of the project in one run.

Sections, each printed as ratios against peers measured in the same run:

1. quality at equal budget (:mod:`auvopt.benchmarks.quality`);
2. speed: ``_evaluate`` throughput against the numpy reference (:mod:`~.evaluate`), whole-run
   time against pymoo's PSO (from section 1), the closed-loop simulation's real-time factor and
   its ratio against ``scipy.integrate.solve_ivp`` (:mod:`~.simulation`);
3. cost growth with obstacles, waypoints and swarm size, fitted exponents (:mod:`~.growth`);
4. the feasible rate on space2 against the evaluation budget (:mod:`~.budget`);
5. generated scenes: feasible rate, gap to the best path found, time (:mod:`~.generated`).
6. the swarms on pymoo's constrained g-suite against pymoo's PSO and DE (:mod:`~.constrained`);
7. the default planner at its default budget on every shipped scene against OMPL's planners given
   its wall time (:mod:`~.default_planner`);
8. the viewer's page: size and cold / warm load time in headless Chromium against plotly-only
   pages (:mod:`~.viewer`).

Flow benchmark: ``--objective time`` against the optimal times of dabry's catalogue and own 3D
flows (:mod:`~.flows`).

Writes ``report.md``, ``results.json`` and the plots into the output folder, atomically.  The
report is rendered from the results exactly as ``results.json`` saves them (NaN as ``null``), so
``auvopt bench --from-results results.json`` (:func:`write_report`) rewrites it byte for byte.
"""

from __future__ import annotations

import datetime as _dt
import json
import os
import platform
import time
from pathlib import Path

import casadi
import numpy as np
import pymoo

import auvopt
from auvopt.benchmarks import (
    budget,
    constrained,
    default_planner,
    evaluate,
    flows,
    generated,
    growth,
    large,
    quality,
    simulation,
    viewer,
)
from auvopt.benchmarks.headlines import headlines_markdown, load_results
from auvopt.benchmarks.numbers import num
from auvopt.benchmarks.panels import scene_panels
from auvopt.experiments.output import AtomicOutput, json_safe
from auvopt.planning.defaults import DEFAULT_POP_SIZE

__all__ = [
    "SECTIONS",
    "SECTION_KEYS",
    "machine_info",
    "report_markdown",
    "run_suite",
    "saved_form",
    "write_report",
]


def machine_info() -> dict:
    """Where the numbers come from."""
    return {
        "date": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
        "machine": f"{platform.machine()}, {os.cpu_count()} cores, {platform.system()}",
        "processor": platform.processor() or platform.machine(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "pymoo": pymoo.__version__,
        "casadi": casadi.__version__,
        "auvopt": auvopt.__version__,
    }


def _quality_figure(result: dict):
    names = list(result["scenarios"])
    fig, axes = scene_panels(names, 4.6)
    for ax, name in zip(axes, names, strict=True):
        sc = result["scenarios"][name]
        rows = sc["rows"]
        y = np.arange(len(rows))
        gap = [max(r["gap_mean_pct"], 1e-3) for r in rows]
        ax.barh(y - 0.2, gap, height=0.4, label="raw")
        pol = [
            max(r["polished_gap_mean_pct"], 1e-3)
            if r["polished_mean_fitness"] is not None
            else np.nan
            for r in rows
        ]
        ax.barh(y + 0.2, pol, height=0.4, label="after polish")
        ax.set_yticks(y, [f"{r['algorithm']} ({r['feasible']}/{r['runs']})" for r in rows])
        ax.set_xscale("log")
        ax.invert_yaxis()
        ax.set_xlabel("gap of mean fitness to best-known (%, log)")
        ax.set_title(f"{name}: best known F = {sc['best_known']:.4f}")
        ax.grid(True, axis="x", which="both", alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle(
        f"Quality at equal budget: {result['n_evals']} evaluations, {len(result['seeds'])} seeds "
        "(label: feasible runs)"
    )
    return fig


class _SectionClock:
    """``log`` that also records, for each logged section (the text up to the next message),
    its wall time and its CPU time (this process and its finished children, s)."""

    def __init__(self, log):
        self._log, self.sections, self._open = log, [], None

    @staticmethod
    def _now() -> tuple[float, float]:
        import resource

        cpu = sum(
            u.ru_utime + u.ru_stime
            for u in (
                resource.getrusage(resource.RUSAGE_SELF),
                resource.getrusage(resource.RUSAGE_CHILDREN),
            )
        )
        return time.perf_counter(), cpu

    def log(self, message: str) -> None:
        self.close()
        self._open = (message.split("] ", 1)[-1].rstrip(" ."), *self._now())
        self._log(message)

    def close(self) -> None:
        if self._open is not None:
            name, wall, cpu = self._open
            now_wall, now_cpu = self._now()
            self.sections.append({"section": name, "wall_s": now_wall - wall,
                                  "cpu_s": now_cpu - cpu})  # fmt: skip
            self._open = None


SECTIONS = (
    ("evaluate", "evaluation throughput", lambda quick: evaluate.run(quick)),
    ("simulation", "closed-loop simulation", lambda quick: simulation.run(quick)),
    ("quality", "quality at equal budget", lambda quick: quality.run(quick, update=not quick)),
    ("growth", "cost growth", lambda quick: growth.run(quick)),
    ("budget", "feasibility against the budget", lambda quick: budget.run(quick)),
    ("generated", "generated scenes", lambda quick: generated.run(quick)),
    ("constrained", "pymoo's constrained suite", lambda quick: constrained.run(quick)),
    ("default_planner", "the default planner at its default budget",
     lambda quick: default_planner.run(quick)),
    ("viewer", "the viewer's page in headless Chromium", lambda quick: viewer.run(quick)),
    ("flows", "time-optimal planning against the optimum in flows", lambda quick: flows.run(quick)),
)  # fmt: skip
"""The sections of the suite, in order: ``(key in results.json, what it measures, run(quick))``."""
SECTION_KEYS = tuple(key for key, _, _ in SECTIONS)


def run_suite(
    quick: bool,
    out_dir: Path,
    log=print,
    sections: tuple[str, ...] | None = None,
    base: dict | None = None,
) -> dict:
    """Run every section (or only ``sections``, replacing those of the saved results ``base``,
    whose other sections are kept as they were measured), write the report; returns the results
    dictionary (with each section's wall and CPU time under ``section_times``; a partial run adds
    an entry to ``remeasured``: which sections, when, on what machine)."""
    if sections is not None:
        unknown = sorted(set(sections) - set(SECTION_KEYS))
        if unknown or base is None:
            raise ValueError(f"sections {unknown}: unknown (known: {', '.join(SECTION_KEYS)})")
    t0 = time.perf_counter()
    clock = _SectionClock(log)
    log = clock.log
    if base is None:
        results = {"machine": machine_info(), "quick": quick}
    else:
        results = dict(base)
        if bool(results.get("quick")) != bool(quick):
            raise ValueError("a partial run must use the saved results' mode (--quick or not)")
    todo = [s for s in SECTIONS if sections is None or s[0] in sections]
    for k, (key, what, run) in enumerate(todo, 1):
        log(f"[{k}/{len(todo)}] {what} ...")
        results[key] = run(quick)
    clock.close()
    elapsed = time.perf_counter() - t0
    if base is None:
        results["elapsed_s"] = elapsed
        results["section_times"] = clock.sections
    else:
        results["section_times"] = [
            t for t in results.get("section_times", [])
            if t["section"] not in {what for key, what, _ in todo}
        ] + clock.sections  # fmt: skip
        entry = {"sections": [key for key, _, _ in todo], "machine": machine_info(),
                 "elapsed_s": elapsed}  # fmt: skip
        results["remeasured"] = [*results.get("remeasured", []), entry]
    with AtomicOutput() as out:
        out.save_figure(out_dir / "growth.png", growth.growth_figure(results["growth"]))
        out.save_figure(out_dir / "growth_large.png", growth.large_figure(results["growth"]))
        out.save_figure(out_dir / "quality.png", _quality_figure(results["quality"]))
        out.save_figure(out_dir / "budget.png", budget.budget_figure(results["budget"]))
        if "flows" in results:
            out.save_figure(out_dir / "flows.png", flows.paths_figure(results["flows"]))
        out.write_text(out_dir / "report.md", report_markdown(saved_form(results)))
        out.write_json(out_dir / "results.json", results)
    return results


def saved_form(results: dict) -> dict:
    """``results`` as ``results.json`` holds them: JSON values only, NaN and inf as None."""
    return json.loads(json.dumps(json_safe(results), allow_nan=False))


def write_report(results_json: str | Path, out_dir: str | Path | None = None) -> tuple[Path, dict]:
    """Rewrite ``report.md`` from a saved ``results.json`` (into ``out_dir``, by default the
    JSON's folder); returns the report's path and the results.  The same text as the run that
    saved the results wrote; :class:`~auvopt.errors.InputError` if the file is not such a run."""
    results = load_results(results_json, render=report_markdown)
    path = (
        Path(results_json).parent / "report.md" if out_dir is None else Path(out_dir) / "report.md"
    )
    with AtomicOutput() as out:
        out.write_text(path, report_markdown(results))
    return path, results


def report_markdown(r: dict) -> str:
    """The report's Markdown from results in their saved form (:func:`saved_form`)."""
    m = r["machine"]
    ev = r["evaluate"]
    sim = r["simulation"]
    q = r["quality"]
    lines = [
        "# auvopt benchmark report",
        "",
        f"Measured {m['date']} on {m['machine']} ({m['processor']}), Python {m['python']}, "
        f"numpy {m['numpy']}, pymoo {m['pymoo']}, CasADi {m['casadi']}, auvopt {m['auvopt']}"
        + (" — **quick mode** (small budgets; not for quoting)." if r["quick"] else "."),
        f"Whole suite: {r['elapsed_s']:.0f} s. Regenerate with `auvopt bench`.",
        *(
            f"Re-measured {e['machine']['date']} (`auvopt bench --sections "
            f"{','.join(e['sections'])}`, {e['elapsed_s']:.0f} s): "
            + ", ".join(e["sections"])
            + "; every other section is the whole suite's run."
            for e in r.get("remeasured", [])
        ),
        "",
        "## Headline ratios",
        "",
        "(The README's headline block is this text: `auvopt bench --headlines README.md`.)",
        "",
        headlines_markdown(r),
    ]
    for name, sc in q["scenarios"].items():
        rows = {row["algorithm"]: row for row in sc["rows"]}
        if "improved-spso" in rows:
            lines.append(
                f"- {name}: improved-spso whole run "
                f"{rows['improved-spso']['time_vs_pymoo_pso']:.2f}× the time of pymoo's PSO."
            )
    lines += [
        "",
        "## 1. Quality at equal budget",
        "",
        f"{q['n_evals']} evaluations, population {q['pop_size']}, seeds {q['seeds'][0]}–"
        f"{q['seeds'][-1]}, penalty fitness of §4 (lower is better; feasible paths score "
        "about 1, infeasible ones over 100). *Gap* is the mean fitness over the best-known "
        "fitness of the scenario (`auvopt/benchmarks/best_known.json`, the best of every "
        "benchmark run so far, raw or polished). *Polished* applies `auvopt.polish` to each "
        "run's result.",
        "",
        "![quality](quality.png)",
        "",
    ]
    for name in q["scenarios"]:
        lines += [f"### {name}", "", quality.format_table(q, name), ""]
    lines += [
        "## 2. Speed",
        "",
        "### Path evaluation (`AUVPathProblem._evaluate`), compiled kernel vs numpy reference",
        "",
        evaluate.format_table(ev["batch"]),
        "",
        "Cost of one path against the number of obstacles and waypoints "
        f"(batch {DEFAULT_POP_SIZE}):",
        "",
        evaluate.format_table([*ev["obstacles"], *ev["waypoints"]]),
        "",
        "Over a 200 x 200 bathymetry grid with min_depth and min_altitude:",
        "",
        evaluate.format_table(ev.get("seabed", [])),
        "",
        "### Closed-loop simulation",
        "",
        simulation.format_summary(sim),
        "",
        "## 3. Cost growth",
        "",
        "![growth](growth.png)",
        "",
        "| series | x | evaluation (µs/path) | whole run (ms) |",
        "|---|---|---:|---:|",
    ]
    g = r["growth"]
    for key in ("obstacles", "waypoints", "swarm"):
        s = g[key]
        for x, e, t in zip(s["x"], s["eval_us_per_path"], s["run_s"], strict=True):
            lines.append(f"| {s['label']} | {x} | {e:.2f} | {t * 1e3:.1f} |")
        lines.append(
            f"| **fitted exponent** | | **{s['eval_exponent']:.2f}** "
            f"| **{s['run_exponent']:.2f}** |"
        )
    lines += [
        "",
        f"Whole runs: ImprovedSPSO, {g['n_gen']} generations. Evaluation: batch "
        f"{DEFAULT_POP_SIZE} (swarm series: batch = swarm size).",
        "",
        "### Large scenes: broad phase against brute force",
        "",
        "![growth on large scenes](growth_large.png)",
        "",
        "```",
        *large.report_lines(g["large"]),
        "```",
        "",
        "## 4. Feasibility against the budget",
        "",
        f"{r['budget']['scenario']}, swarm {r['budget']['pop_size']}, seeds "
        f"{r['budget']['seeds'][0]}–{r['budget']['seeds'][-1]}: feasible runs (median fitness) "
        "per budget. The bars in the figure are the Wilson 95% intervals of the feasible rate.",
        "",
        "![budget](budget.png)",
        "",
        budget.format_table(r["budget"]),
        "",
        "## 5. Generated scenes",
        "",
        generated.format_summary(r["generated"]),
        "",
        generated.format_table(r["generated"]),
        "",
    ]
    if "constrained" in r:
        c = r["constrained"]
        lines += [
            "## 6. The swarms on pymoo's constrained suite",
            "",
            f"pymoo's g-problems, {c['n_evals']:,} evaluations, population {c['pop_size']}, "
            f"seeds {c['seeds'][0]}–{c['seeds'][-1]}; feasible means pymoo's `CV <= 0`. "
            'The swarms use `constraints="epsilon"` unless marked `(deb)` '
            "(`docs/guide/constraints.md`).",
            "",
            constrained.format_table(c),
            "",
        ]
    for key, title, table in (
        ("default_planner", "## 7. The default planner at its default budget",
         default_planner.format_table),
        ("viewer", "## 8. The viewer's page", viewer.format_table),
    ):  # fmt: skip
        if key in r:
            lines += [title, "", table(r[key]), ""]
    if "flows" in r:
        lines += ["## Flow benchmark: dabry's catalogue", "", flows.format_table(r["flows"])]
        lines += ["", "![flows](flows.png)", ""]
    if r.get("section_times"):
        lines += ["## Time per section", "", "| section | wall (s) | CPU (s) |", "|---|---:|---:|"]
        lines += [
            f"| {s['section']} | {num(s['wall_s'], '.1f')} | {num(s['cpu_s'], '.1f')} |"
            for s in r["section_times"]
        ]
        lines.append("")
    return "\n".join(lines)
