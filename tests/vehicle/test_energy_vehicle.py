"""The vehicle's power model in the ``[vehicle]`` table, and flying a plan's speed schedule."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest
from helpers import auvopt, scene_toml

from auvopt import Scenario, simulate
from auvopt.planning.scenario import ScenarioError
from auvopt.sim.simulate import WaypointsError
from auvopt.vehicle.energy import EnergyParams
from auvopt.vehicle.library import KNOT, REMUS_ENDURANCE, energy_params, vehicle_spec

_SCENE = scene_toml(name="open", lower=(-50, -50, 0), upper=(500, 50, 40), start=(0, 0, 20),
                    goal=(400, 0, 20), waypoints=1)  # fmt: skip


def _scene(vehicle: str) -> Scenario:
    return Scenario.from_toml(_SCENE + "[vehicle]\n" + vehicle)


# --- the [vehicle] table ----------------------------------------------------------------------
def test_vehicle_table_sets_the_power_model():
    s = _scene("propulsion_k = 12.0\nhotel_power = 5.0\nspeed_min = 0.4\nspeed_max = 1.8\n")
    assert s.vehicle.energy == EnergyParams(12.0, 5.0, 0.4, 1.8)
    # the power model alone keeps the paper's dynamics and planner limits
    assert s.vehicle.params == vehicle_spec("paper").params
    assert (s.vehicle.max_turn_deg, s.vehicle.max_pitch_deg) == (60.0, 30.0)
    # it survives the scenario's TOML round trip
    assert Scenario.from_toml(s.to_toml()).vehicle.energy == s.vehicle.energy
    assert energy_params(None) == EnergyParams()


@pytest.mark.parametrize(
    "text, key, value",
    [
        ("propulsion_k = 0.0", "vehicle.propulsion_k", "0.0"),
        ("hotel_power = -1.0", "vehicle.hotel_power", "-1.0"),
        ('speed_min = "slow"', "vehicle.speed_min", "slow"),
        ("speed_min = 1.0\nspeed_max = 0.5", "vehicle.speed_max", "0.5"),
        ("speed_max = 40.0", "vehicle.speed_max", "40.0"),  # above the top speed (11.4 m/s)
        ('model = "remus100"\nspeed_max = 3.0', "vehicle.speed_max", "3.0"),
    ],
)
def test_bad_power_model_names_key_and_value(text, key, value):
    with pytest.raises(ScenarioError) as exc:
        _scene(text + "\n")
    assert key in str(exc.value) and value in str(exc.value)


def test_remus100_power_model_through_its_endurance_figures():
    """The fitted P(u) drains the published battery in the published hours at both speeds."""
    e = vehicle_spec("remus100").energy
    for knots, hours in REMUS_ENDURANCE["points"]:
        assert e.power(knots * KNOT) * hours == pytest.approx(REMUS_ENDURANCE["battery_wh"])
    assert e.speed_max == 2.5 and 0 < e.speed_min < e.still_water_speed < e.speed_max


# --- the speed schedule -------------------------------------------------------------------------
def test_speed_schedule_flies_each_segments_set_point():
    """A straight line in still water, slow on its first half and fast on its second: the
    flown surge holds each set point mid-segment, the time and the energy are those of the two
    speeds (up to the short transients)."""
    s = _scene("")
    W = np.array([[0.0, 0.0, 20.0], [200.0, 0.0, 20.0], [400.0, 0.0, 20.0]])
    rep = simulate(W, s, speed_schedule=[0.8, 1.6])
    assert rep.reached_goal
    x, u = rep.states[:, 0], rep.states[:, 5]
    assert np.median(u[(x > 60) & (x < 150)]) == pytest.approx(0.8, rel=0.01)
    assert np.median(u[(x > 260) & (x < 350)]) == pytest.approx(1.6, rel=0.01)
    hand = 200.0 / 0.8 + 200.0 / 1.6
    assert rep.time_to_goal == pytest.approx(hand, rel=0.03)
    e = EnergyParams()
    by_hand = e.power(0.8) * 200.0 / 0.8 + e.power(1.6) * 200.0 / 1.6
    assert rep.energy(e) == pytest.approx(by_hand, rel=0.03)
    # without a schedule the vehicle flies its cruise speed throughout
    cruise = simulate(W, s)
    assert cruise.time_to_goal == pytest.approx(400.0 / 1.5, rel=0.03)


@pytest.mark.parametrize("schedule", [[1.0], [1.0, 0.0], [1.0, float("nan")], ["a", "b"]])
def test_bad_speed_schedule_rejected(schedule):
    W = np.array([[0.0, 0.0, 20.0], [200.0, 0.0, 20.0], [400.0, 0.0, 20.0]])
    with pytest.raises(WaypointsError, match="speed_schedule"):
        simulate(W, speed_schedule=schedule)


# --- plan and track an energy-optimal plan ------------------------------------------------------
def test_energy_plan_tracked_at_its_planned_speeds(tmp_path):
    """``auvopt track`` flies an energy plan's speeds: flown time and energy within 2% of the
    planned ones (at the cruise speed it would arrive in about two thirds of the time)."""
    sys.path.insert(0, str(Path(__file__).parents[1] / "planning"))
    from test_zermelo import _write_unsteady

    scen = _write_unsteady(tmp_path)

    r = auvopt("plan", scen, "--objective", "energy", "--evals", "400", "--out", tmp_path,
               "--no-figures", timeout=900)  # fmt: skip
    assert r.returncode == 0, r.stderr
    traj = json.loads((tmp_path / "plan.json").read_text())["trajectory"]
    assert max(traj["speed"]) < 1.5 * 0.9  # slower than the cruise speed: the schedule matters
    r = auvopt("track", tmp_path / "plan.json", "--no-figures", timeout=900)
    assert r.returncode == 0, r.stderr
    planned = json.loads((tmp_path / "track.json").read_text())["planned"]
    assert planned["energy"] == pytest.approx(traj["energy"])
    assert abs(planned["flown_over_planned"] - 1.0) < 0.02
    assert abs(planned["flown_energy_over_planned"] - 1.0) < 0.02
    assert "x planned)" in r.stdout and "energy planned" in r.stdout
