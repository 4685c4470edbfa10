"""Plausibility warnings (issue 27, item 7): a unit typed wrong gets one line naming the file
and key, at plan time, and the run goes on (it is not an error)."""

import json
import os
import subprocess
import sys
import warnings

import pytest
from helpers import scene_toml, sphere

from auvopt.errors import PlausibilityWarning
from auvopt.planning.plausibility import implausible
from auvopt.planning.problem import AUVPathProblem
from auvopt.planning.scenario import Scenario, load_scenario, shipped_scenarios

SCENE = scene_toml(name="typo", upper=(200, 100, 50), start=(10, 50, 20), goal=(190, 50, 20),
                   waypoints=3, safety_margin=1.0,
                   obstacles=[sphere((100, 50, 20), 15)])  # fmt: skip


def _messages(record) -> list[str]:
    return [str(w.message) for w in record if issubclass(w.category, PlausibilityWarning)]


def test_a_current_as_fast_as_the_vehicle_is_named_with_the_vehicle_s_speed(tmp_path):
    """The speed compared with is the vehicle's (the problem's ``speed``), not a literal."""
    path = tmp_path / "slow.toml"
    path.write_text(SCENE + "[current]\nuniform = [0.6, 0.0, 0.0]\n")
    sc = load_scenario(path)
    with warnings.catch_warnings(record=True) as record:
        warnings.simplefilter("always")
        AUVPathProblem(sc)  # 1.5 m/s: plausible
    assert _messages(record) == []
    with pytest.warns(PlausibilityWarning) as record:
        AUVPathProblem(sc, speed=0.6)  # "at or above"
    (msg,) = _messages(record)
    assert msg.startswith(f"{path}: current.uniform = 0.6 m/s") and "0.6 m/s)" in msg


@pytest.mark.parametrize(
    ("line", "key", "words"),
    [
        ("max_turn_deg = 1.05", "mission.max_turn_deg = 1.05", "radians"),
        ("max_pitch_deg = 0.52", "mission.max_pitch_deg = 0.52", "radians"),
        ("safety_margin = 50.0", "mission.safety_margin = 50", "smallest extent (50 m along z)"),
    ],
)
def test_angle_in_radians_and_margin_larger_than_the_space(tmp_path, line, key, words):
    text = SCENE.replace("safety_margin = 1.0", "")
    path = tmp_path / "s.toml"
    path.write_text(text.replace("waypoints = 3", f"waypoints = 3\n{line}"))
    (found,) = implausible(Scenario.from_toml(path.read_text(), source=str(path)), 1.5)
    with pytest.warns(PlausibilityWarning) as record:
        AUVPathProblem(load_scenario(path))
    (msg,) = _messages(record)
    assert msg.startswith(f"{path}: {key}: ") and words in msg, msg
    assert f"{found[0]} = {found[1]}" in msg


def test_no_warning_on_plausible_values():
    for name in shipped_scenarios():
        assert implausible(load_scenario(name), 1.5) == [], name
    sc = Scenario.from_toml(SCENE.replace("safety_margin = 1.0", "safety_margin = 49.0"))
    assert implausible(sc, 1.5) == [] and implausible(sc, 1e-3) == []


def test_cli_one_line_per_key_once_and_the_run_goes_on(tmp_path):
    path = tmp_path / "typo.toml"
    path.write_text(
        SCENE.replace("waypoints = 3", "waypoints = 3\nmax_turn_deg = 1.05")
        + "[current]\nuniform = [27.0, 0.0, 0.0]\n"
    )
    env = {**os.environ, "MPLBACKEND": "Agg"}
    run = [sys.executable, "-m", "auvopt"]
    r = subprocess.run(
        [*run, "plan", str(path), "--algorithm", "improved-spso", "--evals", "800",
         "--no-figures", "--out", str(tmp_path / "o")],
        capture_output=True, text=True, env=env, timeout=600,
    )  # fmt: skip
    assert r.returncode in (0, 3), r.stderr  # a warning, not an error
    warned = [ln for ln in r.stderr.splitlines() if ln.startswith("auvopt: warning: ")]
    assert len(warned) == 2, r.stderr  # once per key, though several problems are built
    assert f"{path}: current.uniform = 27 m/s" in warned[0] and "1.5 m/s" in warned[0]
    assert f"{path}: mission.max_turn_deg = 1.05" in warned[1] and "radians" in warned[1]
    assert (tmp_path / "o" / "plan.json").is_file()
    t = subprocess.run([*run, "track", str(tmp_path / "o" / "plan.json"), "--no-figures"],
                       capture_output=True, text=True, env=env, timeout=600)  # fmt: skip
    warned = [ln for ln in t.stderr.splitlines() if ln.startswith("auvopt: warning: ")]
    assert t.returncode in (0, 3) and len(warned) == 2, t.stderr
    assert "current.uniform = 27 m/s" in warned[0] and "plan.json:scenario_toml" in warned[0]


def test_track_warns_against_the_speed_the_vehicle_flies(tmp_path):
    """At track time the current is compared with the scenario's ``[vehicle] speed``, or with
    ``--speed`` when given, not with the tracker's default 1.5 m/s."""
    path = tmp_path / "fast.toml"
    path.write_text(
        SCENE.replace("[space]", '[vehicle]\nmodel = "remus100"\nspeed = 2.0\n[space]')
        + "[current]\nuniform = [1.7, 0.0, 0.0]\n"
    )
    sc = load_scenario(path)
    (tmp_path / "plan.json").write_text(
        json.dumps({"scenario_toml": sc.to_toml(), "waypoints": [list(sc.start), list(sc.goal)]})
    )
    env = {**os.environ, "MPLBACKEND": "Agg"}
    run = [sys.executable, "-m", "auvopt", "track", str(tmp_path / "plan.json"), "--no-figures"]
    warned = {}
    for speed in (None, "1.6"):
        extra = [] if speed is None else ["--speed", speed]
        t = subprocess.run([*run, *extra], capture_output=True, text=True, env=env, timeout=600)
        assert t.returncode in (0, 3), t.stderr
        warned[speed] = [ln for ln in t.stderr.splitlines() if "current.uniform" in ln]
    assert warned[None] == []  # 1.7 m/s is below the vehicle's 2.0 m/s (it is above 1.5)
    assert len(warned["1.6"]) == 1 and "(1.6 m/s)" in warned["1.6"][0], warned
