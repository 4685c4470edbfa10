"""Issue 16: the [seabed] table, min_depth / min_altitude, and their exact inside-lengths."""

import math

import numpy as np
import pytest
import xarray as xr
from helpers import scene_toml
from hypothesis import given, settings
from hypothesis import strategies as st

from auvopt import AUVPathProblem, Scenario, ScenarioError, load_scenario
from auvopt.planning import geometry, kernel
from auvopt.planning.hazards import (
    hazard_lengths,
    hazard_lengths_numpy,
    path_hazards,
    scenario_hazards,
    segment_hazard_length,
)
from auvopt.planning.scenario import shipped_scenarios
from auvopt.planning.seabed import Seabed

BASE = scene_toml(upper=(100, 100, 60), start=(5, 5, 20), goal=(95, 95, 20), waypoints=2,
                  min_depth=5.0, min_altitude=4.0)  # fmt: skip
GRID = """[seabed]
x = [0.0, 50.0, 100.0]
y = [0.0, 100.0]
depth = [[40.0, 40.0], [20.0, 30.0], [40.0, 45.0]]
"""


def _scenario(text, tmp_path=None, name="t.toml"):
    if tmp_path is None:
        return Scenario.from_toml(text)
    p = tmp_path / name
    p.write_text(text)
    return load_scenario(p)


def _dense(A, B, seabed_fn, min_depth, h, n=100_001):
    """Independent check: the fraction of n evenly spaced samples in each hazard, times length."""
    t = np.linspace(0.0, 1.0, n)[:, None, None]
    P = A[None] + t * (B - A)[None]
    seg = np.linalg.norm(B - A, axis=-1)
    shallow = (P[..., 2] < min_depth).mean(axis=0) * seg
    deep = (P[..., 2] + h - seabed_fn(P[..., 0], P[..., 1]) > 0).mean(axis=0) * seg
    return np.column_stack([shallow, deep])


# --- the scenario keys -------------------------------------------------------------------------
def test_inline_grid_is_bilinear_between_nodes():
    s = _scenario(BASE + GRID)
    assert s.min_depth == 5.0 and s.min_altitude == 4.0
    b = s.seabed
    # hand-worked: at (25, 50) u = 0.5 in cell 0, v = 0.5: mean of 40, 40, 20, 30
    assert math.isclose(float(b.depth_at(25.0, 50.0)), (40 + 40 + 20 + 30) / 4)
    assert float(b.depth_at(50.0, 0.0)) == 20.0 and float(b.depth_at(100.0, 100.0)) == 45.0
    # linear along a grid line
    assert math.isclose(float(b.depth_at(50.0, 25.0)), 22.5)


def test_flat_depth_and_round_trip_through_toml():
    s = _scenario(BASE + "[seabed]\ndepth = 50.0\n")
    assert float(s.seabed.depth_at(1e6, -3.0)) == 50.0
    for sc in (s, _scenario(BASE + GRID)):
        built = Scenario(
            name="t",
            lower=sc.lower,
            upper=sc.upper,
            start=sc.start,
            goal=sc.goal,
            n_waypoints=2,
            min_depth=sc.min_depth,
            min_altitude=sc.min_altitude,
            seabed=sc.seabed,
        )
        again = Scenario.from_toml(built.to_toml())
        assert again == built and again.seabed == sc.seabed


def _write_nc(path, dims, coords, name, values, attrs=None):
    da = xr.DataArray(values, dims=dims, coords=coords, name=name, attrs=attrs or {})
    da.to_dataset().to_netcdf(path, engine="scipy")


def test_netcdf_depth_on_xy_relative_to_the_scenario_file(tmp_path):
    x, y = np.array([0.0, 50.0, 100.0]), np.array([0.0, 100.0])
    d = np.array([[40.0, 40.0], [20.0, 30.0], [40.0, 45.0]])
    # stored (y, x) with y descending: the reader must transpose and sort by name
    _write_nc(tmp_path / "b.nc", ("y", "x"), {"y": y[::-1], "x": x}, "depth", d.T[::-1])
    s = _scenario(BASE + '[seabed]\nfile = "b.nc"\n', tmp_path)
    assert s.seabed == Seabed(x, y, d)


def test_netcdf_gebco_elevation_on_lat_lon(tmp_path):
    lat = np.array([10.0, 10.001, 10.002])
    lon = np.array([20.0, 20.002])
    elev = -np.array([[40.0, 40.0], [20.0, 30.0], [40.0, 45.0]])
    _write_nc(tmp_path / "g.nc", ("lat", "lon"), {"lat": lat, "lon": lon}, "elevation", elev)
    text = BASE.replace("100.0, 100.0, 60.0", "200.0, 200.0, 60.0").replace(
        "[95.0, 95.0", "[195.0, 195.0"
    )
    text += '[seabed]\nfile = "g.nc"\norigin = [10.0, 20.0]\n'
    s = _scenario(text, tmp_path)
    # WGS84 radii of curvature at lat0 (meridian M, prime vertical N), to first order in the
    # small offsets (a few mm over these 0.002 degrees)
    a, e2, phi = 6_378_137.0, 6.69437999014e-3, math.radians(10.0)
    M = a * (1 - e2) / (1 - e2 * math.sin(phi) ** 2) ** 1.5
    N = a / math.sqrt(1 - e2 * math.sin(phi) ** 2)
    np.testing.assert_allclose(s.seabed.x, M * np.radians(lat - 10.0), atol=0.01)
    np.testing.assert_allclose(s.seabed.y, N * math.cos(phi) * np.radians(lon - 20.0), atol=0.01)
    np.testing.assert_array_equal(s.seabed.depth, -elev)
    with pytest.raises(ScenarioError, match="origin"):
        _scenario(text.replace("origin = [10.0, 20.0]\n", ""), tmp_path)


@pytest.mark.parametrize(
    "extra, key, words",
    [
        ("[seabed]\ndepth = 50.0\nx = [0.0, 100.0]\n", "seabed.x", "flat"),
        ("[seabed]\nfoo = 1\n", "seabed.foo", "unknown key"),
        ("[seabed]\nx = [0.0, 100.0]\ny = [0.0, 100.0]\n", "seabed.depth", "missing"),
        (GRID.replace("[40.0, 45.0]]", "[40.0]]"), "seabed.depth", "3 x 2"),
        (GRID.replace("50.0, 100.0]", "50.0, 40.0]"), "seabed.x", "increasing"),
        (GRID.replace("x = [0.0, ", "x = [10.0, "), "seabed", "cover the space"),
        (GRID.replace("[40.0, 40.0], [20", "[-10.0, 40.0], [20"), "mission.start", "no water"),
        (GRID.replace("[40.0, 40.0], [20", "[22.0, 40.0], [20"), "mission.start", "min_altitude"),
        ("[seabed]\nfile = 'missing.nc'\n", "seabed.file", "no such file"),
        ("[seabed]\ndepth = 50.0\nvariable = 'z'\n", "seabed.variable", "only allowed"),
        (GRID.replace("45.0]]", "nan]]"), "seabed.depth", "finite"),
        ("[seabed]\ndepth = inf\n", "seabed.depth", "finite"),
        ("[seabed]\nfile = 'b.nc'\norigin = [95.0, 0.0]\n", "seabed.origin", "lat0"),
    ],
)
def test_bad_seabed_tables_name_file_key_and_value(tmp_path, extra, key, words):
    with pytest.raises(ScenarioError, match=words) as info:
        _scenario(BASE + extra, tmp_path)
    assert info.value.key == key and str(tmp_path / "t.toml") in str(info.value)


@pytest.mark.parametrize(
    "old, new, key",
    [
        ("min_depth = 5.0", "min_depth = -1.0", "mission.min_depth"),
        ("min_altitude = 4.0", "min_altitude = nan", "mission.min_altitude"),
        ("min_depth = 5.0", "min_depth = 25.0", "mission.start"),
        ("min_altitude = 4.0", "min_altitude = 45.0", "mission.start"),
    ],
)
def test_bad_margins_are_rejected(tmp_path, old, new, key):
    with pytest.raises(ScenarioError) as info:
        _scenario(BASE.replace(old, new), tmp_path)
    assert info.value.key == key


def test_netcdf_with_nan_or_unknown_variable_is_rejected(tmp_path):
    x, y = np.array([0.0, 100.0]), np.array([0.0, 100.0])
    d = np.array([[40.0, np.nan], [40.0, 40.0]])
    _write_nc(tmp_path / "n.nc", ("x", "y"), {"x": x, "y": y}, "depth", d)
    with pytest.raises(ScenarioError, match="NaN") as info:
        _scenario(BASE + '[seabed]\nfile = "n.nc"\n', tmp_path)
    assert info.value.key == "seabed.file" and info.value.value == "n.nc"
    _write_nc(tmp_path / "h.nc", ("x", "y"), {"x": x, "y": y}, "height", d)
    with pytest.raises(ScenarioError, match="no 'depth' or 'elevation'"):
        _scenario(BASE + '[seabed]\nfile = "h.nc"\n', tmp_path)
    cube = np.full((2, 2, 2), 40.0)
    _write_nc(tmp_path / "c.nc", ("x", "y", "t"), {"x": x, "y": y}, "depth", cube)
    with pytest.raises(ScenarioError, match="dimensions") as info:
        _scenario(BASE + '[seabed]\nfile = "c.nc"\n', tmp_path)
    assert info.value.key == "seabed.file"


# --- the inside-lengths ------------------------------------------------------------------------
def test_hand_worked_lengths():
    s = _scenario(BASE + "[seabed]\ndepth = 50.0\n")
    hz = scenario_hazards(s)
    # horizontal at z = 3 over 10 m: all 10 m shallower than 5 m
    # descending from z = 0 to z = 60 over a vertical line: 5 m above 5 m depth, 14 m below 46 m
    A = np.array([[10.0, 10.0, 3.0], [10.0, 10.0, 0.0]])
    B = np.array([[20.0, 10.0, 3.0], [10.0, 10.0, 60.0]])
    out = hazard_lengths(A, B, *hz)
    np.testing.assert_allclose(out, [[10.0, 0.0], [5.0, 14.0]], atol=1e-12)
    np.testing.assert_allclose(segment_hazard_length(A, B, s), [10.0, 19.0], atol=1e-12)


def test_no_hazards_without_the_keys_and_floor_without_seabed():
    assert scenario_hazards(load_scenario("space1")) is None
    s = _scenario(BASE)  # no [seabed]: the floor of the space (z = 60) is the seabed
    A, B = np.array([[10.0, 10.0, 50.0]]), np.array([[90.0, 10.0, 58.0]])
    # 60 - z < 4 for z > 56: the last quarter of the descent
    np.testing.assert_allclose(
        segment_hazard_length(A, B, s), [0.25 * math.hypot(80.0, 8.0)], rtol=1e-12
    )
    np.testing.assert_array_equal(segment_hazard_length(A, B, load_scenario("space2")), [0.0])


@st.composite
def terrain_and_segments(draw):
    nx, ny = draw(st.integers(2, 7)), draw(st.integers(2, 7))
    steps = st.floats(1.0, 40.0)
    gx = np.cumsum([draw(st.floats(-20.0, 20.0))] + [draw(steps) for _ in range(nx - 1)])
    gy = np.cumsum([draw(st.floats(-20.0, 20.0))] + [draw(steps) for _ in range(ny - 1)])
    gd = np.array([[draw(st.floats(0.0, 60.0)) for _ in range(ny)] for _ in range(nx)])
    lo = np.array([gx[0] - 10.0, gy[0] - 10.0, -5.0])
    hi = np.array([gx[-1] + 10.0, gy[-1] + 10.0, 70.0])
    pts = st.tuples(*(st.floats(float(a), float(b)) for a, b in zip(lo, hi, strict=True)))
    A = np.array([draw(pts) for _ in range(4)])
    B = np.array([draw(pts) for _ in range(4)])
    # also segments along grid lines and vertical ones
    A[1, 0] = B[1, 0] = gx[draw(st.integers(0, nx - 1))]
    B[2, :2] = A[2, :2]
    return gx, gy, gd, A, B, draw(st.floats(0.0, 20.0)), draw(st.floats(0.0, 15.0))


@settings(max_examples=60, deadline=None)
@given(terrain_and_segments())
def test_inside_lengths_match_dense_sampling(case):
    gx, gy, gd, A, B, min_depth, h = case
    exact = hazard_lengths(A, B, gx, gy, gd, min_depth, h)
    n = 100_001
    dense = _dense(A, B, lambda x, y: Seabed(gx, gy, gd).depth_at(x, y), min_depth, h, n)
    seg = np.linalg.norm(B - A, axis=-1)[:, None]
    # a sampled indicator is off by at most a sample spacing per crossing (<= 4 per cell)
    crossings = 2 + 4 * (len(gx) + len(gy))
    assert np.all(np.abs(exact - dense) <= crossings * seg / (n - 1) + 1e-9)
    assert np.all(exact >= 0) and np.all(exact <= seg + 1e-9)


@settings(max_examples=60, deadline=None)
@given(terrain_and_segments())
def test_kernel_equals_numpy_reference(case):
    gx, gy, gd, A, B, min_depth, h = case
    np.testing.assert_allclose(
        hazard_lengths(A, B, gx, gy, gd, min_depth, h),
        hazard_lengths_numpy(A, B, gx, gy, gd, min_depth, h),
        rtol=0,
        atol=1e-10,
    )


def test_kernel_equals_numpy_on_a_large_random_terrain():
    rng = np.random.default_rng(3)
    gx, gy = np.linspace(0, 500, 121), np.linspace(0, 500, 97)
    gd = 60 + 30 * rng.standard_normal((121, 97))
    A = rng.uniform([-20, -20, 0], [520, 520, 120], (20_000, 3))
    B = rng.uniform([-20, -20, 0], [520, 520, 120], (20_000, 3))
    fast = hazard_lengths(A, B, gx, gy, gd, 10.0, 5.0)  # parallel kernel (>= PARALLEL_FROM)
    ref = hazard_lengths_numpy(A, B, gx, gy, gd, 10.0, 5.0)
    np.testing.assert_allclose(fast, ref, rtol=0, atol=1e-10)
    assert fast[:, 1].max() > 0 and fast[:, 0].max() > 0


# --- the problem -------------------------------------------------------------------------------
WITHOUT_HAZARDS = [n for n in shipped_scenarios() if scenario_hazards(load_scenario(n)) is None]


def test_the_paper_scenes_have_no_hazards():
    assert {"space1", "space2", "narrow", "forest"} <= set(WITHOUT_HAZARDS)


@pytest.mark.parametrize("name", WITHOUT_HAZARDS)
def test_scenes_without_the_keys_score_exactly_as_before(name):
    s = load_scenario(name)
    rng = np.random.default_rng(0)
    for form in ("penalty", "constrained"):
        p = AUVPathProblem(s, form=form)
        X = rng.uniform(p.xl, p.xu, (64, p.n_var))
        out = {}
        p._evaluate(X, out)
        W = p.decode_population(X)
        raw = kernel.evaluate_paths(
            W, *p.obstacles.spheres, *p.obstacles.boxes, s.max_turn, s.max_pitch
        )
        length, F2, inside, v_psi, v_theta = raw.T
        V = inside / p.L_SE + v_psi + v_theta
        feas = V <= geometry.FEASIBILITY_TOL
        if form == "penalty":
            F = length / p.L_SE + 0.1 * F2 + 100.0 * (np.where(feas, 0.0, 1.0) + V)
            np.testing.assert_array_equal(out["F"][:, 0], F)
        else:
            assert p.n_ieq_constr == 3
            G = np.column_stack([inside / p.L_SE, v_psi, v_theta])
            np.testing.assert_array_equal(out["G"], np.where(feas[:, None], 0.0, G))


def test_problem_adds_the_hazards_to_v_and_to_g():
    s = _scenario(BASE + GRID)
    rng = np.random.default_rng(1)
    for backend in ("numba", "numpy"):
        p = AUVPathProblem(s, form="constrained", backend=backend)
        X = rng.uniform(p.xl, p.xu, (32, p.n_var))
        t = p.terms(X)
        hz = path_hazards(p.decode_population(X), scenario_hazards(s), "numpy") / p.L_SE
        np.testing.assert_allclose(t["V_depth"], hz[:, 0], atol=1e-12)
        np.testing.assert_allclose(t["V_altitude"], hz[:, 1], atol=1e-12)
        np.testing.assert_allclose(
            t["V"], t["V_O"] + t["V_psi"] + t["V_theta"] + hz.sum(axis=1), atol=1e-12
        )
        out = {}
        p._evaluate(X, out)
        assert out["G"].shape == (32, 5)
    # a path at 15 m depth over a seabed at >= 20 m keeps both margins: feasible
    p = AUVPathProblem(s)
    x = np.array([35.0, 35.0, 15.0, 65.0, 65.0, 15.0])
    r = p.report(x)
    assert r.V_depth == 0 and r.V_altitude == 0 and r.feasible
    shallow = p.report(np.array([35.0, 35.0, 3.0, 65.0, 65.0, 3.0]))
    deep = p.report(np.array([35.0, 35.0, 35.0, 65.0, 65.0, 35.0]))
    assert shallow.V_depth > 0 and shallow.V_altitude == 0 and not shallow.feasible
    assert deep.V_altitude > 0 and deep.V_depth == 0 and not deep.feasible
    assert deep.F > 100.0  # the penalty form counts it
