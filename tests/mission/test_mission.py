"""Issue 28: geographic frame, vehicle library and mission export, checked with real parsers."""

from __future__ import annotations

import json
import math

import numpy as np
import pymap3d
import pytest
import xarray as xr
from helpers import GEO_ORIGIN, geo_scene, toml_text

from auvopt.cli import main
from auvopt.experiments.runner import Budget, plan
from auvopt.mission import ExportError, export
from auvopt.planning.frame import GeoFrame
from auvopt.planning.scenario import Scenario, ScenarioError
from auvopt.sim.settings import TrackingSettings
from auvopt.sim.vehicle_settings import settings_for_vehicle, simulated_turn
from auvopt.vehicle.library import (
    planner_limits_deg,
    prestero_turn_rate,
    steady_turn,
    steepest_pitch,
    vehicle_spec,
)

LAT0, LON0 = GEO_ORIGIN
GEO_DOC = geo_scene()
GEO_DOC["obstacles"].append({"type": "box", "lower_geo": [43.0003, 4.9992, 10.0],
                             "upper_geo": [43.0005, 4.9996, 60.0]})  # fmt: skip
GEO = toml_text({"name": "geo", **GEO_DOC})


def _grid():
    lat = np.linspace(42.998, 43.002, 9)
    lon = np.linspace(4.998, 5.002, 11)
    LAT, LON = np.meshgrid(lat, lon, indexing="ij")
    elev = -(80.0 + 2000.0 * (LAT - LAT0) + 1000.0 * (LON - LON0))
    return lat, lon, elev


def _geotiff(path):
    import rioxarray  # noqa: F401  (the .rio accessor)

    lat, lon, elev = _grid()
    da = xr.DataArray(elev[::-1], coords={"y": lat[::-1], "x": lon}, dims=("y", "x"))
    da.rio.write_crs("EPSG:4326").rio.to_raster(path)


def _netcdf(path):
    lat, lon, elev = _grid()
    xr.Dataset({"elevation": (("lat", "lon"), elev)}, coords={"lat": lat, "lon": lon}).to_netcdf(
        path
    )


@pytest.fixture(scope="module")
def scenes(tmp_path_factory):
    d = tmp_path_factory.mktemp("geo")
    _geotiff(d / "gebco.tif")
    _netcdf(d / "gebco.nc")
    out = {}
    for kind in ("tif", "nc"):
        p = d / f"geo_{kind}.toml"
        # absolute: the plan JSON embeds the scenario text, which has no folder of its own
        p.write_text(GEO + f'[seabed]\nfile = "{d / f"gebco.{kind}"}"\n', encoding="utf-8")
        out[kind] = p
    return d, out


def test_frame_round_trip_and_independent_distance():
    f = GeoFrame(LAT0, LON0)
    geo = np.array([[43.001, 5.002, 35.0], [42.999, 4.997, 0.0]])
    ned = f.to_ned(*geo.T)
    np.testing.assert_allclose(f.to_geodetic(ned), geo, atol=1e-9)
    # independent: ENU of the same points (pymap3d's other path) is NED with x/y swapped, z flipped
    e, n, u = pymap3d.geodetic2enu(geo[:, 0], geo[:, 1], -geo[:, 2], LAT0, LON0, 0.0)
    np.testing.assert_allclose(ned, np.column_stack([n, e, -u]), atol=1e-6)
    # 0.001 deg of latitude at 43 N is about 111.1 km / 1000 (WGS84 meridian arc)
    assert 110.9 < f.to_ned(LAT0 + 0.001, LON0, 0.0)[0] < 111.2


def test_geotiff_and_netcdf_grids_agree(scenes):
    _, files = scenes
    from auvopt.planning.scenario import load_scenario

    a, b = load_scenario(files["tif"]), load_scenario(files["nc"])
    np.testing.assert_allclose(a.seabed.x, b.seabed.x, atol=1e-9)
    np.testing.assert_allclose(a.seabed.depth, b.seabed.depth, atol=1e-9)
    assert a.seabed.depth.min() > 70.0


def test_geographic_scene_equals_the_local_metre_scene(scenes):
    from dataclasses import replace

    from auvopt.planning.scenario import load_scenario

    geo = load_scenario(scenes[1]["tif"])
    metres = Scenario.from_toml(replace(geo, frame=None, toml_text="").to_toml())
    assert "_geo" not in metres.to_toml() and metres.frame is None
    # improved-spso: no wall-time-bounded part (the hybrid's roadmap has a time limit)
    a = plan(geo, "improved-spso", budget=Budget(n_evals=3000), seed=3)
    b = plan(metres, "improved-spso", budget=Budget(n_evals=3000), seed=3)
    assert np.ptp(a.waypoints[1:-1], axis=0).max() > 1.0  # a real plan, not the start repeated
    np.testing.assert_allclose(a.waypoints, b.waypoints, atol=1e-9, rtol=0)
    d = a.to_dict()
    np.testing.assert_allclose(
        GeoFrame(LAT0, LON0).to_ned(*np.array(d["waypoints_geo"]).T), a.waypoints, atol=1e-6
    )


@pytest.fixture(scope="module")
def planned(scenes, tmp_path_factory):
    d, files = scenes
    out = tmp_path_factory.mktemp("plan")
    rc = main(
        [
            "plan",
            str(files["nc"]),
            "--evals",
            "4000",
            "--no-figures",
            "--json",
            str(out / "plan.json"),
        ]
    )
    assert rc == 0
    return out


def test_plan_tracks_and_exports_wpl_through_pymavlink(planned, capsys):
    from pymavlink import mavwp

    assert main(["track", str(planned / "plan.json"), "--no-figures"]) == 0
    W = np.array(json.loads((planned / "plan.json").read_text())["waypoints"])
    assert (
        main(
            [
                "export",
                str(planned / "track.json"),
                "--format",
                "wpl",
                "--out",
                str(planned / "m.waypoints"),
            ]
        )
        == 0
    )
    loader = mavwp.MAVWPLoader()
    assert loader.load(str(planned / "m.waypoints")) == len(W) + 1
    items = [loader.wp(i) for i in range(1, loader.count())]
    assert all(w.frame == 3 and w.command == 16 and w.z <= 0 for w in items)
    n, e, dd = pymap3d.geodetic2ned(
        np.array([w.x for w in items]),
        np.array([w.y for w in items]),
        np.array([w.z for w in items]),
        LAT0,
        LON0,
        0.0,
    )
    np.testing.assert_allclose(np.column_stack([n, e, dd]), W, atol=0.01)


def test_geojson_ros_csv_qgc_moos(planned):
    import geojson
    import pandas as pd
    import yaml

    p = planned / "plan.json"
    W = np.array(json.loads(p.read_text())["waypoints"])
    geo = GeoFrame(LAT0, LON0).to_geodetic(W)
    fc = geojson.loads(export(str(p), "geojson"))
    assert fc.is_valid
    line = fc["features"][0]
    np.testing.assert_allclose(
        np.array(line["geometry"]["coordinates"]),
        np.column_stack([geo[:, 1], geo[:, 0], -geo[:, 2]]),
    )
    assert line["properties"]["corridor"]["safety_margin_m"] == 5.0
    doc = yaml.safe_load(export(str(p), "ros"))
    poses = doc["nav_msgs/Path"]["poses"]
    np.testing.assert_allclose(
        [[q["pose"]["position"][k] for k in "xyz"] for q in poses], W[:, [1, 0, 2]] * [1, 1, -1]
    )
    for q in poses:
        assert math.isclose(sum(v * v for v in q["pose"]["orientation"].values()), 1.0)
    gp = doc["geographic_msgs/GeoPath"]["poses"]
    assert [g["pose"]["position"]["latitude"] for g in gp] == pytest.approx(geo[:, 0])
    assert doc["nav_msgs/Path"]["header"]["frame_id"] == "map"
    (planned / "m.csv").write_text(export(str(p), "csv"))
    df = pd.read_csv(planned / "m.csv")
    assert list(df.columns) == [
        "index",
        "x",
        "y",
        "z",
        "lat",
        "lon",
        "depth",
        "leg_length",
        "planned_speed",
    ]
    np.testing.assert_allclose(df[["x", "y", "z"]].to_numpy(), W)
    np.testing.assert_allclose(
        df["leg_length"].sum(), np.linalg.norm(np.diff(W, axis=0), axis=1).sum()
    )
    qgc = json.loads(export(str(p), "qgc"))
    assert qgc["mission"]["vehicleType"] == 12 and len(qgc["mission"]["items"]) == len(W)
    assert all(
        i["params"][6] == pytest.approx(-g)
        for i, g in zip(qgc["mission"]["items"], geo[:, 2], strict=True)
    )
    moos = export(str(p), "moos")
    assert "&id" not in export(str(p), "ros")  # no YAML aliases between the two messages
    pts = moos.split("points = ")[1].split("\n")[0].split(":")
    P = np.array([[float(v) for v in s.split(",")] for s in pts])[:, ::-1]  # (north, east)
    depths = [
        float(b.split("depth = ")[1].split("\n")[0]) for b in moos.split("BHV_ConstantDepth")[1:]
    ]
    assert len(depths) == len(P) >= len(W) - 1
    # every planned waypoint is a MOOS point, and every MOOS point lies on the planned polyline
    # at the depth the plan has there (dense sampling of the polyline, independent of the cut)
    for w in W[1:]:
        assert np.min(np.linalg.norm(P - w[:2], axis=1)) < 1e-3
    t = np.linspace(0, 1, 4001)[:, None]
    dense = np.concatenate([a + t * (b - a) for a, b in zip(W[:-1], W[1:], strict=True)])
    Q = np.column_stack([P, depths])
    gaps = np.linalg.norm(Q[:, None, :] - dense[None], axis=2).min(axis=1)
    assert gaps.max() < 0.1
    assert np.max(np.hypot(*np.diff(np.vstack([W[0, :2], P]), axis=0).T)) <= 16.0 + 1e-9


def test_export_gates_and_origin(planned, tmp_path, capsys):
    p = planned / "plan.json"
    capsys.readouterr()
    assert main(["export", str(p), "--format", "csv", "--out", str(tmp_path / "a.csv")]) == 0
    assert "never tracked" in capsys.readouterr().err
    track = json.loads((planned / "track.json").read_text())
    track["verified"] = False
    bad = tmp_path / "track.json"
    bad.write_text(json.dumps({**track, "plan": str(p)}))
    assert main(["export", str(bad), "--format", "csv", "--out", str(tmp_path / "b.csv")]) == 2
    assert "--force" in capsys.readouterr().err and not (tmp_path / "b.csv").exists()
    assert (
        main(["export", str(bad), "--format", "csv", "--out", str(tmp_path / "b.csv"), "--force"])
        == 0
    )
    # a scene in local metres: geographic formats need --origin
    local = tmp_path / "local.json"
    d = plan("space1", budget=Budget(n_evals=200), seed=1).to_dict()
    local.write_text(json.dumps(d))
    assert main(["export", str(local), "--format", "wpl", "--out", str(tmp_path / "w")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--origin" in err
    assert (
        main(
            [
                "export",
                str(local),
                "--format",
                "geojson",
                "--origin",
                "10,20",
                "--out",
                str(tmp_path / "g.geojson"),
            ]
        )
        == 0
    )
    assert (
        main(
            [
                "export",
                str(local),
                "--format",
                "csv",
                "--origin",
                "north",
                "--out",
                str(tmp_path / "c.csv"),
            ]
        )
        == 2
    )
    assert "--origin = 'north'" in capsys.readouterr().err
    with pytest.raises(ExportError, match="unknown"):
        export(d, "kml")


@pytest.mark.parametrize(
    "edit, key, value",
    [
        (("start_geo = [42.9993", "start_geo = [95.0"), "mission.start_geo", "95.0"),
        ((f"[frame]\norigin = [{LAT0}, {LON0}]", ""), "space.lower_geo", "42.999"),
        (("[mission]", '[vehicle]\nmodel = "nautilus"\n[mission]'), "vehicle.model", "nautilus"),
        (("[mission]", "[vehicle]\nspeed = 0.0\n[mission]"), "vehicle.speed", "0.0"),
        (("[mission]", "[vehicle]\nspeed = -1.5\n[mission]"), "vehicle.speed", "-1.5"),
        ((f"origin = [{LAT0}, {LON0}]", "origin = [91.0, 5.0]"), "frame.origin", "91.0"),
        (("goal_geo = [43.0007, 5.001", "goal_geo = [43.0007, 400.0"), "mission.goal_geo", "400"),
        (("waypoints = 3", "waypoints = 3\nstart = [1.0, 2.0, 3.0]"), "mission.start", "either"),
    ],
)
def test_bad_input_exit_2_one_line(tmp_path, capsys, edit, key, value):
    f = tmp_path / "bad.toml"
    f.write_text(GEO.replace(*edit) + "[seabed]\ndepth = 80.0\n")
    with pytest.raises(ScenarioError):
        Scenario.from_toml(f.read_text(), str(f))
    assert main(["plan", str(f), "--evals", "100", "--no-figures", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and key in err and value in err


def test_cli_vehicle_and_speed_flags_bad(tmp_path, capsys):
    assert main(["plan", "space1", "--vehicle", "nautilus", "--no-figures"]) == 2
    assert "vehicle.model" in capsys.readouterr().err
    assert main(["plan", "space1", "--speed", "-1", "--no-figures"]) == 2
    assert main(["vehicle", "show", "nautilus"]) == 2


def test_paper_vehicle_is_todays_default():
    paper = vehicle_spec("paper")
    assert planner_limits_deg(paper) == (60.0, 30.0) == planner_limits_deg(None)
    assert settings_for_vehicle(paper) == TrackingSettings()
    s = Scenario.from_toml(GEO + '[vehicle]\nmodel = "paper"\n')
    assert (s.max_turn, s.max_pitch) == (math.radians(60.0), math.radians(30.0))


def test_remus100_limits_against_hand_computations(capsys):
    spec = vehicle_spec("remus100")
    # steepest pitch: fin moment |N_uudr| U^2 d_max against z_g W sin(theta) (Prestero's values)
    fin = 6.15 * 1.5**2 * math.radians(13.6)
    assert steepest_pitch(spec) == pytest.approx(math.asin(fin / (0.0196 * 299.0)), rel=1e-9)
    # steady turn of the 5-DOF model: r = tau / (d66 + m11 (m11 - m22) u^2 / d22), v = -m11 u r/d22
    p, u = spec.params, 1.5
    r = fin / (p.d66 + p.m11 * (p.m11 - p.m22) * u * u / p.d22)
    turn = steady_turn(spec)
    assert turn["yaw_rate"] == pytest.approx(r, rel=1e-9)
    # and it was calibrated to the thesis's own linear full-rudder turn (same yaw rate)
    assert abs(turn["yaw_rate"]) == pytest.approx(prestero_turn_rate(1.5), rel=1e-9)
    assert main(["vehicle", "show", "remus100", "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["steady_turn_radius_m"] == pytest.approx(turn["radius"])
    # flown (closed loop, CVODES), the track's circle has the steady state's radius
    assert info["simulated_turn_radius_m"] == pytest.approx(turn["radius"], rel=0.01)
    fast = vehicle_spec("remus100", 2.0)  # the turn needs more thrust than 10.1 N: it slows
    slow_turn = steady_turn(fast)
    assert not slow_turn["thrust_ok"] and slow_turn["surge"] < 2.0
    assert simulated_turn(fast)["radius"] == pytest.approx(slow_turn["radius"], rel=0.02)
    assert 0 < info["heading_time_constant_s"] < info["heading_settling_time_s"] < 120.0
    turn_deg = math.degrees(2 * math.atan(8.0 / turn["radius"]))
    assert info["planner_max_turn_deg"] == pytest.approx(turn_deg)
    s = Scenario.from_toml(GEO + '[vehicle]\nmodel = "remus100"\nspeed = 1.2\n')
    assert math.degrees(s.max_turn) == pytest.approx(planner_limits_deg(s.vehicle)[0])
    assert settings_for_vehicle(s.vehicle).u_d == 1.2


def test_vehicle_speed_reaches_planning_and_tracking():
    from auvopt.planning.problem import AUVPathProblem
    from auvopt.planning.scenario import load_scenario
    from auvopt.planning.vehicle_table import with_vehicle

    base = load_scenario("space1")
    assert AUVPathProblem(base).speed == 1.5
    s = with_vehicle(base, "remus100", 1.2)
    assert s.vehicle.model == "remus100" and s.vehicle.speed == 1.2
    # the shipped scene sets its own limits: the vehicle does not change them
    assert (s.max_turn, s.max_pitch) == (base.max_turn, base.max_pitch)
    problem = AUVPathProblem(s)
    assert problem.speed == 1.2
    x = problem.encode(np.linspace(s.start_array, s.goal_array, s.n_waypoints + 2)[1:-1])
    rep = problem.report(x)
    assert rep.time == pytest.approx(rep.length / 1.2, rel=1e-9)  # still water
    settings = settings_for_vehicle(s.vehicle)
    assert settings.u_d == 1.2 and settings.vehicle == s.vehicle.params
    assert settings.tau_r_max == pytest.approx(6.15 * 1.2**2 * math.radians(13.6))
    # a scene without limits of its own takes the vehicle's
    v = with_vehicle(Scenario.from_toml(GEO), "remus100")
    assert math.degrees(v.max_turn) == pytest.approx(planner_limits_deg(v.vehicle)[0])
    assert with_vehicle(v, None, None) is v


@pytest.mark.parametrize("name", ["space1", "survey"])
def test_remus100_flies_shipped_best_known_paths_verified(name):
    from auvopt.benchmarks.best_known import best_known
    from auvopt.planning.scenario import load_scenario
    from auvopt.planning.vehicle_table import with_vehicle
    from auvopt.sim import simulate

    W = np.array(best_known(name)["waypoints"])
    s = with_vehicle(load_scenario(name), "remus100", 2.0)
    r = simulate(W, s)
    assert r.verified, r.status
    length = np.linalg.norm(np.diff(W, axis=0), axis=1).sum()
    # flown at its own speed: the time to the goal is about length / 2.0 m/s (less R_acc)
    assert r.time_to_goal == pytest.approx((length - 8.0) / 2.0, rel=0.05)
