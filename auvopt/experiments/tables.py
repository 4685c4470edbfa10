"""The paper's Table 2 (SPEC §10): per algorithm over R runs — shortest and mean path length,
mean / best / median fitness, feasible rate, mean planning time, and whether the final fitness
differs significantly from ImprovedSPSO's (two-sided Wilcoxon rank-sum / Mann–Whitney U)."""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Mapping, Sequence

import numpy as np
from scipy.stats import mannwhitneyu

__all__ = ["COLUMNS", "markdown_table", "summary_rows", "to_csv"]

REFERENCE = "improved-spso"
ALPHA = 0.05

COLUMNS = (
    "algorithm",
    "runs",
    "feasible_rate",
    "shortest_length_m",
    "mean_length_m",
    "mean_fitness",
    "best_fitness",
    "median_fitness",
    "mean_time_s",
    "p_vs_improved_spso",
    "significant",
    "polished_feasible_rate",
    "polished_mean_fitness",
    "polished_best_fitness",
)


def summary_rows(
    runs: Mapping[str, Sequence], reference: str = REFERENCE, polished: Mapping | None = None
) -> list[dict]:
    """One row per algorithm from its runs (objects with fitness, length, feasible, time_s);
    ``polished[name]``, if given, the polish of each run (objects with a ``report``).

    Lengths are over feasible runs only (an infeasible path's length means nothing); ``nan``
    when none was feasible.  The p-value compares final fitness with ``reference``'s runs.
    """
    ref = [r.fitness for r in runs.get(reference, [])]
    rows = []
    for name, rs in runs.items():
        fit = np.array([r.fitness for r in rs])
        lengths = np.array([r.length for r in rs if r.feasible])
        p = math.nan
        if name != reference and len(ref) > 0 and len(fit) > 0:
            if np.ptp(np.concatenate([fit, ref])) == 0:
                p = 1.0
            else:
                p = float(mannwhitneyu(fit, ref, alternative="two-sided").pvalue)
        rows.append(
            {
                "algorithm": name,
                "runs": len(rs),
                "feasible_rate": float(np.mean([r.feasible for r in rs])),
                "shortest_length_m": float(lengths.min()) if len(lengths) else math.nan,
                "mean_length_m": float(lengths.mean()) if len(lengths) else math.nan,
                "mean_fitness": float(fit.mean()),
                "best_fitness": float(fit.min()),
                "median_fitness": float(np.median(fit)),
                "mean_time_s": float(np.mean([r.time_s for r in rs])),
                "p_vs_improved_spso": p,
                "significant": (p < ALPHA) if not math.isnan(p) else None,
                **_polished_stats((polished or {}).get(name)),
            }
        )
    return rows


def _polished_stats(results) -> dict:
    if not results:
        return dict.fromkeys(COLUMNS[-3:])
    F = np.array([r.report.F for r in results])
    return {
        "polished_feasible_rate": float(np.mean([r.report.feasible for r in results])),
        "polished_mean_fitness": float(F.mean()),
        "polished_best_fitness": float(F.min()),
    }


def _fmt(v, digits=4):
    if v is None:
        return "—"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return "—" if math.isnan(v) else f"{v:.{digits}g}" if abs(v) < 1e4 else f"{v:.0f}"
    return str(v)


def markdown_table(rows: Sequence[dict], title: str = "") -> str:
    """The rows as a GitHub Markdown table."""
    head = [
        "algorithm",
        "feasible",
        "shortest L (m)",
        "mean L (m)",
        "mean F",
        "best F",
        "median F",
        "mean time (s)",
        f"p vs {REFERENCE}",
        "significant (p<0.05)",
        "polished: feasible",
        "polished: mean F",
        "polished: best F",
    ]
    lines = [f"**{title}**", ""] if title else []
    lines += ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        cells = [
            r["algorithm"],
            f"{round(r['feasible_rate'] * r['runs'])}/{r['runs']}",
            _fmt(r["shortest_length_m"], 5),
            _fmt(r["mean_length_m"], 5),
            _fmt(r["mean_fitness"]),
            _fmt(r["best_fitness"]),
            _fmt(r["median_fitness"]),
            _fmt(r["mean_time_s"], 3),
            _fmt(r["p_vs_improved_spso"], 3),
            _fmt(r["significant"]),
            "—"
            if r["polished_feasible_rate"] is None
            else f"{round(r['polished_feasible_rate'] * r['runs'])}/{r['runs']}",
            _fmt(r["polished_mean_fitness"]),
            _fmt(r["polished_best_fitness"]),
        ]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def to_csv(rows: Sequence[dict]) -> str:
    """The rows as CSV text with the :data:`COLUMNS` header."""
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=COLUMNS, lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: r[k] for k in COLUMNS})
    return buf.getvalue()
