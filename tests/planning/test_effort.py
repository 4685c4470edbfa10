"""One budget for everyone: the NLP's work in equivalent evaluations, and every
planner stops within its evaluation budget."""

import math

import numpy as np
import pytest
from pymoo.optimize import minimize

from auvopt import AUVPathProblem, Hybrid, load_scenario, polish
from auvopt.algorithms.hybrid import line_starts
from auvopt.experiments.registry import make_algorithm
from auvopt.experiments.runner import Budget, plan
from auvopt.planning.effort import NLP_COUNTERS, WithinBudget, nlp_equivalent_evals


def test_exchange_rate_hand_worked():
    calls = dict(zip(NLP_COUNTERS, (10, 9, 4, 4, 3), strict=True))
    # n_var = 6: 10 points + 7 per gradient x 4 + 21 per Hessian x 3
    assert nlp_equivalent_evals(calls, 6) == 10 + 28 + 63
    assert nlp_equivalent_evals({}, 6) == 0
    with pytest.raises(ValueError, match="n_var"):
        nlp_equivalent_evals(calls, 0)
    with pytest.raises(ValueError, match="n_call_nlp_f"):
        nlp_equivalent_evals({"n_call_nlp_f": -1}, 3)


def test_polish_reports_its_nlp_work():
    p = AUVPathProblem(load_scenario("space1"))
    r = polish(p, line_starts(p, 1)[0])
    c = r.nlp_calls
    assert set(c) == set(NLP_COUNTERS) and c["n_call_nlp_hess_l"] >= r.nlp_iterations > 0
    n = p.n_var
    expected = (
        max(c["n_call_nlp_f"], c["n_call_nlp_g"])
        + (n + 1) * max(c["n_call_nlp_grad_f"], c["n_call_nlp_jac_g"])
        + n * (n + 1) // 2 * c["n_call_nlp_hess_l"]
    )
    assert r.nlp_evals == expected and r.work == r.n_evals + expected
    assert r.work > 100 * r.n_evals  # the NLP's work dwarfs its exact checks


@pytest.mark.parametrize("name", ["cmaes", "ga", "de", "pymoo-pso", "pso", "improved-spso"])
def test_every_planner_stops_within_its_budget(name):
    r = plan("space1", name, budget=Budget(1010), seed=2)
    assert r.history_evals[-1] <= 1010
    # and uses it: stops only when one more generation would overrun
    step = r.history_evals[-1] - r.history_evals[-2]
    assert r.history_evals[-1] + step > 1010


def test_pymoo_cmaes_overruns_without_the_cap():
    p = AUVPathProblem(load_scenario("space1"))
    raw = minimize(p, make_algorithm("cmaes"), ("n_evals", 1010), seed=2)
    capped = minimize(p, make_algorithm("cmaes"), WithinBudget(1010), seed=2)
    assert raw.algorithm.evaluator.n_eval > 1010 >= capped.algorithm.evaluator.n_eval


@pytest.mark.parametrize(
    "budget, hessian", [(3000, "exact"), (3000, "limited-memory"), (30000, "limited-memory")]
)
def test_hybrid_counts_the_polish_work_within_the_budget(budget, hessian):
    p = AUVPathProblem(load_scenario("space1"))
    res = minimize(p, Hybrid(polish_hessian=hessian), ("n_evals", budget), seed=1)
    algo = res.algorithm
    work = sum(r.work for r in algo.data["polish"])
    assert algo.data["polish_work"] == work
    assert algo.evaluator.n_eval <= budget
    # the swarm had a quarter of the budget (polish_share 0.75); the polish's NLP work counts
    assert algo.polish_share == 0.75
    assert algo.inner.termination.n_max_evals == budget - math.ceil(0.75 * budget)
    assert algo.data["global_evals"] <= budget // 4
    assert algo.evaluator.n_eval == (
        algo.data["global_evals"] + algo.data["ranking_evals"] + work + 1
    )
    n_first = len(algo.data["candidates"])
    hessians = [r.nlp_calls["n_call_nlp_hess_l"] for r in algo.data["polish"]]
    assert (sum(hessians[:n_first]) > 0) == (hessian == "exact")  # the first pass
    # the refinement (L-BFGS, then the exact Hessian) ends with an exact call only when the
    # budget affords EXACT_REFINE_MIN_ITER exact iterations a round: at 30,000, not at 3,000
    assert (hessians[-1] > 0) == (budget == 30000)
    if budget == 3000 and hessian == "exact":
        # 2,250 cannot give every start 6 IPOPT iterations at 15 + 1 + 120 + 3 a Hessian
        # iteration (and leave as much for the refinement): the best one only
        assert len(algo.data["candidates"]) == 1
    elif budget == 3000:  # without Hessians an iteration costs 19: more starts fit
        assert len(algo.data["candidates"]) > 1
    else:
        assert work > sum(r.n_evals for r in algo.data["polish"]) > 0
    rep = p.report(res.X)
    assert rep.F == pytest.approx(res.F[0], abs=0.0)


def test_hybrid_rejects_a_bad_polish_share():
    for bad in (0, 1, 1.5, True, "half"):
        with pytest.raises(ValueError, match="polish_share"):
            Hybrid(polish_share=bad)
    with pytest.raises(ValueError, match="polish_hessian"):
        Hybrid(polish_hessian="bfgs")
    assert np.isclose(Hybrid(polish_share=0.25).polish_share, 0.25)
