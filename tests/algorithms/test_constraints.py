"""Constraint handling of the swarms (auvopt.algorithms.constraints) and the presets."""

from __future__ import annotations

import functools
import itertools
import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pymoo.core.problem import Problem
from pymoo.operators.mutation.pm import mut_pm
from pymoo.optimize import minimize
from pymoo.problems import get_problem

from auvopt.algorithms import PSO, SPSO2011, ImprovedSPSO
from auvopt.algorithms.common import (
    FEASIBILITY_TOL,
    confine_random,
    deb_better,
    polynomial_mutants,
)
from auvopt.algorithms.constraints import (
    ConstraintHandling,
    difference_points,
    epsilon_better,
    epsilon_level,
    epsilon_rank,
    fly_back,
    gradient_mutation_step,
    initial_epsilon,
    jacobian,
)
from auvopt.algorithms.improved_spso import PRESETS, SPEC_DEFAULTS
from auvopt.planning.problem import AUVPathProblem
from auvopt.planning.scenario import load_scenario

ALGORITHMS = {"PSO": PSO, "SPSO2011": SPSO2011, "ImprovedSPSO": ImprovedSPSO}
REFERENCE = Path(__file__).parents[1] / "data" / "swarms_deb_reference.json"
MODES = [
    "deb",
    "epsilon",
    ConstraintHandling("epsilon", tau_c=0.2, fly_back=True),
]


def _problem(name):
    return AUVPathProblem(load_scenario(name)) if name.startswith("space") else get_problem(name)


class Recording(Problem):
    """A pymoo problem that records every point it evaluates (F and pymoo's CV)."""

    def __init__(self, inner):
        self.inner = inner
        super().__init__(
            n_var=inner.n_var,
            n_obj=1,
            n_ieq_constr=inner.n_ieq_constr,
            xl=inner.xl,
            xu=inner.xu,
        )
        self.F, self.CV = [], []

    def _evaluate(self, x, out, *args, **kwargs):
        F, G = self.inner.evaluate(x, return_values_of=["F", "G"])
        out["F"], out["G"] = F, G
        self.F.append(F[:, 0])
        self.CV.append(np.maximum(G, 0.0).sum(axis=1))


# ---------------------------------------------------------------------------------------------
# The old behaviour, bit for bit
# ---------------------------------------------------------------------------------------------


def _reference_cases():
    data = json.loads(REFERENCE.read_text(encoding="utf-8"))
    return [
        pytest.param(c, id=f"{c['problem']}-{c['algorithm']}-{c['seed']}") for c in data["cases"]
    ]


@pytest.mark.parametrize("case", _reference_cases())
def test_deb_mode_reproduces_the_code_before_issue_15(case):
    # recorded by tests/data/record_swarms_deb_reference.py at the commit named in the file
    cls = ALGORITHMS[case["algorithm"]]
    if cls is ImprovedSPSO:  # recorded with the class defaults, which a bare one now adapts
        cls = functools.partial(ImprovedSPSO.preset, "auv")
    res = minimize(
        _problem(case["problem"]),
        cls(constraints="deb"),
        ("n_evals", case["n_evals"]),
        seed=case["seed"],
    )
    assert (None if res.X is None else res.X.tolist()) == case["X"]
    assert (None if res.F is None else res.F.tolist()) == case["F"]


def test_deb_is_the_default_of_every_swarm():
    for cls in ALGORITHMS.values():
        assert cls().parameters["constraints"]["mode"] == "deb"


# ---------------------------------------------------------------------------------------------
# Every mode: reproducible, never infeasible after a feasible evaluation
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize(("name", "mode"), list(itertools.product(ALGORITHMS, MODES)))
def test_each_mode_reproducible_from_a_seed(name, mode):
    cls = ALGORITHMS[name]
    a, b, c = (
        minimize(get_problem("g7"), cls(constraints=mode), ("n_evals", 1200), seed=s)
        for s in (5, 5, 6)
    )
    assert np.array_equal(a.X, b.X) and np.array_equal(a.F, b.F)
    assert not np.array_equal(a.X, c.X)


@pytest.mark.parametrize(
    ("name", "mode", "problem"), list(itertools.product(ALGORITHMS, MODES, ["g6", "g10"]))
)
def test_never_infeasible_once_a_feasible_point_was_evaluated(name, mode, problem):
    cls = ALGORITHMS[name]
    handling = ConstraintHandling(mode) if isinstance(mode, str) else mode
    tol = FEASIBILITY_TOL if handling.mode == "deb" else 0.0
    for seed in (1, 2, 3):
        rec = Recording(get_problem(problem))
        res = minimize(rec, cls(constraints=mode), ("n_evals", 2000), seed=seed)
        F, CV = np.concatenate(rec.F), np.concatenate(rec.CV)
        feasible = CV <= tol
        if not feasible.any():
            continue
        opt = res.algorithm.opt[0]
        # the returned point is feasible (by the mode's tolerance) and the best feasible one seen
        assert opt.CV[0] <= tol
        if handling.mode == "epsilon":
            assert opt.F[0] == F[feasible].min()
            assert res.F is not None and res.F[0] == F[feasible].min()


def test_epsilon_mode_returns_a_pymoo_feasible_point_where_the_old_tolerance_did_not():
    # g4, SPSO2011, seed 1: Deb's rules with the 1e-9 tolerance keep a point of CV ~ 8e-10 that
    # pymoo does not call feasible (res.X is None) although the swarm evaluated feasible points
    rec = Recording(get_problem("g4"))
    old = minimize(rec, SPSO2011(constraints="deb"), ("n_evals", 20_000), seed=1)
    assert (np.concatenate(rec.CV) == 0.0).any()
    assert old.X is None and 0.0 < old.algorithm.opt[0].CV[0] <= FEASIBILITY_TOL
    new = minimize(get_problem("g4"), SPSO2011(constraints="epsilon"), ("n_evals", 20_000), seed=1)
    assert new.CV[0] == 0.0 and new.F[0] < -30_600


def test_without_constraints_epsilon_is_deb_bit_for_bit():
    # the AUV benchmark's penalty form has no constraints: the mode changes nothing there
    problem = AUVPathProblem(load_scenario("space1"))
    assert problem.n_ieq_constr == 0
    for cls in ALGORITHMS.values():
        a = minimize(problem, cls(constraints="deb"), ("n_evals", 1000), seed=4)
        b = minimize(problem, cls(constraints="epsilon"), ("n_evals", 1000), seed=4)
        assert np.array_equal(a.X, b.X) and np.array_equal(a.F, b.F)


# ---------------------------------------------------------------------------------------------
# Pure functions
# ---------------------------------------------------------------------------------------------


def test_epsilon_level_hand_cases():
    assert epsilon_level(0.0, 8.0, 0.5, 3.0) == 8.0
    assert epsilon_level(0.25, 8.0, 0.5, 3.0) == pytest.approx(1.0)  # 8 * 0.5^3
    assert epsilon_level(0.5, 8.0, 0.5, 3.0) == 0.0
    assert epsilon_level(0.9, 8.0, 0.5, 3.0) == 0.0


def test_initial_epsilon_is_the_theta_quantile():
    CV = np.array([5.0, 0.0, 3.0, np.inf, 1.0, 2.0, 4.0, 0.0, 6.0, 7.0])
    # sorted (inf as the largest finite, 7): 0 0 1 2 3 4 5 6 7 7; index floor(0.2 * 10) = 2
    assert initial_epsilon(CV, 0.2) == 1.0
    assert initial_epsilon(CV, 1.0) == 7.0
    assert initial_epsilon(np.zeros(4), 0.2, tol=1e-9) == 1e-9


def _eps_better_scalar(fa, ca, fb, cb, eps):
    if (ca <= eps and cb <= eps) or ca == cb:
        return fa < fb
    return ca < cb


values = st.sampled_from([0.0, 0.5, 1.0, 2.0, 3.0])


@settings(max_examples=60, deadline=None)
@given(
    st.lists(st.tuples(values, values), min_size=2, max_size=12),
    st.sampled_from([0.0, 0.7, 2.5]),
)
def test_epsilon_comparison_and_rank_against_the_definition(points, eps):
    F = np.array([p[0] for p in points])
    CV = np.array([p[1] for p in points])
    n = len(F)
    got = epsilon_better(F[:, None], CV[:, None], F[None, :], CV[None, :], eps, tol=0.0)
    want = np.array(
        [[_eps_better_scalar(F[i], CV[i], F[j], CV[j], eps) for j in range(n)] for i in range(n)]
    )
    assert np.array_equal(got, want)
    rank = epsilon_rank(F, CV, eps, tol=0.0)
    assert sorted(rank) == list(range(n))
    for i, j in itertools.permutations(range(n), 2):
        if rank[i] < rank[j]:
            assert not want[j, i]  # nobody ranked later beats one ranked earlier
    if eps == 0.0:  # Deb's rules, except equal infeasible violations compare by F
        deb = deb_better(F[:, None], CV[:, None], F[None, :], CV[None, :], tol=0.0)
        tie = (CV[:, None] == CV[None, :]) & (CV[:, None] > 0.0)
        assert np.array_equal(got[~tie], deb[~tie])
        assert np.array_equal(got[tie], (F[:, None] < F[None, :])[tie])


def test_fly_back_moves_only_the_masked_particles():
    X, V = np.array([[0.1, 0.2], [0.3, 0.4]]), np.array([[1.0, -1.0], [2.0, 2.0]])
    Xp = np.array([[0.5, 0.5], [0.6, 0.6]])
    Xn, Vn = fly_back(X, V, Xp, np.array([False, True]), -0.5)
    assert np.array_equal(Xn, [[0.1, 0.2], [0.6, 0.6]])
    assert np.array_equal(Vn, [[1.0, -1.0], [-1.0, -1.0]])


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"mode": "penalty"}, "constraints must be one of 'deb', 'epsilon'"),
        ({"mode": "epsilon", "theta": 1.5}, "theta must be in"),
        ({"mode": "epsilon", "tau_c": 0.0}, "tau_c must be in"),
        ({"mode": "epsilon", "cp": -1.0}, "cp must be a real number > 0"),
        ({"mode": "epsilon", "fly_back": "yes"}, "fly_back must be True or False"),
    ],
)
def test_constraint_handling_validation(kwargs, match):
    with pytest.raises(ValueError, match=match):
        ConstraintHandling(**kwargs)


@pytest.mark.parametrize("cls", ALGORITHMS.values())
def test_constraints_keyword_validation(cls):
    with pytest.raises(ValueError, match="constraints must be one of"):
        cls(constraints="penalty")
    with pytest.raises(ValueError, match="constraints must be one of"):
        cls(constraints=3)
    with pytest.raises(ValueError, match="unknown key"):
        cls(constraints={"mode": "epsilon", "tau": 0.3})
    # the recorded dict builds the same algorithm again
    recorded = cls(constraints=ConstraintHandling("epsilon", tau_c=0.4)).parameters["constraints"]
    assert cls(constraints=recorded).parameters["constraints"] == recorded


# ---------------------------------------------------------------------------------------------
# Presets
# ---------------------------------------------------------------------------------------------


def test_presets():
    assert ImprovedSPSO.preset("auv").parameters == ImprovedSPSO().parameters
    general = ImprovedSPSO.preset("general").parameters
    assert general["constraints"]["mode"] == "epsilon"
    assert general == ImprovedSPSO(**PRESETS["general"]).parameters
    assert general != ImprovedSPSO().parameters
    assert ImprovedSPSO.preset("general", pop_size=20).parameters == general | {"pop_size": 20}
    # the derived name, for provenance (pop_size does not change it)
    assert ImprovedSPSO().parameters["preset"] == "auv"
    assert general["preset"] == "general"
    assert ImprovedSPSO.spec_defaults(pop_size=60).parameters["preset"] == "spec"
    assert ImprovedSPSO(k_max=8).parameters["preset"] == "custom"
    assert ImprovedSPSO(constraints="epsilon").parameters["preset"] == "custom"
    spec = ImprovedSPSO.spec_defaults().parameters
    assert {k: spec[k] for k in SPEC_DEFAULTS} == SPEC_DEFAULTS
    with pytest.raises(ValueError, match="preset must be one of 'auv', 'general'"):
        ImprovedSPSO.preset("paper")
    # the gradient-based mutation and the perturbation: both general presets, the same values
    assert general["gradient_mutation"] == 1 and general["perturb_best"] == 8
    s_general = SPSO2011.preset("general").parameters
    assert s_general["gradient_mutation"] == 1 and s_general["perturb_best"] == 8
    assert SPSO2011().parameters["gradient_mutation"] == 0
    # the final local search: both general presets, neither default
    assert general["polish_share"] == SPSO2011.preset("general").parameters["polish_share"] > 0
    assert ImprovedSPSO().parameters["polish_share"] == SPSO2011().parameters["polish_share"] == 0


# ---------------------------------------------------------------------------------------------
# Random confinement and the perturbation of the best (the general presets)
# ---------------------------------------------------------------------------------------------

GENERAL = {
    "SPSO2011": lambda: SPSO2011.preset("general"),
    "ImprovedSPSO": lambda: ImprovedSPSO.preset("general"),
}


def test_confine_random_against_the_definition():
    rng = np.random.default_rng(3)
    X_prev = rng.random((200, 5))
    X = X_prev + rng.uniform(-1.5, 1.5, size=X_prev.shape)
    V = rng.standard_normal(X.shape)
    Xn, Vn = confine_random(X, V, X_prev, np.random.default_rng(4))
    below, above = X < 0.0, X > 1.0
    inside = ~(below | above)
    assert below.any() and above.any() and inside.any()
    # inside coordinates and their velocities untouched, the input not modified
    assert np.array_equal(Xn[inside], X[inside]) and np.array_equal(Vn[inside], V[inside])
    assert np.array_equal(X, X_prev + (X - X_prev))
    # an outside coordinate lands between the bound it crossed and the previous coordinate
    assert np.all((Xn[below] >= 0.0) & (Xn[below] <= X_prev[below]))
    assert np.all((Xn[above] <= 1.0) & (Xn[above] >= X_prev[above]))
    # its velocity is the step actually taken
    assert np.allclose(Vn[~inside], (Xn - X_prev)[~inside])
    # uniform between the two: the mean fraction of the interval is about 1/2
    frac = np.concatenate([Xn[below] / X_prev[below], (1 - Xn[above]) / (1 - X_prev[above])])
    assert abs(frac.mean() - 0.5) < 0.05


def test_polynomial_mutants_against_pymoo_and_the_definition():
    rng = np.random.default_rng(5)
    P = rng.random((2000, 8))
    mutants = polynomial_mutants(P, np.random.default_rng(6))
    # the same draws through pymoo's own operator
    ref_rng = np.random.default_rng(6)
    eta = ref_rng.uniform(5.0, 30.0, size=2000)
    ref = mut_pm(P, np.zeros(8), np.ones(8), eta, np.full(2000, 1 / 8), True, random_state=ref_rng)
    assert np.array_equal(mutants, ref) and not np.array_equal(mutants, P)
    # every row moved in at least one coordinate, about 1 / D of them (plus the forced one)
    moved = (mutants != P).sum(axis=1)
    assert moved.min() >= 1 and 1.0 < moved.mean() < 2.0
    assert np.all((mutants >= 0.0) & (mutants <= 1.0))
    assert np.array_equal(P, np.random.default_rng(5).random((2000, 8)))  # input untouched


def test_perturb_best_moves_the_worst_particles_next_to_the_best_personal_bests():
    # a swarm on a problem without constraints: ranks are the personal bests' F
    res = minimize(
        get_problem("sphere", n_var=6), SPSO2011(pop_size=10, perturb_best=3), ("n_gen", 3), seed=2
    )
    alg = res.algorithm
    order = np.argsort(alg._PF, kind="stable")
    best, worst = order[:3], order[::-1][:3]
    X, _ = alg._move(*alg._coefficients(0.5))
    # the worst three sit where polynomial mutants of the best three personal bests would be:
    # one to a few coordinates equal to those personal bests' coordinates
    same = (X[worst] == alg._P[best]).sum(axis=1)
    assert np.all(same >= 1) and np.all(same <= 5)
    others = np.setdiff1d(np.arange(10), worst)
    assert not np.any([(X[i] == alg._P[best]).all(axis=1).any() for i in others])


@pytest.mark.parametrize("name", GENERAL)
def test_general_preset_reproducible_from_a_seed(name):
    a, b, c = (
        minimize(get_problem("g7"), GENERAL[name](), ("n_evals", 1200), seed=s) for s in (5, 5, 6)
    )
    assert np.array_equal(a.X, b.X) and np.array_equal(a.F, b.F)
    assert not np.array_equal(a.X, c.X)


@pytest.mark.parametrize(("name", "problem"), list(itertools.product(GENERAL, ["g1", "g6", "g7"])))
def test_general_preset_never_infeasible_once_a_feasible_point_was_evaluated(name, problem):
    for seed in (1, 2):
        rec = Recording(get_problem(problem))
        res = minimize(rec, GENERAL[name](), ("n_evals", 2000), seed=seed)
        F, CV = np.concatenate(rec.F), np.concatenate(rec.CV)
        feasible = CV <= 0.0
        assert feasible.any()
        assert res.CV[0] <= 0.0 and res.F[0] == F[feasible].min()


@pytest.mark.parametrize("cls", [SPSO2011, ImprovedSPSO])
def test_boundary_and_perturb_best_validation(cls):
    with pytest.raises(ValueError, match="boundary must be one of 'clamp', 'random'"):
        cls(boundary="reflect")
    with pytest.raises(ValueError, match="perturb_best must be an integer"):
        cls(perturb_best=True)
    with pytest.raises(ValueError, match="perturb_best must be >= 0"):
        cls(perturb_best=-1)
    with pytest.raises(ValueError, match="perturb_best must be <= 20"):
        cls(pop_size=20, perturb_best=21)
    with pytest.raises(ValueError, match="SPSO2011 preset must be one of|ImprovedSPSO preset"):
        cls.preset("paper")


@pytest.mark.parametrize("cls", [SPSO2011, ImprovedSPSO])
def test_defaults_keep_the_clamp_and_no_perturbation(cls):
    # the switch to the old behaviour: the defaults are the code before the general presets
    p = cls().parameters
    assert p["boundary"] == "clamp" and p["perturb_best"] == 0 and p["gradient_mutation"] == 0
    assert p["polish_share"] == 0.0
    a = minimize(get_problem("g9"), cls(), ("n_evals", 1000), seed=3)
    b = minimize(
        get_problem("g9"), cls(boundary="clamp", perturb_best=0), ("n_evals", 1000), seed=3
    )
    assert np.array_equal(a.X, b.X)


# ---------------------------------------------------------------------------------------------
# Gradient-based mutation (Takahama and Sakai 2006)
# ---------------------------------------------------------------------------------------------


def test_difference_points_and_jacobian_of_linear_constraints_are_exact():
    A = np.array([[2.0, -1.0, 0.5], [0.0, 3.0, -2.0]])
    xl, xu = np.zeros(3), np.array([1.0, 10.0, 100.0])
    x = np.array([0.3, 10.0, 40.0])  # x2 on its upper bound: a backward difference there
    points, h = difference_points(x, xl, xu)
    assert np.allclose(np.abs(h), 1e-6 * (xu - xl)) and h[1] < 0 < h[0]
    assert np.all((points >= xl) & (points <= xu))
    assert np.allclose(jacobian(points @ A.T, A @ x, h), A, atol=1e-6)


def test_gradient_mutation_step_is_the_least_norm_newton_step():
    A = np.array([[1.0, 1.0, 0.0], [-8.0, 0.0, 1.0]])
    b = np.array([1.0, 0.0])
    xl, xu = np.zeros(3), np.full(3, 10.0)
    x = np.array([0.5, 0.8, 5.0])
    G = A @ x - b  # both violated (0.3 and 1.0)
    new = gradient_mutation_step(x, G, A, xl, xu)
    # lands on both constraints' boundaries (linear: exact), with the least-norm step
    assert np.allclose(A @ new - b, 0.0)
    dx = new - x
    assert np.allclose(dx, np.linalg.lstsq(A, -G, rcond=None)[0])
    # only the violated constraints count; a feasible point is returned unchanged
    G1 = np.array([0.3, -1.0])
    new1 = gradient_mutation_step(x, G1, A, xl, xu)
    assert np.isclose(A[0] @ new1 - b[0], 0.0) and np.allclose(new1 - x, -0.15 * A[0])
    assert np.array_equal(gradient_mutation_step(x, -np.abs(G), A, xl, xu), x)
    # clipped into the bounds
    assert np.all(
        gradient_mutation_step(np.array([0.0, 0.0, 10.0]), np.array([-1.0, 10.0]), A, xl, xu) >= 0.0
    )


@pytest.mark.parametrize("cls", [SPSO2011, ImprovedSPSO])
def test_gradient_mutation_repairs_mutants_within_the_budget(cls):
    rec = Recording(get_problem("g1"))
    alg = cls(perturb_best=4, gradient_mutation=1, constraints="epsilon")
    res = minimize(rec, alg, ("n_evals", 3000), seed=4)
    n = sum(len(f) for f in rec.F)
    # extra evaluations were made (D + 1 = 14 per repair), the budget is exceeded by less than
    # one swarm's worth of evaluations (pymoo stops after the iteration that reaches it)
    assert n == res.algorithm.evaluator.n_eval and 3000 <= n < 3000 + alg.pop_size
    sizes = [len(f) for f in rec.F]
    assert 13 in sizes and 1 in sizes  # the Jacobian's points and the repaired mutant
    F, CV = np.concatenate(rec.F), np.concatenate(rec.CV)
    assert res.CV[0] <= 0.0 and res.F[0] == F[CV <= 0.0].min()
    # no effect without perturbation-slot mutants or without constraints
    a = minimize(
        get_problem("sphere", n_var=5),
        cls(perturb_best=2, gradient_mutation=2),
        ("n_evals", 600),
        seed=1,
    )
    b = minimize(get_problem("sphere", n_var=5), cls(perturb_best=2), ("n_evals", 600), seed=1)
    assert np.array_equal(a.X, b.X) and a.algorithm.evaluator.n_eval == 600


@pytest.mark.parametrize("cls", [SPSO2011, ImprovedSPSO])
def test_gradient_mutation_validation(cls):
    with pytest.raises(ValueError, match=r"gradient_mutation \(2\) must not exceed perturb_best"):
        cls(perturb_best=1, gradient_mutation=2)
    with pytest.raises(ValueError, match="gradient_mutation must be an integer"):
        cls(perturb_best=1, gradient_mutation=0.5)
    with pytest.raises(ValueError, match="gradient_mutation must be >= 0"):
        cls(gradient_mutation=-1)


def test_bare_improved_spso_takes_the_preset_that_fits_the_problem():
    """A bare ImprovedSPSO() is the general preset on pymoo's g1 (the AUV values stop near -7.6,
    the optimum is -15) and, bit for bit, the AUV preset on an AUVPathProblem; an explicit
    parameter or a named preset fixes the values on every problem."""
    from auvopt import AUVPathProblem

    g1 = get_problem("g1")
    bare = minimize(g1, ImprovedSPSO(), ("n_evals", 10000), seed=1)
    general = minimize(g1, ImprovedSPSO.preset("general"), ("n_evals", 10000), seed=1)
    auv_on_g1 = minimize(g1, ImprovedSPSO.preset("auv"), ("n_evals", 10000), seed=1)
    assert np.array_equal(bare.X, general.X) and bare.F[0] == general.F[0]
    assert bare.F[0] < -14.99 and auv_on_g1.F[0] > -10.0  # optimum -15
    assert bare.algorithm.parameters["preset"] == "general"
    custom = minimize(g1, ImprovedSPSO(k_max=8), ("n_evals", 400), seed=2).algorithm
    assert custom.parameters == ImprovedSPSO(k_max=8).parameters  # the AUV values but k_max

    with pytest.raises(ValueError, match="'general' preset on this problem: perturb_best"):
        minimize(g1, ImprovedSPSO(pop_size=5), ("n_evals", 100), seed=1)  # 8 mutants of 5?

    space1 = AUVPathProblem("space1")
    a = minimize(space1, ImprovedSPSO(pop_size=20), ("n_evals", 1000), seed=4)
    b = minimize(space1, ImprovedSPSO.preset("auv", pop_size=20), ("n_evals", 1000), seed=4)
    assert np.array_equal(a.X, b.X) and a.F[0] == b.F[0]
    assert a.algorithm.parameters["preset"] == "auv"
