"""The swarm optimisers on the AUV path problem (§4-5): every form, reproducibility."""

from __future__ import annotations

import numpy as np
import pytest
from pymoo.optimize import minimize

from auvopt import PSO, SPSO2011, AUVPathProblem, ImprovedSPSO, load_scenario
from auvopt.algorithms import C_SPSO, W_SPSO
from auvopt.algorithms.common import FEASIBILITY_TOL


@pytest.fixture(scope="module")
def space1():
    return load_scenario("space1")


@pytest.mark.parametrize("form", ["penalty", "constrained"])
def test_improved_spso_reduces_to_spso2011_on_auv_problem(space1, form):
    problem = AUVPathProblem(space1, form=form)
    r1 = minimize(problem, SPSO2011(), ("n_evals", 2000), seed=4)
    r2 = minimize(
        problem,
        ImprovedSPSO(w=W_SPSO, c1=C_SPSO, c2=C_SPSO, mutation=False),
        ("n_evals", 2000),
        seed=4,
    )
    np.testing.assert_array_equal(r1.pop.get("X"), r2.pop.get("X"))


@pytest.mark.parametrize("cls", [SPSO2011, ImprovedSPSO])
def test_constrained_form_finds_feasible_path(space1, cls):
    # space1 is the easy scenario: SPSO-type swarms find a feasible path in 8/8 runs at 10^4
    # evaluations; 5,000 evaluations suffice for this seed.
    problem = AUVPathProblem(space1, form="constrained")
    res = minimize(problem, cls(), ("n_evals", 5000), seed=1)
    assert res.X is not None and res.CV[0] <= FEASIBILITY_TOL
    rep = problem.report(res.X)
    assert rep.feasible
    assert rep.length < 1.3 * np.linalg.norm(space1.goal_array - space1.start_array)


@pytest.mark.parametrize("cls", [PSO, SPSO2011, ImprovedSPSO])
def test_penalty_form_reproducible_and_within_bounds(space1, cls):
    problem = AUVPathProblem(space1)
    r1 = minimize(problem, cls(), ("n_evals", 1200), seed=9, save_history=True)
    r2 = minimize(problem, cls(), ("n_evals", 1200), seed=9)
    np.testing.assert_array_equal(r1.X, r2.X)
    X = np.concatenate([h.off.get("X") for h in r1.history])
    assert np.all(X >= problem.xl) and np.all(X <= problem.xu)
    assert len(X) == 1200
