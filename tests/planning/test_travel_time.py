"""Travel time through a current (objective="time"), against hand-worked cases."""

from __future__ import annotations

import math

import numpy as np
import pytest

from auvopt.planning.current import CurrentField
from auvopt.planning.problem import AUVPathProblem
from auvopt.planning.scenario import Scenario, load_scenario
from auvopt.planning.travel_time import travel_times

LEG = np.array([[[0.0, 0.0, 50.0], [300.0, 0.0, 50.0], [300.0, 400.0, 50.0]]])


def test_still_water_is_length_over_speed():
    T, V = travel_times(LEG, None, 1.5)
    assert T[0] == pytest.approx(700.0 / 1.5) and V[0] == 0


def test_uniform_current_hand_worked():
    # north 0.5 m/s: leg 1 along it at 2.0 m/s; leg 2 (east) crabs: √(1.5² − 0.5²)
    T, V = travel_times(LEG, CurrentField.uniform([0.5, 0.0, 0.0]), 1.5)
    assert T[0] == pytest.approx(300.0 / 2.0 + 400.0 / math.sqrt(2.25 - 0.25), rel=1e-12)
    assert V[0] == 0
    # against it
    T, V = travel_times(LEG[:, ::-1], CurrentField.uniform([0.5, 0.0, 0.0]), 1.5)
    assert T[0] == pytest.approx(400.0 / math.sqrt(2.0) + 300.0 / 1.0, rel=1e-12)


def test_a_leg_that_cannot_be_made_good_is_infeasible():
    T, V = travel_times(LEG, CurrentField.uniform([-2.0, 0.0, 0.0]), 1.5)
    assert V[0] > 0
    T, V = travel_times(LEG, CurrentField.uniform([0.0, 0.0, 1.6]), 1.5)  # across every leg
    assert V[0] > 0


def test_sheared_current_against_dense_integration():
    text = load_scenario("space1_current").to_toml()
    sc = Scenario.from_toml(text)
    W = np.array([[[20.0, 20.0, 10.0], [480.0, 480.0, 90.0]]])
    T, V = travel_times(W, sc.current, 1.5, n_sub=8)
    dense, _ = travel_times(W, sc.current, 1.5, n_sub=20000)
    fine, _ = travel_times(W, sc.current, 1.5, n_sub=64)
    # midpoint rule of the smooth 1/g: second order, 64 pieces 64x closer than 8
    assert V[0] == 0 and T[0] == pytest.approx(dense[0], rel=1e-4)
    assert abs(fine[0] - dense[0]) < abs(T[0] - dense[0]) / 30


def test_problem_time_objective_and_report():
    sc = load_scenario("space1_current")
    p_len = AUVPathProblem(sc)
    p_time = AUVPathProblem(sc, objective="time")
    x = p_len.encode(np.linspace(sc.start, sc.goal, sc.n_waypoints + 2))
    t = p_time.terms(x[None])
    T, _ = travel_times(p_time.decode(x)[None], sc.current, 1.5)
    assert t["time"][0] == pytest.approx(T[0])
    assert t["F1"][0] == pytest.approx(T[0] * 1.5 / p_time.L_SE)
    assert p_len.terms(x[None])["F1"][0] == pytest.approx(1.0)
    rep = p_time.report(x)
    assert rep.time == pytest.approx(T[0]) and rep.length == pytest.approx(p_time.L_SE)
    # the NW cross current slows the diagonal: more time than in still water
    assert rep.time > p_time.L_SE / 1.5
    with pytest.raises(ValueError, match="objective"):
        AUVPathProblem(sc, objective="fuel")
    with pytest.raises(ValueError, match="speed"):
        AUVPathProblem(sc, objective="time", speed=0)


def test_time_objective_penalises_a_path_against_a_strong_current():
    text = load_scenario("space1").to_toml() + "[current]\nuniform = [-1.6, -1.6, 0.0]\n"
    sc = Scenario.from_toml(text)
    p = AUVPathProblem(sc, objective="time")
    x = p.encode(np.linspace(sc.start, sc.goal, sc.n_waypoints + 2))
    rep = p.report(x)
    assert not rep.feasible and rep.time is None and rep.V > 0
