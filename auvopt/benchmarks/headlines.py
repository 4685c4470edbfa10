"""The README's headline block, written from one benchmark run.

:func:`headlines_markdown` turns the results of :func:`auvopt.benchmarks.suite.run_suite` (the
dictionary saved as ``results.json``) into the headline bullets.  The report's "Headline ratios"
section is the same text, so a headline cannot disagree with the table it summarises.
:func:`write_headlines` pastes the block between :data:`START` and :data:`END` in a Markdown file
(the README) and leaves the rest of the file as it was; ``auvopt bench --headlines README.md``
does it after the run, and ``--from-results results.json`` does it from a saved run.
"""

from __future__ import annotations

import json
from pathlib import Path

from auvopt.benchmarks.pages import markers, replace_block
from auvopt.errors import InputError

__all__ = ["END", "START", "headlines_markdown", "load_results", "write_headlines"]

START, END = markers("headlines")


def _leaders(points_by_planner: dict, i: int) -> str:
    """The planner(s) with the most feasible runs at budget index ``i``."""
    best = max(p[i]["feasible"] for p in points_by_planner.values())
    names = [n for n, p in points_by_planner.items() if p[i]["feasible"] == best]
    runs = next(iter(points_by_planner.values()))[i]["runs"]
    return f"{' and '.join(names)} ({best}/{runs})"


def _row(row: dict) -> str:
    """``k/n, mean F (gap)``; the gap only when every run was feasible (else the mean is mostly
    penalty)."""
    gap = f" ({row['gap_mean_pct']:+.2f}%)" if row["feasible"] == row["runs"] else ""
    return f"{row['feasible']}/{row['runs']}, {row['mean_fitness']:.4g}{gap}"


def headlines_markdown(r: dict) -> str:
    """The headline bullets of the benchmark results ``r`` (Markdown, no trailing newline)."""
    ev, sim, q = r["evaluate"]["headline"], r["simulation"], r["quality"]
    lines = [
        f"- Path evaluation (`AUVPathProblem._evaluate`, numba kernel): "
        f"**{ev['kernel_paths_s']:,.0f} paths/s** on {ev['case']}, **{ev['speedup']:.1f}×** the "
        f"plain vectorised numpy implementation ({ev['numpy_paths_s']:,.0f} paths/s) measured in "
        "the same run.",
        f"- Closed-loop verification: **{sim['real_time_factor']:,.0f}×** faster than real time "
        f"on the {sim['simulated_time_s']:.0f} s space1 mission, "
        f"**{sim['speedup_vs_solve_ivp']:.1f}×** as fast as `scipy.integrate.solve_ivp` (RK45) "
        "on the same closed loop.",
        f"- Quality at {q['n_evals']:,} evaluations, {len(q['seeds'])} seeds (feasible runs, "
        "mean fitness, gap to the best path known):",
    ]
    for name, sc in q["scenarios"].items():
        rows = {row["algorithm"]: row for row in sc["rows"]}
        best = min(sc["rows"], key=lambda row: (-row["feasible"], row["mean_fitness"]))
        parts = [f"most feasible, then lowest mean: **{best['algorithm']}** {_row(best)}"]
        for other in ("hybrid", "improved-spso"):
            if other in rows and other != best["algorithm"]:
                parts.append(f"{other} {_row(rows[other])}")
        lines.append(f"  - {name}: " + "; ".join(parts) + ".")
    b = r.get("budget")
    if b:
        points = b["curves"]
        budgets = [p["n_evals"] for p in next(iter(points.values()))]
        leads = "; ".join(
            f"{n:,}: {_leaders(points, i)}" for i, n in enumerate(budgets)
        )  # fmt: skip
        lines.append(
            f"- Feasibility against the budget on {b['scenario']} ({len(b['seeds'])} seeds), "
            f"most feasible runs at each budget — {leads}."
        )
    lines += _new_sections(r)
    if r.get("quick"):
        lines.append("- (quick mode: small budgets, not for quoting)")
    return "\n".join(lines)


def _new_sections(r: dict) -> list[str]:
    """Headlines of the generated suite, the g-suite, large scenes and the Monte Carlo run (each
    only when its section ran)."""
    lines = []
    g = r.get("generated")
    if g:
        lines.append(_generated_line(g) if "classes" in g else _saved_before_classes_line(g))
    c = r.get("constrained")
    if c:
        counts = {}
        for cell in c["problems"].values():
            for row in cell["rows"]:
                k = counts.setdefault(row["algorithm"], [0, 0, 0])
                k[0] += row["feasible"] == row["runs"]
                k[1] += bool(row["no_worse_than_pso"])
                k[2] += row["gap_pct"] is not None and abs(row["gap_pct"]) <= 1.0
        n = len(c["problems"])
        lines.append(
            f"- pymoo's constrained g-suite ({n} problems, {len(c['seeds'])} seeds, "
            f"{c['n_evals']:,} evaluations; problems feasible in every run / no worse than pymoo's "
            "PSO / within 1 % of the optimum): "
            + "; ".join(f"{a} {k[0]}/{n}, {k[1]}/{n}, {k[2]}/{n}" for a, k in counts.items())
            + "."
        )
    large = (r.get("growth") or {}).get("large")
    if large and large.get("rows"):
        top = large["rows"][-1]
        ten = next((row for row in large["rows"] if row["obstacles"] == 10_000), None)
        lines.append(
            f"- Large scenes: at {top['obstacles']:,} obstacles the broad phase evaluates a path "
            f"in {top['eval_grid_us']:.0f} µs ({top['eval_brute_us'] / top['eval_grid_us']:.1f}× "
            "the brute force, identical answers"
            + (f"; {1e6 / ten['eval_grid_us']:,.0f} paths/s at 10,000" if ten else "")
            + f"); planning {top['plan_s']:.1f} s, tracking {top['track_s']:.1f} s; fitted "
            f"exponent of evaluation time per path {large['exponents']['eval_grid_us']:.2f} "
            f"(brute force {large['exponents']['eval_brute_us']:.2f})."
        )
    d = r.get("default_planner")
    if d:
        cells = []
        for name, sc in d["scenarios"].items():
            rows = {row["algorithm"]: row for row in sc["rows"]}
            h = rows.pop("hybrid")
            peer = min(rows.values(), key=lambda row: row["mean_fitness"])
            cells.append(
                f"{name} {h['feasible']}/{h['runs']}, {h['mean_fitness']:.5g} "
                f"({h['gap_mean_pct']:+.2f}%), {h['median_time_s']:.2f} s "
                f"[best OMPL peer {peer['algorithm']} {peer['feasible']}/{peer['runs']}, "
                f"{peer['mean_fitness']:.5g}]"
            )
        lines.append(
            f"- The default planner as `auvopt plan` runs it ({d['n_evals']:,} equivalent "
            "evaluations; feasible runs, mean F (gap to best-known), median planning time; OMPL's "
            "planners with the same wall time): " + "; ".join(cells) + "."
        )
    sim = r.get("simulation") or {}
    if "mc_p_verified" in sim:
        lo, hi = sim["mc_p_verified_ci"]
        lines.append(
            f"- Monte Carlo robustness of the space1 plan ({sim['mc_samples']:,} flights, 20 % "
            f"model mismatch, 0.2 m/s current noise): P(verified) {sim['mc_p_verified']:.3f} "
            f"[{lo:.3f}, {hi:.3f}], {sim['mc_robust_s']:.1f} s on {sim['mc_workers']} threads, "
            f"{sim['mc_speedup']:.1f}× the same flights one by one."
        )
    return lines


def _saved_before_classes_line(g: dict) -> str:
    """The generated suite saved before scene classes: every algorithm's feasible runs, mean gap,
    scenes where it found the best path and median time (its report renders as written)."""
    rows = sorted(g["rows"], key=lambda row: (-row["feasible"], row["mean_gap_pct"] or 1e9))
    cells = [
        f"{row['algorithm']} {row['feasible']}/{row['runs']}"
        + (f", gap {row['mean_gap_pct']:.2f}%" if row["mean_gap_pct"] is not None else "")
        + f", best on {row['best_on_scenes']}/{row['n_scenes']} scenes"
        + f", median {row['median_time_s']:.2f} s"
        for row in rows
    ]
    return (
        f"- Generated scenes ({g['n_scenes']} scenes x {len(g['seeds'])} seeds, "
        f"{g['n_evals']:,} evaluations; feasible runs, mean gap to the best path found on "
        "the scene): " + "; ".join(cells) + "."
    )


def _generated_line(g: dict) -> str:
    """The generated suite: per scene class, the default planner's feasible runs, mean gap and
    median time, and the OMPL peer of lowest mean fitness at the same wall time."""
    default = g["algorithms"][0]
    peers = [a for a in g["algorithms"] if a.startswith("ompl-")]
    cells = []
    for cls, rows in [*g["classes"].items(), ("all", g["rows"])]:
        by = {row["algorithm"]: row for row in rows}
        h = by[default]
        gap = f", gap {h['mean_gap_pct']:.2f}%" if h["mean_gap_pct"] is not None else ""
        cell = f"{cls} {h['feasible']}/{h['runs']}{gap}, {h['median_time_s']:.2f} s"
        if peers:
            peer = min((by[a] for a in peers), key=lambda row: row["mean_fitness"])
            cell += (
                f", mean F {h['mean_fitness']:.4f} [best OMPL peer {peer['algorithm']} "
                f"{peer['feasible']}/{peer['runs']}, mean F {peer['mean_fitness']:.4f}]"
            )
        cells.append(cell)
    return (
        f"- Generated scenes ({g['n_scenes']} certified scenes x {len(g['seeds'])} seeds; "
        f"{default} as `auvopt plan` runs it; feasible runs, mean gap to the best path found on "
        "the scene, median planning time; OMPL's planners with the same wall time): "
        + "; ".join(cells)
        + "."
    )


def write_headlines(path: str | Path, results: dict) -> str:
    """Replace the text between the markers in ``path`` by the headlines of ``results``;
    returns the block.  The file is replaced atomically; ValueError if the markers are missing
    or out of order."""
    return replace_block(path, "headlines", headlines_markdown(results))


def load_results(path: str | Path, render=headlines_markdown) -> dict:
    """A saved ``results.json`` of ``auvopt bench``; :class:`~auvopt.errors.InputError` naming
    the file (and the first key that is missing or of the wrong type) if it is not one that
    ``render`` (the headline block by default) can be written from."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"{path}: no such results file")
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: not JSON ({exc})") from None
    if not isinstance(data, dict):
        raise InputError(
            f"{path}: a JSON {type(data).__name__}, not an 'auvopt bench' results.json (an object)"
        )
    missing = [k for k in ("evaluate", "simulation", "quality") if k not in data]
    if missing:
        raise InputError(f"{path}: not an 'auvopt bench' results.json (no {', '.join(missing)})")
    try:
        render(data)
    except KeyError as exc:
        raise InputError(f"{path}: key {exc} missing (not a complete results.json)") from None
    except (TypeError, ValueError, IndexError, AttributeError) as exc:
        raise InputError(f"{path}: a value of the wrong type or shape ({exc})") from None
    return data
