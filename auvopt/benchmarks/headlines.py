"""The README's headline block, written from one benchmark run (issue 17).

:func:`headlines_markdown` turns the results of :func:`auvopt.benchmarks.suite.run_suite` (the
dictionary saved as ``results.json``) into the headline bullets.  The report's "Headline ratios"
section is the same text, so a headline cannot disagree with the table it summarises.
:func:`write_headlines` pastes the block between :data:`START` and :data:`END` in a Markdown file
(the README) and leaves the rest of the file as it was; ``auvopt bench --headlines README.md``
does it after the run, and ``--from-results results.json`` does it from a saved run.
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path

__all__ = ["END", "START", "headlines_markdown", "load_results", "write_headlines"]

START = "<!-- headlines:start -->"
END = "<!-- headlines:end -->"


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
    if r.get("quick"):
        lines.append("- (quick mode: small budgets, not for quoting)")
    return "\n".join(lines)


def write_headlines(path: str | Path, results: dict) -> str:
    """Replace the text between the markers in ``path`` by the headlines of ``results``;
    returns the block.  The file is replaced atomically; ValueError if the markers are missing
    or out of order."""
    path = Path(path)
    text = path.read_text(encoding="utf-8")
    i, j = text.find(START), text.find(END)
    if i < 0 or j < 0 or j < i or text.count(START) != 1 or text.count(END) != 1:
        raise ValueError(
            f"{path}: needs exactly one {START!r} followed by one {END!r} line for the headlines"
        )
    block = headlines_markdown(results)
    new = text[: i + len(START)] + "\n" + block + "\n" + text[j:]
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(new)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return block


def load_results(path: str | Path) -> dict:
    """A saved ``results.json`` of ``auvopt bench``; ValueError naming the file if it is not."""
    path = Path(path)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except json.JSONDecodeError as exc:
        raise ValueError(f"{path}: not JSON ({exc})") from None
    missing = [k for k in ("evaluate", "simulation", "quality") if k not in data]
    if missing:
        raise ValueError(f"{path}: not an 'auvopt bench' results.json (no {', '.join(missing)})")
    return data
