"""The command line in subprocesses (§11)."""

import json
import math
import os
import signal
import subprocess
import sys
import time
import tomllib

import numpy as np
import pytest
from helpers import assert_png, auvopt, scene_toml

from auvopt.planning.scenario import shipped_scenarios

PLAN_KEYS = {
    "scenario", "scenario_toml", "algorithm", "seed", "waypoints", "fitness", "length",
    "feasible", "history", "history_evals", "time_s", "auvopt_version", "pymoo_version",
    "casadi_version", "params", "created", "schema",
}  # fmt: skip


def independent_check(toml_text: str, W: np.ndarray, step: float = 0.05):
    """Dense sampling of the polyline against the scenario file parsed on its own: returns
    (deepest penetration into an inflated obstacle (m, <= 0 means none), in bounds, max turn,
    max |pitch|) — nothing from auvopt's geometry code is used."""
    d = tomllib.loads(toml_text)
    m = d["mission"].get("safety_margin", 0.0)
    lo, hi = np.array(d["space"]["lower"]), np.array(d["space"]["upper"])
    pts = []
    for a, b in zip(W[:-1], W[1:], strict=True):
        k = max(2, int(np.linalg.norm(b - a) / step) + 1)
        pts.append(a + np.linspace(0, 1, k)[:, None] * (b - a))
    P = np.concatenate(pts)
    depth = -np.inf
    for ob in d.get("obstacles", []):
        if ob["type"] == "sphere":
            pen = ob["radius"] + m - np.linalg.norm(P - np.array(ob["center"]), axis=1)
        else:
            blo, bhi = np.array(ob["lower"]) - m, np.array(ob["upper"]) + m
            pen = np.minimum(P - blo, bhi - P).min(axis=1)
        depth = max(depth, pen.max())
    inside = bool(np.all((P >= lo - 1e-9) & (P <= hi + 1e-9)))
    S = np.diff(W, axis=0)
    heading = np.degrees(np.arctan2(S[:, 1], S[:, 0]))
    turns = np.abs((np.diff(heading) + 180) % 360 - 180)
    pitch = np.degrees(np.arctan2(-S[:, 2], np.hypot(S[:, 0], S[:, 1])))
    return depth, inside, turns.max(), np.abs(pitch).max(), d["mission"]


def test_version_and_help():
    r = auvopt("--version")
    assert r.returncode == 0 and r.stdout.startswith("auvopt ")
    r = auvopt("--help")
    assert r.returncode == 0 and "plan" in r.stdout and "compare" in r.stdout


def test_names_are_the_registry_s():
    from auvopt.experiments import names, registry

    assert names.ALGORITHM_NAMES == tuple(registry.ALGORITHMS)
    assert set(names.COMPARE_ALGORITHMS) <= set(registry.ALGORITHMS)
    assert names.DEFAULT_ALGORITHM in registry.ALGORITHMS


def test_track_does_not_import_the_planners():
    """``auvopt track``'s parser and command modules leave pymoo, OMPL and the registry out."""
    code = (
        "import sys\n"
        "from auvopt.cli import build_parser\n"
        "args = build_parser().parse_args(['track', 'plan.json'])\n"
        "assert args.func.__name__ == 'cmd_track'\n"
        "from auvopt.experiments import figures, output, trajectory\n"
        "import auvopt.sim\n"
        "heavy = ('pymoo', 'ompl', 'auvopt.experiments.registry', 'auvopt.algorithms',\n"
        "         'distributed')\n"
        "print(sorted(m for m in heavy if m in sys.modules))\n"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "[]"
    r = auvopt("plan", "--help")
    assert r.returncode == 0 and "ompl-bitstar" in r.stdout and "mopso" in r.stdout


@pytest.fixture(scope="module")
def planned(tmp_path_factory):
    out = tmp_path_factory.mktemp("plan")
    r = auvopt("plan", "space1", "--algorithm", "improved-spso", "--evals", "4000", "--out", out)
    return out, r


def test_plan_writes_json_and_figures(planned):
    out, r = planned
    data = json.loads((out / "plan.json").read_text())
    assert PLAN_KEYS <= set(data)
    assert r.returncode == (0 if data["feasible"] else 3), r.stderr
    assert data["scenario"] == "space1" and data["algorithm"] == "improved-spso"
    assert data["seed"] == 1 and data["params"]["pop_size"] == 40
    W = np.array(data["waypoints"])
    assert W.shape == (7, 3) and W[0].tolist() == [20, 20, 50] and W[-1].tolist() == [480, 480, 50]
    h = np.array(data["history"])
    assert np.all(np.diff(h) <= 0) and math.isclose(h[-1], data["fitness"])
    assert data["history_evals"][-1] == 4000 and len(h) == len(data["history_evals"])
    assert "fitness" in r.stdout and str(out / "plan.json") in r.stdout
    for name in ("plan_path.png", "plan_convergence.png"):
        assert_png(out / name)


def test_plan_same_seed_same_path(tmp_path, planned):
    out, _ = planned
    r = auvopt("plan", "space1", "--algorithm", "improved-spso", "--evals", "4000",
               "--out", tmp_path, "--json", tmp_path / "again.json")  # fmt: skip
    assert r.returncode in (0, 3)
    a = json.loads((out / "plan.json").read_text())
    b = json.loads((tmp_path / "again.json").read_text())
    assert a["waypoints"] == b["waypoints"] and a["fitness"] == b["fitness"]


def test_track_a_plan(planned, tmp_path):
    out, _ = planned
    r = auvopt("track", out / "plan.json", "--out", tmp_path)
    rep = json.loads((tmp_path / "track.json").read_text())
    assert r.returncode == (0 if rep["verified"] else 3), r.stderr
    for key in ("reached_goal", "verified", "cross_track_rms", "cross_track_max", "vertical_rms",
                "vertical_max", "min_clearance", "control_effort", "time_to_goal"):  # fmt: skip
        assert key in rep
    assert "verified" in r.stdout
    pngs = sorted(tmp_path.glob("track_*.png"))
    assert len(pngs) >= 3
    for p in pngs:
        assert_png(p)


def test_compare_small(tmp_path):
    r = auvopt("compare", "space1", "--runs", "2", "--algorithms", "improved-spso,de",
               "--evals", "1000", "--out", tmp_path)  # fmt: skip
    assert r.returncode in (0, 3), r.stderr
    table = (tmp_path / "table.md").read_text()
    assert "improved-spso" in table and "| de |" in table and "Fisher p (Holm)" in table
    assert "Comparisons with improved-spso" in table
    csv_lines = (tmp_path / "table.csv").read_text().splitlines()
    assert csv_lines[0].startswith("algorithm,runs,feasible_runs") and len(csv_lines) == 3
    rows = {r["algorithm"]: r for r in json.loads((tmp_path / "runs.json").read_text())["summary"]}
    assert rows["de"]["max_evals"] <= 1000 and rows["improved-spso"]["max_evals"] <= 1000
    runs = json.loads((tmp_path / "runs.json").read_text())
    assert [r["seed"] for r in runs["runs"]["de"]] == [1, 2]
    assert "post-hoc polish: mean F" in table
    for raw, pol in zip(runs["runs"]["de"], runs["polished"]["de"], strict=True):
        assert pol["F"] <= raw["fitness"]  # the polish never returns a worse path
    for name in ("convergence.png", "best_paths.png"):
        assert_png(tmp_path / name)
    assert table.splitlines()[0] in r.stdout


BAD_SCENARIO = scene_toml(name="bad", upper=(10, 10, 10), start=(1, 1, 1), goal=(9, 9, 9),
                          waypoints=2, colour="red")  # fmt: skip


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (("plan", "no_such_scenario"), "no_such_scenario"),
        (("plan", "missing/file.toml"), "missing/file.toml"),
        (("plan", "{bad}"), "mission.colour"),
        (("plan", "space1", "--algorithm", "simulated-annealing"), "simulated-annealing"),
        (("plan", "space1", "--evals", "0"), "--evals"),
        (("plan", "space1", "--evals", "many"), "many"),
        (("plan", "space1", "--evals", "10", "--gens", "10"), "--gens"),
        (("plan", "space1", "--seed", "-3"), "-3"),
        (("track", "no/plan.json"), "no/plan.json"),
        (("track", "{notjson}"), "not a JSON"),
        (("compare", "space1", "--algorithms", "de,foo"), "foo"),
        (("compare", "space1", "--runs", "0"), "--runs"),
        (("frobnicate",), "frobnicate"),
    ],
)
def test_bad_input_exit_2_one_line(tmp_path, args, needle):
    bad = tmp_path / "bad.toml"
    bad.write_text(BAD_SCENARIO)
    notjson = tmp_path / "plan.json"
    notjson.write_text("{ not json")
    args = [str(a).replace("{bad}", str(bad)).replace("{notjson}", str(notjson)) for a in args]
    r = auvopt(*args, "--out" if args[0] != "frobnicate" else "--x", tmp_path / "o", cwd=tmp_path)
    assert r.returncode == 2, (r.returncode, r.stderr)
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    assert "Traceback" not in r.stderr and needle in lines[0]
    assert not (tmp_path / "o").exists() or not any((tmp_path / "o").iterdir())


def test_interrupted_run_leaves_no_partial_output(tmp_path):
    out = tmp_path / "cmp"
    env = {**os.environ, "MPLBACKEND": "Agg"}
    proc = subprocess.Popen(
        [sys.executable, "-m", "auvopt", "compare", "space1", "--runs", "8", "--out", str(out)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
    )  # fmt: skip
    time.sleep(6)
    assert proc.poll() is None, "the comparison ended too soon to be interrupted"
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 1 and "interrupted" in err
    assert not out.exists() or list(out.rglob("*")) == []


@pytest.mark.parametrize("name", shipped_scenarios())
def test_default_planner_path_passes_independent_check_and_tracking(tmp_path, name):
    r = auvopt("plan", name, "--out", tmp_path)
    data = json.loads((tmp_path / "plan.json").read_text())
    assert data["algorithm"] == "hybrid"
    depth, inside, turn, pitch, mission = independent_check(
        data["scenario_toml"], np.array(data["waypoints"])
    )
    assert r.returncode == 0 and data["feasible"], r.stdout + r.stderr
    assert depth <= 1e-6, f"path enters an inflated obstacle by {depth} m"
    assert inside
    assert turn <= mission.get("max_turn_deg", 60) + 1e-6
    assert pitch <= mission.get("max_pitch_deg", 30) + 1e-6
    # and the vehicle flies it: goal reached, every margin kept, inside the space (§9); in a
    # current with the integral LOS guidance (the paper's lookahead law keeps a standing offset)
    current = "current" in tomllib.loads(data["scenario_toml"])
    t = auvopt("track", tmp_path / "plan.json", *(["--guidance", "ilos"] if current else []))
    assert t.returncode == 0, t.stdout + t.stderr
    assert json.loads((tmp_path / "track.json").read_text())["verified"]


def _dense_travel_time(toml_text: str, W: np.ndarray, speed: float = 1.5, n: int = 4000) -> float:
    """Travel time (s) of the polyline through the file's layered current, from the file parsed
    on its own: the current linear in depth between the layers, the ground speed along each leg
    ``v·d + √(U² − |v⊥|²)`` (holding U through the water, crabbing against the cross current),
    integrated with the midpoint rule over ``n`` pieces per leg."""
    layers = tomllib.loads(toml_text)["current"]["layers"]
    depth = np.array([lay["depth"] for lay in layers])
    vel = np.array([lay["velocity"] for lay in layers])
    total = 0.0
    for a, b in zip(W[:-1], W[1:], strict=True):
        L = np.linalg.norm(b - a)
        d = (b - a) / L
        p = a + ((np.arange(n) + 0.5) / n)[:, None] * (b - a)
        v = np.stack([np.interp(p[:, 2], depth, vel[:, k]) for k in range(3)], axis=1)
        along = v @ d
        g = along + np.sqrt(speed**2 - (np.sum(v * v, axis=1) - along**2))
        total += float(np.sum(L / n / g))
    return total


def test_plan_objective_time_is_recorded_and_scored_by_travel_time(tmp_path):
    """``--objective time``: F1 is the travel time in the scene's current over the still-water
    time of the straight line; the JSON records the objective (and ``length`` by default)."""
    r = auvopt("plan", "space1_current", "--objective", "time", "--evals", "3000",
               "--out", tmp_path, "--no-figures")  # fmt: skip
    data = json.loads((tmp_path / "plan.json").read_text())
    assert r.returncode == 0, r.stderr
    assert data["objective"] == "time" and data["feasible"]
    W = np.array(data["waypoints"])
    T = _dense_travel_time(data["scenario_toml"], W)
    assert data["report"]["time"] == pytest.approx(T, rel=1e-4)
    L_SE = np.linalg.norm(W[-1] - W[0])
    assert data["report"]["F1"] == pytest.approx(T * 1.5 / L_SE, rel=1e-4)
    assert data["report"]["F1"] != pytest.approx(data["length"] / L_SE, rel=1e-3)
    assert f"travel time {T:.1f} s" in r.stdout
    r = auvopt("plan", "space1_current", "--evals", "400", "--out", tmp_path, "--no-figures",
               "--json", tmp_path / "length.json")  # fmt: skip
    data = json.loads((tmp_path / "length.json").read_text())
    assert data["objective"] == "length"
    assert data["report"]["F1"] == pytest.approx(data["length"] / L_SE, rel=1e-12)
    r = auvopt("plan", "space1", "--objective", "speed", "--out", tmp_path)
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1
    assert "--objective" in r.stderr and "speed" in r.stderr
