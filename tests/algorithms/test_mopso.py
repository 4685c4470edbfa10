"""Tests of the multi-objective swarm (auvopt.MOPSO, SMPSO) on pymoo's test problems."""

from __future__ import annotations

import numpy as np
import pytest
from pymoo.core.problem import Problem
from pymoo.indicators.hv import HV
from pymoo.optimize import minimize
from pymoo.problems import get_problem
from pymoo.util.dominator import Dominator

import auvopt
from auvopt.algorithms.mopso import (
    MOPSO,
    binary_tournament,
    constrained_dominates,
    constriction,
    nondominated,
)
from auvopt.experiments.registry import DEFAULTS, make_algorithm
from auvopt.planning.effort import WithinBudget

REF = np.array([1.1, 1.1])


def run(problem, seed, n_evals=10_000, **params):
    return minimize(problem, MOPSO(**params), WithinBudget(n_evals), seed=seed)


# ---------------------------------------------------------------------------------------------
# Building blocks against hand-worked cases and pymoo's own dominance relation
# ---------------------------------------------------------------------------------------------


def test_constriction_hand_values():
    # phi <= 4: 1; phi = 5: 2 / (2 - 5 - sqrt(5)) = -0.381966; phi -> 4+: -> -1
    chi = constriction([3.0, 4.0, 5.0, 4.0 + 1e-12])
    assert chi[0] == 1.0 and chi[1] == 1.0
    assert chi[2] == pytest.approx(2.0 / (2.0 - 5.0 - np.sqrt(5.0)))
    assert chi[2] == pytest.approx(-0.381966, abs=1e-6)
    assert chi[3] == pytest.approx(-1.0, abs=1e-5)


def test_constrained_dominance_matches_pymoo_dominator():
    rng = np.random.default_rng(3)
    F = rng.integers(0, 3, size=(60, 2)).astype(float)
    CV = np.where(rng.random(60) < 0.5, 0.0, rng.integers(1, 3, size=60).astype(float))
    a, b = np.repeat(np.arange(60), 60), np.tile(np.arange(60), 60)
    ours = constrained_dominates(F[a], CV[a], F[b], CV[b])
    theirs = np.array(
        [Dominator.get_relation(F[i], F[j], CV[i], CV[j]) == 1 for i, j in zip(a, b, strict=True)]
    )
    np.testing.assert_array_equal(ours, theirs)


def test_nondominated_hand_worked():
    F = np.array([[1.0, 3.0], [2.0, 2.0], [2.0, 2.0], [3.0, 3.0], [0.0, 0.0], [3.0, 1.0]])
    CV = np.array([0.0, 0.0, 0.0, 0.0, 0.5, 0.0])
    # (0, 0) is infeasible; (3, 3) is dominated; the second (2, 2) is a duplicate
    assert nondominated(F, CV).tolist() == [0, 1, 5]
    # nothing feasible: the least-violating points, then Pareto among them
    CV = np.array([1.0, 0.5, 0.5, 0.5, 2.0, 0.5])
    assert nondominated(F, CV).tolist() == [1, 5]


def test_binary_tournament_prefers_the_less_crowded():
    crowding = np.array([0.1, np.inf, 0.5])
    rng = np.random.default_rng(0)
    winners = binary_tournament(crowding, 2000, rng)
    pairs = np.random.default_rng(0).integers(0, 3, size=(2000, 2))
    expected = np.where(crowding[pairs[:, 1]] > crowding[pairs[:, 0]], pairs[:, 1], pairs[:, 0])
    np.testing.assert_array_equal(winners, expected)
    # member 0 (most crowded) wins only against itself: probability 1/9
    assert np.mean(winners == 0) == pytest.approx(1 / 9, abs=0.03)
    assert np.mean(winners == 1) == pytest.approx(5 / 9, abs=0.03)


# ---------------------------------------------------------------------------------------------
# Runs
# ---------------------------------------------------------------------------------------------


def test_reproducible_from_the_seed():
    problem = get_problem("zdt1", n_var=10)
    a, b, c = run(problem, 7, 2_000), run(problem, 7, 2_000), run(problem, 8, 2_000)
    np.testing.assert_array_equal(a.X, b.X)
    np.testing.assert_array_equal(a.F, b.F)
    assert a.F.shape != c.F.shape or not np.array_equal(a.F, c.F)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_zdt1_reaches_the_true_fronts_hypervolume(seed):
    problem = get_problem("zdt1")
    true = HV(ref_point=REF)(problem.pareto_front())
    res = run(problem, seed)
    assert res.algorithm.evaluator.n_eval <= 10_000
    assert len(res.F) <= 100  # the archive size
    assert HV(ref_point=REF)(res.F) >= 0.99 * true


def test_zdt2_covers_the_non_convex_front_a_weighted_sum_cannot():
    problem = get_problem("zdt2")
    pf = problem.pareto_front()
    true = HV(ref_point=REF)(pf)
    fronts = [run(problem, seed).F for seed in range(2, 7)]
    hvs = [HV(ref_point=REF)(F) for F in fronts]
    assert np.median(hvs) >= 0.99 * true

    # Independent check of the blind spot: on a dense sampling of the true front
    # f2 = 1 - f1^2, every weighted sum w1 f1 + w2 f2 (w >= 0) is minimised at an end point.
    f1 = np.linspace(0.0, 1.0, 2001)
    dense = np.column_stack([f1, 1.0 - f1**2])
    angles = np.linspace(0.0, np.pi / 2, 181)
    W = np.column_stack([np.cos(angles), np.sin(angles)])
    argmins = np.argmin(dense @ W.T, axis=0)
    assert set(argmins.tolist()) <= {0, len(f1) - 1}

    # The swarm's front has many points in the interior, on the true front (g = 1), and none of
    # them is the minimiser of any weighted sum over that front: they are unsupported.
    F = fronts[int(np.argmax(hvs))]
    inside = (F[:, 0] > 0.05) & (F[:, 0] < 0.95)
    assert inside.sum() >= 50
    np.testing.assert_allclose(F[inside, 1], 1.0 - F[inside, 0] ** 2, atol=0.02)
    assert not inside[np.argmin(F @ W.T, axis=0)].any()


def test_constrained_bnh_front_is_feasible_and_complete():
    problem = get_problem("bnh")
    pf = problem.pareto_front()
    lo, hi = pf.min(axis=0), pf.max(axis=0)
    hv = HV(ref_point=REF)
    res = run(problem, 1)
    assert np.all(res.CV <= 0.0)
    assert np.all(problem.evaluate(res.X, return_values_of=["G"]) <= 1e-12)
    assert hv((res.F - lo) / (hi - lo)) >= 0.98 * hv((pf - lo) / (hi - lo))


class Infeasible(Problem):
    """Two objectives and one constraint nobody meets: G = 1 + |x|^2 > 0 everywhere."""

    def __init__(self):
        super().__init__(n_var=3, n_obj=2, n_ieq_constr=1, xl=-1.0, xu=1.0)

    def _evaluate(self, x, out, *args, **kwargs):
        out["F"] = np.column_stack([x[:, 0], -x[:, 0]])
        out["G"] = 1.0 + np.sum(x**2, axis=1)


def test_without_a_feasible_point_the_archive_holds_the_least_violating():
    res = minimize(Infeasible(), MOPSO(pop_size=20, archive_size=15), WithinBudget(2_000), seed=1)
    algo = res.algorithm
    CV = algo.opt.get("CV")[:, 0]
    assert len(CV) == 15
    assert np.all(np.diff(CV) >= 0.0)  # ranked by violation
    np.testing.assert_array_equal(algo._crowding, -CV)
    # the archive holds the smallest violation any personal best reached
    pbest = algo.pop.get("CV")[:, 0]
    assert pbest.min() >= CV.min()
    assert CV.min() == pytest.approx(1.0, abs=0.05)  # the swarm closed in on x = 0
    assert res.X is None  # nothing feasible to return


def test_single_objective_problem_keeps_the_best_point():
    problem = get_problem("sphere", n_var=4)
    res = minimize(problem, MOPSO(pop_size=20), WithinBudget(4_000), seed=2)
    seen = res.algorithm.pop.get("F")[:, 0]
    assert float(res.F[0]) <= seen.min()
    assert float(res.F[0]) < 1e-3


def test_stops_within_the_budget():
    res = minimize(get_problem("zdt1"), MOPSO(pop_size=30), WithinBudget(1_000), seed=1)
    assert res.algorithm.evaluator.n_eval == 990


@pytest.mark.parametrize(
    "params",
    [
        {"pop_size": 0},
        {"archive_size": 0},
        {"c1_min": 3.0},
        {"c2_max": -1.0},
        {"w": float("nan")},
        {"max_velocity_rate": 0.0},
        {"bounce": 2.0},
        {"mutation_every": -1},
        {"mutation_every": 1.5},
        {"eta_m": 0.0},
        {"mutation_prob_var": 1.5},
        {"sampling": "uniform"},
    ],
)
def test_bad_parameters_raise(params):
    with pytest.raises(ValueError):
        MOPSO(**params)


def test_unknown_keyword_is_a_type_error():
    with pytest.raises(TypeError, match="archiv_size"):
        MOPSO(archiv_size=10)


def test_registered_and_public():
    algo = make_algorithm("mopso", pop_size=30, archive_size=50)
    assert isinstance(algo, MOPSO) and algo.params.archive_size == 50
    assert "mopso" in DEFAULTS
    assert auvopt.MOPSO is MOPSO
    with pytest.raises(ValueError, match="archive_size"):
        make_algorithm("mopso", archive_size=0)
