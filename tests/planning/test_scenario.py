"""Scenario loading and validation (§2)."""

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from helpers import box, scene_toml, sphere

from auvopt import Scenario, ScenarioError, load_scenario
from auvopt.planning.scenario import shipped_scenarios

VALID = scene_toml(upper=(100, 100, 50), start=(5, 5, 10), goal=(95, 95, 10), waypoints=3,
                   safety_margin=2.0, obstacles=[sphere((50, 50, 20), 10),
                                                 box((20, 60, 0), (30, 70, 50))])  # fmt: skip


def write(tmp_path, text, name="s.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_space1_matches_spec():
    s = load_scenario("space1")
    assert (s.lower, s.upper) == ((0, 0, 0), (500, 500, 100))
    assert (s.start, s.goal, s.n_waypoints, s.safety_margin) == (
        (20, 20, 50),
        (480, 480, 50),
        5,
        5.0,
    )
    assert math.isclose(math.degrees(s.max_turn), 60) and math.isclose(
        math.degrees(s.max_pitch), 30
    )
    assert [(sp.center, sp.radius) for sp in s.spheres] == [
        ((120, 130, 50), 45),
        ((250, 250, 40), 60),
        ((380, 360, 60), 50),
        ((330, 440, 30), 35),
        ((200, 60, 70), 30),
    ]
    assert [(b.lower, b.upper) for b in s.boxes] == [
        ((160, 300, 0), (230, 380, 100)),
        ((300, 120, 30), (380, 200, 100)),
        ((420, 250, 50), (480, 320, 100)),
    ]


def test_space2_matches_spec():
    s = load_scenario("space2")
    assert (s.start, s.goal, s.n_waypoints, s.safety_margin) == (
        (20, 480, 70),
        (480, 30, 30),
        6,
        5.0,
    )
    assert [(b.lower, b.upper) for b in s.boxes] == [
        ((200, 0, 60), (240, 400, 100)),
        ((320, 380, 0), (380, 460, 50)),
    ]
    assert [(sp.center, sp.radius) for sp in s.spheres] == [
        ((100, 100, 30), 40),
        ((300, 300, 50), 55),
        ((400, 150, 40), 45),
        ((150, 350, 50), 50),
        ((420, 420, 60), 35),
        ((110, 420, 70), 25),
    ]


def test_at_least_four_shipped_scenarios_all_load():
    names = shipped_scenarios()
    assert {"space1", "space2", "narrow", "forest"} <= set(names)
    assert load_scenario("forest").n_obstacles >= 40


def test_load_by_path_and_inflation(tmp_path):
    s = load_scenario(write(tmp_path, VALID))
    c, r = s.sphere_arrays(inflated=True)
    assert r.tolist() == [12.0] and c.tolist() == [[50, 50, 20]]
    lo, hi = s.box_arrays(inflated=True)
    assert lo.tolist() == [[18, 58, -2]] and hi.tolist() == [[32, 72, 52]]
    lo0, hi0 = s.box_arrays(inflated=False)
    assert lo0.tolist() == [[20, 60, 0]]


def test_toml_round_trip():
    s = load_scenario("space2")
    again = Scenario.from_toml(s.to_toml())
    assert again == s
    built = Scenario(
        name="code",
        lower=(0, 0, 0),
        upper=(10, 10, 10),
        start=(1, 1, 1),
        goal=(9, 9, 9),
        n_waypoints=2,
    )
    assert Scenario.from_toml(built.to_toml()) == built


def test_defaults_for_optional_keys(tmp_path):
    text = VALID.replace("safety_margin = 2.0\n", "").split("[[obstacles]]")[0]
    s = load_scenario(write(tmp_path, text))
    assert s.safety_margin == 0.0 and s.spheres == () and s.boxes == ()
    assert math.isclose(s.max_turn, math.radians(60)) and s.description == ""


def test_shipped_load_from_any_directory(tmp_path):
    code = "import auvopt; print(auvopt.load_scenario('space1').n_obstacles)"
    out = subprocess.run(
        [sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, check=True
    )
    assert out.stdout.strip() == "8"


def test_a_folder_named_like_a_shipped_scene_does_not_hide_it(tmp_path, monkeypatch):
    """``auvopt plan forest --out forest`` leaves a folder ``forest``; the name still loads."""
    (tmp_path / "forest").mkdir()
    monkeypatch.chdir(tmp_path)
    assert (
        load_scenario("forest").n_obstacles
        == load_scenario(Path(__file__).parents[2] / "problems" / "forest.toml").n_obstacles
    )


BAD = [
    # (replace this, with that, key named in the message, value named in the message)
    ("upper = [100.0, 100.0, 50.0]", "upper = [100.0, 0.0, 50.0]", "space.upper", "0.0"),
    ("start = [5.0, 5.0, 10.0]", "start = [500.0, 5.0, 10.0]", "mission.start", "500.0"),
    ("goal = [95.0, 95.0, 10.0]", "goal = [50.0, 50.0, 25.0]", "mission.goal", "50.0"),
    ("goal = [95.0, 95.0, 10.0]", "goal = [5.0, 5.0, 10.0]", "mission.goal", "5.0"),
    ("radius = 10.0", "radius = -1.0", "radius", "-1.0"),
    ("radius = 10.0", "radius = 0.0", "radius", "0.0"),
    ("upper = [30.0, 70.0, 50.0]", "upper = [10.0, 70.0, 50.0]", "box 0 upper", "10.0"),
    ("waypoints = 3", "waypoints = 0", "mission.waypoints", "0"),
    ("waypoints = 3", "waypoints = 2.5", "mission.waypoints", "2.5"),
    ("safety_margin = 2.0", "safety_margin = -2.0", "mission.safety_margin", "-2.0"),
    ("safety_margin = 2.0", "safety_margin = 2.0\nmax_turn_deg = 0.0", "max_turn_deg", "0.0"),
    ("safety_margin = 2.0", "safety_margin = 2.0\nmax_pitch_deg = 200.0", "max_pitch_deg", "200"),
    ("safety_margin = 2.0", "safety_margin = nan", "mission.safety_margin", "nan"),
    ("radius = 10.0", "radius = inf", "radius", "inf"),
    ("start = [5.0, 5.0, 10.0]", "start = [5.0, 5.0]", "mission.start", "[5.0, 5.0]"),
    ("start = [5.0, 5.0, 10.0]", 'start = "here"', "mission.start", "here"),
    ('type = "sphere"', 'type = "cone"', "obstacles[0].type", "cone"),
    ("radius = 10.0", "radius = 10.0\ncolour = 3", "obstacles[0].colour", "3"),
    ("safety_margin = 2.0", "safety_margin = 2.0\nspeed = 1.0", "mission.speed", "1.0"),
    ('name = "t"', 'name = "t"\nauthor = "me"', "author", "me"),
    ("[mission]", "[mision]", "mision", ""),
    ("waypoints = 3\n", "", "mission.waypoints", "None"),
]


@pytest.mark.parametrize(("old", "new", "key", "value"), BAD)
def test_each_bad_file_names_file_key_value(tmp_path, old, new, key, value):
    assert old in VALID
    p = write(tmp_path, VALID.replace(old, new, 1), name="bad.toml")
    with pytest.raises(ScenarioError) as err:
        load_scenario(p)
    msg = str(err.value)
    assert str(p) in msg and key in msg and value in msg, msg
    assert isinstance(err.value, ValueError)


def test_missing_file_and_unknown_name_and_bad_toml(tmp_path):
    with pytest.raises(ScenarioError, match="no such file"):
        load_scenario(tmp_path / "nope.toml")
    with pytest.raises(ScenarioError, match="space1"):
        load_scenario("no_such_scenario")
    p = write(tmp_path, "name = [", name="broken.toml")
    with pytest.raises(ScenarioError, match="broken.toml.*not valid TOML"):
        load_scenario(p)
    # the file as a whole: no "<file> = ''" in the message; the offending line quoted
    p = write(tmp_path, 'name = "x"\n[space]\nlower = [np.float64(0.0), 0, 0]\n', name="typo.toml")
    with pytest.raises(ScenarioError) as err:
        load_scenario(p)
    assert str(err.value).startswith(f"{p}: not valid TOML (")
    assert str(err.value).endswith("line 3, column 10)): lower = [np.float64(0.0), 0, 0]")


def test_start_inside_inflated_but_not_raw_obstacle_rejected(tmp_path):
    # 11 m from the sphere centre: outside the raw radius 10, inside the inflated 12
    text = VALID.replace("start = [5.0, 5.0, 10.0]", "start = [39.0, 50.0, 20.0]")
    with pytest.raises(ScenarioError, match="inflated obstacle sphere 0"):
        load_scenario(write(tmp_path, text))


def test_arrays_are_copies():
    s = load_scenario("space1")
    c, _ = s.sphere_arrays()
    c[:] = 0
    assert not np.all(s.sphere_arrays()[0] == 0)


def test_shipped_files_are_package_data():
    root = Path(__file__).resolve().parents[2]
    assert (root / "problems" / "space1.toml").is_file()
    assert all(p.suffix in (".toml", ".nc") for p in (root / "problems").iterdir())
    # the bathymetry files are package data too
    assert '"auvopt.problems" = ["*.toml", "*.nc"]' in (root / "pyproject.toml").read_text()


def test_large_scenario_file_parsed_by_the_fast_parser_loads_equal(tmp_path):
    from auvopt.benchmarks.scenes import random_sphere_scene
    from auvopt.planning import scenario as scenario_mod

    scene = random_sphere_scene(12_000, seed=5)
    text = scene.to_toml()
    assert len(text) >= scenario_mod.FAST_TOML_FROM  # the rtoml path is the one exercised
    path = tmp_path / "big.toml"
    path.write_text(text)
    assert load_scenario(path) == scene
    bad = text.replace("radius = ", "radius = -", 1)
    path.write_text(bad)
    with pytest.raises(ScenarioError, match=r"sphere 0 radius = -"):
        load_scenario(path)
    path.write_text(text + "[[obstacles\n")
    with pytest.raises(ScenarioError, match="not valid TOML"):
        load_scenario(path)


def test_large_load_leaves_the_garbage_collector_as_it_was(tmp_path):
    import gc

    from auvopt.benchmarks.scenes import random_sphere_scene

    text = random_sphere_scene(12_000, seed=5).to_toml()
    path = tmp_path / "big.toml"
    path.write_text(text + "[[obstacles\n")
    assert gc.isenabled()
    with pytest.raises(ScenarioError, match="not valid TOML"):
        load_scenario(path)
    assert gc.isenabled()
    gc.disable()
    try:
        path.write_text(text)
        assert len(load_scenario(path).spheres) == 12_000
        assert not gc.isenabled()
    finally:
        gc.enable()


def test_obstacle_arrays_are_the_caller_s_and_not_pickled():
    import pickle

    sc = load_scenario("space2")
    c, r = sc.sphere_arrays(inflated=False)
    lo, hi = sc.box_arrays(inflated=True)
    assert c.shape == (len(sc.spheres), 3) and lo.shape == (len(sc.boxes), 3)
    assert np.array_equal(c, [s.center for s in sc.spheres])
    assert np.array_equal(lo, np.array([b.lower for b in sc.boxes]) - sc.safety_margin)
    c[:] = -1.0
    r[:] = -1.0
    lo[:] = -1.0
    c2, r2 = sc.sphere_arrays(inflated=True)
    assert np.array_equal(c2, [s.center for s in sc.spheres])
    assert np.array_equal(r2, np.array([s.radius for s in sc.spheres]) + sc.safety_margin)
    lo2 = sc.box_arrays(inflated=True)[0]
    assert np.array_equal(lo2[0], np.array(sc.boxes[0].lower) - sc.safety_margin)
    back = pickle.loads(pickle.dumps(sc))
    assert "_obstacle_arrays" not in back.__dict__ and back == sc
    assert np.array_equal(back.sphere_arrays()[1], r2)
