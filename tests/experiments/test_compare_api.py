"""The scriptable comparison API: paper settings by name, ablation rows, --param,
--waypoints and the public names."""

import json
import subprocess
import sys

import numpy as np
import pytest

import auvopt
from auvopt.algorithms.improved_spso import SPEC_DEFAULTS
from auvopt.cli import parse_params
from auvopt.experiments.registry import (
    ABLATIONS,
    ALGORITHMS,
    COMPARE_ALGORITHMS,
    DEFAULTS,
    UnknownAlgorithmError,
    make_algorithm,
)


def test_paper_settings_by_name():
    a = make_algorithm("improved-spso-paper")
    for key, value in SPEC_DEFAULTS.items():
        assert getattr(a.params, key) == value
    # §5 by value, independently of SPEC_DEFAULTS
    assert (a.params.w0, a.params.w_max, a.params.w_min) == (0.6, 0.9, 0.4)
    assert (a.params.c1_max, a.params.c1_min, a.params.c2_min, a.params.c2_max) == (
        1.6, 0.8, 0.8, 1.6)  # fmt: skip
    assert a.params.k_max == 10
    assert make_algorithm("improved-spso-paper", k_max=4).params.k_max == 4
    with pytest.raises(UnknownAlgorithmError, match="k_mx"):
        make_algorithm("improved-spso-paper", k_mx=4)
    pso, spso = make_algorithm("pso").params, make_algorithm("spso2011").params
    assert (pso.w_start, pso.w_end, pso.c1, pso.c2, pso.max_velocity_rate) == (0.9, 0.4, 2, 2, 0.2)
    assert spso.w == pytest.approx(1 / (2 * np.log(2))) and spso.c == pytest.approx(0.5 + np.log(2))


def test_every_planner_states_its_defaults_and_ablations_are_rows():
    assert set(DEFAULTS) == set(ALGORITHMS)
    assert set(ABLATIONS.values()) <= set(COMPARE_ALGORITHMS)
    assert ABLATIONS["swarm+polish"] == "hybrid" and ABLATIONS["swarm only"] == "improved-spso"


def test_line_polish_ablation_uses_no_swarm_and_stays_in_budget():
    r = auvopt.plan("space1", "line-polish", budget=auvopt.Budget(12000), seed=5)
    other = auvopt.plan("space1", "line-polish", budget=auvopt.Budget(12000), seed=6)
    assert r.history_evals[-1] <= 12000
    np.testing.assert_array_equal(r.x, other.x)  # deterministic: no random numbers at all
    assert r.feasible


def test_n_waypoints_overrides_the_scenario():
    p = auvopt.AUVPathProblem("space1", n_waypoints=4)
    assert p.n_var == 12 and p.scenario.n_waypoints == 4
    assert auvopt.Scenario.from_toml(p.scenario.to_toml()).n_waypoints == 4
    for bad in (0, 2.5, True):
        with pytest.raises(ValueError, match="n_waypoints"):
            auvopt.AUVPathProblem("space1", n_waypoints=bad)
    r = auvopt.plan("space1", "pso", budget=auvopt.Budget(400), n_waypoints=3)
    assert r.waypoints.shape == (5, 3) and "waypoints = 3" in r.to_dict()["scenario_toml"]


def test_param_items():
    assert parse_params(["w_start=0.8", "mutation=false", "topology=ring"], ["pso"]) == {
        "pso": {"w_start": 0.8, "mutation": False, "topology": "ring"}
    }
    assert parse_params(["de:CR=0.5", "pop_size=20"], ["de", "ga"]) == {
        "de": {"CR": 0.5, "pop_size": 20},
        "ga": {"pop_size": 20},
    }
    for bad in ("w", "=3", "cmaes:sigma=1"):
        with pytest.raises(ValueError, match="--param"):
            parse_params([bad], ["pso"])


def _cli(*args):
    return subprocess.run(
        [sys.executable, "-m", "auvopt", *map(str, args)], capture_output=True, text=True
    )


def test_cli_param_and_waypoints(tmp_path):
    r = _cli("plan", "space1", "--algorithm", "pso", "--param", "w_start=0.8", "--waypoints", 3,
             "--evals", 400, "--out", tmp_path)  # fmt: skip
    assert r.returncode in (0, 3), r.stderr
    data = json.loads((tmp_path / "plan.json").read_text())
    assert data["params"]["w_start"] == 0.8 and len(data["waypoints"]) == 5
    bad = _cli("plan", "space1", "--algorithm", "pso", "--param", "w_strt=0.8", "--out", tmp_path)
    assert bad.returncode == 2 and "w_strt" in bad.stderr and len(bad.stderr.splitlines()) == 1
    bad = _cli("plan", "space1", "--algorithm", "pso", "--param", "c1=-1", "--out", tmp_path)
    assert bad.returncode == 2 and "c1" in bad.stderr and "Traceback" not in bad.stderr


def test_public_names_are_the_experiment_functions():
    from auvopt.experiments import plan_figures, runner, study

    assert auvopt.compare is runner.compare and auvopt.study is study.study
    assert auvopt.paths_figure is plan_figures.paths_figure
    for name in auvopt.__all__:
        assert getattr(auvopt, name) is not None


def test_one_clearance_vocabulary():
    from auvopt.benchmarks.best_known import best_known

    p = auvopt.AUVPathProblem("space1")
    W = np.array(best_known("space1")["waypoints"])
    rep = p.report(W[1:-1].ravel())
    d = rep.to_dict()
    assert d["planned_clearance_inflated_m"] == d["clearance"] == rep.planned_clearance_inflated
    assert rep.clearance == pytest.approx(p.clearances(W[1:-1].ravel()[None])[0])
    track = auvopt.simulate(W, p.scenario)
    s = track.summary()
    assert s["flown_clearance_raw_m"] == s["min_clearance"] == track.flown_clearance_raw
    # flown against the raw obstacles, planned against the inflated ones: the raw distance is
    # larger by up to the safety margin, minus the tracking error
    margin = p.scenario.safety_margin
    assert track.min_clearance > rep.clearance + margin - track.cross_track_max - track.vertical_max
