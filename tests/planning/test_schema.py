"""The scenario schema (auvopt.planning.schema) against the validator and the docs: every key it
documents loads, every table rejects a key it does not document (naming it), the rendered key
table lists every key, and the defaults it shows are what a scenario without the key gets."""

import copy
import math
import re
from pathlib import Path

import numpy as np
import pytest
import rtoml
import xarray as xr
from helpers import docs_hooks

from auvopt import load_scenario
from auvopt.planning import schema
from auvopt.planning.schema import OPTIONAL, REQUIRED, SCENARIO_KEYS

ROOT = Path(__file__).resolve().parents[2]
SHIPPED_BATHYMETRY = ROOT / "problems" / "survey_bathymetry.nc"
ORIGIN = [45.0, 10.0]
"""[frame] origin of the geographic examples; 0.001° is about 111 m north, 79 m east there."""
DROP = object()
"""A patch value that removes the key."""


def base() -> dict:
    """The smallest valid scenario: a 100 x 100 x 50 m space, start and goal at 20 m depth."""
    return {
        "space": {"lower": [0.0, 0.0, 0.0], "upper": [100.0, 100.0, 50.0]},
        "mission": {"start": [10.0, 10.0, 20.0], "goal": [90.0, 90.0, 20.0], "waypoints": 3},
    }


def patched(patch: dict) -> dict:
    """``base()`` with dotted ``table.key`` entries of ``patch`` set (or dropped: DROP)."""
    data = base()
    for dotted, value in patch.items():
        *path, leaf = dotted.split(".")
        table = data
        for p in path:
            table = table.setdefault(p, {})
        if value is DROP:
            table.pop(leaf, None)
        else:
            table[leaf] = copy.deepcopy(value)
    return data


def load(data: dict, tmp_path, name="s.toml"):
    p = tmp_path / name
    p.write_text(rtoml.dumps(data), encoding="utf-8")
    return load_scenario(p)


def current_grid(path, lat_lon=False, names=("vo", "uo")):
    """A 0.1 m/s northward, 0.2 m/s eastward current on a grid covering the base space."""
    if lat_lon:
        coords = {"lat": np.linspace(44.999, 45.002, 4), "lon": np.linspace(9.998, 10.003, 5)}
    else:
        coords = {"x": np.linspace(-10.0, 110.0, 4), "y": np.linspace(-10.0, 110.0, 5)}
    dims = tuple(coords)
    ds = xr.Dataset(
        {
            names[0]: (dims, np.full((4, 5), 0.1), {"units": "m/s"}),
            names[1]: (dims, np.full((4, 5), 0.2), {"units": "m/s"}),
            **({"w_up": (dims, np.zeros((4, 5)), {"units": "m/s"})} if len(names) > 2 else {}),
        },
        coords=coords,
    )
    ds.to_netcdf(path)
    return str(path)


def timed_current_grid(path):
    """A current on x, y and time (0 and 100 s) that turns from north to east."""
    coords = {"x": np.linspace(-10.0, 110.0, 4), "y": np.linspace(-10.0, 110.0, 5),
              "time": [0.0, 100.0]}  # fmt: skip
    dims = tuple(coords)
    turn = np.broadcast_to(np.array([0.0, 1.0]), (4, 5, 2))
    ds = xr.Dataset(
        {
            "vo": (dims, 0.1 * (1 - turn), {"units": "m/s"}),
            "uo": (dims, 0.1 * turn, {"units": "m/s"}),
        },
        coords=coords,
    )
    ds.to_netcdf(path)
    return str(path)


def latlon_bathymetry(path):
    """A 60 m deep lat/lon bathymetry around ORIGIN (needs an origin to become metres)."""
    ds = xr.Dataset(
        {"depth": (("lat", "lon"), np.full((4, 5), 60.0))},
        coords={"lat": np.linspace(44.999, 45.002, 4), "lon": np.linspace(9.998, 10.003, 5)},
    )
    ds.to_netcdf(path)
    return str(path)


SPHERE = {"type": "sphere", "center": [50.0, 50.0, 30.0], "radius": 5.0}
BOX = {"type": "box", "lower": [40.0, 40.0, 30.0], "upper": [60.0, 60.0, 40.0]}
LAYERS = [{"depth": 0.0, "velocity": [0.1, 0.0, 0.0]}, {"depth": 50.0, "velocity": [0.0, 0.1, 0]}]
GRID_SEABED = {"x": [0.0, 100.0], "y": [0.0, 100.0], "depth": [[45.0, 45.0], [46.0, 46.0]]}


def example(name: str, tmp_path) -> dict:
    """A valid value for the key ``name`` (with the keys it goes with) as a patch of base()."""
    frame = {"frame.origin": ORIGIN}
    cur_file = {"current.file": current_grid(tmp_path / "c.nc")}
    vehicle_params = {f"vehicle.{k.leaf}": 1.1 * k.default for k in SCENARIO_KEYS
                      if k.table == "vehicle" and k.leaf not in ("model", "speed")}  # fmt: skip
    examples = {
        "name": {"name": "renamed"},
        "description": {"description": "a scene"},
        "space": {"space": {"lower": [0.0, 0.0, 0.0], "upper": [120.0, 110.0, 60.0]}},
        "mission": {"mission": {"start": [5.0, 5.0, 5.0], "goal": [9.0, 9.0, 9.0], "waypoints": 1}},
        "obstacles": {"obstacles": [SPHERE, BOX]},
        "seabed": {"seabed": {"depth": 45.0}},
        "current": {"current": {"uniform": [0.1, 0.0, 0.0]}},
        "frame": frame,
        "vehicle": {"vehicle": {}},
        "space.lower": {"space.lower": [-5.0, 0.0, 0.0]},
        "space.lower_geo": {**frame, "space.lower": DROP, "space.lower_geo": [*ORIGIN, 0.0]},
        "space.upper": {"space.upper": [100.0, 100.0, 60.0]},
        "space.upper_geo": {**frame, "space.upper": DROP,
                            "space.upper_geo": [45.001, 10.0015, 50.0]},
        "mission.start": {"mission.start": [12.0, 10.0, 20.0]},
        "mission.start_geo": {**frame, "mission.start": DROP,
                              "mission.start_geo": [45.0001, 10.0001, 20.0]},
        "mission.goal": {"mission.goal": [90.0, 80.0, 20.0]},
        "mission.goal_geo": {**frame, "mission.goal": DROP,
                             "mission.goal_geo": [45.0008, 10.0011, 20.0]},
        "mission.waypoints": {"mission.waypoints": 4},
        "mission.safety_margin": {"mission.safety_margin": 2.0},
        "mission.max_turn_deg": {"mission.max_turn_deg": 45.0},
        "mission.max_pitch_deg": {"mission.max_pitch_deg": 20.0},
        "mission.min_depth": {"mission.min_depth": 5.0},
        "mission.min_altitude": {"mission.min_altitude": 5.0},
        "obstacles[].type": {"obstacles": [SPHERE]},
        "obstacles[].center": {"obstacles": [SPHERE]},
        "obstacles[].center_geo": {**frame, "obstacles": [
            {"type": "sphere", "center_geo": [45.0004, 10.0006, 30.0], "radius": 5.0}]},
        "obstacles[].radius": {"obstacles": [SPHERE]},
        "obstacles[].lower": {"obstacles": [BOX]},
        "obstacles[].lower_geo": {**frame, "obstacles": [
            {"type": "box", "lower_geo": [45.0004, 10.0004, 30.0], "upper": [60.0, 60.0, 40.0]}]},
        "obstacles[].upper": {"obstacles": [BOX]},
        "obstacles[].upper_geo": {**frame, "obstacles": [
            {"type": "box", "lower": [40.0, 40.0, 30.0], "upper_geo": [45.0005, 10.0007, 40.0]}]},
        "seabed.depth": {"seabed.depth": 45.0},
        "seabed.x": {"seabed": GRID_SEABED},
        "seabed.y": {"seabed": GRID_SEABED},
        # a scenario file's relative names are relative to its folder: the shipped file by path
        "seabed.file": {"seabed.file": str(SHIPPED_BATHYMETRY)},
        "seabed.variable": {"seabed.file": str(SHIPPED_BATHYMETRY), "seabed.variable": "depth"},
        "seabed.origin": {"seabed.file": latlon_bathymetry(tmp_path / "b.nc"),
                          "seabed.origin": ORIGIN},
        "current.uniform": {"current.uniform": [0.1, 0.2, 0.0]},
        "current.layers": {"current.layers": LAYERS},
        "current.file": cur_file,
        "current.origin": {"current.file": current_grid(tmp_path / "ll.nc", lat_lon=True),
                           "current.origin": ORIGIN},
        "current.variables": {**cur_file, "current.variables": {"north": "vo"}},
        "current.start": {"current.file": timed_current_grid(tmp_path / "t.nc"),
                          "current.start": 50.0},
        "current.layers[].depth": {"current.layers": LAYERS},
        "current.layers[].velocity": {"current.layers": LAYERS},
        **{f"current.variables.{comp}": {
            "current.file": current_grid(tmp_path / "n.nc", names=("v_n", "v_e", "w_up")),
            "current.variables": {"north": "v_n", "east": "v_e", "up": "w_up"}}
           for comp in ("north", "east", "up")},
        "frame.origin": frame,
        "vehicle.model": {"vehicle.model": "remus100"},
        "vehicle.speed": {"vehicle.speed": 1.2},
        **{k: {k: v} for k, v in vehicle_params.items()},
    }  # fmt: skip
    return examples[name]


@pytest.mark.parametrize("name", [k.name for k in SCENARIO_KEYS])
def test_every_schema_key_loads_with_a_valid_value(name, tmp_path):
    patch = example(name, tmp_path)
    s = load(patched(patch), tmp_path)
    # the key was read, not ignored: the scenario differs from the base one, and the value shows
    (tmp_path / "plain").mkdir()
    assert s != load(base(), tmp_path / "plain"), name
    leaf = name.rpartition(".")[2]
    if name in ("mission.safety_margin", "mission.min_depth", "mission.min_altitude"):
        assert getattr(s, leaf) == patch[name]
    elif name in ("mission.max_turn_deg", "mission.max_pitch_deg"):
        assert math.isclose(math.degrees(getattr(s, leaf.replace("_deg", ""))), patch[name])
    elif name.startswith("vehicle.") and name != "vehicle.model":
        spec = s.vehicle
        got = spec.speed if leaf == "speed" else getattr(spec, leaf, None)
        if got is None:
            got = getattr(spec.energy if hasattr(spec.energy, leaf) else spec.params, leaf)
        assert math.isclose(got, patch[name])
    elif name == "vehicle.model":
        assert s.vehicle.model == "remus100"
    elif name.endswith("_geo"):
        assert s.frame is not None and s.frame.origin == tuple(ORIGIN)
    elif name.startswith("current"):
        assert s.current is not None and s.current.max_speed > 0
    elif name.startswith("seabed"):
        assert s.seabed is not None


def minimal_with_table(table: str, tmp_path) -> dict:
    """A valid scenario that has ``table``: the example of the table's first key."""
    if not table:
        return base()
    return patched(example(next(k.name for k in SCENARIO_KEYS if k.table == table), tmp_path))


def _target(data: dict, table: str) -> dict:
    node = data
    for part in table.split(".") if table else []:
        node = node[part.removesuffix("[]")]
        node = node[0] if isinstance(node, list) else node
    return node


@pytest.mark.parametrize("table", schema.tables())
def test_every_table_rejects_an_unknown_key_naming_it(table, tmp_path):
    data = minimal_with_table(table, tmp_path)
    _target(data, table)["not_a_key"] = 1.0
    with pytest.raises(ValueError) as err:
        load(data, tmp_path)
    where = re.sub(r"\[\]", "[0]", table)
    named = f"{where}.not_a_key" if table else "not_a_key"
    msg = str(err.value)
    assert f"{named} = 1.0: unknown key (known: " in msg and "s.toml" in msg, msg
    known = msg.rpartition("(known: ")[2].rstrip(")").split(", ")
    kind = data["obstacles"][0]["type"] if table == "obstacles[]" else None
    assert set(known) == schema.keys_of(table, kind)


def test_obstacle_keys_depend_on_the_type(tmp_path):
    data = patched({"obstacles": [{**SPHERE, "lower": [0.0, 0.0, 0.0]}]})
    with pytest.raises(ValueError, match=r"obstacles\[0\]\.lower = \[0\.0, 0\.0, 0\.0\]: unknown"):
        load(data, tmp_path)
    assert schema.obstacle_types() == ("sphere", "box")


def rendered_rows() -> dict[str, list[str]]:
    """The generated key table's rows: key name -> [type, unit, default, rule, meaning]."""
    rows = {}
    for line in docs_hooks().scenario_keys_markdown().splitlines():
        m = re.match(r"\| `([^`]+)`(?: \(\w+\))? \| (.*) \|$", line)
        if m:
            rows[m[1]] = re.split(r"(?<!\\) \| ", m[2])
    return rows


def test_rendered_table_lists_every_key_once_and_the_guide_shows_it():
    rows = rendered_rows()
    assert list(rows) == [k.name for k in SCENARIO_KEYS]
    for k in SCENARIO_KEYS:
        assert len(rows[k.name]) == 5 and all(rows[k.name]), k.name
        assert k.meaning in rows[k.name][4].replace("\\|", "|")
    page = (ROOT / "docs" / "guide" / "scenario-format.md").read_text(encoding="utf-8")
    assert "<!-- auvopt:scenario-keys -->" in page
    assert "| `mission.safety_margin` |" not in page  # no hand-written copy of the table
    assert "| `obstacles[].radius` (sphere) |" in docs_hooks().expand_markers(page)


def effective(s, name: str):
    """What the scenario ``s`` uses for the key ``name`` (in the file's units)."""
    table, _, leaf = name.rpartition(".")
    if table == "mission":
        return math.degrees(getattr(s, leaf[:-4])) if leaf.endswith("_deg") else getattr(s, leaf)
    if table == "vehicle":
        if leaf in ("model", "speed"):
            return getattr(s.vehicle, leaf)
        if hasattr(s.vehicle.energy, leaf):
            return getattr(s.vehicle.energy, leaf)
        return getattr(s.vehicle.params, leaf, None) or getattr(s.vehicle, leaf)
    return getattr(s, leaf)


def _shown(cell: str):
    m = re.match(r'`"?([^`"]*)"?`', cell)
    assert m, cell
    try:
        return float(m[1])
    except ValueError:
        return m[1]


def test_table_defaults_are_what_a_scenario_without_the_key_gets(tmp_path):
    rows = rendered_rows()
    plain = load(base(), tmp_path)
    with_vehicle = load(patched({"vehicle": {}}), tmp_path)
    valued = [k for k in SCENARIO_KEYS if k.default not in (REQUIRED, OPTIONAL)]
    assert {k.name for k in valued} >= {"mission.safety_margin", "mission.max_turn_deg",
                                        "vehicle.speed", "vehicle.m11", "description"}  # fmt: skip
    for k in valued:
        s = with_vehicle if k.table == "vehicle" else plain
        shown = _shown(rows[k.name][2])
        got = effective(s, k.name)
        if isinstance(got, float):  # radians and back: equal to rounding
            assert math.isclose(shown, got, rel_tol=1e-12), k.name
            assert math.isclose(got, k.default, rel_tol=1e-12), k.name
        else:
            assert shown == got == k.default, k.name
    # keys whose default is what their absence means
    assert plain.name == "s" and "file's stem" in rows["name"][2]
    assert (plain.seabed, plain.current, plain.frame, plain.vehicle) == (None, None, None, None)
    assert plain.spheres == () and plain.boxes == ()


def test_dataclass_defaults_are_the_schema_defaults():
    from auvopt import Scenario

    s = Scenario("t", (0, 0, 0), (10, 10, 10), (1, 1, 1), (9, 9, 9), 1)
    assert s.safety_margin == schema.default_of("mission.safety_margin")
    assert math.degrees(s.max_turn) == pytest.approx(schema.default_of("mission.max_turn_deg"))
    assert math.degrees(s.max_pitch) == pytest.approx(schema.default_of("mission.max_pitch_deg"))
    assert (s.min_depth, s.min_altitude, s.description) == (0.0, 0.0, "")
    with pytest.raises(ValueError, match="mission.start has no default value"):
        schema.default_of("mission.start")


def test_vehicle_keys_are_the_model_parameters_and_limits():
    from dataclasses import fields

    from auvopt.vehicle.energy import EnergyParams
    from auvopt.vehicle.params import AUVParams

    names = {f.name for f in fields(AUVParams)} | {"tau_u_max", "tau_q_max", "tau_r_max"}
    power = {f.name for f in fields(EnergyParams)}
    assert schema.keys_of("vehicle") == names | power | {"model", "speed"}


def test_schema_is_well_formed():
    names = [k.name for k in SCENARIO_KEYS]
    assert len(set(names)) == len(names)
    for table in schema.tables()[1:]:  # every table and array of tables has its own row
        assert table.removesuffix("[]") in names, table
    assert schema.geo_twins("mission") == ("start", "goal")
    assert schema.key("mission.start_geo").type == "[lat, lon, depth]"
    for bad in ({"name": "Mission.X"}, {"name": "mission.x", "meaning": ""},
                {"name": "mission.x", "kind": "sphere"}):  # fmt: skip
        fields = {"name": "x", "type": "number", "unit": "m", "default": 0.0, "rule": "≥ 0",
                  "meaning": "m", **bad}  # fmt: skip
        with pytest.raises(ValueError, match="scenario key"):
            schema.Key(**fields)
