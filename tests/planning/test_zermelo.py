"""Time along the path, the Zermelo polish, the flow lattice and the flow plan (issue 30)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from auvopt.planning.current import CurrentField
from auvopt.planning.flow_lattice import LatticeSettings, arrival_times, lattice_path
from auvopt.planning.flow_plan import flow_plan
from auvopt.planning.problem import AUVPathProblem
from auvopt.planning.scenario import Scenario, load_scenario
from auvopt.planning.travel_time import travel_times
from auvopt.planning.zermelo import current_interpolant, zermelo_polish
from auvopt.vehicle.energy import EnergyParams

U = 1.5


def _box(lower, upper, start, goal, waypoints=5) -> Scenario:
    return Scenario.from_toml(
        f"""name = "t"
[space]
lower = {list(lower)}
upper = {list(upper)}
[mission]
start = {list(start)}
goal = {list(goal)}
waypoints = {waypoints}
"""
    )


def _in_time(velocity_at_t, t_end=4000.0, n=401) -> CurrentField:
    """A field uniform in space, ``velocity_at_t(t)`` sampled on a time axis (linear between)."""
    t = np.linspace(0.0, t_end, n)
    x, y = np.array([-1e4, 1e4]), np.array([-1e4, 1e4])
    V = np.array([velocity_at_t(tt) for tt in t])  # (n, 3)
    values = np.broadcast_to(V[None, None], (2, 2, n, 3))
    return CurrentField("grid", ("x", "y", "t"), (x, y, t), values)


# --- time along the path ------------------------------------------------------------------------
def test_steady_field_ignores_departure_bit_for_bit():
    s = load_scenario("space1_current")
    rng = np.random.default_rng(3)
    W = rng.uniform(s.lower_array, s.upper_array, (64, 7, 3))
    W[:, 0], W[:, -1] = s.start_array, s.goal_array
    T0, V0 = travel_times(W, s.current, U)
    T1, V1 = travel_times(W, s.current, U, t0=1234.5)
    assert np.array_equal(T0, T1) and np.array_equal(V0, V1)


def test_steady_field_with_a_frozen_time_axis_agrees():
    """The same layers field given as a gridded field with two equal time slices takes the
    time-ordered path and must agree with the steady midpoint rule."""
    s = load_scenario("space1_current")
    c = s.current
    z = c.axes[0]
    x, y, t = np.array([-1.0, 600.0]), np.array([-1.0, 600.0]), np.array([0.0, 1e4])
    values = np.broadcast_to(c.values[None, None, :, None], (2, 2, len(z), 2, 3))
    frozen = CurrentField("grid", ("x", "y", "z", "t"), (x, y, z, t), values)
    assert not frozen.is_steady
    rng = np.random.default_rng(4)
    W = rng.uniform(s.lower_array, s.upper_array, (32, 6, 3))
    T0, V0 = travel_times(W, c, U)
    T1, V1 = travel_times(W, frozen, U, t0=50.0)
    np.testing.assert_allclose(T1, T0, rtol=1e-12)
    np.testing.assert_allclose(V1, V0, rtol=1e-12, atol=1e-15)


def test_along_current_growing_in_time_hand_integrated():
    """u_N = a t along a northward path: L = U T + a T²/2."""
    a, L = 1e-3, 2000.0
    field = _in_time(lambda t: (a * t, 0.0, 0.0))
    W = np.linspace([0.0, 0.0, 10.0], [L, 0.0, 10.0], 21)[None]
    T, V = travel_times(W, field, U)
    exact = (-U + math.sqrt(U * U + 2 * a * L)) / a
    assert V[0] == 0.0
    assert T[0] == pytest.approx(exact, rel=1e-5)
    # second order in the piece length: twice the pieces, a quarter of the error
    W2 = np.linspace([0.0, 0.0, 10.0], [L, 0.0, 10.0], 41)[None]
    T_fine, _ = travel_times(W2, field, U)
    assert abs(T_fine[0] - exact) < abs(T[0] - exact) / 3.5
    # departing later the current is stronger all the way: L = U T + a (t0 T + T²/2)
    t0 = 500.0
    T2, _ = travel_times(W, field, U, t0=t0)
    exact2 = (-(U + a * t0) + math.sqrt((U + a * t0) ** 2 + 2 * a * L)) / a
    assert T2[0] == pytest.approx(exact2, rel=1e-5)


def test_cross_current_growing_in_time_hand_integrated():
    """v_E = b t across a northward path: ds/dt = sqrt(U² − b² t²), integrated in closed form."""
    b, L = 2e-4, 1500.0
    field = _in_time(lambda t: (0.0, b * t, 0.0))
    W = np.linspace([0.0, 0.0, 10.0], [L, 0.0, 10.0], 41)[None]
    T, V = travel_times(W, field, U)

    def s(t):
        r = math.sqrt(U * U - (b * t) ** 2)
        return 0.5 * t * r + U * U / (2 * b) * math.asin(b * t / U)

    exact = brentq(lambda t: s(t) - L, 0.0, U / b * 0.999999)
    assert V[0] == 0.0
    assert T[0] == pytest.approx(exact, rel=1e-5)


# --- the Zermelo polish -------------------------------------------------------------------------
def test_zermelo_uniform_current_closed_form():
    """Uniform current c: the time-optimal path is the straight line, heading constant with the
    water velocity cancelling the cross current: T = L / (c_par + sqrt(U² − c_perp²))."""
    c = np.array([0.3, 0.6, 0.0])
    s = dataclasses.replace(
        _box([0, -600, 0], [1200, 600, 100], [0, 0, 50], [1000, 400, 50]),
        current=CurrentField.uniform(c.tolist()),
        toml_text="",
    )
    d = (s.goal_array - s.start_array) / np.linalg.norm(s.goal_array - s.start_array)
    c_par = float(c @ d)
    c_perp = np.linalg.norm(c - c_par * d)
    T = 1000 * math.hypot(1, 0.4) / (c_par + math.sqrt(U * U - c_perp**2))
    # start from a bent path: the polish must straighten it
    W0 = np.array([s.start, [300.0, 400.0, 60.0], s.goal])
    tr = zermelo_polish(s, W0, speed=U)
    assert tr.success
    assert tr.duration == pytest.approx(T, rel=1e-6)
    w = U * np.column_stack([np.cos(tr.psi) * np.cos(tr.theta), np.sin(tr.psi) * np.cos(tr.theta)])
    w_exact = (c_par + math.sqrt(U * U - c_perp**2)) * d[:2] - c[:2]
    np.testing.assert_allclose(w, np.broadcast_to(w_exact, w.shape), atol=1e-4)
    assert tr.arrival_error < 1e-6


def test_zermelo_linear_shear_closed_form():
    """Zermelo's linear shear ``u_N = −k y`` (Bryson & Ho 1975, §2.7): the costate gives the
    time-optimal heading in closed form, ``tan ψ(t) = tan ψ_0 + k t``.  The end point of that
    extremal after ``T`` (adaptive integration) is the goal; the polish must find ``T``."""
    k, T = U / 2000.0, 1500.0
    psi0 = math.radians(-60.0)

    def rhs(t, p):
        psi = math.atan(math.tan(psi0) + k * t)
        return [U * math.cos(psi) - k * p[1], U * math.sin(psi)]

    sol = solve_ivp(rhs, (0.0, T), [0.0, 0.0], rtol=1e-12, atol=1e-9)
    xf, yf = sol.y[:, -1]
    x, y = np.array([-4000.0, 4000.0]), np.linspace(-4000.0, 4000.0, 81)
    values = np.zeros((2, 81, 3))
    values[:, :, 0] = -k * y[None, :]  # linear in y: the grid's interpolation is exact
    s = dataclasses.replace(
        _box([-4000, -4000, 0], [4000, 4000, 20], [0, 0, 10], [float(xf), float(yf), 10]),
        current=CurrentField("grid", ("x", "y"), (x, y), values),
        toml_text="",
    )
    tr = zermelo_polish(s, np.array([s.start, s.goal]), speed=U)
    assert tr.success and tr.arrival_error < 1e-2
    assert tr.duration == pytest.approx(T, rel=1e-3)
    psi = np.arctan(np.tan(psi0) + k * 0.5 * (tr.t[:-1] + tr.t[1:]))
    np.testing.assert_allclose(tr.psi, psi, atol=0.02)


# --- strong currents: drift -----------------------------------------------------------------------
def _jet_scenario():
    """A northward jet of 3 m/s (twice the vehicle's speed) across the straight line."""
    s = _box([0, 0, 0], [1000, 1000, 20], [0, 200, 10], [600, 800, 10], waypoints=8)
    x = np.array([-1.0, 1001.0])
    y = np.linspace(0, 1000, 101)
    jet = 3.0 * np.exp(-(((y - 500.0) / 150.0) ** 2))
    values = np.zeros((2, 101, 3))
    values[:, :, 0] = jet[None]
    return dataclasses.replace(
        s, current=CurrentField("grid", ("x", "y"), (x, y), values), toml_text=""
    )


def test_current_faster_than_vehicle_is_crossed_by_drifting():
    s = _jet_scenario()
    assert s.current.max_speed > U
    problem = AUVPathProblem(s, objective="time")
    # the straight leg cannot be made good (leg model), yet the goal is reachable
    _, V = travel_times(np.array([[s.start, s.goal]]), s.current, U)
    assert V[0] > 0
    fp = flow_plan(problem, objective="time", speed=U)
    assert fp.feasible
    tr = fp.trajectory
    # independent check: integrate the controls through the field's own (scipy) interpolation
    p = s.start_array.copy()
    for k in range(len(tr.psi)):
        w = U * np.array(
            [
                math.cos(tr.psi[k]) * math.cos(tr.theta[k]),
                math.sin(tr.psi[k]) * math.cos(tr.theta[k]),
                0.0,
            ]
        )
        sol = solve_ivp(
            lambda t, y, w=w: w + s.current.velocity(y[None], t)[0],
            (tr.t[k], tr.t[k + 1]),
            p,
            rtol=1e-10,
            atol=1e-8,
        )
        p = sol.y[:, -1]
    assert np.linalg.norm(p - s.goal_array) < 0.5
    # where the jet is faster than the vehicle, the vehicle is carried (ground speed > U)
    speed = np.linalg.norm(np.diff(tr.p, axis=0), axis=1) / np.diff(tr.t)
    assert speed.max() > U


# --- lattice ----------------------------------------------------------------------------------
def test_lattice_in_still_water_is_near_the_straight_line():
    s = _box([0, 0, 0], [1000, 1000, 20], [0, 0, 10], [1000, 700, 10])
    r = lattice_path(AUVPathProblem(s, objective="time"), speed=U)
    straight = math.hypot(1000, 700) / U
    assert straight <= r.time <= straight * 1.0001  # the direct edge start -> goal exists
    np.testing.assert_allclose(r.waypoints[[0, -1]], [s.start, s.goal])


def test_lattice_goes_with_the_gyre():
    """A steady gyre (clockwise seen from above, NED): going from west to east, the north side
    flows east; the lattice must take it, and the Zermelo polish keep the side."""
    s = _box([0, 0, 0], [1000, 1000, 20], [500, 50, 10], [500, 950, 10], waypoints=8)
    x, y = np.linspace(0, 1000, 41), np.linspace(0, 1000, 41)
    X, Y = np.meshgrid(x, y, indexing="ij")
    A = 1.0
    # stream function psi = A L/pi sin(pi x/L) sin(pi y/L); u_N = dpsi/dy, u_E = -dpsi/dx
    u_n = A * np.sin(np.pi * X / 1000) * np.cos(np.pi * Y / 1000)
    u_e = -A * np.cos(np.pi * X / 1000) * np.sin(np.pi * Y / 1000)
    values = np.stack([u_n, u_e, 0 * u_n], axis=-1)
    s = dataclasses.replace(
        s, current=CurrentField("grid", ("x", "y"), (x, y), values), toml_text=""
    )
    problem = AUVPathProblem(s, objective="time")
    r = lattice_path(problem, speed=U)
    side = np.mean(r.waypoints[1:-1, 0]) - 500.0
    east_on_north = s.current.velocity([[900.0, 500.0, 10.0]])[0, 1]
    assert np.sign(side) == np.sign(east_on_north) * 1.0  # the side where the flow goes east
    fp = flow_plan(problem, objective="time", speed=U)
    assert fp.feasible
    assert np.sign(np.mean(fp.trajectory.p[:, 0]) - 500.0) == np.sign(side)
    assert fp.trajectory.duration < r.time
    straight, V = travel_times(np.array([[s.start, s.goal]]), s.current, U)
    assert V[0] > 0 or fp.trajectory.duration < straight[0]


# --- energy ---------------------------------------------------------------------------------------
def test_energy_optimal_uses_less_energy_time_optimal_is_faster():
    s = _jet_scenario()
    problem = AUVPathProblem(s, objective="time")
    e = EnergyParams()
    ft = flow_plan(problem, objective="time", speed=U, energy=e)
    fe = flow_plan(problem, objective="energy", speed=U, energy=e)
    assert ft.feasible and fe.feasible
    assert fe.trajectory.energy < ft.trajectory.energy
    assert ft.trajectory.duration < fe.trajectory.duration
    assert np.all(fe.trajectory.speed >= e.speed_min - 1e-9)
    assert np.all(fe.trajectory.speed <= e.speed_max + 1e-9)
    # the energy is the integral of the power model over the trajectory's intervals
    dt = np.diff(fe.trajectory.t)
    assert fe.trajectory.energy == pytest.approx(float(np.sum(dt * e.power(fe.trajectory.speed))))


def test_energy_params_validate():
    with pytest.raises(ValueError, match="speed_min"):
        EnergyParams(speed_min=2.0, speed_max=1.0)
    with pytest.raises(ValueError, match="propulsion_k"):
        EnergyParams(propulsion_k=0.0)
    e = EnergyParams(propulsion_k=30.0, hotel_power=60.0)
    assert e.still_water_speed == pytest.approx(1.0)


# --- departure window -----------------------------------------------------------------------------
def test_departure_window_picks_the_favourable_time():
    """An along-track current that reverses in time: +0.8 m/s before 1000 s, −0.8 m/s after
    (linear between 900 and 1100 s).  Leaving early is fastest."""

    def v(t):
        return (float(np.interp(t, [0, 900, 1100, 4000], [0.8, 0.8, -0.8, -0.8])), 0.0, 0.0)

    s = dataclasses.replace(
        _box([0, -300, 0], [1200, 300, 20], [0, 0, 10], [1000, 0, 10]),
        current=_in_time(v),
        toml_text="",
    )
    problem = AUVPathProblem(s, objective="time")
    late = flow_plan(problem, objective="time", speed=U, depart=1200.0)
    best = flow_plan(problem, objective="time", speed=U, depart_window=(0.0, 1200.0))
    assert best.feasible and late.feasible
    assert best.trajectory.departure < 900.0 - 1000.0 / (U + 0.8) + 1.0
    assert best.trajectory.duration == pytest.approx(1000.0 / (U + 0.8), rel=1e-4)
    assert late.trajectory.duration == pytest.approx(1000.0 / (U - 0.8), rel=1e-4)


# --- scenario keys and the command line ---------------------------------------------------------
def _write_unsteady(tmp_path, start=None):
    """A NetCDF current on x, y, time: a northward flow of 0.6 m/s that turns to the east."""
    import xarray as xr

    x, y, t = np.linspace(0, 1000, 11), np.linspace(0, 1000, 11), np.linspace(0, 3000, 7)
    turn = np.clip(t / 3000.0, 0, 1)[None, None, :]
    vo = np.broadcast_to(0.6 * (1 - turn), (11, 11, 7))
    uo = np.broadcast_to(0.6 * turn, (11, 11, 7))
    ds = xr.Dataset(
        {
            "vo": (("x", "y", "time"), vo, {"units": "m/s"}),
            "uo": (("x", "y", "time"), uo, {"units": "m/s"}),
        },
        coords={"x": x, "y": y, "time": t},
    )
    ds.to_netcdf(tmp_path / "flow.nc")
    extra = "" if start is None else f"start = {start}\n"
    text = f"""name = "unsteady"
[space]
lower = [0.0, 0.0, 0.0]
upper = [1000.0, 1000.0, 20.0]
[mission]
start = [100.0, 100.0, 10.0]
goal = [900.0, 700.0, 10.0]
waypoints = 8
[current]
file = "flow.nc"
{extra}
[[obstacles]]
type = "sphere"
center = [500.0, 420.0, 10.0]
radius = 60.0
"""
    path = tmp_path / "unsteady.toml"
    path.write_text(text)
    return path


def test_current_start_shifts_the_time_axis(tmp_path):
    from auvopt.planning.current import CurrentError
    from auvopt.planning.scenario import load_scenario as load

    s0 = load(_write_unsteady(tmp_path))
    s1 = load(_write_unsteady(tmp_path, start=1500.0))
    p = [[500.0, 500.0, 10.0]]
    np.testing.assert_allclose(s1.current.velocity(p, 0.0), s0.current.velocity(p, 1500.0))
    with pytest.raises(CurrentError, match="current.start"):
        load(_write_unsteady(tmp_path, start=-1.0))
    text = (
        (tmp_path / "unsteady.toml")
        .read_text()
        .replace('file = "flow.nc"', "uniform = [0.1, 0, 0]")
    )
    (tmp_path / "u.toml").write_text(text.replace("start = -1.0", "start = 5.0"))
    with pytest.raises(CurrentError, match="only allowed with file"):
        load(tmp_path / "u.toml")


def test_cli_plan_time_in_unsteady_current_then_track(tmp_path):
    import json
    import subprocess
    import sys

    scen = _write_unsteady(tmp_path)

    def cli(*args):
        return subprocess.run(
            [sys.executable, "-m", "auvopt", *map(str, args)],
            capture_output=True,
            text=True,
            timeout=900,
        )

    r = cli("plan", scen, "--objective", "time", "--depart-window", "0,1500", "--evals", "800",
            "--out", tmp_path, "--no-figures")  # fmt: skip
    assert r.returncode == 0, r.stderr
    data = json.loads((tmp_path / "plan.json").read_text())
    traj = data["trajectory"]
    assert 0.0 <= traj["departure"] <= 1500.0
    assert traj["time"] == pytest.approx(traj["t"][-1] - traj["t"][0])
    assert "time-optimal trajectory" in r.stdout
    r = cli("track", tmp_path / "plan.json", "--no-figures")
    assert r.returncode == 0, r.stderr
    tracked = json.loads((tmp_path / "track.json").read_text())
    assert tracked["planned"]["departure"] == traj["departure"]
    assert abs(tracked["planned"]["flown_over_planned"] - 1.0) < 0.01
    for bad in (("--depart-window", "9,1"), ("--depart-window", "a,b")):
        r = cli("plan", scen, "--objective", "time", *bad, "--out", tmp_path)
        assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1
    r = cli("plan", scen, "--depart-window", "0,10", "--out", tmp_path)
    assert r.returncode == 2 and "--depart-window" in r.stderr


def test_lattice_and_polish_change_depth_over_a_wall():
    """A wall across the whole width up to 40 m depth from the floor: the only way is over it,
    a change of depth that the lattice must make within the 30° pitch limit."""
    s = Scenario.from_toml(
        """name = "over"
[space]
lower = [0.0, 0.0, 0.0]
upper = [500.0, 200.0, 100.0]
[mission]
start = [20.0, 100.0, 80.0]
goal = [480.0, 100.0, 80.0]
waypoints = 6
safety_margin = 5.0
[[obstacles]]
type = "box"
lower = [240.0, 0.0, 40.0]
upper = [260.0, 200.0, 100.0]
"""
    )
    problem = AUVPathProblem(s, objective="time")
    r = lattice_path(problem, speed=U)
    assert math.isfinite(r.time)
    P = r.waypoints
    assert np.min(P[:, 2]) <= 35.0  # above the inflated wall's top
    pitch = np.arctan2(np.abs(np.diff(P[:, 2])), np.linalg.norm(np.diff(P[:, :2], axis=0), axis=1))
    assert np.all(pitch <= s.max_pitch + 1e-9)
    assert np.all(problem.segment_inside_length(P[:-1], P[1:]) == 0)
    fp = flow_plan(problem, objective="time", speed=U)
    assert fp.feasible and fp.trajectory.duration < r.time
    assert np.all(np.abs(fp.trajectory.theta) <= s.max_pitch + 1e-6)


# --- the closed loop in a time-varying current --------------------------------------------------
def test_closed_loop_keeps_a_large_gridded_current_out_of_the_compiler():
    from auvopt.sim.integrator import EMBED_LIMIT, closed_loop
    from auvopt.vehicle import AUVParams

    n = int(math.ceil((EMBED_LIMIT / 3 / 4) ** 0.5)) + 1
    x = y = np.linspace(0, 1000, n)
    t = np.linspace(0, 100, 4)
    big = CurrentField("grid", ("x", "y", "t"), (x, y, t), np.full((n, n, 4, 3), 0.1))
    assert big.values.size > EMBED_LIMIT
    assert closed_loop(AUVParams(), 4, chunk=50, backend="auto", current=big).backend == "vm"


def test_flight_samples_the_current_at_the_vehicles_time():
    """u_N(t) along a northward path: slack water until 1000 s, 0.5 m/s with the vehicle after.
    Departing at 1500 s the flight is faster, by about what the leg model predicts."""
    from auvopt.sim import simulate

    field = _in_time(lambda t: (float(np.interp(t, [0, 1000, 1100, 4000], [0, 0, 0.5, 0.5])), 0, 0))
    s = dataclasses.replace(
        _box([0, -200, 0], [1000, 200, 40], [0, 0, 20], [900, 0, 20]), current=field, toml_text=""
    )
    W = np.array([s.start, [450.0, 0.0, 20.0], s.goal])
    slack = simulate(W, s, backend="vm", start_time=0.0)
    flood = simulate(W, s, backend="vm", start_time=1500.0)
    assert slack.reached_goal and flood.reached_goal
    T_slack, _ = travel_times(W[None], field, U, t0=0.0)
    T_flood, _ = travel_times(W[None], field, U, t0=1500.0)
    assert T_flood[0] < 0.8 * T_slack[0]
    ratio = flood.time_to_goal / slack.time_to_goal
    assert ratio == pytest.approx(T_flood[0] / T_slack[0], rel=0.02)


def test_lattice_reaches_the_analytic_cone_of_a_strong_uniform_current():
    """A uniform current 4 U along x: from a point the vehicle reaches exactly the cone of
    half-angle asin(U / |c|) = 14.48° downstream, the straight line at ground speed
    c_par + sqrt(U² - c_perp²) the fastest way to each point of it.  The lattice (48 directions
    where the current exceeds the vehicle) must reach every node within its steepest move in
    the cone (atan(1/4) = 14.04°), no node outside the cone, and no node faster than the
    straight line (exactly as fast along its moves)."""
    c = np.array([4.0 * U, 0.0, 0.0])
    s = _box([0, 0, 0], [1000, 1000, 10], [0, 500, 5], [1000, 500, 5])
    s = dataclasses.replace(s, current=CurrentField("uniform", (), (), c), toml_text="")
    nodes, arrival = arrival_times(AUVPathProblem(s, objective="time"), speed=U)
    D = nodes[:-2] - s.start_array
    L = np.linalg.norm(D, axis=1)
    T = arrival[:-2]
    out = L > 0
    D, L, T = D[out], L[out], T[out]
    d = D / L[:, None]
    c_par = d @ c
    c_perp2 = np.maximum(c @ c - c_par**2, 0.0)
    angle = np.degrees(np.arctan2(np.abs(D[:, 1]), D[:, 0]))
    in_cone = (angle <= math.degrees(math.asin(U / np.linalg.norm(c)))) & (c_perp2 < U**2)
    ground = c_par + np.sqrt(np.maximum(U**2 - c_perp2, 0.0))
    straight = np.full(L.shape, np.inf)
    straight[in_cone] = L[in_cone] / ground[in_cone]
    within_moves = 4 * np.abs(D[:, 1]) <= D[:, 0] + 1e-9
    assert np.all(np.isfinite(T[within_moves]))
    assert np.all(np.isinf(T[~in_cone]))
    assert np.all(T[np.isfinite(T)] >= straight[np.isfinite(T)] * (1 - 1e-9))
    on_move = within_moves & (
        (np.abs(D[:, 1]) < 1e-9) | (np.abs(4 * np.abs(D[:, 1]) - D[:, 0]) < 1e-9)
    )
    np.testing.assert_allclose(T[on_move], straight[on_move], rtol=1e-9)
    # 16 directions (radius 2) reach only the current's own line: the cone is narrower
    narrow = LatticeSettings(strong_radius=2)
    _, a16 = arrival_times(AUVPathProblem(s, objective="time"), speed=U, settings=narrow)
    assert np.sum(np.isfinite(a16)) < np.sum(np.isfinite(arrival)) / 4


def test_bspline_current_is_casadis_own_interpolating_spline():
    """The B-spline current from scipy's coefficients is the spline CasADi's interpolant fits
    (a non-uniform 2D grid), and it interpolates the grid values."""
    import casadi as ca

    rng = np.random.default_rng(5)
    axes = [np.linspace(0.0, 900.0, 19), np.sort(np.r_[0.0, rng.uniform(0, 400, 11), 400.0])]
    values = rng.normal(size=(19, 13, 3))
    own = current_interpolant(CurrentField("grid", ("x", "y"), tuple(axes), values))
    assert own.name() == "v_c_bspline"
    fitted = ca.interpolant("fit", "bspline", axes, np.moveaxis(values, -1, 0).ravel(order="F"))
    P = np.column_stack([rng.uniform(0, 900, 50), rng.uniform(0, 400, 50), np.zeros(50)])
    got = np.array([np.asarray(own(p, 0.0)).ravel() for p in P])
    want = np.array([np.asarray(fitted(p[:2])).ravel() for p in P])
    np.testing.assert_allclose(got, want, atol=1e-7)
    node = np.asarray(own([axes[0][4], axes[1][7], 0.0], 0.0)).ravel()
    np.testing.assert_allclose(node, values[4, 7], atol=1e-12)
