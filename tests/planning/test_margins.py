"""Issue 16: verification that keeps the margins; the survey scene; the polish over terrain."""

import math

import casadi as ca
import numpy as np
import pytest

from auvopt import AUVPathProblem, Scenario, Sphere, load_scenario, polish, simulate
from auvopt.experiments.runner import plan
from auvopt.planning.scenario import shipped_scenarios
from auvopt.planning.seabed import Seabed
from auvopt.planning.survey_terrain import survey_bathymetry, survey_depth, write_survey_bathymetry
from auvopt.sim.settings import SettingsError, TrackingSettings

OPEN = dict(lower=(0.0, 0.0, 0.0), upper=(400.0, 200.0, 100.0), n_waypoints=1)


def test_a_flight_into_the_obstacle_margin_is_not_verified():
    # a straight line passing 2 m from a sphere whose margin is 5 m
    s = Scenario(
        name="pass",
        start=(10.0, 100.0, 50.0),
        goal=(390.0, 100.0, 50.0),
        safety_margin=5.0,
        spheres=(Sphere((200.0, 122.0, 50.0), 20.0),),
        **OPEN,
    )
    W = np.array([s.start, (200.0, 100.0, 50.0), s.goal])
    rep = simulate(W, s)
    assert rep.reached_goal and rep.min_clearance > 0 and rep.inside_space
    assert not rep.verified and "obstacles clearance" in rep.status
    assert abs(rep.min_clearance - 2.0) < 0.05
    assert math.isclose(rep.obstacle_intrusion, 5.0 - rep.min_clearance)
    # time inside the margin: the chord of the inflated sphere at 22 m from its centre, flown at
    # about u_d = 1.5 m/s
    chord = 2.0 * math.sqrt(25.0**2 - 22.0**2)
    assert abs(rep.obstacle_intrusion_time - chord / 1.5) < 0.05 * chord / 1.5
    m = rep.margins["obstacles"]
    assert abs(m["tightest_point"][0] - 200.0) < 2.0 and m["margin"] == 5.0
    assert abs(m["tightest_t"] - rep.t[np.argmin(np.abs(rep.states[:, 0] - 200.0))]) < 2.0
    # the same flight keeps 30 % of the margin
    assert simulate(W, s, margin_keep=0.3).verified


def test_surface_and_seabed_margins_in_the_report():
    bed = Seabed.flat(60.0, (0.0, 0.0), (400.0, 200.0))
    s = Scenario(
        name="layers",
        start=(10.0, 100.0, 30.0),
        goal=(390.0, 100.0, 30.0),
        min_depth=10.0,
        min_altitude=10.0,
        seabed=bed,
        **OPEN,
    )
    up = simulate(np.array([s.start, (200.0, 100.0, 4.0), s.goal]), s)
    z = up.states[:, 2]
    assert up.min_depth_clearance == z.min() and 3.0 < z.min() < 5.0
    assert math.isclose(up.surface_intrusion, 10.0 - z.min())
    assert up.surface_intrusion_time == pytest.approx(np.count_nonzero(z < 10.0) * 0.05)
    assert not up.verified and up.reached_goal and up.inside_space
    assert simulate(np.array([s.start, (200.0, 100.0, 4.0), s.goal]), s, margin_keep=0.0).verified
    down = simulate(np.array([s.start, (200.0, 100.0, 55.0), s.goal]), s)
    z = down.states[:, 2]
    assert down.min_seabed_clearance == pytest.approx(60.0 - z.max(), abs=1e-9)
    assert down.seabed_intrusion == pytest.approx(10.0 - (60.0 - z.max()), abs=1e-9)
    assert not down.verified
    ok = simulate(np.array([s.start, (200.0, 100.0, 30.0), s.goal]), s)
    assert ok.verified and ok.surface_intrusion == 0 and ok.seabed_intrusion == 0
    assert ok.surface_intrusion_time == 0 and ok.seabed_intrusion_time == 0


@pytest.mark.parametrize("bad", [-0.1, 1.5, True, "0.8", math.nan])
def test_margin_keep_is_validated(bad):
    with pytest.raises(SettingsError, match="margin_keep"):
        TrackingSettings(margin_keep=bad)


def test_default_margin_keep_is_eighty_percent():
    assert TrackingSettings().margin_keep == 0.8


def test_shipped_bathymetry_is_the_generators_output(tmp_path):
    shipped = load_scenario("survey").seabed
    assert shipped == survey_bathymetry()
    path = write_survey_bathymetry(tmp_path / "b.nc")
    assert path.stat().st_size < 200_000
    g = np.linspace(0, 500, 51)
    # the grid samples the analytic terrain (rounded to the millimetre)
    X, Y = np.meshgrid(g, g, indexing="ij")
    np.testing.assert_allclose(shipped.depth, survey_depth(X, Y), atol=5e-4)
    # a ridge (shallow crest near x = 200) and a canyon (deep floor near y = 150, x > 300)
    assert survey_depth(200.0, 100.0) < 60.0 < survey_depth(100.0, 100.0)
    assert survey_depth(450.0, 150.0) > survey_depth(450.0, 300.0) + 25.0


def test_casadi_interpolant_is_the_same_bilinear_seabed():
    bed = load_scenario("survey").seabed
    f = ca.interpolant("b", "linear", [bed.x, bed.y], bed.depth.ravel(order="F"))
    rng = np.random.default_rng(0)
    P = rng.uniform(0, 500, (200, 2))
    got = np.array([float(f(p)) for p in P])
    np.testing.assert_allclose(got, bed.depth_at(P[:, 0], P[:, 1]), atol=1e-9)


def _dense_clearances(scenario, W, n=2001):
    t = np.linspace(0.0, 1.0, n)[:, None, None]
    P = (W[:-1][None] + t * np.diff(W, axis=0)[None]).reshape(-1, 3)
    floor = (
        scenario.seabed.depth_at(P[:, 0], P[:, 1])
        if scenario.seabed is not None
        else np.full(len(P), scenario.upper[2])
    )
    return P[:, 2].min(), (floor - P[:, 2]).min()


def test_polish_keeps_depth_and_altitude_over_the_survey_terrain():
    s = load_scenario("survey")
    p = AUVPathProblem(s)
    raw = plan(s, "improved-spso", seed=3)
    res = polish(p, raw.x)
    assert res.report.feasible and res.report.V_altitude == 0 and res.report.V_depth == 0
    depth, altitude = _dense_clearances(s, p.decode(res.x))
    assert depth >= s.min_depth and altitude >= s.min_altitude - 1e-9


@pytest.mark.parametrize("name", shipped_scenarios())
def test_default_planner_keeps_every_margin_on_every_shipped_scene(name):
    s = load_scenario(name)
    result = plan(s, seed=1)
    assert result.feasible
    depth, altitude = _dense_clearances(s, result.waypoints)
    assert depth >= s.min_depth and altitude >= s.min_altitude - 1e-9
    # in a current with the integral LOS guidance (the lookahead law keeps a standing offset)
    rep = simulate(result.waypoints, s, guidance="ilos" if s.current is not None else "lookahead")
    assert rep.verified, rep.status
    for m in rep.margins.values():
        assert m["clearance"] >= 0.8 * m["margin"]


def test_large_scene_margin_distances_use_the_grid_and_equal_the_full_loop():
    from auvopt.benchmarks.scenes import random_sphere_scene
    from auvopt.planning.broadphase import BROADPHASE_FROM
    from auvopt.sim import margins
    from auvopt.sim.simulate import obstacle_clearance

    sc = random_sphere_scene(3000, seed=5)
    assert sc.n_obstacles >= BROADPHASE_FROM
    t = np.linspace(0.0, 1.0, 6000)[:, None]
    P = sc.start_array + t * (sc.goal_array - sc.start_array) + np.sin(30 * t) * [40.0, -25.0, 8.0]
    c, r = sc.sphere_arrays(inflated=False)
    lo, hi = sc.box_arrays(inflated=False)
    ref = np.full(len(P), np.inf)
    margins.point_distances(P, c, r, lo.reshape(-1, 3), hi.reshape(-1, 3), ref)
    got = margins.obstacle_distances(P, sc)
    assert np.array_equal(got, ref) and (got < sc.safety_margin).any()  # the path grazes some
    assert got.min() == obstacle_clearance(P, sc)
    a = margins.margin_checks(P, 0.1, sc, float(got.min()), got)["obstacles"]
    assert a == margins.margin_checks(P, 0.1, sc)["obstacles"]
    assert a.intrusion_time == pytest.approx(0.1 * np.count_nonzero(ref < sc.safety_margin))
