"""The hybrid's refinement: a chain of polish calls (L-BFGS, then the exact Hessian from its
result), within the budget, and no start polished twice."""

import numpy as np
import pytest
from pymoo.optimize import minimize

from auvopt import AUVPathProblem, Hybrid, load_scenario
from auvopt.algorithms.hybrid import EXACT_REFINE_MIN_ITER, line_starts


@pytest.fixture(scope="module")
def forest():
    return AUVPathProblem(load_scenario("forest"))


@pytest.fixture(scope="module")
def run(forest):
    return minimize(forest, Hybrid(), ("n_evals", 40000), seed=2)


def _hessians(r) -> int:
    return r.nlp_calls["n_call_nlp_hess_l"]


def test_the_refinement_chains_lbfgs_then_the_exact_hessian(forest, run):
    algo = run.algorithm
    calls = algo.data["polish"]
    first = calls[: len(algo.data["candidates"])]
    lbfgs, exact = calls[len(first) :]
    assert all(_hessians(r) == 0 for r in first) and _hessians(lbfgs) == 0
    assert _hessians(exact) > 0  # 40,000 buys the exact Hessian
    # each call starts where the one before ended: the first-pass winner, then the L-BFGS result
    best = min(first, key=lambda r: (not r.report.feasible, r.report.F))
    assert lbfgs.input_report.F == best.report.F
    assert exact.input_report.F == lbfgs.report.F
    # and the run returns the end of the chain, never worse than any step (exact re-evaluation)
    assert run.F[0] == forest.report(exact.x).F <= lbfgs.report.F <= best.report.F
    assert forest.report(run.X).feasible
    assert algo.evaluator.n_eval <= 40000


def test_no_start_is_polished_twice(forest):
    # forest, seed 1: the swarm's best is one of the converted routes it started on, unmoved;
    # of the five starts (swarm's best, two routes, two line starts) four are polished
    res = minimize(forest, Hybrid(), ("n_evals", 40000), seed=1)
    starts = res.algorithm.data["candidates"]
    assert len(starts) == 4
    assert len(res.algorithm.data["polish"]) == 4 + 2  # one first pass each, the chain's two

    def count(x):
        return sum(np.array_equal(x, s) for s in starts)

    assert count(res.algorithm.data["raw_X"]) == 1
    assert all(count(x) == 1 for x in line_starts(forest, 2))
    assert all(count(s) == 1 for s in starts)


def test_a_small_budget_refines_with_lbfgs_only(forest):
    # 6,000 leaves the polish 4,500: far fewer than EXACT_REFINE_MIN_ITER exact iterations of
    # 3 + 25 + 300 a round, so the exact call is skipped and no Hessian is evaluated
    n = forest.n_var
    assert 4500 < 2 * EXACT_REFINE_MIN_ITER * (3 + n + 1 + n * (n + 1) // 2)
    res = minimize(forest, Hybrid(), ("n_evals", 6000), seed=1)
    calls = res.algorithm.data["polish"]
    assert all(_hessians(r) == 0 for r in calls)
    assert res.algorithm.evaluator.n_eval <= 6000
    # an exact-only chain falls back to L-BFGS for its one call rather than refine nothing
    only = minimize(forest, Hybrid(refine_hessians=("exact",)), ("n_evals", 6000), seed=1)
    n_first = len(only.algorithm.data["candidates"])
    assert len(only.algorithm.data["polish"]) == n_first + 1
    assert all(_hessians(r) == 0 for r in only.algorithm.data["polish"])


def test_lbfgs_only_refinement_is_the_chain_s_first_step(forest, run):
    lm = minimize(forest, Hybrid(refine_hessians=("limited-memory",)), ("n_evals", 40000), seed=2)
    chain = run.algorithm.data["polish"]
    assert lm.F[0] == chain[-2].report.F  # the same L-BFGS refinement; the chain adds one call
    assert run.F[0] <= lm.F[0]


@pytest.mark.parametrize("bad", [(), ("bfgs",), "exact", None, ("exact", 1)])
def test_bad_refine_hessians_are_named(bad):
    with pytest.raises(ValueError, match="refine_hessians"):
        Hybrid(refine_hessians=bad)
