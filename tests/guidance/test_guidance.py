"""Lookahead guidance (§7) and the Lyapunov controller's exact rate derivatives (§8)."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from auvopt import AUVModel, TrackingSettings
from auvopt.control import controller_function, lyapunov_function
from auvopt.guidance import (
    desired_rates,
    lookahead_angles,
    path_frame_errors,
    segment_angles,
    should_switch,
    wrap,
)

coord = st.floats(-300, 300, allow_nan=False)
points = st.tuples(coord, coord, st.floats(0, 100))


def test_sign_convention_right_and_below():
    P0, P1 = np.array([0.0, 0.0, 50.0]), np.array([100.0, 0.0, 50.0])  # heading north
    x_e, y_e, z_e = path_frame_errors(np.array([30.0, 4.0, 53.0]), P0, P1)
    assert (x_e, y_e, z_e) == pytest.approx((30.0, 4.0, 3.0))  # east = right, deeper = below
    alpha, beta = segment_angles(P0, P1)
    psi_d, theta_d = lookahead_angles(alpha, beta, y_e, z_e, 15.0, 15.0)
    assert psi_d < alpha  # right of the path: turn left (to port)
    assert theta_d > beta  # below the path: nose up, climb
    assert psi_d == pytest.approx(-math.atan(4.0 / 15.0))
    assert theta_d == pytest.approx(math.atan(3.0 / 15.0))


def test_climbing_segment_has_positive_elevation_and_sign_flips_left():
    P0, P1 = np.array([0.0, 0.0, 50.0]), np.array([0.0, 50.0, 0.0])  # east and up, 45°
    alpha, beta = segment_angles(P0, P1)
    assert alpha == pytest.approx(math.pi / 2) and beta == pytest.approx(math.pi / 4)
    # Heading east, north is to the left: y_e < 0.
    _, y_e, _ = path_frame_errors(np.array([5.0, 10.0, 40.0]), P0, P1)
    assert y_e == pytest.approx(-5.0)
    # A point straight above P0 (smaller z) lies above the climbing path: z_e < 0.
    x_e, _, z_e = path_frame_errors(np.array([0.0, 0.0, 40.0]), P0, P1)
    assert z_e == pytest.approx(-10 / math.sqrt(2)) and x_e == pytest.approx(10 / math.sqrt(2))


@settings(max_examples=200, deadline=None)
@given(points, points, points)
def test_path_frame_is_a_rotation(p, a, b):
    p, P0, P1 = map(np.array, (p, a, b))
    d = P1 - P0
    if np.linalg.norm(d[:2]) < 1e-3:
        return
    e = np.array(path_frame_errors(p, P0, P1))
    np.testing.assert_allclose(np.linalg.norm(e), np.linalg.norm(p - P0), rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(e[0], (p - P0) @ d / np.linalg.norm(d), rtol=1e-9, atol=1e-7)
    # y_e is the horizontal offset from the segment's vertical plane, positive to the right.
    right = np.array([-d[1], d[0], 0.0]) / np.linalg.norm(d[:2])
    np.testing.assert_allclose(e[1], (p - P0) @ right, rtol=1e-9, atol=1e-7)


@settings(max_examples=100, deadline=None)
@given(points, points, points, st.floats(-10, 10), st.floats(-1.2, 1.2))
def test_numpy_and_casadi_agree(p, a, b, psi, theta):
    p, P0, P1 = map(np.array, (p, a, b))
    args = (p, P0, P1)
    num = path_frame_errors(*args)
    sym = path_frame_errors(*(ca.DM(v) for v in args))
    np.testing.assert_allclose(num, [float(v) for v in sym], rtol=1e-12, atol=1e-9)
    al, be = segment_angles(P0, P1)
    pd, td = lookahead_angles(al, be, num[1], num[2], 15.0, 15.0)
    q_d, r_d = desired_rates(psi, theta, pd, td, 0.6, 0.6)
    q_s, r_s = desired_rates(ca.DM(psi), ca.DM(theta), ca.DM(pd), ca.DM(td), 0.6, 0.6)
    assert float(q_s) == pytest.approx(q_d, abs=1e-12)
    assert float(r_s) == pytest.approx(r_d, abs=1e-12)
    assert abs(r_d) <= 0.6 * math.pi + 1e-12


def test_wrap():
    a = np.array([0.0, 3.0, 3.5, -3.5, 7.0, -20.0])
    w = wrap(a)
    assert np.all(np.abs(w) <= math.pi)
    np.testing.assert_allclose(np.cos(w), np.cos(a), atol=1e-12)
    np.testing.assert_allclose(np.sin(w), np.sin(a), atol=1e-12)


@pytest.mark.parametrize(
    ("x_e", "dist", "last", "expected"),
    [
        (50.0, 60.0, False, False),  # neither test
        (92.0, 9.0, False, True),  # x_e >= L - R_acc
        (91.9, 8.0, False, True),  # within R_acc of P_(k+1)
        (99.0, 12.0, True, False),  # last segment: only the distance test counts
        (95.0, 7.9, True, True),
    ],
)
def test_switching_rule(x_e, dist, last, expected):
    assert bool(should_switch(x_e, 100.0, dist, 8.0, last)) is expected
    sym = should_switch(ca.DM(x_e), 100.0, ca.DM(dist), 8.0, ca.DM(float(last)))
    assert bool(float(sym)) is expected


_KAPPA = controller_function()
_F = AUVModel().f
_C = TrackingSettings().controller_vector()


@settings(max_examples=60, deadline=None)
@given(
    st.tuples(st.floats(-20, 120), st.floats(-20, 20), st.floats(30, 70)),
    st.floats(-0.5, 0.5),
    st.floats(-3, 3),
    st.tuples(*[st.floats(-1, 2)] + [st.floats(-0.3, 0.3)] * 4),
)
def test_desired_rate_derivatives_are_exact(pos, theta, psi, nu):
    """q̇_d, ṙ_d inside τ (recovered from the unsaturated law) match a finite difference of
    q_d, r_d along ẋ = f(x, τ)."""
    x = np.array([*pos, theta, psi, *nu])
    P0, P1 = [0.0, 0.0, 50.0], [100.0, 30.0, 40.0]
    tau, tau_raw, guide, err, _ = (np.array(v).ravel() for v in _KAPPA(x, P0, P1, _C))
    k_u, k_q, k_r = _C[0], _C[1], _C[2]
    th, u, v, w, q, r = x[3], x[5], x[6], x[7], x[8], x[9]
    qd_dot = (tau_raw[1] + (50.0 * u * w - 50.0 * q - 10.0 * math.sin(th))) / 80.0 + k_q * err[1]
    rd_dot = (tau_raw[2] + (-50.0 * u * v - 50.0 * r)) / 80.0 + k_r * err[2]
    assert tau_raw[0] == pytest.approx(
        215.0 * (-k_u * err[0]) - (265 * v * r - 265 * w * q - 70 * u)
    )
    xdot = np.array(_F(x, tau_raw)).ravel()
    h = 1e-5

    def rates(xx):
        g = np.array(_KAPPA(xx, P0, P1, _C)[2]).ravel()
        return g[2], g[3]

    (qp, rp), (qm, rm) = rates(x + h * xdot), rates(x - h * xdot)
    if abs(wrap(x[4] - np.array(_KAPPA(x, P0, P1, _C)[2]).ravel()[0])) > 3.0:
        return  # too close to the ±π cut of wrap for a finite difference
    assert qd_dot == pytest.approx((qp - qm) / (2 * h), abs=1e-6)
    assert rd_dot == pytest.approx((rp - rm) / (2 * h), abs=1e-6)
    np.testing.assert_allclose(tau, np.clip(tau_raw, [-800, -400, -400], [800, 400, 400]))


def test_lyapunov_function_value():
    assert lyapunov_function(1.0, 2.0, -2.0) == pytest.approx(4.5)
