"""Record res.X, res.F of the swarms for the bit-for-bit test of ``constraints="deb"``.

Run once from the repository root at commit e12feab (before ``constraints=`` was added):
``python tests/data/record_swarms_deb_reference.py`` writes ``swarms_deb_reference.json``
next to this file, with the commit it ran at.
"""

import json
import subprocess
from pathlib import Path

from pymoo.optimize import minimize
from pymoo.problems import get_problem

from auvopt.algorithms import PSO, SPSO2011, ImprovedSPSO
from auvopt.planning.problem import AUVPathProblem
from auvopt.planning.scenario import load_scenario


def problem(name):
    return AUVPathProblem(load_scenario(name)) if name.startswith("space") else get_problem(name)


commit = subprocess.check_output(["git", "rev-parse", "HEAD"], text=True).strip()
cases = []
for name, n_evals in [("g1", 2000), ("g6", 2000), ("g9", 2000), ("space2", 2000)]:
    for cls in (PSO, SPSO2011, ImprovedSPSO):
        for seed in (3, 11):
            res = minimize(problem(name), cls(), ("n_evals", n_evals), seed=seed)
            case = {"problem": name, "algorithm": cls.__name__, "seed": seed, "n_evals": n_evals}
            case["X"] = res.X.tolist() if res.X is not None else None
            case["F"] = res.F.tolist() if res.F is not None else None
            cases.append(case)
record = {
    "commit": commit,
    "script": "recorded with the code of this commit, before the constraints= switch",
    "cases": cases,
}
out = Path(__file__).with_name("swarms_deb_reference.json")
out.write_text(json.dumps(record, indent=1), encoding="utf-8")
