"""A plan carries its data (issue 27, item 4): a shipped scene's files come from the package,
never the working directory; a plan JSON embeds (or pins by SHA-256) its bathymetry and current
files, so it tracks from any folder after the original folder is gone; the scenario text is
written back without float noise."""

import json
import math
import os
import shutil
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from helpers import auvopt, geo_scene, scene_toml, sphere, toml_text

from auvopt.planning.datafiles import (
    DataFileError,
    embed_data_files,
    scenario_from_document,
)
from auvopt.planning.scenario import Scenario, load_scenario

ROOT = Path(__file__).resolve().parents[2]

SCENE = scene_toml(name="portable", upper=(200, 100, 50), start=(10, 50, 20), goal=(190, 50, 20),
                   waypoints=3, safety_margin=2.0, min_altitude=5.0,
                   obstacles=[sphere((100, 50, 20), 15)]) + (
    '[seabed]\nfile = "bathy.nc"\n[current]\nfile = "flow.nc"\n'
)  # fmt: skip

# the seabed: 60 m deep at x = 0, 45 m at x = 200 (a slope the path must clear by 5 m)
BX, BY = np.linspace(0.0, 200.0, 9), np.linspace(0.0, 100.0, 9)
BDEPTH = np.repeat(np.linspace(60.0, 45.0, 9)[:, None], 9, axis=1)


def write_bathymetry(path, depth=BDEPTH):
    xr.Dataset({"depth": (("x", "y"), depth)}, coords={"x": BX, "y": BY}).to_netcdf(path)


def write_current(path):
    x, y = np.linspace(0.0, 200.0, 6), np.linspace(0.0, 100.0, 4)
    north = np.full((6, 4), 0.1)
    east = 0.05 * np.sin(np.pi * x / 200.0)[:, None] * np.ones((1, 4))
    ds = xr.Dataset({"vo": (("x", "y"), north), "uo": (("x", "y"), east)}, coords={"x": x, "y": y})
    ds["vo"].attrs["units"] = "m/s"
    ds["uo"].attrs["units"] = "m/s"
    ds.to_netcdf(path)


def test_shipped_scene_ignores_a_decoy_in_the_working_directory(tmp_path, monkeypatch):
    shipped = ROOT / "problems" / "survey_bathymetry.nc"
    with xr.open_dataset(shipped) as ds:
        decoy = ds.load().copy()
    decoy["depth"][:] = 155.0  # a flat seabed: the depths 58-155 m would become 155 m
    decoy.to_netcdf(tmp_path / "survey_bathymetry.nc")
    (tmp_path / "survey.toml").write_text("not the shipped file")
    monkeypatch.chdir(tmp_path)
    sc = load_scenario("survey")
    with xr.open_dataset(shipped) as ds:
        expected = np.asarray(ds["depth"].values, dtype=float)
    np.testing.assert_array_equal(sc.seabed.depth, expected)
    assert sc.seabed.depth.min() < 100.0  # not the decoy's 155 m
    assert dict(sc.data_files)["seabed.file"] == str(shipped.resolve())


def test_plan_tracks_from_another_folder_after_the_original_is_deleted(tmp_path):
    src, moved, elsewhere = tmp_path / "src", tmp_path / "moved", tmp_path / "elsewhere"
    for d in (src, moved, elsewhere):
        d.mkdir()
    (src / "scene.toml").write_text(SCENE)
    write_bathymetry(src / "bathy.nc")
    write_current(src / "flow.nc")
    # decoys of the same names where the later commands run: they must change nothing
    write_bathymetry(elsewhere / "bathy.nc", depth=np.full_like(BDEPTH, 26.0))
    shutil.copy(src / "flow.nc", elsewhere / "unrelated.nc")
    original = load_scenario(src / "scene.toml")

    r = auvopt("plan", src / "scene.toml", "--out", src / "out", "--no-figures", cwd=src)
    assert r.returncode == 0, r.stderr
    first = auvopt("track", src / "out" / "plan.json", "--no-figures", "--guidance", "ilos",
                   cwd=src)  # fmt: skip
    assert first.returncode == 0, first.stdout + first.stderr
    flown = json.loads((src / "out" / "track.json").read_text())

    data = json.loads((src / "out" / "plan.json").read_text())
    assert set(data["data_files"]) == {"seabed.file", "current.file"}
    assert all("base64" in e for e in data["data_files"].values())  # small: embedded
    shutil.copy(src / "out" / "plan.json", moved / "plan.json")
    shutil.rmtree(src)

    again = scenario_from_document(data, moved / "plan.json")
    assert again == original  # seabed and current by value
    np.testing.assert_array_equal(again.seabed.depth, BDEPTH)
    t = auvopt("track", moved / "plan.json", "--no-figures", "--guidance", "ilos",
               cwd=elsewhere)  # fmt: skip
    assert t.returncode == 0, t.stdout + t.stderr
    refly = json.loads((moved / "track.json").read_text())
    for key in ("time_to_goal", "min_clearance", "cross_track_rms", "verified", "margins"):
        assert refly[key] == flown[key], key
    r = auvopt("robust", moved / "plan.json", "--samples", "4", "--scheduler", "sync",
               "--out", elsewhere / "robust", cwd=elsewhere)  # fmt: skip
    assert r.returncode == 0, r.stdout + r.stderr
    assert json.loads((elsewhere / "robust" / "robust.json").read_text())["samples"] == 4
    r = auvopt("export", moved / "plan.json", "--origin", "43.0,5.0", "--format", "geojson",
               "--out", elsewhere / "mission.geojson", cwd=elsewhere)  # fmt: skip
    assert r.returncode == 0, r.stdout + r.stderr  # the mission's scene from the plan's own files
    exported = json.loads((elsewhere / "mission.geojson").read_text())
    points = [f for f in exported["features"] if f["geometry"]["type"] == "Point"]
    assert len(points) == len(data["waypoints"])


def test_large_data_files_are_pinned_by_hash_relative_to_the_plan(tmp_path):
    a = tmp_path / "a"
    (a / "data").mkdir(parents=True)
    (a / "scene.toml").write_text(SCENE.replace('"bathy.nc"', '"data/bathy.nc"'))
    write_bathymetry(a / "data" / "bathy.nc")
    write_current(a / "flow.nc")
    sc = load_scenario(a / "scene.toml")
    (a / "plans").mkdir()
    entries = embed_data_files(sc, a / "plans", max_bytes=0)  # everything "large"
    assert entries["seabed.file"]["path"] == os.path.join("..", "data", "bathy.nc")
    assert all("base64" not in e and len(e["sha256"]) == 64 for e in entries.values())
    doc = {"scenario_toml": sc.to_toml(), "data_files": entries}
    # plan and data moved together (same relative layout), the original folder gone
    b = tmp_path / "b"
    shutil.copytree(a, b)
    shutil.rmtree(a)
    assert scenario_from_document(doc, b / "plans" / "plan.json") == sc
    # the pinned file changed: a clear error naming the key, not another scenario
    write_bathymetry(b / "data" / "bathy.nc", depth=BDEPTH + 1.0)
    with pytest.raises(DataFileError, match=r"data_files\.seabed\.file.*changed"):
        scenario_from_document(doc, b / "plans" / "plan.json")
    plan = b / "plans" / "plan.json"
    plan.write_text(json.dumps({**doc, "waypoints": [list(sc.start), list(sc.goal)]}))
    r = auvopt("track", plan, "--no-figures", cwd=tmp_path)
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(lines) == 1, r.stderr
    assert str(plan) in lines[0] and "seabed.file" in lines[0] and "SHA-256" in lines[0]


def test_damaged_embedded_file_is_bad_input(tmp_path):
    (tmp_path / "scene.toml").write_text(SCENE)
    write_bathymetry(tmp_path / "bathy.nc")
    write_current(tmp_path / "flow.nc")
    sc = load_scenario(tmp_path / "scene.toml")
    entries = embed_data_files(sc, tmp_path)
    entries["current.file"]["sha256"] = "0" * 64
    with pytest.raises(DataFileError, match=r"data_files\.current\.file\.base64: SHA-256"):
        scenario_from_document({"scenario_toml": sc.to_toml(), "data_files": entries},
                               tmp_path / "p.json")  # fmt: skip


@pytest.mark.parametrize("deg", [60.0, 45.0, 30.0, 47.3, 12.345678, 179.99])
def test_scenario_text_has_the_degrees_as_given(tmp_path, deg):
    """Degrees -> radians -> degrees is not exact (60 -> 59.99999999999999); the text writes
    the shortest number that reads back as the same radians."""
    sc = Scenario(
        name="t", lower=(0.0, 0.0, 0.0), upper=(10.0, 10.0, 10.0), start=(1.0, 1.0, 1.0),
        goal=(9.0, 9.0, 9.0), n_waypoints=1, max_turn=math.radians(deg),
        max_pitch=math.radians(deg / 2),
    )  # fmt: skip
    text = sc.to_toml()
    assert f"max_turn_deg = {deg!r}\n" in text and f"max_pitch_deg = {deg / 2!r}\n" in text
    assert Scenario.from_toml(text) == sc


def test_rewritten_text_of_a_file_current_scene_has_no_float_noise(tmp_path):
    (tmp_path / "scene.toml").write_text(SCENE.replace("waypoints = 3", "waypoints = 3\n"
                                                       "max_turn_deg = 60.0"))  # fmt: skip
    write_bathymetry(tmp_path / "bathy.nc")
    write_current(tmp_path / "flow.nc")
    text = load_scenario(tmp_path / "scene.toml").to_toml()  # regenerated (absolute path)
    assert "max_turn_deg = 60.0\n" in text and "max_pitch_deg = 30.0\n" in text


GEO_SCENE = toml_text({
    "name": "portable-geo", **geo_scene(min_altitude=5.0),
    "vehicle": {"model": "remus100", "speed": 2.0},
    "seabed": {"file": "gebco.nc"}, "current": {"file": "flow.nc"},
})  # fmt: skip


def write_geo_files(folder, offset=0.0):
    """A lat/lon bathymetry (76-84 m deep; ``offset`` m deeper) and an x/y current (m) in
    ``folder``."""
    lat, lon = np.linspace(42.998, 43.002, 9), np.linspace(4.998, 5.002, 11)
    LAT, LON = np.meshgrid(lat, lon, indexing="ij")
    elev = -(80.0 + offset + 2000.0 * (LAT - 43.0) + 1000.0 * (LON - 5.0))
    xr.Dataset({"elevation": (("lat", "lon"), elev)}, coords={"lat": lat, "lon": lon}).to_netcdf(
        folder / "gebco.nc"
    )
    x = y = np.linspace(-300.0, 300.0, 5)
    ds = xr.Dataset(
        {"vo": (("x", "y"), np.full((5, 5), 0.1)), "uo": (("x", "y"), np.full((5, 5), -0.05))},
        coords={"x": x, "y": y},
    )
    for v in ("vo", "uo"):
        ds[v].attrs["units"] = "m/s"
    ds.to_netcdf(folder / "flow.nc")


def test_plan_with_a_vehicle_and_geographic_keys_tracks_from_another_folder(tmp_path):
    """A ``[vehicle]`` table, a ``[frame]`` and ``*_geo`` keys do not lose the data files: the
    plan embeds the lat/lon bathymetry and the current, and ``track`` (also with ``--speed``,
    which reloads the scenario for another speed) flies it from another folder after the
    original one is gone, decoys of the same names there changing nothing."""
    src, moved, elsewhere = tmp_path / "src", tmp_path / "moved", tmp_path / "elsewhere"
    for d in (src, moved, elsewhere):
        d.mkdir()
    (src / "scene.toml").write_text(GEO_SCENE)
    write_geo_files(src)
    write_geo_files(elsewhere, offset=-50.0)  # decoy: the seabed 50 m shallower
    original = load_scenario(src / "scene.toml")
    assert original.vehicle.model == "remus100" and original.vehicle.speed == 2.0
    assert original.frame is not None and {k for k, _ in original.data_files} == {
        "seabed.file",
        "current.file",
    }

    r = auvopt("plan", src / "scene.toml", "--out", src / "out", "--no-figures",
               "--algorithm", "improved-spso", "--evals", "2000", cwd=src)  # fmt: skip
    assert r.returncode in (0, 3), r.stderr
    data = json.loads((src / "out" / "plan.json").read_text())
    assert set(data["data_files"]) == {"seabed.file", "current.file"}
    assert all("base64" in e for e in data["data_files"].values())
    shutil.copy(src / "out" / "plan.json", moved / "plan.json")
    shutil.rmtree(src)

    again = scenario_from_document(data, moved / "plan.json")
    assert again == original  # seabed, current, frame and vehicle by value
    assert again.seabed.depth.min() > 70.0  # the plan's bathymetry, not the decoy's
    for extra, speed in (((), 2.0), (("--speed", "1.8"), 1.8)):
        t = auvopt("track", moved / "plan.json", "--no-figures", "--out", elsewhere / "t",
                   *extra, cwd=elsewhere)  # fmt: skip
        assert t.returncode in (0, 3), t.stdout + t.stderr
        assert "Traceback" not in t.stderr and "no such file" not in t.stderr
        flown = json.loads((elsewhere / "t" / "track.json").read_text())
        assert flown["settings"]["u_d"] == speed
        assert "by remus100" in t.stdout
