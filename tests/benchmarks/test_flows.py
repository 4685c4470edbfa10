"""The flow benchmark's reference side: closed forms, the committed references, the scenes."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from auvopt.benchmarks import flows
from auvopt.benchmarks.flow_scenes import CASES_DIR, field_metres, scene_path
from auvopt.benchmarks.zermelo import (
    CATALOGUE,
    VEHICLE_SPEED,
    flow,
    linear_shear_time,
    polyline_time,
    refine,
    uniform_time,
)
from auvopt.planning.scenario import load_scenario

REF = flows.reference()
DABRY = [n for n, e in REF.items() if e["source"] == "dabry"]


def test_shooting_reproduces_zermelo_linear_shear_closed_form():
    case = flow("linear")
    exact = linear_shear_time(1.0, 1.0) / case.time_scale
    _, T, miss = refine(case, [0.3], 0.6)
    assert miss < 1e-10
    assert T == pytest.approx(exact, rel=1e-9)
    # the closed form itself: D = asinh(u) + u sqrt(1 + u^2) with u = tan th0 = s T / 2
    u = linear_shear_time(1.0, 1.0) / 2
    assert math.asinh(u) + u * math.sqrt(1 + u * u) == pytest.approx(1.0, abs=1e-12)
    assert REF["linear"]["t_refined"] == pytest.approx(exact, rel=1e-8)


def test_uniform_current_reference_is_the_closed_form():
    case = flow("uniform")
    exact = uniform_time(1.0, (0.3, 0.4), (1.0, 0.0)) / case.time_scale
    assert exact == pytest.approx(1.0 / (0.3 + math.sqrt(1 - 0.16)) / case.time_scale)
    assert REF["uniform"]["t_refined"] == pytest.approx(exact, rel=1e-8)


def _gyre_rhs(scale, bl):
    """The Kularatne gyre's state-costate ODE with its Jacobian by hand (scaled units)."""
    k = math.pi

    def f(t, y):
        x = bl + y[:2] * scale
        a, b = k * (x[0] - 0.5), k * (x[1] - 0.5)
        v = np.array((-math.sin(a) * math.cos(b), math.cos(a) * math.sin(b)))
        J = (
            k
            * scale
            * np.array(
                [
                    [-math.cos(a) * math.cos(b), math.sin(a) * math.sin(b)],
                    [-math.sin(a) * math.sin(b), math.cos(a) * math.cos(b)],
                ]
            )
        )
        p = y[2:]
        return np.concatenate((-p / np.linalg.norm(p) + v, -J.T @ p))

    return f


def test_committed_gyre_time_rederived_from_its_costate():
    e = REF["gyre"]
    a = e["initial_heading"][0]
    y0 = np.concatenate((e["x_init_scaled"], [-math.cos(a), -math.sin(a)]))
    scale = e["scaling"]["length_scale"]
    rhs = _gyre_rhs(scale, np.asarray(e["bl"]))
    target = np.asarray(e["x_target_scaled"])

    sol = solve_ivp(
        rhs, (0, 2 * e["t_refined"]), y0, method="Radau", rtol=1e-10, atol=1e-12, dense_output=True
    )
    ts = np.linspace(0.9 * e["t_refined"], 1.1 * e["t_refined"], 20001)
    dist = np.linalg.norm(sol.sol(ts)[:2].T - target, axis=1)
    assert dist.min() < 1e-6
    assert ts[np.argmin(dist)] == pytest.approx(e["t_refined"], abs=2e-5)
    # dabry's own time is the first sample inside its radius, below the exact time
    assert 0 < e["dabry"]["raw_below_refined_pct"] < 10


@pytest.mark.parametrize("name", DABRY)
def test_port_agrees_with_dabry_and_refinement_is_above_raw(name):
    e = REF[name]
    assert e["dabry"]["success"]
    assert e["dabry"]["port_max_abs_error"] < 1e-9
    assert e["miss"] < 1e-9
    assert e["t_refined"] > e["dabry"]["t_raw"]


def test_polyline_time_uniform_and_time_varying_by_hand():
    def uni(t, P):
        return np.broadcast_to((0.3, 0.4, 0.0), np.shape(P)).copy()

    T, ok, _ = polyline_time([[0, 0, 0], [100, 0, 0], [100, 50, 0]], uni, 1.5)
    t1 = 100 / (0.3 + math.sqrt(1.5**2 - 0.4**2))
    t2 = 50 / (0.4 + math.sqrt(1.5**2 - 0.3**2))
    assert ok and T == pytest.approx(t1 + t2, rel=1e-8)

    def ramp(t, P):  # along-track current a t: D = U T + a T^2 / 2
        return np.array([[0.002 * t, 0.0, 0.0]])

    T, ok, _ = polyline_time([[0, 0, 0], [500, 0, 0]], ramp, 1.0, t0=10.0)
    a, U, t0 = 0.002, 1.0, 10.0
    # x(t) = U (t - t0) + a (t^2 - t0^2) / 2 = 500
    t_end = (-U + math.sqrt(U**2 + 2 * a * (500 + U * t0 + a * t0**2 / 2))) / a
    assert ok and T == pytest.approx(t_end - t0, rel=1e-7)

    def strong(t, P):  # cross current above the vehicle's speed: the leg cannot be made good
        return np.array([[0.0, 1.6, 0.0]])

    T, ok, leg = polyline_time([[0, 0, 0], [100, 0, 0]], strong, 1.5)
    assert not ok and math.isinf(T) and leg == 0


@pytest.mark.parametrize("name", list(REF))
def test_scene_current_matches_the_analytic_field(name):
    case = CATALOGUE[name]
    sc = load_scenario(str(scene_path(name)))
    e = REF[name]
    rng = np.random.default_rng(3)
    lo, hi = np.asarray(sc.lower), np.asarray(sc.upper)
    P = lo + rng.random((200, 3)) * (hi - lo)
    t = 0.7 * e["t_refined_s"] if case.unsteady else 0.0
    grid = sc.current.velocity(P, t)
    exact = field_metres(case)(t, P)
    if case.circles:  # point vortices: compare away from the cores
        c = np.array([case.scaled((cx, cy)) for cx, cy, _ in case.circles]) * 1000.0
        far = np.min(np.linalg.norm(P[:, None, :2] - c[None], axis=2), axis=1) > 150.0
        grid, exact = grid[far], exact[far]
    err = np.max(np.linalg.norm(grid - exact, axis=1))
    assert err < 0.05 * max(VEHICLE_SPEED, np.max(np.linalg.norm(exact, axis=1)))
    assert ("t" in sc.current.names) == case.unsteady
    assert np.allclose(sc.start[:2], np.asarray(e["x_init_scaled"])[:2] * case.metres_per_unit)


def test_package_data_is_small():
    total = sum(p.stat().st_size for p in CASES_DIR.iterdir() if p.suffix in (".nc", ".json"))
    assert total < 2_000_000


def test_every_required_case_is_there():
    need = {
        "linear",
        "gyre",
        "three_vortices",
        "point_symmetric_techy2011",
        "big_rankine",
        "moving_vortex",
        "double_gyre_time_dependent",
        "shear_ridge_3d",
        "canyon_jet_3d",
        "uniform",
    }
    assert need <= set(REF)
    for name in ("shear_ridge_3d", "canyon_jet_3d"):
        z = np.asarray(REF[name]["path_scaled"])[:, 2] * REF[name]["scaling"]["length_scale"]
        assert np.ptp(z) > 20.0  # depth matters: the optimum changes depth by over 20 m
        assert REF[name]["path_inside_domain"]


def test_planned_path_cannot_beat_the_optimum():
    r = flows.run(cases=["uniform"], waypoints=[5], track=False)
    row = r["cases"]["uniform"]["rows"][0]
    assert row["true_feasible"]
    assert 1.0 - 1e-9 <= row["ratio"] < 1.01
    assert r["cases"]["uniform"]["polyline_32_ratio"] == pytest.approx(1.0, abs=1e-6)


@pytest.mark.parametrize("name", ["shear_ridge_3d", "canyon_jet_3d", "gyre"])
def test_committed_optimal_path_flies_in_its_time(name):
    """The committed path, flown leg by leg (200 legs) through the analytic field, takes the
    committed optimal time to within the polyline's own excess: never less."""
    e = REF[name]
    case = CATALOGUE[name]
    W = np.asarray(e["path_scaled"]) * case.metres_per_unit
    if W.shape[1] == 2:
        W = np.column_stack((W, np.full(len(W), 5.0)))
    T, ok, _ = polyline_time(W, field_metres(case), VEHICLE_SPEED)
    assert ok
    assert 1.0 - 1e-7 <= T / e["t_refined_s"] < 1.0005


def test_trajectory_truth_of_a_hand_worked_crab_in_a_uniform_current():
    """A straight crossing of a uniform current: the water velocity that makes good the line is
    ``w = g d - c`` with ``g = c.d + sqrt(U^2 - |c_perp|^2)``; flown from a departure of 50 s
    its path takes ``L / g`` and its controls end on the goal. A heading 0.05 rad off misses."""
    from auvopt.planning.zermelo import Trajectory

    c = np.array([0.3, -0.6, 0.0])
    A, B = np.array([0.0, 0.0, 5.0]), np.array([800.0, 600.0, 5.0])
    L = np.linalg.norm(B - A)
    d = (B - A) / L
    g = c @ d + math.sqrt(VEHICLE_SPEED**2 - (c @ c - (c @ d) ** 2))
    w = g * d - c
    n = 6
    t = 50.0 + np.linspace(0.0, L / g, n + 1)

    def traj(psi):
        return Trajectory(
            t=t,
            p=A + np.outer(np.linspace(0.0, 1.0, n + 1), B - A),
            psi=np.full(n, psi),
            theta=np.zeros(n),
            speed=np.full(n, np.linalg.norm(w)),
            energy=0.0,
            arrival_error=0.0,
            success=True,
        )

    def field(_t, P):
        return np.tile(c, (len(np.atleast_2d(P)), 1))

    psi = math.atan2(w[1], w[0])
    good = flows.trajectory_truth(traj(psi), field, B)
    assert np.linalg.norm(w) == pytest.approx(VEHICLE_SPEED)
    assert good["path_s"] == pytest.approx(L / g, rel=1e-8)
    assert good["miss_m"] < 1e-3
    off = flows.trajectory_truth(traj(psi + 0.05), field, B)
    assert off["miss_m"] == pytest.approx(2 * VEHICLE_SPEED * (L / g) * math.sin(0.025), rel=1e-6)
