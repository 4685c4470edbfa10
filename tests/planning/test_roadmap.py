"""The OMPL roadmap stage, RoadmapSampling, the corridor encoding and the OMPL peers."""

import numpy as np
import pytest
from helpers import auvopt, box, scene_toml
from hypothesis import given, settings
from hypothesis import strategies as st
from pymoo.core.population import Population
from pymoo.optimize import minimize

from auvopt.algorithms import SPSO2011, Hybrid, ImprovedSPSO
from auvopt.algorithms.ompl_planner import OMPLPlanner
from auvopt.planning.problem import AUVPathProblem
from auvopt.planning.roadmap import RoadmapSettings, find_routes, route_to_x, segments_free
from auvopt.planning.sampling import RoadmapSampling
from auvopt.planning.scenario import Scenario

WALL = scene_toml(name="wall_test", upper=(500, 500, 100), start=(20, 250, 50), goal=(480, 250, 50),
                  waypoints=5, safety_margin=5.0,
                  obstacles=[box((240, 0, 0), (260, 380, 100)),
                             box((240, 430, 0), (260, 500, 100))])  # fmt: skip

SEALED = scene_toml(name="sealed", upper=(300, 300, 100), start=(20, 150, 50), goal=(250, 150, 50),
                    waypoints=4, safety_margin=2.0,
                    obstacles=[box((140, 0, 0), (160, 300, 100))])  # fmt: skip


def dense_penetration(scenario: Scenario, W: np.ndarray, step=0.05) -> float:
    """Deepest penetration (m) of a densely sampled polyline into an inflated obstacle,
    computed from the scenario's obstacle list (no auvopt geometry); <= 0 means none."""
    m = scenario.safety_margin
    pts = [a + np.linspace(0, 1, max(2, int(np.linalg.norm(b - a) / step)))[:, None] * (b - a)
           for a, b in zip(W[:-1], W[1:], strict=True)]  # fmt: skip
    P = np.concatenate(pts)
    depth = -np.inf
    for ob in scenario.spheres:
        pen = ob.radius + m - np.linalg.norm(P - np.array(ob.center), axis=1)
        depth = max(depth, float(pen.max()))
    for ob in scenario.boxes:
        lo, hi = np.array(ob.lower) - m, np.array(ob.upper) + m
        depth = max(depth, float(np.minimum(P - lo, hi - P).min(axis=1).max()))
    return depth


@pytest.fixture(scope="module")
def wall():
    return AUVPathProblem(Scenario.from_toml(WALL, "wall.toml"))


@pytest.mark.parametrize("name", ["space1", "space2", "forest"])
def test_routes_are_collision_free_by_dense_sampling(name):
    problem = AUVPathProblem(name)
    routes = find_routes(problem, RoadmapSettings(seed=3))
    assert len(routes) >= 2
    for r in routes:
        assert np.allclose(r[0], problem.start) and np.allclose(r[-1], problem.goal)
        assert dense_penetration(problem.scenario, r) < 1e-6
    lengths = [np.sum(np.linalg.norm(np.diff(r, axis=0), axis=1)) for r in routes]
    assert lengths == sorted(lengths)


def test_routes_take_distinct_passages(wall):
    settings = RoadmapSettings(seed=1, routes=3, planner="rrtconnect", iterations=4000)
    routes = find_routes(wall, settings)
    assert len(routes) >= 2
    # the passage of each route is where it crosses the wall (x = 250): distinct points
    cross = []
    for r in routes:
        i = int(np.flatnonzero(r[:-1, 0] < 250)[-1])
        t = (250 - r[i, 0]) / (r[i + 1, 0] - r[i, 0])
        cross.append(r[i] + t * (r[i + 1] - r[i]))
    d = [np.linalg.norm(a - b) for k, a in enumerate(cross) for b in cross[k + 1 :]]
    assert min(d) > 10.0


def test_conversion_keeps_routes_collision_free(wall):
    for seed in range(3):
        for r in find_routes(wall, RoadmapSettings(seed=seed)):
            W = wall.decode(route_to_x(wall, r))
            assert W.shape == (wall.n_waypoints + 2, 3)
            assert dense_penetration(wall.scenario, W) < 1e-6
            assert wall.report(wall.encode(W)).V_O == 0.0


def test_segments_free_matches_dense_sampling(wall):
    rng = np.random.default_rng(0)
    lo, hi = wall.scenario.lower_array, wall.scenario.upper_array
    A, B = rng.uniform(lo, hi, (300, 3)), rng.uniform(lo, hi, (300, 3))
    free = segments_free(wall, A, B)
    dense = np.array(
        [dense_penetration(wall.scenario, np.array([a, b]), 0.5) for a, b in zip(A, B, strict=True)]
    )
    # dense sampling can miss a graze of less than the step; disagreements only there
    assert np.all(free[dense > 0.5] == False)  # noqa: E712
    assert np.all(free[dense < -0.5])


@pytest.mark.parametrize(
    "scene, broadphase", [("survey", "auto"), ("space1", "auto"), ("forest", "grid")]
)
def test_the_motion_callback_answers_as_segments_free(scene, broadphase):
    """OMPL's per-motion check (one segment at a time, blocking spheres merged into the
    scene's) gives segments_free's answer on segments that cross obstacles, the seabed, the
    blockers and the space's faces."""
    from auvopt.planning.roadmap import MotionCheck

    problem = AUVPathProblem(scene, broadphase=broadphase)
    rng = np.random.default_rng(3)
    lo, hi = problem.scenario.lower_array, problem.scenario.upper_array
    pad = 0.05 * (hi - lo)
    A, B = rng.uniform(lo - pad, hi + pad, (400, 3)), rng.uniform(lo - pad, hi + pad, (400, 3))
    B[:100] = A[:100] + rng.normal(0.0, 0.02 * problem.L_SE, (100, 3))  # short motions
    extra = (rng.uniform(lo, hi, (3, 3)), np.full(3, 0.1 * problem.L_SE))
    for blockers in (None, extra):
        check = MotionCheck(problem, blockers)
        got = np.array([check(tuple(a), tuple(b)) for a, b in zip(A, B, strict=True)])
        want = segments_free(problem, A, B, blockers)
        assert np.array_equal(got, want)
        assert 0 < want.sum() < len(want)  # both answers occur


def test_sealed_goal_gives_no_route_within_bounded_time():
    problem = AUVPathProblem(Scenario.from_toml(SEALED, "sealed.toml"))
    assert find_routes(problem, RoadmapSettings(time_limit=0.5)) == []


def test_sampling_is_reproducible_and_starts_on_routes(wall):
    def run(seed):
        return minimize(wall, ImprovedSPSO(sampling=RoadmapSampling()), ("n_gen", 3), seed=seed)

    a, b, c = run(5), run(5), run(6)
    assert np.array_equal(a.X, b.X) and a.F[0] == b.F[0]
    assert not np.array_equal(a.X, c.X)
    s = RoadmapSampling(fraction=0.25)
    X = s.do(wall, 40, random_state=np.random.default_rng(2)).get("X")
    assert X.shape == (40, wall.n_var)
    assert np.all(X >= wall.xl) and np.all(X <= wall.xu)
    routes = [route_to_x(wall, r) for r in s.last_routes]
    assert any(np.allclose(X[i], routes[0]) for i in range(10))
    assert wall.terms(X[:10])["V_O"].max() < wall.terms(X[10:])["V_O"].min() + 1e-12


def test_swarms_take_sampling_like_pymoo():
    problem = AUVPathProblem("space1")
    rng = np.random.default_rng(0)
    X0 = problem.xl + rng.random((10, problem.n_var)) * (problem.xu - problem.xl)
    for sampling in (X0, Population.new(X=X0)):
        algo = SPSO2011(pop_size=10, sampling=sampling)
        algo.setup(problem, termination=("n_gen", 1), seed=1)
        pop = algo.ask()
        assert np.allclose(pop.get("X"), X0)
    with pytest.raises(ValueError, match="shape"):
        minimize(problem, SPSO2011(pop_size=12, sampling=X0), ("n_gen", 2), seed=1)
    with pytest.raises(ValueError, match="sampling"):
        SPSO2011(sampling="random")


@given(st.integers(0, 2**31 - 1))
@settings(max_examples=30, deadline=None)
def test_corridor_round_trip(seed):
    problem = AUVPathProblem("space2", encoding="corridor")
    rng = np.random.default_rng(seed)
    x = problem.xl + rng.random(problem.n_var) * (problem.xu - problem.xl)
    W = problem.decode(x)
    lo, hi = problem.scenario.lower_array, problem.scenario.upper_array
    assert np.all(W >= lo - 1e-9) and np.all(W <= hi + 1e-9)
    clipped = np.any((W[1:-1, :2] <= lo[:2] + 1e-9) | (W[1:-1, :2] >= hi[:2] - 1e-9))
    x2 = problem.encode(W)
    assert np.all(x2 >= problem.xl) and np.all(x2 <= problem.xu)
    if not clipped:  # the map is linear per station: an exact inverse
        assert np.allclose(x2, x, atol=1e-9)
        assert np.allclose(problem.decode(x2), W, atol=1e-9)


def test_corridor_stations_follow_the_reference():
    problem = AUVPathProblem("narrow", encoding="corridor", reference="roadmap")
    ref = problem.encoding.reference
    mid = 0.5 * (problem.xl + problem.xu)
    mid[2::3] = problem.encoding.origin[:, 2]  # zero offsets, the stations' own depth
    W = problem.decode(mid)
    # zero offsets put every waypoint on the reference route
    seg = np.diff(ref, axis=0)
    for p in W[1:-1]:
        t = np.einsum("ij,ij->i", p - ref[:-1], seg) / np.einsum("ij,ij->i", seg, seg)
        t = np.clip(t, 0, 1)
        assert np.min(np.linalg.norm(ref[:-1] + t[:, None] * seg - p, axis=1)) < 1e-6
    with pytest.raises(ValueError, match="encoding"):
        AUVPathProblem("space1", encoding="polar")
    with pytest.raises(ValueError, match="corridor"):
        AUVPathProblem("space1", reference="roadmap")


def test_hybrid_finds_the_gap_and_ompl_peer_is_judged_exactly(wall):
    res = minimize(wall, Hybrid(), ("n_evals", 3000), seed=2)
    rep = wall.report(res.X)
    assert rep.feasible and dense_penetration(wall.scenario, wall.decode(res.X)) < 1e-6
    assert len(res.algorithm.routes) >= 1
    off = minimize(wall, Hybrid(roadmap=False), ("n_evals", 3000), seed=2)
    assert off.algorithm.routes == []
    peer = minimize(wall, OMPLPlanner("rrtconnect", time_limit=0.5), seed=1)
    assert peer.algorithm.evaluator.n_eval > 1  # one evaluation plus the counted segment checks
    assert peer.F[0] == pytest.approx(wall.report(peer.X).F)


def test_cli_sealed_goal_is_exit_3_with_one_line(tmp_path):
    path = tmp_path / "sealed.toml"
    path.write_text(SEALED)
    r = auvopt("plan", path, "--evals", "2000", "--out", tmp_path / "out", timeout=120)
    assert r.returncode == 3, r.stderr
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "no feasible path" in lines[0]
