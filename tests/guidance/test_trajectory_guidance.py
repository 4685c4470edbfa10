"""Trajectory-tracking guidance: hand-worked set points, and a planned trajectory flown in time
across a jet twice the vehicle's speed, against the plan integrated independently (scipy)."""

from __future__ import annotations

import dataclasses
import math

import casadi as ca
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from auvopt.guidance.trajectory import reference_point, trajectory_setpoints
from auvopt.planning.current import CurrentField
from auvopt.planning.scenario import Scenario
from auvopt.sim import simulate
from auvopt.sim.simulate import WaypointsError

U = 1.5
LIMIT = math.radians(30.0)


def _setpoints(p, p_ref, w_ff, vc_ref=(0, 0, 0), vc_here=(0, 0, 0), gain=0.2, fb=0.5, u_max=1.8):
    args = [np.asarray(a, dtype=float) for a in (p, p_ref, w_ff, vc_ref, vc_here)]
    return trajectory_setpoints(*args, gain, fb, u_max, LIMIT)


def test_on_the_reference_the_feed_forward_is_the_set_point():
    psi, theta, u = _setpoints([0, 0, 5], [0, 0, 5], [0.0, U, 0.0])
    assert (psi, theta, u) == pytest.approx((math.pi / 2, 0.0, U))


def test_feedback_is_bounded_and_adds_to_the_feed_forward():
    # 10 m right (east) of the reference: K e = (0, -2, 0) m/s, bounded to 0.5 m/s
    psi, theta, u = _setpoints([0, 10, 5], [0, 0, 5], [U, 0.0, 0.0])
    assert psi == pytest.approx(math.atan2(-0.5, U))
    assert u == pytest.approx(math.hypot(U, 0.5))
    # 1 m behind: K e = 0.2 m/s along, inside the bound
    psi, theta, u = _setpoints([-1, 0, 5], [0, 0, 5], [U, 0.0, 0.0])
    assert (psi, u) == pytest.approx((0.0, U + 0.2))
    # far behind: the speed is capped at u_max
    _, _, u = _setpoints([-100, 0, 5], [0, 0, 5], [U, 0.0, 0.0])
    assert u == pytest.approx(1.8)


def test_the_forecast_current_difference_is_compensated():
    # the current at the vehicle is 1 m/s stronger eastward than at the reference point:
    # the water velocity must take 1 m/s of east off the feed-forward
    psi, _, u = _setpoints(
        [0, 0, 5], [0, 0, 5], [U, 0, 0], vc_ref=[0, 2, 0], vc_here=[0, 3, 0], u_max=2.0
    )
    assert psi == pytest.approx(math.atan2(-1.0, U))
    assert u == pytest.approx(math.hypot(U, 1.0))


def test_pitch_is_clipped_and_signed_nose_up_for_a_climb():
    _, theta, _ = _setpoints([0, 0, 50], [0, 0, 50], [0.1, 0.0, -U])  # w_D < 0: upward
    assert theta == pytest.approx(LIMIT)
    _, theta, _ = _setpoints([0, 0, 50], [0, 0, 50], [U, 0.0, U * math.tan(0.1)])
    assert theta == pytest.approx(-0.1)


def test_numpy_and_casadi_give_the_same_set_points():
    rng = np.random.default_rng(3)
    for _ in range(5):
        a = [rng.normal(size=3) * s for s in (20, 20, 1, 2, 2)]
        num = _setpoints(*a)
        sym = [ca.SX.sym(f"a{i}", 3) for i in range(5)]
        f = ca.Function("f", sym, list(trajectory_setpoints(*sym, 0.2, 0.5, 1.8, LIMIT)))
        got = [float(v) for v in f(*a)]
        assert got == pytest.approx([float(v) for v in num], abs=1e-12)


def test_reference_point_is_linear_in_time_and_held_after_the_interval():
    P0, P1 = np.array([0.0, 0.0, 5.0]), np.array([10.0, 20.0, 5.0])
    p, v = reference_point(12.5, 10.0, 20.0, P0, P1)
    np.testing.assert_allclose(p, [2.5, 5.0, 5.0])
    np.testing.assert_allclose(v, [1.0, 2.0, 0.0])
    p, v = reference_point(25.0, 10.0, 20.0, P0, P1)
    np.testing.assert_allclose(p, P1)
    np.testing.assert_allclose(v, 0.0)


# --- a planned trajectory flown in time -------------------------------------------------------
def _jet_scene():
    """A northward jet of 3 m/s (twice the vehicle's speed) centred on y = 500 m."""
    s = Scenario.from_toml(
        """name = "jet"
[space]
lower = [0.0, 0.0, 0.0]
upper = [1500.0, 1000.0, 20.0]
[mission]
start = [100.0, 200.0, 10.0]
goal = [600.0, 800.0, 10.0]
waypoints = 5
"""
    )
    x = np.array([-1.0, 1501.0])
    y = np.linspace(0, 1000, 201)
    values = np.zeros((2, 201, 3))
    values[:, :, 0] = 3.0 * np.exp(-(((y - 500.0) / 150.0) ** 2))[None]
    return dataclasses.replace(
        s, current=CurrentField("grid", ("x", "y"), (x, y), values), toml_text=""
    )


def _plan(s, n=64, T=400.0, depart=0.0):
    """A trajectory across the jet: water velocity due east at U; the jet carries the vehicle
    about 530 m north.  Its nodes, integrated through the field's own interpolation by DOP853."""
    w = np.array([0.0, U, 0.0])

    def rhs(t, p):
        return w + s.current.velocity(p[None], t)[0]

    sol = solve_ivp(
        rhs,
        (depart, depart + T),
        s.start_array,
        method="DOP853",
        rtol=1e-10,
        atol=1e-8,
        dense_output=True,
    )
    t = depart + np.linspace(0.0, T, n + 1)
    return t, sol.sol(t).T, np.tile(w, (n, 1)), sol


def test_a_trajectory_across_a_jet_twice_the_vehicle_speed_is_flown_in_time():
    s = _jet_scene()
    t, P, W, truth = _plan(s)
    assert s.current.max_speed == pytest.approx(2 * U)
    assert P[-1, 0] - P[0, 0] > 500  # the jet carries the plan far north
    s = dataclasses.replace(s, goal=tuple(P[-1]))
    rep = simulate(P, s, guidance="trajectory", reference=(t, W))
    assert rep.verified, rep.status
    # it arrives (within R_acc of the goal, from the planned arrival on) when the plan does
    assert 400.0 - 0.05 <= rep.time_to_goal <= 400.0 * 1.005
    assert np.linalg.norm(rep.states[-1, 0:3] - P[-1]) < 3.0
    # after the start-up (at rest, speeding up) the vehicle is where the plan is, when it is
    late = rep.t > 30.0
    err = np.linalg.norm(rep.states[late, 0:3] - truth.sol(rep.t[late]).T, axis=1)
    assert err.max() < 3.0
    # the reported position error is the planned position (chord) minus the vehicle's
    assert np.abs(rep.path_errors[late]).max() < 3.0


def test_trajectory_flown_from_a_later_departure_in_an_unsteady_field():
    """The same jet switched on at t = 100 s (a time axis): the plan departs at 50 s."""
    base = _jet_scene()
    cur = base.current
    t_axis = np.array([0.0, 100.0, 101.0, 2000.0])
    on = np.array([0.0, 0.0, 1.0, 1.0])
    values = cur.values[:, :, None, :] * on[None, None, :, None]
    s = dataclasses.replace(
        base, current=CurrentField("grid", ("x", "y", "t"), (*cur.axes, t_axis), values)
    )
    t, P, W, truth = _plan(s, depart=50.0)
    s = dataclasses.replace(s, goal=tuple(P[-1]))
    rep = simulate(P, s, guidance="trajectory", reference=(t, W), start_time=50.0)
    assert rep.verified, rep.status
    assert 400.0 - 0.05 <= rep.time_to_goal <= 400.0 * 1.005
    late = rep.t > 30.0
    err = np.linalg.norm(rep.states[late, 0:3] - truth.sol(50.0 + rep.t[late]).T, axis=1)
    assert err.max() < 3.0


def test_trajectory_guidance_needs_a_matching_reference():
    s = _jet_scene()
    t, P, W, _ = _plan(s, n=8)
    with pytest.raises(WaypointsError, match="needs reference"):
        simulate(P, s, guidance="trajectory")
    with pytest.raises(WaypointsError, match="9 times"):
        simulate(P, s, guidance="trajectory", reference=(t, W[:-1]))
    with pytest.raises(WaypointsError, match="start_time"):
        simulate(P, s, guidance="trajectory", reference=(t + 1.0, W))
    with pytest.raises(WaypointsError, match="only with guidance"):
        simulate(P, s, reference=(t, W))
