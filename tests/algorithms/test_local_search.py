"""The final local search of the swarms (auvopt.algorithms.local_search, ``polish_share``)."""

from __future__ import annotations

import numpy as np
import pytest
from pymoo.optimize import minimize
from pymoo.problems import get_problem
from test_constraints import Recording  # a problem that records every point it evaluates

from auvopt.algorithms import SPSO2011, ImprovedSPSO
from auvopt.algorithms.local_search import POLISH_MARGIN, LocalSearchStopError, slsqp_polish


class Counter:
    """An evaluation callback of a hand-written problem that records every point."""

    def __init__(self, f, g, limit=None):
        self.f, self.g, self.limit = f, g, limit
        self.X, self.F, self.G = [], [], []

    def __call__(self, X):
        if self.limit is not None and sum(map(len, self.X)) + len(X) > self.limit:
            raise LocalSearchStopError("budget")
        F = np.array([self.f(x) for x in X])
        G = np.array([self.g(x) for x in X]).reshape(len(X), -1)
        self.X.append(X), self.F.append(F), self.G.append(G)
        return F, G, np.zeros((len(X), 0))

    def best(self):
        X, F, G = np.concatenate(self.X), np.concatenate(self.F), np.concatenate(self.G)
        feasible = np.all(G <= 0.0, axis=1)
        i = np.flatnonzero(feasible)[np.argmin(F[feasible])]
        return X[i], F[i], G[i]


def test_slsqp_polish_solves_a_hand_worked_qp_feasibly():
    # min (x - 2)^2 + (y - 1)^2  s.t.  x + y <= 2,  0 <= x, y <= 3:  the projection of (2, 1)
    # onto x + y = 2 is (1.5, 0.5), f = 0.5; the constraint is tightened by the margin
    ev = Counter(lambda x: (x[0] - 2) ** 2 + (x[1] - 1) ** 2, lambda x: [x[0] + x[1] - 2.0])
    assert slsqp_polish(ev, np.array([0.2, 0.1]), np.zeros(2), np.full(2, 3.0)) is True
    x, f, g = ev.best()
    assert np.allclose(x, [1.5, 0.5], atol=1e-6) and abs(f - 0.5) < 1e-6
    assert g[0] <= 0.0 and g[0] > -1e-6  # on the boundary, on its feasible side
    # every point evaluated lies in the box (forward differences, backward on the upper bound)
    X = np.concatenate(ev.X)
    assert np.all((X >= 0.0) & (X <= 3.0))
    # batches: single points and the D = 2 points of a gradient
    assert {len(b) for b in ev.X} == {1, 2}


def test_slsqp_polish_ends_on_the_bounds_exactly():
    # min x0 + 2 x1 on [1, 5] x [-3, 4], no constraints: the corner (1, -3), f = -5 (to rounding)
    ev = Counter(lambda x: x[0] + 2 * x[1], lambda x: [])
    assert slsqp_polish(ev, np.array([4.0, 3.0]), np.array([1.0, -3.0]), np.array([5.0, 4.0]))
    F = np.concatenate(ev.F)
    assert abs(F.min() + 5.0) < 1e-12
    assert np.all(np.concatenate(ev.X) >= [1.0, -3.0])


def test_slsqp_polish_stops_when_the_callback_says_so_or_a_value_is_not_finite():
    f, g = (lambda x: (x[0] - 2) ** 2 + (x[1] - 1) ** 2), (lambda x: [x[0] + x[1] - 2.0])
    ev = Counter(f, g, limit=7)
    assert slsqp_polish(ev, np.array([0.2, 0.1]), np.zeros(2), np.full(2, 3.0)) is False
    assert sum(map(len, ev.X)) <= 7
    nan = Counter(lambda x: np.nan if x[0] > 0.5 else -x[0], lambda x: [])
    assert slsqp_polish(nan, np.array([0.1]), np.zeros(1), np.ones(1)) is False


def test_polish_margin_keeps_an_active_constraint_feasible():
    # the optimum of min -x s.t. x - 0.7 <= 0 is the boundary; the margin keeps the returned
    # point at CV = 0 exactly (pymoo's feasibility) instead of a rounding error beyond it
    ev = Counter(lambda x: -x[0], lambda x: [x[0] - 0.7])
    slsqp_polish(ev, np.array([0.1]), np.zeros(1), np.ones(1))
    x, f, g = ev.best()
    assert g[0] <= 0.0 and abs(x[0] - 0.7) < 10 * POLISH_MARGIN + 1e-9


@pytest.mark.parametrize("cls", [SPSO2011, ImprovedSPSO])
def test_polish_share_within_the_budget_and_never_infeasible(cls):
    rec = Recording(get_problem("g7"))
    alg = cls.preset("general", polish_share=0.2)
    res = minimize(rec, alg, ("n_evals", 3000), seed=3)
    n = sum(len(f) for f in rec.F)
    assert n == res.algorithm.evaluator.n_eval and 3000 <= n < 3000 + alg.pop_size
    sizes = {len(f) for f in rec.F}
    assert 10 in sizes and 1 in sizes  # the gradients' forward differences and SLSQP's points
    F, CV = np.concatenate(rec.F), np.concatenate(rec.CV)
    assert res.CV[0] <= 0.0 and res.F[0] == F[CV <= 0.0].min()
    # the polish reaches g7's optimum (24.3062) where the swarm alone does not
    alone = minimize(
        get_problem("g7"), cls.preset("general", polish_share=0.0), ("n_evals", 3000), seed=3
    )
    assert res.F[0] < 24.307 < alone.F[0]
    # the best particle's personal best is the result
    assert res.algorithm._PF[res.algorithm._best] == res.F[0]


@pytest.mark.parametrize("cls", [SPSO2011, ImprovedSPSO])
def test_polish_reproducible_from_a_seed_and_inactive_without_an_evaluation_budget(cls):
    a, b = (
        minimize(get_problem("g4"), cls.preset("general"), ("n_evals", 2000), seed=7)
        for _ in range(2)
    )
    assert np.array_equal(a.X, b.X) and np.array_equal(a.F, b.F)
    # an n_gen termination: no local search, the run is the one without the option
    c, d = (
        minimize(get_problem("g4"), cls.preset("general", polish_share=s), ("n_gen", 30), seed=7)
        for s in (0.05, 0.0)
    )
    assert np.array_equal(c.X, d.X) and c.algorithm.evaluator.n_eval == d.algorithm.evaluator.n_eval


@pytest.mark.parametrize("cls", [SPSO2011, ImprovedSPSO])
def test_polish_share_validation_and_default(cls):
    assert cls().parameters["polish_share"] == 0.0
    assert cls.preset("general").parameters["polish_share"] == 0.05
    for bad, match in (
        (1.0, "polish_share must be < 1.0"),
        (-0.1, "polish_share must be >= 0.0"),
        (True, "polish_share must be a real number"),
        ("0.1", "polish_share must be a real number"),
    ):
        with pytest.raises(ValueError, match=match):
            cls(polish_share=bad)


@pytest.mark.parametrize("cls", [SPSO2011, ImprovedSPSO])
def test_general_presets_end_on_g4s_vertex_to_the_last_digits(cls):
    # g4's optimum has three bounds and two constraints active: the bounds are reached (to
    # rounding) and the last run without the margin gains the digits the margin costs (the
    # margin alone ends about 1.2e-7 above the optimum, pymoo's PSO 1.8e-7 at the median)
    problem = get_problem("g4")
    optimum = float(np.asarray(problem.pareto_front()).ravel()[0])
    res = minimize(problem, cls.preset("general"), ("n_evals", 20000), seed=1)
    assert res.CV[0] <= 0.0 and res.F[0] - optimum < 1e-9
    assert np.allclose(res.X[[0, 1, 3]], [78.0, 33.0, 45.0], rtol=0.0, atol=1e-12)
