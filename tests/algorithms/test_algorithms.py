"""Tests of the swarm optimisers of §5 (auvopt.PSO, auvopt.SPSO2011, auvopt.ImprovedSPSO)."""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest
from pymoo.core.callback import Callback
from pymoo.core.evaluator import Evaluator
from pymoo.core.population import Population
from pymoo.core.problem import Problem
from pymoo.optimize import minimize
from pymoo.problems import get_problem
from pymoo.termination import get_termination

import auvopt
from auvopt.algorithms import C_SPSO, PSO, SPSO2011, W_SPSO, ImprovedSPSO
from auvopt.algorithms.base import BatchEvaluator
from auvopt.algorithms.common import (
    FEASIBILITY_TOL,
    best_index,
    best_informants,
    centre_of_gravity,
    cognitive_factor,
    confine,
    deb_better,
    hypersphere_sample,
    linear_inertia,
    nonlinear_inertia,
    progress,
    random_topology,
    social_factor,
    threshold_mutation,
    update_counters,
)
from auvopt.algorithms.improved_spso import SPEC_DEFAULTS

ALGORITHMS = [PSO, SPSO2011, ImprovedSPSO]


def fixed(cls):
    """``cls`` with its class defaults on every problem: a bare ImprovedSPSO() takes the general
    preset on a problem other than an AUVPathProblem, ``preset("auv")`` keeps the defaults."""
    return functools.partial(ImprovedSPSO.preset, "auv") if cls is ImprovedSPSO else cls


# ---------------------------------------------------------------------------------------------
# Small problems
# ---------------------------------------------------------------------------------------------


class ShiftedSphere(Problem):
    """Sphere whose minimum (1.5, ..., 1.5) lies outside the box [-1, 1]^D: the swarm presses on
    the upper bound, so confinement is exercised constantly."""

    def __init__(self, n_var=5):
        super().__init__(n_var=n_var, n_obj=1, xl=-1.0, xu=1.0)

    def _evaluate(self, x, out, *args, **kwargs):
        out["F"] = np.sum((x - 1.5) ** 2, axis=1)


class Constant(Problem):
    """F = 1 everywhere: no personal best ever improves, no particle is ever worse than g."""

    def __init__(self, n_var=3):
        super().__init__(n_var=n_var, n_obj=1, xl=0.0, xu=1.0)

    def _evaluate(self, x, out, *args, **kwargs):
        out["F"] = np.ones(len(x))


class ConstrainedSphere(Problem):
    """min sum x^2 s.t. x0 >= 0.5 and x1 >= 0.25 on [-1, 1]^4; optimum F = 0.3125."""

    def __init__(self):
        super().__init__(n_var=4, n_obj=1, n_ieq_constr=2, xl=-1.0, xu=1.0)

    def _evaluate(self, x, out, *args, **kwargs):
        out["F"] = np.sum(x**2, axis=1)
        out["G"] = np.column_stack([0.5 - x[:, 0], 0.25 - x[:, 1]])


class Recorder(Callback):
    """Records, after every generation, everything a test may want to look at."""

    def __init__(self):
        super().__init__()
        self.off_X, self.pop_F, self.pop_CV, self.n_eval, self.coef, self.mut = (
            [],
            [],
            [],
            [],
            [],
            [],
        )
        self.counters, self.unit_X = [], []

    def notify(self, algorithm):
        self.off_X.append(algorithm.off.get("X").copy())
        self.pop_F.append(algorithm.pop.get("F")[:, 0].copy())
        self.pop_CV.append(algorithm.pop.get("CV")[:, 0].copy())
        self.n_eval.append(algorithm.evaluator.n_eval)
        self.coef.append((algorithm.w, algorithm.c1, algorithm.c2))
        self.mut.append(algorithm.n_mutations)
        self.counters.append(getattr(algorithm, "counters", np.zeros(0)).copy())
        self.unit_X.append(algorithm._X.copy())


def run(algorithm, problem, termination=("n_gen", 30), seed=1, **kwargs):
    return minimize(problem, algorithm, termination, seed=seed, **kwargs)


# ---------------------------------------------------------------------------------------------
# Reproducibility and the pymoo interfaces
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize("cls", ALGORITHMS)
def test_same_seed_identical_and_different_seeds_differ(cls):
    problem = get_problem("rastrigin", n_var=6)
    a, b = Recorder(), Recorder()
    r1 = run(cls(pop_size=20), problem, seed=7, callback=a)
    r2 = run(cls(pop_size=20), problem, seed=7, callback=b)
    r3 = run(cls(pop_size=20), problem, seed=8)
    np.testing.assert_array_equal(np.array(a.off_X), np.array(b.off_X))
    np.testing.assert_array_equal(r1.X, r2.X)
    assert r1.F[0] == r2.F[0]
    assert not np.array_equal(r1.X, r3.X)


@pytest.mark.parametrize("cls", ALGORITHMS)
def test_global_numpy_random_state_untouched(cls):
    legacy = np.random.mtrand._rand  # the global RandomState behind np.random.*
    legacy.seed(123)
    before = legacy.get_state()[1].copy()
    run(cls(pop_size=10), get_problem("sphere", n_var=4), ("n_gen", 10))
    np.testing.assert_array_equal(legacy.get_state()[1], before)


@pytest.mark.parametrize("cls", ALGORITHMS)
def test_minimize_next_loop_and_ask_tell_agree(cls):
    cls = fixed(cls)
    problem = get_problem("ackley", n_var=5)
    term = ("n_evals", 600)
    res = minimize(problem, cls(pop_size=20), term, seed=3)

    alg = cls(pop_size=20)
    alg.setup(problem, termination=get_termination(*term), seed=3)
    while alg.has_next():
        alg.next()
    res_loop = alg.result()

    alg = cls(pop_size=20)
    alg.setup(problem, termination=get_termination(*term), seed=3)
    while alg.has_next():
        pop = alg.ask()
        alg.evaluator.eval(problem, pop)
        alg.tell(infills=pop)
    res_at = alg.result()

    # ask-and-tell with the user's own evaluation (n_gen termination: pymoo's counter is not used)
    alg = cls(pop_size=20)
    alg.setup(problem, termination=get_termination("n_gen", 30), seed=3)
    while alg.has_next():
        pop = alg.ask()
        pop.set("F", problem.evaluate(pop.get("X")))
        alg.tell(infills=pop)
    np.testing.assert_array_equal(res.X, alg.result().X)

    np.testing.assert_array_equal(res.X, res_loop.X)
    np.testing.assert_array_equal(res.X, res_at.X)
    assert res.F[0] == res_loop.F[0] == res_at.F[0]
    assert alg.evaluator.n_eval == 0


@pytest.mark.parametrize("cls", ALGORITHMS)
def test_every_iteration_evaluates_exactly_m_and_history(cls):
    rec = Recorder()
    res = run(
        cls(pop_size=12),
        get_problem("sphere", n_var=3),
        ("n_gen", 9),
        callback=rec,
        save_history=True,
    )
    assert rec.n_eval == [12 * g for g in range(1, 10)]
    assert [len(x) for x in rec.off_X] == [12] * 9
    assert len(res.history) == 9
    assert [h.n_gen for h in res.history] == list(range(1, 10))
    # the result is the best personal best
    F = res.pop.get("F")[:, 0]
    assert res.F[0] == F.min()
    assert len(res.opt) == 1
    # best-so-far never gets worse
    best = [h.opt[0].F[0] for h in res.history]
    assert all(b2 <= b1 for b1, b2 in zip(best, best[1:], strict=False))


@pytest.mark.parametrize("cls", ALGORITHMS)
def test_default_and_time_terminations(cls):
    rec = Recorder()
    res = minimize(get_problem("sphere", n_var=3), cls(pop_size=10), seed=1, callback=rec)
    assert res.F[0] < 1e-3
    assert all(n % 10 == 0 for n in rec.n_eval)
    # tau follows termination.perc, so w/c1/c2 are always finite and within the schedule's range
    assert all(np.isfinite(c).all() for c in np.array(rec.coef, dtype=float))
    res = minimize(get_problem("sphere", n_var=3), cls(pop_size=10), ("time", 0.2), seed=1)
    assert res.algorithm.evaluator.n_eval % 10 == 0


@pytest.mark.parametrize("cls", ALGORITHMS)
def test_verbose_display_columns(cls, capsys):
    run(cls(pop_size=10), get_problem("sphere", n_var=3), ("n_gen", 3), verbose=True)
    out = capsys.readouterr().out
    header = out.splitlines()[1]
    for col in ("n_gen", "n_eval", "f_avg", "f_min", "w", "c1", "c2"):
        assert f" {col} " in f" {header} ", col
    assert ("mutations" in header) == (cls is ImprovedSPSO)
    assert len([ln for ln in out.splitlines() if ln.strip().startswith(("1 |", "2 |", "3 |"))]) == 3


# ---------------------------------------------------------------------------------------------
# ImprovedSPSO reduces to SPSO2011
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "problem",
    [get_problem("rastrigin", n_var=8), ConstrainedSphere(), get_problem("g1")],
    ids=["rastrigin", "constrained", "g1"],
)
def test_improved_spso_with_constants_is_spso2011_bit_for_bit(problem):
    a, b = Recorder(), Recorder()
    r1 = run(SPSO2011(), problem, ("n_gen", 60), seed=5, callback=a)
    r2 = run(
        ImprovedSPSO(w=W_SPSO, c1=C_SPSO, c2=C_SPSO, mutation=False),
        problem,
        ("n_gen", 60),
        seed=5,
        callback=b,
    )
    np.testing.assert_array_equal(np.array(a.off_X), np.array(b.off_X))
    np.testing.assert_array_equal(r1.X, r2.X)
    assert math.isclose(W_SPSO, 0.7213475204444817) and math.isclose(C_SPSO, 1.1931471805599454)


def test_improved_spso_defaults_differ_from_spso2011():
    problem = get_problem("rastrigin", n_var=8)
    r1 = run(SPSO2011(), problem, seed=5)
    r2 = run(ImprovedSPSO(), problem, seed=5)
    assert not np.array_equal(r1.X, r2.X)


# ---------------------------------------------------------------------------------------------
# Bounds
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize("cls", [*ALGORITHMS, lambda **kw: ImprovedSPSO(sigma=1.0, k_max=1, **kw)])
def test_positions_never_leave_bounds(cls):
    problem = ShiftedSphere()
    rec = Recorder()
    run(cls(pop_size=20), problem, ("n_gen", 60), callback=rec)
    X = np.concatenate(rec.off_X)
    assert np.all(X >= problem.xl) and np.all(X <= problem.xu)
    U = np.concatenate(rec.unit_X)
    assert np.all(U >= 0.0) and np.all(U <= 1.0)
    # not vacuous: the swarm did press against the upper bound
    assert np.mean(X == problem.xu) > 0.05


def test_confine():
    X = np.array([[-0.2, 0.5, 1.3]])
    V = np.array([[-0.4, 0.1, 0.6]])
    Xc, Vc = confine(X, V, -0.5)
    np.testing.assert_array_equal(Xc, [[0.0, 0.5, 1.0]])
    np.testing.assert_array_equal(Vc, [[0.2, 0.1, -0.3]])
    Xc, Vc = confine(X, V, 0.0)
    np.testing.assert_array_equal(Vc, [[0.0, 0.1, 0.0]])


# ---------------------------------------------------------------------------------------------
# Schedules (§5), values computed by hand
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("tau", "w"),
    [
        (0.0, 0.6),
        (0.1, 0.75),
        (0.2, 0.9),
        (0.6, 0.775),
        (0.8, 0.4 + 0.5 * (1 - 0.5625)),
        (1.0, 0.4),
    ],
)
def test_nonlinear_inertia(tau, w):
    assert nonlinear_inertia(tau, 0.6, 0.9, 0.4, 0.2) == pytest.approx(w, abs=1e-15)


@pytest.mark.parametrize(
    ("tau", "c1", "c2"), [(0.0, 1.6, 0.8), (0.5, 1.4, 1.0), (0.25, 1.55, 0.85), (1.0, 0.8, 1.6)]
)
def test_learning_factors(tau, c1, c2):
    assert cognitive_factor(tau, 1.6, 0.8, 2.0) == pytest.approx(c1, abs=1e-15)
    assert social_factor(tau, 0.8, 1.6, 2.0) == pytest.approx(c2, abs=1e-15)


def test_linear_inertia():
    assert linear_inertia(0.0, 0.9, 0.4) == 0.9
    assert linear_inertia(0.5, 0.9, 0.4) == pytest.approx(0.65)
    assert linear_inertia(1.0, 0.9, 0.4) == pytest.approx(0.4)


@pytest.mark.parametrize("termination", [("n_gen", 10), ("n_evals", 200)])
def test_schedule_uses_t_from_termination(termination):
    # 10 iterations allowed (200 / 20); generation g is iteration t = g - 1, tau = t / 10
    rec = Recorder()
    problem = get_problem("sphere", n_var=3)
    run(ImprovedSPSO.spec_defaults(pop_size=20), problem, termination, callback=rec)
    assert len(rec.coef) == 10
    for g, (w, c1, c2) in enumerate(rec.coef):
        tau = g / 10
        assert w == pytest.approx(nonlinear_inertia(tau, 0.6, 0.9, 0.4, 0.2), abs=1e-12)
        assert c1 == pytest.approx(1.6 - 0.8 * tau**2, abs=1e-12)
        assert c2 == pytest.approx(0.8 + 0.8 * tau**2, abs=1e-12)
    assert rec.coef[2][0] == pytest.approx(0.9)  # tau = 0.2 = t_min: the peak
    assert rec.coef[5][0] == pytest.approx(0.4 + 0.5 * (1 - (0.3 / 0.8) ** 2))
    # the re-tuned defaults (SPEC_DEFAULTS): c2 from 0 to 1.82 with lambda2 = 1.83, and so on
    rec = Recorder()
    run(ImprovedSPSO.preset("auv", pop_size=20), problem, termination, callback=rec)
    for g, (w, c1, c2) in enumerate(rec.coef):
        tau = g / 10
        assert w == pytest.approx(nonlinear_inertia(tau, 0.47, 0.82, 0.22, 0.2), abs=1e-12)
        assert c1 == pytest.approx(1.57 - 0.79 * tau**2.84, abs=1e-12)
        assert c2 == pytest.approx(1.82 * tau**1.83, abs=1e-12)
    rec = Recorder()
    run(PSO(pop_size=20), get_problem("sphere", n_var=3), termination, callback=rec)
    assert [c[0] for c in rec.coef] == pytest.approx([0.9 - 0.05 * g for g in range(10)])


def test_fixed_coefficients_override_schedules():
    rec = Recorder()
    run(
        ImprovedSPSO(pop_size=10, w=0.5, c2=1.0),
        get_problem("sphere", n_var=3),
        ("n_gen", 5),
        callback=rec,
    )
    assert all(c[0] == 0.5 and c[2] == 1.0 for c in rec.coef)
    assert rec.coef[-1][1] == pytest.approx(1.57 - 0.79 * 0.8**2.84)  # c1 still scheduled


def test_progress_other_termination_uses_perc():
    class Fake:
        n_iter = 3
        termination = get_termination("time", 10.0)

    Fake.termination.perc = 0.37
    assert progress(Fake(), 10) == 0.37


# ---------------------------------------------------------------------------------------------
# Mutation
# ---------------------------------------------------------------------------------------------


def test_threshold_mutation_unit():
    rng = np.random.default_rng(0)
    X = np.full((4, 3), 0.5)
    k = np.array([0, 10, 11, 12])
    Xm, km, mask = threshold_mutation(X, k, 10, 0.2, rng)
    np.testing.assert_array_equal(mask, [False, False, True, True])
    np.testing.assert_array_equal(km, [0, 10, 0, 0])
    np.testing.assert_array_equal(Xm[:2], X[:2])
    assert np.all(np.abs(Xm[2:] - 0.5) <= 0.2) and np.all(Xm[2:] != 0.5)
    # nobody above the threshold: no random number is drawn
    rng = np.random.default_rng(0)
    state = rng.bit_generator.state
    threshold_mutation(X, np.array([10, 3, 0, 1]), 10, 0.2, rng)
    assert rng.bit_generator.state == state
    np.testing.assert_array_equal(
        update_counters(np.array([0, 4, 7]), [True, False, True]), [1, 0, 8]
    )


def test_stagnation_trigger_fires_every_k_max_plus_one_iterations():
    # constant F: no personal best ever improves, so every counter grows by one per iteration and
    # the whole swarm mutates at iterations 4, 8, 12, ... for k_max = 3
    rec = Recorder()
    run(
        ImprovedSPSO(pop_size=8, k_max=3, mutation_trigger="stagnation"),
        Constant(),
        ("n_gen", 14),
        callback=rec,
    )
    expected = [0] + [8 if t % 4 == 0 else 0 for t in range(1, 14)]
    assert rec.mut == expected
    # with the global trigger no particle is ever worse than g (all tie), so nothing mutates
    rec = Recorder()
    run(ImprovedSPSO(pop_size=8, k_max=3), Constant(), ("n_gen", 14), callback=rec)
    assert rec.mut == [0] * 14


@pytest.mark.parametrize("trigger", ["global", "stagnation"])
def test_mutation_fires_exactly_when_counter_passes_threshold(trigger):
    k_max = 2
    rec = Recorder()
    problem = get_problem("rastrigin", n_var=4)
    run(
        ImprovedSPSO(pop_size=10, k_max=k_max, mutation_trigger=trigger),
        problem,
        ("n_gen", 40),
        callback=rec,
    )
    k = np.zeros(10, dtype=int)
    total = 0
    for g in range(1, 40):
        F_x = problem.evaluate(rec.off_X[g])[:, 0]
        if trigger == "global":
            worse = F_x > rec.pop_F[g].min()
        else:
            worse = ~(rec.pop_F[g] < rec.pop_F[g - 1])
        k = np.where(worse, k + 1, 0)
        fired = k > k_max
        k[fired] = 0
        assert rec.mut[g] == fired.sum()
        np.testing.assert_array_equal(rec.counters[g], k)
        # mutated particles start their next move elsewhere; the others stay where evaluated
        unit = (rec.off_X[g] - problem.xl) / (problem.xu - problem.xl)
        assert np.all(np.any(rec.unit_X[g][fired] != unit[fired], axis=1))
        np.testing.assert_allclose(rec.unit_X[g][~fired], unit[~fired], atol=1e-12)
        total += fired.sum()
    assert total > 0


# ---------------------------------------------------------------------------------------------
# Deb's rules and constrained problems
# ---------------------------------------------------------------------------------------------


def test_deb_better_cases():
    tol = FEASIBILITY_TOL
    F_a = np.array([1.0, 5.0, 5.0, 1.0, 1.0, 2.0])
    CV_a = np.array([0.0, 0.0, 0.3, 0.2, tol, 0.0])
    F_b = np.array([2.0, 1.0, 1.0, 1.0, 0.0, 2.0])
    CV_b = np.array([0.0, 0.5, 0.5, 0.1, 1e-3, 0.0])
    np.testing.assert_array_equal(
        deb_better(F_a, CV_a, F_b, CV_b), [True, True, True, False, True, False]
    )
    assert best_index([3.0, 1.0, 0.5, 2.0], [0.0, 0.0, 1.0, 0.0]) == 1
    assert best_index([3.0, 1.0], [0.4, 0.2]) == 1
    assert best_index([1.0, 1.0], [0.0, 0.0]) == 0


def test_topology_and_informants():
    rng = np.random.default_rng(1)
    links = random_topology(30, 3, rng)
    assert links.diagonal().all()
    assert np.all(links.sum(axis=1) <= 4) and np.all(links.sum(axis=1) >= 1)
    F = rng.random(30)
    L = best_informants(links, F, np.zeros(30))
    for j in range(30):
        informants = np.flatnonzero(links[:, j])
        assert L[j] == informants[np.argmin(F[informants])]
    assert np.array_equal(random_topology(5, 0, rng), np.eye(5, dtype=bool))


def test_centre_of_gravity_and_hypersphere():
    X, P, L = np.zeros((2, 2)), np.ones((2, 2)), np.full((2, 2), 2.0)
    G = centre_of_gravity(X, P, L, np.array([False, True]), 1.2, 0.6)
    np.testing.assert_allclose(G, [[0.8, 0.8], [0.6, 0.6]])
    rng = np.random.default_rng(2)
    G = np.full((2000, 5), 0.5)
    X = np.zeros((2000, 5))
    R = np.linalg.norm(G[0] - X[0])
    for kind, mean_ratio in (("clerc", 0.5), ("uniform", 5 / 6)):
        S = hypersphere_sample(G, X, rng, kind)
        d = np.linalg.norm(S - G, axis=1) / R
        assert np.all(d <= 1.0 + 1e-12)
        assert d.mean() == pytest.approx(mean_ratio, abs=0.03)


@pytest.mark.parametrize("cls", ALGORITHMS)
def test_constrained_problem_deb_rules(cls):
    problem = ConstrainedSphere()
    rec = Recorder()
    res = run(fixed(cls)(), problem, ("n_gen", 150), callback=rec)
    assert res.CV[0] <= FEASIBILITY_TOL
    assert res.F[0] == pytest.approx(0.3125, abs=2e-2)
    # a personal best is only ever replaced by a Deb-better one
    for g in range(1, len(rec.pop_F)):
        changed = (rec.pop_F[g] != rec.pop_F[g - 1]) | (rec.pop_CV[g] != rec.pop_CV[g - 1])
        assert np.all(
            deb_better(rec.pop_F[g], rec.pop_CV[g], rec.pop_F[g - 1], rec.pop_CV[g - 1])[changed]
        )


@pytest.mark.parametrize("cls", [SPSO2011, ImprovedSPSO])
def test_pymoo_g1(cls):
    # G1 (13 variables, 9 linear constraints, optimum -15 in a corner).  At 10^4 evaluations, far
    # below the 5e5 of the CEC 2006 protocol where -15 is the norm, swarms with Deb's rules sit at
    # -6 ... -10; the trivial feasible point x = 0 scores 0, a random feasible point about -2.
    res = [run(cls(), get_problem("g1"), ("n_evals", 10_000), seed=s) for s in (1, 2, 3)]
    assert all(r.CV[0] <= FEASIBILITY_TOL for r in res)
    assert np.median([r.F[0] for r in res]) < -5.0


@pytest.mark.parametrize(
    "problem", [ShiftedSphere(), ConstrainedSphere(), get_problem("g1")], ids=lambda p: p.name()
)
def test_batch_evaluator_matches_pymoo_evaluator(problem):
    X = np.random.default_rng(3).uniform(problem.xl, problem.xu, size=(25, problem.n_var))
    ours, theirs = Population.new(X=X), Population.new(X=X)
    BatchEvaluator().eval(problem, ours)
    Evaluator().eval(problem, theirs)
    for key in ("F", "G", "H", "CV", "feas"):
        assert np.array_equal(ours.get(key), theirs.get(key)), key
    assert [ind.evaluated for ind in ours] == [ind.evaluated for ind in theirs]
    # every individual owns its row: changing one leaves the others alone
    before = ours.get("F").copy()
    ours[0].F[:] = -1.0
    assert np.array_equal(ours.get("F")[1:], before[1:])


@pytest.mark.parametrize("cls", ALGORITHMS)
def test_batch_evaluator_is_the_default_and_a_given_evaluator_is_kept(cls):
    assert type(cls().evaluator) is BatchEvaluator
    given = Evaluator()
    assert cls(evaluator=given).evaluator is given
    problem = ConstrainedSphere()
    ours = run(cls(), problem, ("n_gen", 20))
    theirs = run(cls(evaluator=Evaluator()), problem, ("n_gen", 20))
    assert np.array_equal(ours.X, theirs.X) and np.array_equal(ours.F, theirs.F)


def test_batch_evaluator_rejects_wrong_number_of_values():
    class Short(Problem):
        def __init__(self):
            super().__init__(n_var=2, n_obj=1, xl=0.0, xu=1.0)

        def _evaluate(self, x, out, *args, **kwargs):
            out["F"] = np.zeros(len(x))
            out["extra"] = np.zeros(len(x) - 1)

    with pytest.raises(ValueError, match="returned 4 values of 'extra' for 5 solutions"):
        BatchEvaluator().eval(Short(), Population.new(X=np.zeros((5, 2))))


def test_infeasible_everywhere_returns_least_infeasible_when_asked():
    class Impossible(Problem):
        def __init__(self):
            super().__init__(n_var=2, n_obj=1, n_ieq_constr=1, xl=0.0, xu=1.0)

        def _evaluate(self, x, out, *args, **kwargs):
            out["F"] = x[:, 0]
            out["G"] = 2.0 - x[:, 1]

    res = run(SPSO2011(pop_size=10), Impossible(), ("n_gen", 30), return_least_infeasible=True)
    assert res.X[1] == pytest.approx(1.0)
    res = run(SPSO2011(pop_size=10), Impossible(), ("n_gen", 5))
    assert res.X is None


# ---------------------------------------------------------------------------------------------
# Validation
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("cls", "kwargs", "match"),
    [
        (PSO, {"pop_size": 0}, "pop_size"),
        (SPSO2011, {"pop_size": -5}, "pop_size"),
        (ImprovedSPSO, {"pop_size": 2.5}, "pop_size"),
        (PSO, {"max_velocity_rate": 0.0}, "max_velocity_rate"),
        (PSO, {"c1": -1.0}, "c1"),
        (SPSO2011, {"K": -1}, "K"),
        (SPSO2011, {"hypersphere": "ball"}, "hypersphere"),
        (SPSO2011, {"w": float("nan")}, "w"),
        (ImprovedSPSO, {"w_min": 0.95}, "w_min"),
        (ImprovedSPSO, {"w0": 1.0}, "w0"),
        (ImprovedSPSO, {"t_min": 0.0}, "t_min"),
        (ImprovedSPSO, {"t_min": 1.0}, "t_min"),
        (ImprovedSPSO, {"c1_min": 2.0}, "c1_min"),
        (ImprovedSPSO, {"c2_min": 0.5, "c2_max": 0.4}, "c2_min"),
        (ImprovedSPSO, {"lambda1": 0.0}, "lambda1"),
        (ImprovedSPSO, {"mutation_trigger": "always"}, "mutation_trigger"),
        (ImprovedSPSO, {"k_max": -1}, "k_max"),
        (ImprovedSPSO, {"sigma": 0.0}, "sigma"),
        (ImprovedSPSO, {"sigma": -0.1}, "sigma"),
        (ImprovedSPSO, {"mutation": "yes"}, "mutation"),
        (ImprovedSPSO, {"c1": -0.1}, "c1"),
    ],
)
def test_validation_errors(cls, kwargs, match):
    with pytest.raises(ValueError, match=match):
        cls(**kwargs)


@pytest.mark.parametrize("cls", ALGORITHMS)
def test_unknown_keyword_is_rejected(cls):
    with pytest.raises(TypeError, match="sigmaa"):
        cls(sigmaa=0.1)


def test_parameters_and_public_names():
    assert auvopt.ImprovedSPSO is ImprovedSPSO and auvopt.SPSO2011 is SPSO2011 and auvopt.PSO is PSO
    p = ImprovedSPSO(k_max=7).parameters
    assert p["k_max"] == 7 and p["sigma"] == 0.2 and p["mutation_trigger"] == "global"
    spec = ImprovedSPSO.spec_defaults().parameters
    # it changes exactly those
    assert spec == ImprovedSPSO().parameters | SPEC_DEFAULTS | {"preset": "spec"}
    assert (spec["K"], spec["w0"], spec["w_max"], spec["w_min"], spec["t_min"]) == (
        3, 0.6, 0.9, 0.4, 0.2
    )  # fmt: skip
    assert (spec["c1_max"], spec["c1_min"], spec["c2_min"], spec["c2_max"]) == (1.6, 0.8, 0.8, 1.6)
    assert (spec["lambda1"], spec["lambda2"], spec["sigma"]) == (2.0, 2.0, 0.2)
    assert SPSO2011().parameters == {
        "pop_size": 40,
        "K": 3,
        "w": W_SPSO,
        "c": C_SPSO,
        "hypersphere": "clerc",
        "constraints": {
            "mode": "deb",
            "theta": 0.2,
            "tau_c": 0.2,
            "cp": 3.0,
            "fly_back": False,
            "fly_back_velocity": -0.5,
        },
        "boundary": "clamp",
        "perturb_best": 0,
        "gradient_mutation": 0,
        "polish_share": 0.0,
    }


def test_multi_objective_problem_rejected():
    with pytest.raises(ValueError, match="single-objective"):
        minimize(get_problem("zdt1"), SPSO2011(), ("n_gen", 2))


# ---------------------------------------------------------------------------------------------
# Standard benchmark functions, 10-D
# ---------------------------------------------------------------------------------------------

# Budget: 20,000 evaluations (swarm 40, 500 iterations), median of three seeds.  Thresholds from
# the literature on 10-D versions of these functions at comparable budgets (Clerc, "Standard
# Particle Swarm Optimisation", 2012; Zambrano-Bigiarini, Clerc and Rojas, "Standard PSO 2011 at
# CEC-2013", where SPSO2011 solves Sphere to machine precision, leaves 10-D Rastrigin a few to ~20
# units above 0 and 10-D Rosenbrock in the valley at O(1-10)), loosened so that every algorithm
# must do far better than the best of 20,000 uniform random samples (medians: Sphere 0.12 on
# pymoo's [0, 1]^10, Rastrigin 66, Rosenbrock 170, Ackley 16.8) without matching the published
# means.  ImprovedSPSO's threshold mutation (most of the swarm kicked every k_max + 1 iterations)
# costs it precision on these unimodal or regular functions, hence the loose Sphere bound.
THRESHOLDS = {"sphere": 1e-3, "rastrigin": 30.0, "rosenbrock": 20.0, "ackley": 3.0}


@pytest.mark.parametrize("name", list(THRESHOLDS))
@pytest.mark.parametrize("cls", ALGORITHMS)
def test_standard_functions_10d(cls, name):
    problem = get_problem(name, n_var=10)
    F = [run(cls(), problem, ("n_evals", 20_000), seed=s).F[0] for s in (1, 2, 3)]
    assert np.median(F) < THRESHOLDS[name], F
