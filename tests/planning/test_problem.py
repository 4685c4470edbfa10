"""The pymoo Problem (§3–4): hand-worked fitness, forms, kernel vs numpy reference."""

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from auvopt import AUVPathProblem, Scenario, load_scenario

EMPTY = Scenario(
    name="empty",
    lower=(-50, -50, -50),
    upper=(50, 50, 50),
    start=(0, 0, 0),
    goal=(10, 0, 0),
    n_waypoints=1,
)


def test_hand_worked_penalty_fitness():
    p = AUVPathProblem(EMPTY)
    r = p.report(np.array([5.0, 5.0, 0.0]))
    # two segments of sqrt(50), headings +45 and -45 deg: one 90 deg turn
    assert math.isclose(r.length, 2 * math.sqrt(50))
    assert math.isclose(r.F1, 2 * math.sqrt(50) / 10)
    assert math.isclose(r.F2, 0.5)
    assert math.isclose(r.V_psi, math.pi / 2 - math.pi / 3)
    assert r.V_O == 0 and r.V_theta == 0 and r.F3 == 1 and not r.feasible
    assert math.isclose(r.F, r.F1 + 0.1 * 0.5 + 100 * (1 + math.pi / 6))


def test_hand_worked_pitch_and_straight_line():
    p = AUVPathProblem(EMPTY)
    straight = p.report(np.array([5.0, 0, 0]))
    assert straight.F2 == 0 and straight.feasible and math.isclose(straight.F, 1.0)
    # climb 5 m over 5 m: theta0 = +45 deg (z decreasing is nose-up), theta1 = -45 deg
    climb = p.report(np.array([5.0, 0, -5.0]))
    assert math.isclose(climb.V_theta, 2 * (math.pi / 4 - math.pi / 6))
    assert math.isclose(climb.F2, (math.pi / 2) / math.pi)


def test_hand_worked_collision_violation():
    sc = Scenario(
        name="one",
        lower=(-50, -50, -50),
        upper=(50, 50, 50),
        start=(-20, 0, 0),
        goal=(20, 0, 0),
        n_waypoints=1,
        safety_margin=1.0,
        spheres=(),
        boxes=(),
    )
    from auvopt import Box, Sphere

    sc = dataclasses.replace(
        sc,
        toml_text="",
        spheres=(Sphere((0, 0, 0), 4.0),),
        boxes=(Box((10, -1, -1), (12, 1, 1)),),
    )
    p = AUVPathProblem(sc)
    r = p.report(np.array([0.0, 0, 0]))
    # chord through the inflated sphere (r = 5): 10 m; through the inflated box x 9..13: 4 m
    assert math.isclose(r.V_O, 14 / 40)
    assert math.isclose(r.F, 1 + 100 * (1 + 14 / 40))
    assert r.clearance == 0.0


def test_forms_and_constraints():
    X = np.random.default_rng(1).uniform(0, 500, (50, 15))
    X[:, 2::3] = 50
    pen = AUVPathProblem("space1")
    con = AUVPathProblem("space1", form="constrained")
    mul = AUVPathProblem("space1", form="multi")
    mul3 = AUVPathProblem("space1", form="multi", clearance=True)
    t = pen.terms(X)
    F_con, G_con = con.evaluate(X, return_values_of=["F", "G"])
    assert np.allclose(F_con[:, 0], t["F1"] + 0.1 * t["F2"])
    assert G_con.shape == (50, 3) and con.n_ieq_constr == 3 and pen.n_ieq_constr == 0
    assert np.array_equal(G_con.sum(axis=1) <= 0, t["feasible"])
    F_mul = mul.evaluate(X, return_values_of=["F"])
    assert np.allclose(F_mul, np.column_stack([t["F1"], t["F2"]]))
    F3 = mul3.evaluate(X, return_values_of=["F"])
    assert F3.shape == (50, 3) and np.allclose(F3[:, 2], -mul3.clearances(X))
    assert np.allclose(pen.evaluate(X, return_values_of=["F"])[:, 0], t["penalty"])
    assert mul.report(X[0]).F == pytest.approx(pen.report(X[0]).F)


def test_every_infeasible_worse_than_every_feasible():
    p = AUVPathProblem("space1")
    X = np.random.default_rng(2).uniform(p.xl, p.xu, (2000, p.n_var))
    F = p.fitness(X)
    feas = p.terms(X)["feasible"]
    straightish = np.linspace(p.start, p.goal, 7)[1:-1].ravel()
    assert feas.sum() < len(feas)  # random paths nearly all collide
    if feas.any():
        assert F[feas].max() < F[~feas].min()
    assert p.report(straightish).F > 100


def test_decode_encode():
    p = AUVPathProblem("space2")
    x = np.arange(18.0)
    W = p.decode(x)
    assert W.shape == (8, 3) and np.array_equal(W[0], [20, 480, 70])
    assert np.array_equal(W[-1], [480, 30, 30]) and np.array_equal(W[1], [0, 1, 2])
    assert np.array_equal(p.encode(W), x) and np.array_equal(p.encode(W[1:-1]), x)
    assert np.array_equal(p.xl, np.zeros(18)) and np.array_equal(p.xu[:3], [500, 500, 100])
    with pytest.raises(ValueError, match="expected"):
        p.decode(np.zeros(5))


@pytest.mark.parametrize("name", ["space1", "space2", "narrow", "forest"])
@settings(max_examples=10, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_kernel_equals_numpy_reference(name, seed):
    fast = AUVPathProblem(name)
    ref = AUVPathProblem(name, backend="numpy")
    rng = np.random.default_rng(seed)
    X = rng.uniform(fast.xl, fast.xu, (64, fast.n_var))
    X[:8] = np.round(X[:8] / 50) * 50  # grid points: on faces, vertical and repeated points
    a, b = fast.terms(X), ref.terms(X)
    for k in a:
        assert np.allclose(a[k], b[k], rtol=1e-10, atol=1e-10), k


@settings(max_examples=25, deadline=None)
@given(x=arrays(float, 15, elements=st.floats(0, 100)))
def test_report_matches_evaluate(x):
    p = AUVPathProblem("space1")
    F = p.evaluate(x[None], return_values_of=["F"])[0, 0]
    assert p.report(x).F == F


def test_bad_arguments():
    with pytest.raises(ValueError, match="form"):
        AUVPathProblem("space1", form="pareto")
    with pytest.raises(ValueError, match="weights"):
        AUVPathProblem("space1", weights=(1, 2))
    with pytest.raises(ValueError, match="weights"):
        AUVPathProblem("space1", weights=(1, float("nan"), 1))
    with pytest.raises(ValueError, match="backend"):
        AUVPathProblem("space1", backend="jax")
    with pytest.raises(ValueError, match="clearance"):
        AUVPathProblem("space1", clearance=True)
    with pytest.raises(ValueError, match="no_such"):
        AUVPathProblem("no_such")


def test_large_batch_parallel_kernel_agrees():
    p = AUVPathProblem("forest")
    X = np.random.default_rng(3).uniform(p.xl, p.xu, (5000, p.n_var))
    ref = AUVPathProblem("forest", backend="numpy")
    assert np.allclose(p.fitness(X), ref.fitness(X), rtol=1e-10)


def test_scenario_roundtrip_problem_equal():
    s = load_scenario("space1")
    assert AUVPathProblem(s).n_var == 15
