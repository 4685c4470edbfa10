"""Ocean currents: the [current] table, the CasADi field, the relative-velocity model."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
import xarray as xr
from helpers import scene_toml

import auvopt
from auvopt.benchmarks.best_known import best_known
from auvopt.planning.current import CurrentError, CurrentField, parse_current
from auvopt.planning.scenario import Scenario, load_scenario
from auvopt.sim import TrackingSettings, simulate
from auvopt.sim.integrator import closed_loop
from auvopt.vehicle.current import current_function

BASE = scene_toml(name="c", upper=(400, 300, 100), start=(10, 10, 50), goal=(390, 290, 50),
                  waypoints=3)  # fmt: skip
W1 = np.array([[0.0, 0.0, 50.0], [400.0, 0.0, 50.0]])
X0 = np.array([0.0, 6.0, 53.0, 0.0, 0.3, 1.2, 0.0, 0.0, 0.0, 0.0])


def gyre(x, y, t, A=0.4, eps=0.25, omega=2 * np.pi / 200.0, L=200.0):
    """The classic double gyre (Shadden et al. 2005) on [0, 2L] × [0, L] (m), speeds in m/s."""
    a = eps * np.sin(omega * t)
    X, Y = x / L, y / L
    f = a * X**2 + (1 - 2 * a) * X
    df = 2 * a * X + (1 - 2 * a)
    u = -np.pi * A * np.sin(np.pi * f) * np.cos(np.pi * Y)  # along x (north)
    v = np.pi * A * np.cos(np.pi * f) * np.sin(np.pi * Y) * df  # along y (east)
    return u, v


def write_gyre(path, n=(81, 41)):
    times = np.arange(0.0, 241.0, 20.0)
    x = np.linspace(0.0, 400.0, n[0])
    y = np.linspace(0.0, 200.0, n[1])
    T, X, Y = np.meshgrid(times, x, y, indexing="ij")
    u, v = gyre(X, Y, T)
    depth = np.array([0.0, 100.0])
    shape = (len(times), 2, n[0], n[1])
    ds = xr.Dataset(
        {
            "vo": (("time", "depth", "x", "y"), np.broadcast_to(u[:, None], shape).copy()),
            "uo": (("time", "depth", "x", "y"), np.broadcast_to(v[:, None], shape).copy()),
        },
        coords={"time": times, "depth": depth, "x": x, "y": y},
    )
    ds["vo"].attrs["units"] = "m s-1"
    ds["uo"].attrs["units"] = "m/s"
    ds.to_netcdf(path)
    return path


def scen(text: str, tmp_path, name="s.toml") -> Scenario:
    p = tmp_path / name
    p.write_text(
        BASE.replace("upper = [400.0, 300.0", "upper = [400.0, 200.0").replace("290.0", "190.0")
        + text
    )
    return load_scenario(p)


# --- the table --------------------------------------------------------------------------------
def test_uniform_and_layers_parse_and_round_trip(tmp_path):
    s = scen("[current]\nuniform = [0.1, -0.2, 0.0]\n", tmp_path)
    assert s.current.kind == "uniform"
    np.testing.assert_array_equal(s.current.velocity([[1, 2, 3]]), [[0.1, -0.2, 0.0]])
    assert Scenario.from_toml(s.to_toml()) == s
    text = (
        "[[current.layers]]\ndepth = 0.0\nvelocity = [0.0, 0.4, 0.0]\n"
        "[[current.layers]]\ndepth = 100.0\nvelocity = [0.0, 0.0, 0.0]\n"
    )
    s = scen(text, tmp_path)
    np.testing.assert_allclose(s.current.velocity([[0, 0, 25.0]]), [[0.0, 0.3, 0.0]])
    again = Scenario.from_toml(s.to_toml())
    assert again.current == s.current


def test_shipped_current_scene():
    s = load_scenario("space1_current")
    assert s.current is not None and s.current.kind == "layers"
    assert "space1_current" in auvopt.planning.scenario.shipped_scenarios()
    assert s.current.max_speed == pytest.approx(0.3, abs=1e-3)


@pytest.mark.parametrize(
    ("text", "key", "words"),
    [
        ("[current]\nuniform = [0.1, 0.2]\n", "current.uniform", "three numbers"),
        ("[current]\nuniform = [0.1, 0.2, nan]\n", "current.uniform", "finite"),
        ("[current]\nspeed = 1\n", "current.speed", "unknown key"),
        ("[current]\n", "current", "exactly one"),
        ("[current]\nuniform = [0, 0, 0]\norigin = [1, 2]\n", "current.origin", "only"),
        (
            "[[current.layers]]\ndepth = 0.0\nvelocity = [0, 0, 0]\n"
            "[[current.layers]]\ndepth = 60.0\nvelocity = [0, 0, 0]\n",
            "current.layers",
            "does not cover",
        ),
        (
            "[[current.layers]]\ndepth = 50.0\nvelocity = [0, 0, 0]\n"
            "[[current.layers]]\ndepth = 0.0\nvelocity = [0, 0, 0]\n",
            "current.layers",
            "increasing",
        ),
        ('[current]\nfile = "nope.nc"\n', "current.file", "no such file"),
    ],
)
def test_bad_tables_name_the_key(tmp_path, text, key, words):
    with pytest.raises(ValueError) as err:
        scen(text, tmp_path)
    msg = str(err.value)
    assert "s.toml" in msg and key in msg and words in msg


def _grid_file(path, **over):
    x = np.linspace(-10.0, 410.0, 5)
    y = np.linspace(-10.0, 210.0, 4)
    u = np.ones((5, 4)) * 0.1
    data = {"vo": (("x", "y"), u), "uo": (("x", "y"), 2 * u)}
    data.update(over.pop("data", {}))
    ds = xr.Dataset(data, coords={"x": x, "y": y})
    for v in ds.data_vars:
        ds[v].attrs["units"] = over.get("units", "m/s")
    ds.to_netcdf(path)


@pytest.mark.parametrize(
    ("over", "key", "words"),
    [
        ({"units": "cm/s"}, "units", "m/s"),
        ({"data": {"vo": (("x", "y"), np.full((5, 4), np.nan))}}, "vo", "NaN"),
    ],
)
def test_bad_netcdf_names_the_problem(tmp_path, over, key, words):
    _grid_file(tmp_path / "f.nc", **over)
    with pytest.raises(CurrentError) as err:
        scen('[current]\nfile = "f.nc"\n', tmp_path)
    assert key in str(err.value) and words in str(err.value)


def test_netcdf_variable_and_coverage_errors(tmp_path):
    _grid_file(tmp_path / "f.nc")
    with pytest.raises(CurrentError, match="current.variables.north.*no such variable"):
        scen('[current]\nfile = "f.nc"\nvariables = { north = "v" }\n', tmp_path)
    small = xr.Dataset(
        {"vo": (("x", "y"), np.zeros((2, 2))), "uo": (("x", "y"), np.zeros((2, 2)))},
        coords={"x": [0.0, 100.0], "y": [0.0, 200.0]},
    )
    for v in small.data_vars:
        small[v].attrs["units"] = "m/s"
    small.to_netcdf(tmp_path / "small.nc")
    with pytest.raises(CurrentError, match="does not cover.*x range"):
        scen('[current]\nfile = "small.nc"\n', tmp_path)


def test_lonlat_grid_uses_the_origin(tmp_path):
    lat0, lon0 = 60.0, 5.0
    lat = lat0 + np.linspace(-0.001, 0.005, 7)
    lon = lon0 + np.linspace(-0.001, 0.005, 6)
    LON = np.broadcast_to(lon, (7, 6))
    ds = xr.Dataset(
        {
            "northward_velocity": (("latitude", "longitude"), np.zeros((7, 6))),
            "eastward_velocity": (("latitude", "longitude"), (LON - lon0) * 100.0),
        },
        coords={"latitude": lat, "longitude": lon},
    )
    ds["northward_velocity"].attrs.update(
        units="m s-1", standard_name="northward_sea_water_velocity"
    )
    ds["eastward_velocity"].attrs.update(units="m s-1", standard_name="eastward_sea_water_velocity")
    ds.to_netcdf(tmp_path / "ll.nc")
    with pytest.raises(CurrentError, match="origin"):
        scen('[current]\nfile = "ll.nc"\n', tmp_path)
    s = scen(f'[current]\nfile = "ll.nc"\norigin = [{lat0}, {lon0}]\n', tmp_path)
    # y (east, m) = N cos(lat0) (lon − lon0) π/180 to first order, N the WGS84 prime-vertical
    # radius at lat0 => u_E = 100 (lon − lon0) = 100 y / (N cos lat0 π/180)
    y = 150.0
    N = 6_378_137.0 / np.sqrt(1 - 6.69437999014e-3 * np.sin(np.radians(lat0)) ** 2)
    expect = 100.0 * y / (N * np.cos(np.radians(lat0)) * np.pi / 180.0)
    np.testing.assert_allclose(
        s.current.velocity([[100.0, y, 50.0]])[0], [0, expect, 0], rtol=1e-6, atol=1e-12
    )
    again = Scenario.from_toml(s.to_toml())  # absolute file path in the text
    assert again.current == s.current


# --- the CasADi field -------------------------------------------------------------------------
def test_casadi_interpolant_matches_numpy_on_the_double_gyre(tmp_path):
    write_gyre(tmp_path / "gyre.nc")
    s = scen('[current]\nfile = "gyre.nc"\n', tmp_path)
    f = s.current
    assert f.names == ("x", "y", "z", "t")
    rng = np.random.default_rng(3)
    P = rng.uniform([0, 0, 0], [400, 200, 100], (200, 3))
    t = rng.uniform(0, 300, 200)  # beyond 240 s: held at the last time
    F = current_function(f)
    got = np.array([F(P[i], t[i]).full().ravel() for i in range(200)])
    np.testing.assert_allclose(got, f.velocity(P, t), atol=1e-12)
    # and at the file's times the grid resolves the analytic gyre (5 m spacing) to < 1 %
    t = rng.choice(np.arange(0.0, 241.0, 20.0), 200)
    got = np.array([F(P[i], t[i]).full().ravel() for i in range(200)])
    u, v = gyre(P[:, 0], P[:, 1], t)
    np.testing.assert_allclose(got[:, 0], u, atol=0.01 * 0.4 * np.pi)
    np.testing.assert_allclose(got[:, 1], v, atol=0.01 * 0.4 * np.pi)


def _cvodes_reference(loop, s, W, x0, grid, offset=(0.0, 0.0, 0.0)):
    p = loop.parameter_vector(s, W, current_offset=offset)
    x = ca.SX.sym("x", 10)
    t = ca.SX.sym("t")
    ode = loop.rhs_t(x, 0.0, p, t)
    opts = {"abstol": 1e-11, "reltol": 1e-11}
    F = ca.integrator("cl", "cvodes", {"x": x, "t": t, "ode": ode}, 0.0, grid, opts)
    return np.array(F(x0=x0)["xf"])


@pytest.mark.parametrize("kind", ["uniform", "shear", "gyre"])
def test_rk4_in_a_current_matches_cvodes(tmp_path, kind):
    """The compiled RK4 against cvodes on the same closed loop with the current inside."""
    if kind == "uniform":
        field = CurrentField.uniform([0.2, -0.3, 0.05])
    elif kind == "shear":
        text = (
            "[[current.layers]]\ndepth = 0.0\nvelocity = [0.0, 0.5, 0.0]\n"
            "[[current.layers]]\ndepth = 100.0\nvelocity = [-0.2, -0.1, 0.0]\n"
        )
        field = scen(text, tmp_path).current
    else:
        write_gyre(tmp_path / "gyre.nc")
        field = scen('[current]\nfile = "gyre.nc"\n', tmp_path).current
    s = TrackingSettings()
    r = simulate(W1, settings=s, x0=X0, current=field)
    assert r.current == field.describe()
    loop = closed_loop(s.vehicle, 2, s.chunk, s.backend, current=field)
    grid = np.arange(1, 11) * 20.0
    ref = _cvodes_reference(loop, s, W1, X0, grid)
    got = r.states[np.round(grid / s.dt).astype(int)].T
    np.testing.assert_allclose(got, ref, atol=1e-5)


def test_the_current_carries_the_vehicle():
    """Relative-velocity model: the current adds v_c to the position rates and nothing else."""
    field = CurrentField.uniform([0.3, -0.2, 0.1])
    s = TrackingSettings()
    loop = closed_loop(s.vehicle, 2, s.chunk, s.backend, current=field)
    still = closed_loop(s.vehicle, 2, s.chunk, s.backend)
    p = loop.parameter_vector(s, W1)
    rng = np.random.default_rng(0)
    for _ in range(5):
        scale = np.array([10, 10, 10, 0.2, 1, 1, 0.2, 0.2, 0.1, 0.1])
        x = rng.normal(size=10) * scale + np.array([0, 0, 50] + [0] * 7)
        diff = (loop.rhs(x, 0.0, p) - still.rhs(x, 0.0, p)).full().ravel()
        np.testing.assert_allclose(diff, [0.3, -0.2, 0.1] + [0.0] * 7, atol=1e-12)


def test_zero_current_gives_still_water_results_exactly():
    sc = load_scenario("space1")
    path = best_known("space1")["waypoints"]
    a = simulate(path, sc)
    b = simulate(path, sc, current=[0.0, 0.0, 0.0])
    assert np.array_equal(a.states, b.states) and np.array_equal(a.taus, b.taus)
    assert a.current is None and b.current.startswith("uniform")


def test_still_water_loop_equals_the_unchanged_model_step_by_step():
    """The new loop graph (state rows t, y_int, z_int; current terms) against RK4 of §6's
    AUVModel.f and the controller κ evaluated in Python — today's closed loop, independently."""
    from auvopt.control import controller_function

    s = TrackingSettings()
    r = simulate(W1, settings=s, x0=X0)
    f = auvopt.AUVModel(s.vehicle).f
    kappa = controller_function(s.vehicle)
    c = s.controller_vector()
    x = X0.copy()
    for _ in range(400):

        def rate(y):
            return f(y, kappa(y, W1[0], W1[1], c)[0]).full().ravel()

        k1 = rate(x)
        k2 = rate(x + 0.5 * s.dt * k1)
        k3 = rate(x + 0.5 * s.dt * k2)
        k4 = rate(x + s.dt * k3)
        x = x + s.dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    np.testing.assert_allclose(r.states[400], x, rtol=0, atol=1e-10)


def test_parse_current_rejects_non_table():
    with pytest.raises(CurrentError, match="must be a table"):
        parse_current([1, 2], "f.toml")
