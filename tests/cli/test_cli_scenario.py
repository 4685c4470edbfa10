"""``auvopt scenario generate`` and ``auvopt scenario show`` in subprocesses."""

from __future__ import annotations

import math

import numpy as np
import pytest
from helpers import assert_png, auvopt

from auvopt.planning.generate import SceneOptions, generate_scene
from auvopt.planning.problem import AUVPathProblem
from auvopt.planning.scenario import load_scenario


def test_generate_writes_the_certified_scene_of_its_seed(tmp_path):
    out = tmp_path / "s.toml"
    args = ("scenario", "generate", "mix", "--seed", "9", "--difficulty", "0.7", "--out", out)
    r = auvopt(*args)
    assert r.returncode == 0, r.stderr
    assert "certified solvable by witness" in r.stdout
    expected = generate_scene(SceneOptions(kind="mix", difficulty=0.7), 9).scenario
    assert out.read_text(encoding="utf-8") == expected.to_toml()
    assert load_scenario(out) == expected
    first = out.read_bytes()
    assert auvopt(*args).returncode == 0 and out.read_bytes() == first  # reproducible


def test_generate_certified_by_ompl_and_slsqp_when_told_to_ignore_the_witness(tmp_path):
    out = tmp_path / "w.toml"
    r = auvopt("scenario", "generate", "walls", "--seed", "3", "--difficulty", "0",
               "--no-witness", "--certify-time", "1", "--out", out)  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert "certified solvable by ompl+slsqp seed" in r.stdout
    sc = load_scenario(out)
    line = np.linspace(sc.start_array, sc.goal_array, sc.n_waypoints + 2)
    p = AUVPathProblem(sc)
    assert not p.report(p.encode(line)).feasible  # the certificate had to leave the line


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--difficulty", "1.5"], "scene option difficulty = 1.5"),
        (["--size", "100", "500", "100"], "scene option size = "),
        (["--walls", "7"], "scene option walls = 7"),
        (["--obstacles", "3"], "scene option obstacles = 3: only for kinds forest, mix"),
        (["--seed", "-1"], "--seed"),
        (["--certify-time", "0"], "--certify-time"),
        (["--max-pitch", "95"], "scene option max_pitch_deg = 95.0"),
        (["--waypoints", "0"], "scene option waypoints = 0"),
    ],
)
def test_generate_bad_options_exit_2_and_write_nothing(tmp_path, extra, message):
    out = tmp_path / "bad.toml"
    r = auvopt("scenario", "generate", "walls", "--out", out, *extra)
    assert r.returncode == 2, r.stdout + r.stderr
    assert message in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert not out.exists()


def test_generate_climb_with_the_given_limits(tmp_path):
    out = tmp_path / "c.toml"
    r = auvopt("scenario", "generate", "climb", "--seed", "5", "--max-pitch", "24",
               "--waypoints", "6", "--out", out)  # fmt: skip
    assert r.returncode == 0, r.stderr
    sc = load_scenario(out)
    expected = generate_scene(SceneOptions(kind="climb", max_pitch_deg=24.0, waypoints=6), 5)
    assert sc == expected.scenario
    assert math.isclose(math.degrees(sc.max_pitch), 24.0) and sc.n_waypoints == 6
    drawn = tmp_path / "d.toml"
    assert auvopt("scenario", "generate", "climb", "--seed", "5", "--out", drawn).returncode == 0
    assert load_scenario(drawn) == generate_scene(SceneOptions(kind="climb"), 5).scenario


def test_generate_rejects_unknown_kind_and_non_toml_output(tmp_path):
    r = auvopt("scenario", "generate", "cave", "--out", tmp_path / "a.toml")
    assert r.returncode == 2 and "invalid choice: 'cave'" in r.stderr
    r = auvopt("scenario", "generate", "walls", "--out", tmp_path / "a.txt")
    assert r.returncode == 2 and "expected a .toml file" in r.stderr
    assert list(tmp_path.iterdir()) == []


def test_generate_uncertifiable_scene_exits_3_and_writes_nothing(tmp_path):
    out = tmp_path / "no.toml"
    r = auvopt("scenario", "generate", "walls", "--difficulty", "0", "--max-turn", "1",
               "--certify-time", "0.5", "--certify-runs", "1", "--max-tries", "2",
               "--out", out)  # fmt: skip
    assert r.returncode == 3, r.stdout + r.stderr
    assert "none of 2 attempts was certified solvable" in r.stderr
    assert not out.exists()


def test_show_draws_a_scene_file_and_a_shipped_scene(tmp_path):
    scene = tmp_path / "maze.toml"
    scene.write_text(generate_scene(SceneOptions(kind="maze"), 2).to_toml(), encoding="utf-8")
    r = auvopt("scenario", "show", scene, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "straight line" in r.stdout and "(blocked)" in r.stdout
    assert_png(tmp_path / "maze.png")
    r = auvopt("scenario", "show", "swall", "--out", tmp_path / "fig" / "swall.png")
    assert r.returncode == 0, r.stderr
    assert_png(tmp_path / "fig" / "swall.png")
    r = auvopt("scenario", "show", tmp_path / "missing.toml")
    assert r.returncode == 2 and "no such file" in r.stderr
