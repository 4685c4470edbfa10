"""Generated scenes and the shipped wall / swall scenes."""

from __future__ import annotations

import math

import numpy as np
import pytest
from helpers import polyline_angles
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from auvopt.planning.generate import (
    CLIMB_PITCH_DEG,
    CLIMB_WAYPOINTS,
    KINDS,
    SceneOptionError,
    SceneOptions,
    generate_scene,
)
from auvopt.planning.problem import AUVPathProblem
from auvopt.planning.scenario import Scenario, load_scenario

options_st = st.builds(
    SceneOptions,
    kind=st.sampled_from([k for k in KINDS if k != "climb"]),
    size=st.tuples(st.floats(300, 900), st.floats(250, 800), st.floats(40, 150)),  # fmt: skip
    difficulty=st.floats(0, 1),
)
# a climb needs a space long for its depth and not too wide for it (SceneOptions says so)
climb_st = st.builds(
    lambda L, d, w, difficulty: SceneOptions(
        kind="climb", size=(L, w * d, d), difficulty=difficulty
    ),
    L=st.floats(560, 900),
    d=st.floats(80, 100),
    w=st.floats(3, 5),
    difficulty=st.floats(0, 1),
)
options_st = st.one_of(options_st, climb_st)
seed_st = st.integers(0, 2**32 - 1)


def _inside_depth(scenario: Scenario, points: np.ndarray) -> np.ndarray:
    """How deep each point lies inside the union of inflated obstacles (m; <= 0 outside),
    computed here from the obstacle list, independently of the planning kernels."""
    m = scenario.safety_margin
    depth = np.full(len(points), -np.inf)
    for s in scenario.spheres:
        depth = np.maximum(depth, s.radius + m - np.linalg.norm(points - s.center, axis=1))
    for b in scenario.boxes:
        lo, hi = np.array(b.lower) - m, np.array(b.upper) + m
        depth = np.maximum(depth, np.min(np.minimum(points - lo, hi - points), axis=1))
    return depth


def _dense(P: np.ndarray, step: float = 0.25) -> np.ndarray:
    """Points every ``step`` metres along the polyline ``P`` (its corners included)."""
    out = [P[:1]]
    for a, b in zip(P[:-1], P[1:], strict=True):
        k = max(2, math.ceil(np.linalg.norm(b - a) / step) + 1)
        out.append(a + np.linspace(0, 1, k)[1:, None] * (b - a))
    return np.concatenate(out)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(options=options_st, seed=seed_st)
def test_every_generated_scene_loads_and_is_reproducible(options, seed, tmp_path_factory):
    g = generate_scene(options, seed)
    text = g.to_toml()
    assert Scenario.from_toml(text) == g.scenario
    path = tmp_path_factory.mktemp("scene") / "scene.toml"
    path.write_text(text, encoding="utf-8")
    assert load_scenario(path) == g.scenario
    again = generate_scene(options, seed)
    assert again.to_toml() == text
    assert (again.witness is None) == (g.witness is None)
    if g.witness is not None:
        np.testing.assert_array_equal(again.witness, g.witness)
    other = generate_scene(options, seed, attempt=1)
    assert other.to_toml() != text
    sc = g.scenario
    if options.n_waypoints is None:  # a climb's n is drawn from the seed
        assert options.kind == "climb" and sc.n_waypoints in CLIMB_WAYPOINTS
    else:
        assert sc.n_waypoints == options.n_waypoints
    assert sc.upper == options.size and sc.lower == (0.0, 0.0, 0.0)


@settings(max_examples=60, deadline=None)
@given(options=options_st, seed=seed_st)
def test_start_and_goal_are_free_and_inside(options, seed):
    sc = generate_scene(options, seed).scenario
    ends = np.array([sc.start, sc.goal])
    assert np.all(_inside_depth(sc, ends) < 0)
    assert np.all((ends >= sc.lower_array) & (ends <= sc.upper_array))


@settings(max_examples=40, deadline=None)
@given(
    kind=st.sampled_from(["walls", "maze", "mix"]),
    size=st.tuples(st.floats(300, 900), st.floats(250, 800), st.floats(40, 150)),
    difficulty=st.floats(0, 1),
    seed=seed_st,
)
def test_gated_scenes_block_the_line_and_their_witness_is_feasible(kind, size, difficulty, seed):
    g = generate_scene(SceneOptions(kind=kind, size=size, difficulty=difficulty), seed)
    sc = g.scenario
    line = np.array([sc.start, sc.goal])
    assert _inside_depth(sc, _dense(line)).max() > 0, "the straight line must be blocked"
    W = g.witness
    assert W.shape == (sc.n_waypoints + 2, 3)
    np.testing.assert_array_equal(W[0], sc.start)
    np.testing.assert_array_equal(W[-1], sc.goal)
    assert _inside_depth(sc, _dense(W)).max() < 0
    assert np.all((W >= sc.lower_array) & (W <= sc.upper_array))
    turn, pitch = polyline_angles(W)
    assert turn <= 60 and pitch <= 30
    problem = AUVPathProblem(sc)
    assert problem.report(problem.encode(W)).feasible


def _cross_section_free(sc: Scenario, x: float, k: int = 241):
    """Points ``(y, z)`` of a k x k grid over the cross-section at ``x`` outside every box (no
    margin), and the free mask, from the obstacle list alone."""
    y, z = np.meshgrid(np.linspace(0, sc.upper[1], k), np.linspace(0, sc.upper[2], k))
    P = np.column_stack([np.full(y.size, x), y.ravel(), z.ravel()])
    blocked = np.zeros(len(P), bool)
    for b in sc.boxes:
        blocked |= np.all((P >= np.array(b.lower)) & (P <= np.array(b.upper)), axis=1)
    return P[:, 1:], ~blocked


@settings(max_examples=40, deadline=None)
@given(options=climb_st, seed=seed_st)
def test_climb_is_one_full_width_wall_with_a_door_at_a_depth_extreme_off_the_line(options, seed):
    g = generate_scene(options, seed)
    sc = g.scenario
    L, W, D = sc.upper
    m = sc.safety_margin
    assert not sc.spheres
    x0s, x1s = {b.lower[0] for b in sc.boxes}, {b.upper[0] for b in sc.boxes}
    assert len(x0s) == len(x1s) == 1, "one wall"
    (x0,), (x1,) = x0s, x1s
    assert sc.start[0] < x0 < x1 < sc.goal[0]
    yz, free = _cross_section_free(sc, (x0 + x1) / 2)
    assert free.any()
    lo, hi = yz[free].min(axis=0), yz[free].max(axis=0)
    in_box = np.all((yz >= lo) & (yz <= hi), axis=1)
    # the free points are exactly one rectangle: the wall spans the rest of the width and depth
    assert np.array_equal(free, in_box)
    (y0, z0), (y1, z1) = lo, hi
    assert y1 - y0 < 0.3 * W and z1 - z0 < 0.31 * D
    # the door lies off the straight line, which the wall blocks
    yc = (y0 + y1) / 2
    assert abs(yc - (sc.start[1] + sc.goal[1]) / 2) > (y1 - y0) / 2 + m
    line = np.array([sc.start, sc.goal])
    assert _inside_depth(sc, _dense(line)).max() > 0
    # shallow door with a deep start, or deep door with a shallow start
    if z0 < D / 2:
        assert z1 <= 0.37 * D and sc.start[2] >= 0.87 * D
    else:
        assert z0 >= 0.63 * D and sc.start[2] <= 0.13 * D
    pitch_deg = math.degrees(sc.max_pitch)
    assert CLIMB_PITCH_DEG[0] <= pitch_deg <= CLIMB_PITCH_DEG[1]
    assert sc.n_waypoints in CLIMB_WAYPOINTS
    # the witness climbs within the limits through the door
    turn, pitch = polyline_angles(g.witness)
    assert turn <= math.degrees(sc.max_turn) and pitch <= pitch_deg
    assert _inside_depth(sc, _dense(g.witness)).max() < 0
    problem = AUVPathProblem(sc)
    assert problem.report(problem.encode(g.witness)).feasible


def test_climb_limits_are_drawn_from_the_seed_unless_given():
    drawn = {
        (round(math.degrees(sc.max_pitch), 1), sc.n_waypoints)
        for sc in (generate_scene(SceneOptions(kind="climb"), s).scenario for s in range(12))
    }
    assert len({p for p, _ in drawn}) > 3 and {n for _, n in drawn} == set(CLIMB_WAYPOINTS)
    sc = generate_scene(SceneOptions(kind="climb", max_pitch_deg=22.5, waypoints=7), 3).scenario
    assert math.isclose(math.degrees(sc.max_pitch), 22.5) and sc.n_waypoints == 7
    # other kinds keep 30 degrees by default and take the options too
    sc = generate_scene(SceneOptions(kind="walls"), 3).scenario
    assert math.isclose(math.degrees(sc.max_pitch), 30)
    sc = generate_scene(SceneOptions(kind="forest", max_pitch_deg=21.0, waypoints=5), 3).scenario
    assert math.isclose(math.degrees(sc.max_pitch), 21) and sc.n_waypoints == 5


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"size": (400.0, 500.0, 100.0)}, "too short for a climb"),
        ({"size": (800.0, 800.0, 60.0)}, "too wide for a climb"),
        ({"max_pitch_deg": 5.0}, "too short for a climb"),
    ],
)
def test_climb_that_does_not_fit_the_space_is_an_error(kwargs, message):
    with pytest.raises(SceneOptionError, match=f"scene option size = .*{message}"):
        SceneOptions(kind="climb", **kwargs)


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_two_walls_have_gaps_on_opposite_sides(seed):
    g = generate_scene(SceneOptions(kind="walls", walls=2), seed)
    sc = g.scenario
    half = sc.upper[1] / 2
    sides = []
    for x0 in sorted({b.lower[0] for b in sc.boxes}):
        pieces = sorted((b for b in sc.boxes if b.lower[0] == x0), key=lambda b: b.lower[1])
        assert len(pieces) == 2 and pieces[0].lower[1] == 0 and pieces[1].upper[1] == sc.upper[1]
        gap_centre = (pieces[0].upper[1] + pieces[1].lower[1]) / 2
        sides.append(np.sign(gap_centre - half))
    assert len(sides) == 2 and sides[0] == -sides[1] != 0


def test_kinds_differ_in_what_they_draw():
    forest = generate_scene(SceneOptions(kind="forest", difficulty=1.0), 5).scenario
    assert len(forest.spheres) == 36 and len(forest.boxes) == 12  # 12 + 36 d, a quarter boxes
    maze = generate_scene(SceneOptions(kind="maze", walls=2), 5).scenario
    assert not maze.spheres and len(maze.boxes) > 4  # doors: pieces above or below too
    mix = generate_scene(SceneOptions(kind="mix", obstacles=7), 5).scenario
    assert len(mix.spheres) == 7 and mix.boxes


@pytest.mark.parametrize(
    ("kwargs", "key"),
    [
        ({"kind": "cave"}, "kind"),
        ({"difficulty": 1.5}, "difficulty"),
        ({"difficulty": True}, "difficulty"),
        ({"size": (100.0, 500.0, 100.0)}, "size"),
        ({"size": (500.0, 500.0)}, "size"),
        ({"size": (500.0, math.nan, 100.0)}, "size"),
        ({"walls": 3}, "walls"),
        ({"walls": 0}, "walls"),
        ({"size": (656.0, 784.0, 131.0), "difficulty": 0.92, "walls": 3}, "walls"),
        ({"kind": "forest", "walls": 1}, "walls"),
        ({"kind": "climb", "walls": 1}, "walls"),
        ({"kind": "walls", "obstacles": 3}, "obstacles"),
        ({"waypoints": 0}, "waypoints"),
        ({"safety_margin": -1.0}, "safety_margin"),
        ({"safety_margin": 50.0}, "safety_margin"),
        ({"kind": "maze", "size": (500.0, 500.0, 40.0), "safety_margin": 8.0}, "safety_margin"),
        ({"max_turn_deg": 0.0}, "max_turn_deg"),
        ({"max_pitch_deg": 90.0}, "max_pitch_deg"),
    ],
)
def test_bad_options_name_the_option_and_value(kwargs, key):
    with pytest.raises(SceneOptionError, match=f"scene option {key} = "):
        SceneOptions(**kwargs)


def test_margin_rules_apply_only_where_there_are_gaps_or_doors():
    SceneOptions(kind="forest", safety_margin=50.0)  # a forest has no gap to keep open
    SceneOptions(kind="walls", size=(500.0, 500.0, 40.0), safety_margin=6.0)  # no doors


def test_bad_seed_is_an_error():
    with pytest.raises(SceneOptionError, match="seed = -1"):
        generate_scene(SceneOptions(), -1)


# --- the shipped scenes whose route must leave the straight line ---------------------------------
HAND_ROUTES = {
    # climb to 30 m and pass the shallow gap (y 380-460, depth 0-50) 170 m off the line
    "wall": [(20, 250, 50), (100, 330, 40), (180, 420, 30), (250, 420, 30), (320, 420, 30),
             (400, 330, 40), (480, 250, 50)],
    # S: up through the first gap (y 320-400), down through the second (y 100-180)
    "swall": [(20, 250, 50), (55, 305, 50), (90, 360, 50), (160, 360, 50), (340, 140, 50),
              (410, 140, 50), (445, 195, 50), (480, 250, 50)],
}  # fmt: skip


@pytest.mark.parametrize("name", list(HAND_ROUTES))
def test_shipped_scene_is_solvable_by_a_hand_route_off_the_line(name):
    sc = load_scenario(name)
    assert sc.upper == (500.0, 500.0, 100.0) and sc.safety_margin == 5.0
    assert math.isclose(math.degrees(sc.max_turn), 60) and math.isclose(
        math.degrees(sc.max_pitch), 30
    )
    P = np.array(HAND_ROUTES[name], dtype=float)
    assert P.shape == (sc.n_waypoints + 2, 3)
    problem = AUVPathProblem(sc)
    rep = problem.report(problem.encode(P))
    assert rep.feasible, rep
    assert _inside_depth(sc, _dense(P)).max() < 0
    turn, pitch = polyline_angles(P)
    assert turn <= 60 and pitch <= 30
    line = np.array([sc.start, sc.goal])
    assert _inside_depth(sc, _dense(line)).max() > 0
    straight = np.linspace(sc.start_array, sc.goal_array, sc.n_waypoints + 2)
    assert not problem.report(problem.encode(straight)).feasible
