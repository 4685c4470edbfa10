""" "Verified" holds between samples (auvopt.sim.verify): a plate thinner than one sample step,
an obstacle inside the last acceptance radius and an arrival of the noisy navigation estimate
alone are not verified, by simulate() and by the batched flights alike; the shipped scenes'
plans stay verified."""

from __future__ import annotations

import numpy as np
import pytest

from auvopt.benchmarks.best_known import best_known
from auvopt.planning.scenario import Box, Scenario, load_scenario
from auvopt.sim import TrackingSettings, simulate
from auvopt.sim.batch import simulate_batch
from auvopt.sim.noise import SensorNoise
from auvopt.sim.simulate import initial_state
from auvopt.vehicle import AUVParams

SPACE = dict(lower=(0.0, 0.0, 0.0), upper=(300.0, 100.0, 50.0), n_waypoints=1, safety_margin=0.0)
START, GOAL = (10.0, 50.0, 20.0), (250.0, 50.0, 20.0)
W = np.array([START, GOAL])
PLATE = 0.01  # m thick, across the whole space


def _plate_at(x: float) -> Box:
    return Box((x, 0.0, 0.0), (x + PLATE, 100.0, 50.0))


def _scene(*boxes) -> Scenario:
    return Scenario(name="plate", start=START, goal=GOAL, boxes=tuple(boxes), **SPACE)


@pytest.fixture(scope="module")
def free_flight():
    """The straight flight without obstacles (obstacles do not change the flight itself)."""
    r = simulate(W, _scene())
    assert r.verified and r.swept_inside_length == 0.0
    return r


@pytest.fixture(scope="module")
def plate(free_flight):
    """A 1 cm plate centred between two samples near the middle of the flight: every sample
    outside it, the straight line between them through it."""
    x = free_flight.states[:, 0]
    i = int(np.searchsorted(x, 130.0))
    gap = x[i + 1] - x[i]
    assert gap > 3 * PLATE  # one step at cruise speed: ~7.5 cm
    return _scene(_plate_at(0.5 * (x[i] + x[i + 1]) - PLATE / 2))


def test_a_plate_between_two_samples_is_not_verified(free_flight, plate):
    r = simulate(W, plate)
    np.testing.assert_array_equal(r.states, free_flight.states)
    # every sample is outside the plate: the samples alone say "no contact"
    assert r.min_clearance > 0 and r.reached_goal and r.inside_space
    assert not r.verified
    # the segment crosses the plate almost square: its inside length is about the thickness
    assert r.swept_inside_length == pytest.approx(PLATE, rel=0.05)
    assert "between samples" in r.status


def test_the_batched_flights_share_the_rule(free_flight, plate):
    settings = TrackingSettings()
    x0 = initial_state(W)[None]
    for scene, verified in ((plate, False), (_scene(), True)):
        b = simulate_batch(W, scene, settings, x0, [AUVParams()], np.zeros((1, 3)))
        assert b.min_clearance[0] > 0 and b.reached_goal[0]
        assert bool(b.verified[0]) is verified and bool(b.collision[0]) is not verified
        assert b.swept_inside_length[0] == simulate(W, scene).swept_inside_length


def test_the_final_approach_is_checked(free_flight):
    """The run stops R_acc (8 m) before the goal; a plate 3 m before the goal is on the final
    approach, which the samples never reach."""
    end = free_flight.states[-1, 0:3]
    assert np.linalg.norm(end - np.array(GOAL)) == pytest.approx(8.0, abs=0.1)
    r = simulate(W, _scene(_plate_at(GOAL[0] - 3.0)))
    np.testing.assert_array_equal(r.states, free_flight.states)
    assert r.min_clearance > 4.0 and r.reached_goal
    assert not r.verified
    assert r.swept_inside_length == pytest.approx(PLATE, rel=0.05)
    behind = simulate(W, _scene(_plate_at(GOAL[0] + 3.0)))  # past the goal: never flown
    assert behind.verified and behind.swept_inside_length == 0.0


def test_arrival_is_judged_on_the_true_position():
    """With 6 m of position noise the estimate comes within R_acc of the goal while the vehicle
    is 15-23 m away (seeds 0-5); the run goes on until the vehicle itself is within R_acc, and
    stops at the first sample where it is."""
    noise = SensorNoise(position=6.0)
    for seed in range(4):
        r = simulate(W, _scene(), sensor_noise=noise, noise_seed=seed)
        gaps = np.linalg.norm(r.states[:, 0:3] - np.array(GOAL), axis=1)
        assert r.reached_goal and r.verified
        assert r.arrival_error == pytest.approx(gaps[-1]) and gaps[-1] <= 8.0
        assert np.all(gaps[:-1] > 8.0)
        assert r.time_to_goal == pytest.approx(r.t[-1])


@pytest.mark.parametrize("name", ["space1", "space2", "wall"])
def test_shipped_plans_stay_verified(name):
    r = simulate(np.array(best_known(name)["waypoints"]), load_scenario(name))
    assert r.verified and r.swept_inside_length == 0.0 and r.arrival_error <= 8.0
