"""The paper's Table 2 (§10), with the statistics a referee expects.

Per algorithm over R runs: the feasible rate with its Wilson 95 % interval, path lengths and
fitness among the feasible runs, fitness over all runs, planning time and work (equivalent
evaluations, :mod:`auvopt.planning.effort`), the work to reach a target fitness, and the
comparison with the reference (ImprovedSPSO): Fisher's exact test on the feasible rates,
Mann–Whitney U on the feasible runs' fitness and on all runs ranked in Deb's order (infeasible
last), each with its Vargha–Delaney A12 and Holm's correction over the algorithms
(:mod:`auvopt.experiments.stats`).  Every statistic carries the number of runs it rests on.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Mapping, Sequence

import numpy as np

from auvopt.experiments.stats import (
    ALPHA,
    a12,
    deb_ranks,
    fisher_feasibility,
    holm,
    mann_whitney,
    wilson_interval,
)

__all__ = ["COLUMNS", "TARGETS", "markdown_table", "summary_rows", "to_csv"]

REFERENCE = "improved-spso"

TARGETS = (0.05, 0.01)
"""Target gaps: a run reaches target g when its best-so-far fitness <= (1 + g) * best-known."""

COLUMNS = (
    "algorithm",
    "runs",
    "feasible_runs",
    "feasible_rate",
    "feasible_ci_low",
    "feasible_ci_high",
    "shortest_length_m",
    "mean_length_m",
    "median_fitness_feasible",
    "best_fitness",
    "mean_fitness",
    "median_fitness",
    "mean_time_s",
    "mean_evals",
    "max_evals",
    "reached_5pct",
    "median_evals_to_5pct",
    "median_time_to_5pct_s",
    "reached_1pct",
    "median_evals_to_1pct",
    "median_time_to_1pct_s",
    "p_feasibility",
    "p_feasibility_holm",
    "p_feasible_fitness",
    "p_feasible_fitness_holm",
    "a12_feasible",
    "p_all_ranked",
    "p_all_ranked_holm",
    "a12_all",
    "significant",
    "polished_feasible_rate",
    "polished_mean_fitness",
    "polished_best_fitness",
)


def _evals(r) -> float:
    """Work of a run in equivalent evaluations: its last history count, else nan."""
    h = getattr(r, "history_evals", None)
    return float(h[-1]) if h is not None and len(h) else math.nan


def _to_target(r, target: float | None) -> tuple[float, float]:
    """(evaluations, seconds) at which run ``r`` first reached ``target``; nan if never."""
    best = getattr(r, "history", None)
    if target is None or best is None or len(best) == 0:
        return (math.nan, math.nan)
    hit = np.flatnonzero(np.asarray(best) <= target)
    if len(hit) == 0:
        return (math.nan, math.nan)
    times = getattr(r, "history_time_s", None)
    t = float(times[hit[0]]) if times is not None and len(times) else math.nan
    return (float(r.history_evals[hit[0]]), t)


def _median(values) -> float:
    v = np.asarray([x for x in values if not math.isnan(x)], dtype=float)
    return float(np.median(v)) if len(v) else math.nan


def summary_rows(
    runs: Mapping[str, Sequence],
    reference: str = REFERENCE,
    polished: Mapping | None = None,
    best_known: float | None = None,
) -> list[dict]:
    """One row per algorithm from its runs (objects with fitness, length, feasible, time_s and,
    optionally, history / history_evals / history_time_s); ``polished[name]``, if given, the
    polish of each run (objects with a ``report``); ``best_known`` the scenario's best-known
    fitness (for the work to reach within 5 % and 1 % of it).

    Lengths and ``median_fitness_feasible`` are over feasible runs only (``nan`` when none was);
    the p-values and A12 compare with ``reference``'s runs (``nan`` for the reference itself or
    when a sample is empty); ``*_holm`` are Holm-adjusted over the algorithms of the table;
    ``significant`` is whether any Holm-adjusted p is below :data:`~auvopt.experiments.stats.
    ALPHA`.
    """
    ref = runs.get(reference, [])
    ref_F = np.array([r.fitness for r in ref], dtype=float)
    ref_ok = np.array([r.feasible for r in ref], dtype=bool)
    rows = []
    for name, rs in runs.items():
        F = np.array([r.fitness for r in rs], dtype=float)
        ok = np.array([r.feasible for r in rs], dtype=bool)
        lengths = np.array([r.length for r in rs if r.feasible])
        k, n = int(ok.sum()), len(rs)
        lo, hi = wilson_interval(k, n)
        row = {
            "algorithm": name,
            "runs": n,
            "feasible_runs": k,
            "feasible_rate": k / n if n else math.nan,
            "feasible_ci_low": lo,
            "feasible_ci_high": hi,
            "shortest_length_m": float(lengths.min()) if len(lengths) else math.nan,
            "mean_length_m": float(lengths.mean()) if len(lengths) else math.nan,
            "median_fitness_feasible": float(np.median(F[ok])) if k else math.nan,
            "best_fitness": float(F.min()),
            "mean_fitness": float(F.mean()),
            "median_fitness": float(np.median(F)),
            "mean_time_s": float(np.mean([r.time_s for r in rs])),
            "mean_evals": float(np.mean([_evals(r) for r in rs])),
            "max_evals": float(np.max([_evals(r) for r in rs])),
        }
        for gap, tag in zip(TARGETS, ("5pct", "1pct"), strict=True):
            target = None if best_known is None else (1.0 + gap) * best_known
            hits = [_to_target(r, target) for r in rs]
            row[f"reached_{tag}"] = (
                None if target is None else sum(not math.isnan(e) for e, _ in hits)
            )
            row[f"median_evals_to_{tag}"] = _median([e for e, _ in hits])
            row[f"median_time_to_{tag}_s"] = _median([t for _, t in hits])
        vs = name != reference and len(ref) > 0
        row["p_feasibility"] = (
            fisher_feasibility(k, n, int(ref_ok.sum()), len(ref)) if vs else math.nan
        )
        row["p_feasible_fitness"] = mann_whitney(F[ok], ref_F[ref_ok]) if vs else math.nan
        row["a12_feasible"] = a12(F[ok], ref_F[ref_ok]) if vs else math.nan
        if vs:
            ranks = deb_ranks(np.concatenate([F, ref_F]), np.concatenate([ok, ref_ok]))
            row["p_all_ranked"] = mann_whitney(ranks[:n], ranks[n:])
            row["a12_all"] = a12(ranks[:n], ranks[n:])
        else:
            row["p_all_ranked"] = row["a12_all"] = math.nan
        row.update(_polished_stats((polished or {}).get(name)))
        rows.append(row)
    for key in ("p_feasibility", "p_feasible_fitness", "p_all_ranked"):
        adjusted = holm([r[key] for r in rows])
        for r, p in zip(rows, adjusted, strict=True):
            r[f"{key}_holm"] = float(p)
    for r in rows:
        ps = [r[f"{k}_holm"] for k in ("p_feasibility", "p_feasible_fitness", "p_all_ranked")]
        ps = [p for p in ps if not math.isnan(p)]
        r["significant"] = any(p < ALPHA for p in ps) if ps else None
    return [{k: r[k] for k in COLUMNS} for r in rows]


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


def _p(p, a):
    """``p (A12)`` cell."""
    return "—" if p is None or math.isnan(p) else f"{_fmt(p, 2)} ({_fmt(a, 2)})"


def _to(r, tag):
    e, t = r[f"median_evals_to_{tag}"], r[f"median_time_to_{tag}_s"]
    return "—" if math.isnan(e) else f"{_fmt(e, 6)} ({_fmt(t, 2)})"


def markdown_table(rows: Sequence[dict], title: str = "") -> str:
    """The rows as a GitHub Markdown table, with a legend saying what each column rests on."""
    head = [
        "algorithm",
        "feasible (95 % Wilson CI)",
        "shortest L (m)",
        "mean L (m)",
        "median F, feasible runs",
        "best F",
        "median F, all runs",
        "mean time (s)",
        "mean / max work (evals)",
        "reached 5 % / 1 %",
        "median evals (s) to 5 % / 1 %",
        "Fisher p (Holm), feasibility",
        "MW p (Holm) (A12), feasible runs",
        "MW p (Holm) (A12), all runs, infeasible last",
        "post-hoc polish: feasible",
        "post-hoc polish: mean F",
        "post-hoc polish: best F",
    ]
    lines = [f"**{title}**", ""] if title else []
    lines += ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        n, k = r["runs"], r["feasible_runs"]
        reached = (
            "—"
            if r["reached_5pct"] is None
            else f"{r['reached_5pct']}/{n} / {r['reached_1pct']}/{n}"
        )
        cells = [
            r["algorithm"],
            f"{k}/{n} ({_fmt(r['feasible_ci_low'], 2)}–{_fmt(r['feasible_ci_high'], 2)})",
            _fmt(r["shortest_length_m"], 5),
            _fmt(r["mean_length_m"], 5),
            f"{_fmt(r['median_fitness_feasible'])} (n={k})",
            _fmt(r["best_fitness"]),
            _fmt(r["median_fitness"]),
            _fmt(r["mean_time_s"], 3),
            f"{_fmt(r['mean_evals'], 6)} / {_fmt(r['max_evals'], 6)}",
            reached,
            f"{_to(r, '5pct')} / {_to(r, '1pct')}",
            _fmt(r["p_feasibility_holm"], 2),
            _p(r["p_feasible_fitness_holm"], r["a12_feasible"]),
            _p(r["p_all_ranked_holm"], r["a12_all"]),
            "—"
            if r["polished_feasible_rate"] is None
            else f"{round(r['polished_feasible_rate'] * n)}/{n}",
            _fmt(r["polished_mean_fitness"]),
            _fmt(r["polished_best_fitness"]),
        ]
        lines.append("| " + " | ".join(cells) + " |")
    ref = next((r["algorithm"] for r in rows if math.isnan(r["p_all_ranked"])), REFERENCE)
    lines += [
        "",
        f"Comparisons with {ref}: two-sided tests, Holm-adjusted over the {len(rows) - 1} other "
        f"rows of each column (family-wise alpha {ALPHA}). A12 = P(row's run beats a {ref} run)"
        " + ½ P(tie): 0.5 no difference, > 0.5 the row is better. 'Feasible runs' compares the "
        "n feasible runs of each side only; 'all runs' ranks every run in Deb's order "
        "(feasible by fitness, then infeasible by penalty fitness). Work: exact evaluations "
        "plus the NLP's evaluations at the exchange rate of docs/guide/comparisons.md. "
        "Targets: best-so-far fitness within 5 % / 1 % of the scenario's best-known. "
        "Post-hoc polish: every run's result polished afterwards, outside the budget.",
    ]
    return "\n".join(lines) + "\n"


def to_csv(rows: Sequence[dict]) -> str:
    """The rows as CSV text with the :data:`COLUMNS` header."""
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=COLUMNS, lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: r[k] for k in COLUMNS})
    return buf.getvalue()
