"""Switchback starts (auvopt.planning.switchback): too-steep legs of a route replaced by spirals
that keep the pitch limit, checked against hand-worked cases and an independent leg geometry; and
the default planner on a small scene whose straight descent to the only gap is too steep."""

from __future__ import annotations

import math

import numpy as np
import pytest
from helpers import legs

from auvopt.experiments.runner import plan
from auvopt.planning.polish import polish
from auvopt.planning.problem import AUVPathProblem
from auvopt.planning.scenario import Box, Scenario
from auvopt.planning.switchback import run_shortfall, switchback_starts, switchback_waypoints


def test_run_shortfall_hand_cases():
    one = [(0, 0, 0), (100, 0, 100)]
    assert run_shortfall(one, math.radians(45)) == pytest.approx(0.0, abs=1e-9)
    assert run_shortfall(one, math.radians(30)) == pytest.approx(
        100 / math.tan(math.radians(30)) - 100
    )
    # the pair (1, 2) lacks 50 m at 45 deg; the whole route (0, 2) lacks nothing
    two = [(0, 0, 0), (50, 0, 0), (100, 0, 100)]
    assert run_shortfall(two, math.radians(45)) == pytest.approx(50.0)
    assert run_shortfall(two, math.radians(90)) == 0.0


@pytest.mark.parametrize("senses", [(1.0,), (-1.0,)])
def test_detour_keeps_the_limits_and_the_route_corner(senses):
    theta, turn_max, slack, n = math.radians(30), math.radians(60), 0.9, 5
    route = np.array([(0.0, 0.0, 0.0), (100.0, 0.0, 0.0), (200.0, 0.0, 100.0)])
    assert run_shortfall(route, theta) > 0  # the second segment is too steep as it stands
    W = switchback_waypoints(route, n, theta, turn_max, slack, senses)
    assert W.shape == (n + 2, 3)
    np.testing.assert_allclose(W[0], route[0])
    np.testing.assert_allclose(W[-1], route[-1], atol=1e-9)
    corner = np.flatnonzero(np.all(np.isclose(W, route[1]), axis=1))
    assert len(corner) == 1  # the corner (the passage) is kept
    h, pitch, turn = legs(W)
    assert np.all(pitch <= theta + 1e-12)
    after = slice(int(corner[0]), None)  # the spiral: its turns between its legs
    assert np.all(np.abs(turn[after]) <= turn_max + 1e-12)
    assert np.all(np.sign(turn[after]) == senses[0])
    # the spiral's horizontal run is what the slack pitch needs for its depth change
    assert h[after].sum() == pytest.approx(100 / math.tan(slack * theta), rel=1e-9)
    assert run_shortfall(W, theta) == 0.0


def test_no_detour_where_nothing_is_too_steep():
    route = np.array([(0.0, 0.0, 0.0), (100.0, 0.0, 20.0), (200.0, 0.0, 0.0)])
    assert switchback_waypoints(route, 5, math.radians(30), math.radians(60), 0.9, ()) is None


def test_a_corner_is_dropped_when_its_segment_fits_no_spiral():
    # the last segment (10 m across, 40 m down) needs a spiral of more turns than 4 legs allow
    theta, turn_max = math.radians(30), math.radians(60)
    route = np.array([(0.0, 0.0, 0.0), (190.0, 0.0, 10.0), (200.0, 0.0, 50.0)])
    W = switchback_waypoints(route, 3, theta, turn_max, 0.9, (1.0,))
    assert W is not None and W.shape == (5, 3)
    _, pitch, turn = legs(W)
    assert np.all(pitch <= theta + 1e-12) and np.all(np.abs(turn) <= turn_max + 1e-12)
    np.testing.assert_allclose(W[[0, -1]], route[[0, -1]], atol=1e-9)


def deep_gap(n: int = 5) -> Scenario:
    """A full-width wall at x 145-150 whose only gap (y 20-55, depth 62-80) is deep, close to a
    shallow start: the straight descent to the gap is steeper than the 20 degree limit."""
    boxes = [
        Box((145.0, 0.0, 0.0), (150.0, 20.0, 80.0)),
        Box((145.0, 55.0, 0.0), (150.0, 200.0, 80.0)),
        Box((145.0, 20.0, 0.0), (150.0, 55.0, 62.0)),
    ]
    return Scenario(
        name="deep-gap",
        lower=(0.0, 0.0, 0.0),
        upper=(300.0, 200.0, 80.0),
        start=(10.0, 100.0, 5.0),
        goal=(290.0, 100.0, 5.0),
        n_waypoints=n,
        safety_margin=2.0,
        max_turn=math.radians(60),
        max_pitch=math.radians(20),
        boxes=tuple(boxes),
    )


def test_switchback_starts_fit_a_too_steep_route_and_polish_feasible():
    sc = deep_gap()
    problem = AUVPathProblem(sc, n_waypoints=sc.n_waypoints)
    gap = np.array([147.5, 37.5, 70.0])
    route = np.array([problem.start, gap, problem.goal])  # through the gap, too steep
    assert run_shortfall(route, sc.max_pitch) > 0
    X, work = switchback_starts(problem, [route])
    assert len(X) >= 1 and work >= len(X)
    _, pitch, _ = legs(problem.decode(X[0]))
    assert np.all(pitch <= sc.max_pitch + 1e-12)
    assert any(polish(problem, x).report.feasible for x in X)


def test_no_switchback_starts_from_routes_within_the_limit():
    sc = deep_gap()
    problem = AUVPathProblem(sc, n_waypoints=sc.n_waypoints)
    flat = np.array([problem.start, (150.0, 150.0, 10.0), problem.goal])
    X, work = switchback_starts(problem, [flat])
    assert X.shape == (0, problem.n_var) and work == 0


@pytest.mark.parametrize("seed", [1, 2])
def test_default_planner_feasible_where_the_straight_descent_is_too_steep(seed):
    result = plan(deep_gap(), "hybrid", seed=seed)
    assert result.report.feasible


def test_diagnosis_names_the_missing_run_not_a_sealed_goal():
    from auvopt.planning.diagnose import Diagnosis

    steep = Diagnosis(5, 0.02, (), 1, None, 13, None, 16.0, 20.0).line()
    assert "16 m more horizontal run than max_pitch_deg = 20" in steep
    assert "sealed" not in steep
    sealed = Diagnosis(5, 0.02, (), 0, None, 13).line()
    assert "the goal may be sealed off" in sealed
    within = Diagnosis(5, 0.02, (), 2, None, 13).line()  # routes keep the limit: no run named
    assert "horizontal run" not in within and "2 collision-free route(s)" in within


def test_scenes_without_a_too_steep_leg_plan_as_without_switchbacks(monkeypatch):
    """The starts apply only where a leg is too steep: on the shipped wall scene (routes within
    the limit, a swarm best within it) the hybrid's path is the same with the source switched
    off."""
    import auvopt.algorithms.hybrid as hybrid
    from auvopt.experiments.runner import Budget

    budget = Budget(n_evals=6000)
    with_starts = plan("wall", "hybrid", seed=3, budget=budget)
    calls = []

    def none(problem, routes, index=0):
        calls.append(len(routes))
        return np.empty((0, problem.n_var)), 0

    monkeypatch.setattr(hybrid, "switchback_starts", none)
    without = plan("wall", "hybrid", seed=3, budget=budget)
    assert calls  # the stub was asked, so the hook is on this path
    np.testing.assert_array_equal(with_starts.waypoints, without.waypoints)
    assert with_starts.stages["found_by"]["start"] != "switchback"


def test_relaxed_retry_only_when_the_iterations_ran_out():
    """A sealed goal: the pitch-limited call and the call without the limit fail; the longer
    retry runs when their iteration cap ended them, never after a wall-time cap (an OMPL peer's
    endless iterations), so a time-capped search keeps its two calls."""
    from helpers import box, scene_toml

    from auvopt.planning.roadmap import RoadmapSettings, plan_routes

    sealed = scene_toml(name="sealed", upper=(300, 300, 100), start=(20, 150, 50),
                        goal=(250, 150, 50), waypoints=4, safety_margin=2.0,
                        obstacles=[box((140, 0, 0), (160, 300, 100))])  # fmt: skip
    problem = AUVPathProblem(Scenario.from_toml(sealed, "sealed.toml"))
    by_iterations = plan_routes(problem, RoadmapSettings(iterations=200, time_limit=30.0))
    assert by_iterations.routes == [] and by_iterations.calls == 3
    by_time = plan_routes(problem, RoadmapSettings(iterations=2**62, time_limit=0.2))
    assert by_time.routes == [] and by_time.calls == 2
