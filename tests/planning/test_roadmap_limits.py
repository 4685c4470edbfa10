"""The roadmap within the vehicle's limits (pitch-limited motions, the conversion's waypoint
choice), its work counted, and the hybrid's rescue rounds while nothing is feasible."""

import json
import math
from pathlib import Path

import numpy as np
import pytest
from helpers import auvopt, scene_toml
from pymoo.optimize import minimize
from test_roadmap import dense_penetration

from auvopt.algorithms import Hybrid
from auvopt.experiments.runner import Budget, plan
from auvopt.planning.problem import AUVPathProblem
from auvopt.planning.roadmap import (
    RoadmapSettings,
    convert_route,
    plan_routes,
    segment_check_evals,
    segments_free,
)
from auvopt.planning.scenario import Scenario, load_scenario

CLIMB = Path(__file__).parents[1] / "data" / "hard_climb.toml"
"""A full-width wall whose only gap is shallow and off the line, a deep start, a 25 degree pitch
limit, 5 waypoints."""

OPEN = scene_toml(name="open_test", upper=(500, 500, 100), start=(10, 250, 95), goal=(300, 250, 5),
                  waypoints=5, safety_margin=1.0, max_pitch_deg=10.0)  # fmt: skip

# 90 m of depth to make good at 6 degrees needs 856 m of horizontal travel; six legs in a
# 60 m x 60 m box have at most 6 * 85 m: no path of 5 waypoints is feasible.
STEEP = scene_toml(name="steep_test", upper=(60, 60, 100), start=(10, 30, 95), goal=(50, 30, 5),
                   waypoints=5, safety_margin=1.0, max_pitch_deg=6.0)  # fmt: skip


def angles_deg(W: np.ndarray):
    """Turns and |pitch| of a polyline (degrees), computed leg by leg with math only."""
    heads, pitches = [], []
    for a, b in zip(W[:-1], W[1:], strict=True):
        dx, dy, dz = (float(v) for v in b - a)
        heads.append(math.degrees(math.atan2(dy, dx)))
        pitches.append(math.degrees(math.atan2(abs(dz), math.hypot(dx, dy))))
    turns = [
        abs((h2 - h1 + 180.0) % 360.0 - 180.0) for h1, h2 in zip(heads[:-1], heads[1:], strict=True)
    ]
    return turns, pitches


@pytest.fixture(scope="module")
def climb():
    return AUVPathProblem(load_scenario(CLIMB))


def test_pitch_limited_routes_keep_the_limit_on_every_segment(climb):
    limited = 0
    for seed in range(3):
        found = plan_routes(
            climb, RoadmapSettings(planner="rrtconnect", iterations=3000, seed=seed)
        )
        if not found.pitch_limited:
            continue
        limited += 1
        for route in found.routes:
            _, pitches = angles_deg(route)
            assert max(pitches) <= 25.0 + 1e-9
            assert dense_penetration(climb.scenario, route) <= 0.0
    assert limited >= 1  # the climb is found at the limit, not only by the unlimited fallback


def test_a_steep_line_is_replaced_by_a_route_at_the_limit():
    """Open water, the straight line at 17 degrees, the limit 10: the unlimited search keeps the
    line, the pitch-limited one must travel 510 m horizontally and keeps the limit."""
    problem = AUVPathProblem(Scenario.from_toml(OPEN, "open.toml"))
    for seed in range(2):
        line = plan_routes(problem, RoadmapSettings(seed=seed, pitch_limited=False))
        assert max(angles_deg(line.routes[0])[1]) > 10.0
        found = plan_routes(problem, RoadmapSettings(planner="rrtconnect", seed=seed))
        assert found.pitch_limited and found.routes
        for route in found.routes:
            _, pitches = angles_deg(route)
            assert max(pitches) <= 10.0 + 1e-9
            horizontal = np.hypot(*np.diff(route[:, :2], axis=0).T).sum()
            assert horizontal >= 90.0 / math.tan(math.radians(10.0)) - 1e-6


def test_segments_free_with_pitch_matches_the_angle(climb):
    rng = np.random.default_rng(4)
    A = rng.uniform([0, 0, 0], [130, 500, 100], (400, 3))  # in front of the wall
    B = rng.uniform([0, 0, 0], [130, 500, 100], (400, 3))
    plain = segments_free(climb, A, B)
    limited = segments_free(climb, A, B, pitch=True)
    for a, b, f0, f1 in zip(A, B, plain, limited, strict=True):
        _, (pitch,) = angles_deg(np.array([a, b]))
        assert f1 == (f0 and pitch <= 25.0)
    assert plain.sum() > limited.sum() > 0


def test_conversion_keeps_every_limit_on_a_route_that_allows_it(climb):
    # climbs at 20.4 degrees to 12 m (the gap's inflated roof is 15 m), turns 63 degrees (more
    # than the limit: a corner the waypoints must cut), crosses the gap level, then descends
    route = np.array([[20, 250, 95], [120, 450, 12], [185, 450, 12], [480, 250, 60]], float)
    assert segments_free(climb, route[:-1], route[1:], pitch=True).all()
    turns, _ = angles_deg(route)
    assert max(turns) > 60.0
    x, checks = convert_route(climb, route)
    W = climb.decode(x)
    turns, pitches = angles_deg(W)
    assert max(turns) <= 60.0 + 1e-9
    assert max(pitches) <= 25.0 + 1e-9
    assert dense_penetration(climb.scenario, W) <= 0.0
    assert climb.report(x).feasible
    assert checks > 0


def test_segment_checks_count_at_n_plus_one_an_evaluation(climb):
    assert segment_check_evals(climb, 0) == 0
    assert segment_check_evals(climb, 6) == 1  # n = 5: a path's 6 segments
    assert segment_check_evals(climb, 7) == 2
    found = plan_routes(climb, RoadmapSettings(seed=1))
    assert found.segment_checks > 0
    assert found.evals(climb) == segment_check_evals(climb, found.segment_checks)


def test_max_checks_caps_the_roadmap_work(climb):
    free = plan_routes(climb, RoadmapSettings(planner="rrtconnect", iterations=3000, seed=2))
    capped = plan_routes(
        climb, RoadmapSettings(planner="rrtconnect", iterations=3000, seed=2, max_checks=50)
    )
    assert capped.segment_checks < free.segment_checks


def test_the_hybrid_charges_the_roadmap(climb):
    res = minimize(climb, Hybrid(), ("n_evals", 6000), seed=3)
    data = res.algorithm.data
    assert data["roadmap_evals"] > 0
    first = res.algorithm.stages[0]
    assert first["stage"] == "roadmap" and first["evals"] == data["roadmap_evals"]
    assert res.algorithm.evaluator.n_eval <= 6000


def test_a_never_feasible_scene_spends_the_budget_and_reports_its_stages():
    problem = AUVPathProblem(Scenario.from_toml(STEEP, "steep.toml"))
    E = 12_000
    algo = Hybrid()
    res = minimize(problem, algo, ("n_evals", E), seed=1)
    assert not problem.report(res.X).feasible
    n = res.algorithm.evaluator.n_eval
    assert E - 2 * algo.polish_budget() <= n <= E  # no round fits in what is left
    stages = res.algorithm.stages
    assert sum(st["evals"] for st in stages) == n
    assert max(st["round"] for st in stages) >= 1
    assert {"roadmap", "swarm", "polish"} <= {st["stage"] for st in stages}
    assert all(st["feasible"] is False for st in stages if st["F"] is not None)
    found = res.algorithm.data["found_by"]
    assert found["stage"] in ("polish", "swarm") and found["start"] in (
        "swarm",
        "route",
        "helix",
        "switchback",
        "line",
    )


def test_a_feasible_first_round_ends_the_run(climb):
    r = plan(climb.scenario, seed=2, budget=Budget(n_evals=40_000))
    assert r.feasible
    rounds = {st["round"] for st in r.stages["stages"]}
    if r.stages["found_by"]["round"] == 0:
        assert rounds == {0}
    d = r.to_dict()
    assert d["stages"]["stages"] == json.loads(json.dumps(r.stages["stages"]))


def test_cli_summary_names_the_stages(tmp_path):
    path = tmp_path / "steep.toml"
    path.write_text(STEEP)
    r = auvopt("plan", path, "--evals", "8000", "--no-figures", "--json", tmp_path / "p.json")
    assert r.returncode == 3, r.stderr
    assert "stages (" in r.stdout and "roadmap" in r.stdout and "returned path from" in r.stdout


def test_an_ompl_peer_stays_within_an_evaluation_budget():
    from auvopt.algorithms.ompl_planner import OMPLPlanner

    problem = AUVPathProblem("narrow")
    res = minimize(
        problem, OMPLPlanner("informed-rrtstar", time_limit=0.5), ("n_evals", 300), seed=1
    )
    assert 1 < res.algorithm.evaluator.n_eval <= 300  # its checks counted, and capped
    assert res.F[0] == pytest.approx(problem.report(res.X).F)
