"""Helical starts (auvopt.planning.helix) and the default planner on scenes the pitch limit forces
off the line: a vertical mission, a goal far below a close start, a goal by the space's floor
under min_altitude."""

from __future__ import annotations

import math

import numpy as np
import pytest
from helpers import legs

from auvopt.experiments.runner import Budget, plan
from auvopt.planning.helix import PITCH_SLACK, helix_starts, helix_waypoints
from auvopt.planning.problem import AUVPathProblem
from auvopt.planning.scenario import Scenario


def vertical(n: int = 9, pitch_deg: float = 30.0, **extra) -> Scenario:
    return Scenario(
        name="vertical",
        lower=(0.0, 0.0, 0.0),
        upper=(200.0, 200.0, 200.0),
        start=(100.0, 100.0, 10.0),
        goal=(100.0, 100.0, 190.0),
        n_waypoints=n,
        safety_margin=5.0,
        max_pitch=math.radians(pitch_deg),
        **extra,
    )


@pytest.mark.parametrize("sense", [1.0, -1.0])
def test_vertical_spiral_closes_one_turn_at_the_slack_pitch(sense):
    n, theta = 9, math.radians(30.0)
    P = helix_waypoints((0, 0, 0), (0, 0, 180), n, theta, math.radians(60), 0.9, sense)
    assert P.shape == (n + 2, 3)
    np.testing.assert_allclose(P[-1], (0, 0, 180))
    h, pitch, turn = legs(P)
    run = 180.0 / math.tan(0.9 * theta)  # the horizontal run the slack pitch needs
    np.testing.assert_allclose(h, run / (n + 1), rtol=1e-9)
    np.testing.assert_allclose(pitch, 0.9 * theta, rtol=1e-9)
    np.testing.assert_allclose(turn, sense * 2 * math.pi / (n + 1), atol=1e-9)  # one full turn


def test_offset_spiral_ends_at_the_goal_with_equal_turns():
    start, goal = np.array([0.0, 0.0, 0.0]), np.array([60.0, 30.0, 150.0])
    P = helix_waypoints(start, goal, 7, math.radians(25), math.radians(60), 0.9, 1.0)
    h, pitch, turn = legs(P)
    np.testing.assert_allclose(P[-1], goal)  # the brentq turn angle closes the polyline
    np.testing.assert_allclose(turn, turn[0], atol=1e-9)
    assert 0 < turn[0] <= math.radians(60)
    np.testing.assert_allclose(pitch, 0.9 * math.radians(25), rtol=1e-9)


def test_no_spiral_where_the_line_keeps_the_pitch_or_the_turn_limit_forbids_it():
    theta, psi = math.radians(30), math.radians(60)
    assert helix_waypoints((0, 0, 0), (300, 0, 50), 5, theta, psi, 0.9, 1.0) is None
    # n = 3: a closed turn needs 90 degrees a corner, over the 60 degree limit
    assert helix_waypoints((0, 0, 0), (0, 0, 100), 3, theta, psi, 0.9, 1.0) is None
    assert len(helix_starts(AUVPathProblem(vertical()), len(PITCH_SLACK))) == 0


def test_vertical_starts_stay_in_the_space_and_are_feasible_by_report():
    pb = AUVPathProblem(vertical())
    X = helix_starts(pb)
    assert X.shape == (2, pb.n_var)
    for x, W in zip(X, pb.decode_population(X), strict=True):
        assert np.all(W >= np.array(pb.scenario.lower) - 1e-9)
        assert np.all(W <= np.array(pb.scenario.upper) + 1e-9)
        assert pb.report(x).V == 0.0


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_default_planner_plans_the_vertical_mission(seed):
    sc = vertical()
    r = plan(sc, seed=seed, budget=Budget(n_evals=20_000))
    rep = AUVPathProblem(sc).report(r.x)  # the problem's own report, not the planner's
    assert rep.V <= 1e-9, rep
    _, pitch, turn = legs(r.waypoints)
    assert pitch.max() <= sc.max_pitch + 1e-6 and np.abs(turn).max() <= sc.max_turn + 1e-6
    # the path needs the run the pitch limit forces: at least 180 m / tan(30 deg) horizontally
    h = np.hypot(*np.diff(r.waypoints, axis=0)[:, :2].T).sum()
    assert h >= 180.0 / math.tan(sc.max_pitch) - 1e-6


def test_default_planner_reaches_a_goal_by_the_floor_under_min_altitude():
    """min_altitude without [seabed]: the floor is a 2 x 2 grid, which the polish's B-spline
    interpolant refused (an internal error before)."""
    sc = Scenario(
        name="floor",
        lower=(0.0, 0.0, 0.0),
        upper=(400.0, 400.0, 100.0),
        start=(20.0, 200.0, 10.0),
        goal=(380.0, 200.0, 88.0),
        n_waypoints=5,
        safety_margin=5.0,
        min_altitude=10.0,
    )
    r = plan(sc, seed=1, budget=Budget(n_evals=8_000))
    assert AUVPathProblem(sc).report(r.x).V <= 1e-9
    t = np.linspace(0, 1, 200)[:, None]
    W = r.waypoints
    dense = np.concatenate([a + t * (b - a) for a, b in zip(W[:-1], W[1:], strict=True)])
    assert dense[:, 2].max() <= 100.0 - 10.0 + 1e-6  # the floor 100 m, 10 m altitude kept
