"""Guidance in a current: the paper's lookahead law against ILOS, side by side.

For every shipped scenario (its best-known path, its own ``[current]`` if it has one) and for
space1 in a uniform 0.3 m/s cross current (perpendicular to the start → goal line, towards the
north-west), both guidance laws fly the same path; the table gives verified, cross-track and
vertical RMS/max and the time to goal.

Usage: ``python -m auvopt.benchmarks.currents``; :func:`run` returns the rows.
"""

from __future__ import annotations

import argparse

import numpy as np

from auvopt.benchmarks.best_known import best_known
from auvopt.experiments.output import AtomicOutput
from auvopt.planning.scenario import load_scenario, shipped_scenarios
from auvopt.sim import simulate

__all__ = ["cross_current", "format_table", "run"]


def cross_current(scenario, speed: float = 0.3) -> list[float]:
    """A uniform current of ``speed`` (m/s) across the start → goal line, to its left (NED)."""
    d = np.asarray(scenario.goal, dtype=float) - np.asarray(scenario.start, dtype=float)
    d[2] = 0.0
    d /= np.linalg.norm(d)
    return [-speed * d[1], speed * d[0], 0.0]


def _cases():
    for name in shipped_scenarios():
        sc = load_scenario(name)
        base = name.removesuffix("_current")
        entry = best_known(base)
        if entry is not None:
            yield name, sc, entry["waypoints"], None
    sc = load_scenario("space1")
    yield "space1 + 0.3 m/s cross", sc, best_known("space1")["waypoints"], cross_current(sc)


def run() -> list[dict]:
    """One row per (case, guidance law)."""
    rows = []
    for label, sc, W, current in _cases():
        for guidance in ("lookahead", "ilos"):
            r = simulate(W, sc, current=current, guidance=guidance)
            rows.append(
                {
                    "case": label,
                    "current": r.current,
                    "guidance": guidance,
                    "verified": r.verified,
                    "cross_track_rms": r.cross_track_rms,
                    "cross_track_max": r.cross_track_max,
                    "vertical_rms": r.vertical_rms,
                    "min_clearance": r.min_clearance,
                    "time_to_goal": r.time_to_goal,
                }
            )
    return rows


def format_table(rows: list[dict]) -> str:
    """The rows as a Markdown table."""
    lines = [
        "| case | guidance | verified | cross-track RMS (m) | max (m) | vertical RMS (m) "
        "| min clearance (m) | time to goal (s) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        ttg = "—" if r["time_to_goal"] is None else f"{r['time_to_goal']:.1f}"
        lines.append(
            f"| {r['case']} | {r['guidance']} | {'yes' if r['verified'] else 'NO'} "
            f"| {r['cross_track_rms']:.3f} | {r['cross_track_max']:.3f} | {r['vertical_rms']:.3f} "
            f"| {r['min_clearance']:.2f} | {ttg} |"
        )
    return "\n".join(lines)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", help="also write the rows to this file")
    args = parser.parse_args(argv)
    rows = run()
    print(format_table(rows))
    if args.json:
        with AtomicOutput() as out:
            out.write_json(args.json, rows)


if __name__ == "__main__":
    main()
