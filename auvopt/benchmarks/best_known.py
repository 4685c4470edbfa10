"""The best path ever found for each shipped scenario, kept as data (``best_known.json``).

Each entry holds the penalty fitness (§4), the waypoints (start and goal included) and how
and when it was obtained.  Benchmarks compare their runs against it (the "gap") and record a run
that beats it; an entry is re-checked by the exact evaluation before it is stored.
"""

from __future__ import annotations

import datetime as _dt
import json
import os
import tempfile
from pathlib import Path

import numpy as np

from auvopt.planning.problem import AUVPathProblem
from auvopt.planning.scenario import load_scenario, shipped_scenarios

__all__ = ["BEST_KNOWN_FILE", "best_known", "improve_best_known", "update_best_known"]

BEST_KNOWN_FILE = Path(__file__).with_name("best_known.json")


def _load() -> dict:
    if not BEST_KNOWN_FILE.is_file():
        return {}
    return json.loads(BEST_KNOWN_FILE.read_text(encoding="utf-8"))


def best_known(scenario_name: str) -> dict | None:
    """``{"fitness", "length", "waypoints", "how", "when"}`` of the scenario, or None."""
    return _load().get(scenario_name)


def update_best_known(scenario_name: str, x, fitness: float, how: str) -> bool:
    """Record ``x`` as the scenario's best-known path if it is feasible and beats the stored one.

    The fitness is recomputed by the exact evaluation (the argument only guards against a mix-up);
    returns whether the file changed.  The file is replaced atomically.
    """
    problem = AUVPathProblem(load_scenario(scenario_name))
    rep = problem.report(np.asarray(x, dtype=float))
    if not rep.feasible:
        raise ValueError(f"{scenario_name}: the path to record is not feasible")
    if not np.isclose(rep.F, fitness, rtol=1e-9, atol=1e-12):
        raise ValueError(f"{scenario_name}: fitness {fitness} != exact evaluation {rep.F}")
    data = _load()
    old = data.get(scenario_name)
    if old is not None and old["fitness"] <= rep.F:
        return False
    data[scenario_name] = {
        "fitness": rep.F,
        "length": rep.length,
        "F2": rep.F2,
        "waypoints": problem.decode(np.asarray(x, dtype=float)).tolist(),
        "how": str(how),
        "when": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
    }
    fd, tmp = tempfile.mkstemp(dir=BEST_KNOWN_FILE.parent, suffix=".tmp")
    with os.fdopen(fd, "w", encoding="utf-8") as f:
        json.dump(data, f, indent=1, sort_keys=True)
        f.write("\n")
    os.replace(tmp, BEST_KNOWN_FILE)
    return True


def improve_best_known(
    evals: int = 50_000, seeds=(1, 2, 3, 4), n_random: int = 100, random_seed: int = 0
) -> dict[str, float]:
    """Try to beat ``best_known.json`` on every shipped scenario; returns the best fitness after.

    Long hybrid runs (``evals`` evaluations, 5 polished swarm bests and 8 line starts, one run
    per seed), then the polish of ``n_random`` random bent-line starts (the straight line plus
    Gaussian offsets of 2-20 % of ``L_SE`` per waypoint, from ``numpy.random.default_rng
    (random_seed)``).  Each feasible result that beats the stored one replaces it.
    """
    from pymoo.optimize import minimize

    from auvopt.algorithms.hybrid import Hybrid, line_starts
    from auvopt.planning.polish import polish

    out = {}
    rng = np.random.default_rng(random_seed)
    for name in shipped_scenarios():
        problem = AUVPathProblem(load_scenario(name))
        for seed in seeds:
            res = minimize(
                problem, Hybrid(n_polish=5, line_starts=8), ("n_evals", evals), seed=seed
            )
            rep = problem.report(res.X)
            if rep.feasible:
                how = f"improve_best_known: Hybrid(n_polish=5, line_starts=8), {evals} evals"
                update_best_known(name, res.X, rep.F, f"{how}, seed {seed}")
        line = line_starts(problem, 1)[0]
        for k in range(n_random):
            sigma = rng.uniform(0.02, 0.2) * problem.L_SE
            x = np.clip(line + rng.normal(0.0, sigma, problem.n_var), problem.xl, problem.xu)
            pol = polish(problem, x)
            if pol.improved:
                how = f"improve_best_known: polish of random start {k} (rng {random_seed})"
                update_best_known(name, pol.x, pol.report.F, how)
        out[name] = (best_known(name) or {}).get("fitness", float("nan"))
    return out
