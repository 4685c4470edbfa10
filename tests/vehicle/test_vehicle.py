"""AUV model (§6): parameters, CasADi model vs an independent numpy implementation, and the
CasADi-generated RK4 against the adaptive cvodes integrator."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from auvopt import AUVModel, AUVParams
from auvopt.vehicle import ParameterError


def numpy_xdot(x, tau, m11, m22, m33, m55, m66, d11, d22, d33, d55, d66, W):
    """§6 written out independently (plain math, no CasADi)."""
    _, _, _, th, ps, u, v, w, q, r = x
    tu, tq, tr = tau
    return np.array(
        [
            u * math.cos(ps) * math.cos(th) - v * math.sin(ps) + w * math.cos(ps) * math.sin(th),
            u * math.sin(ps) * math.cos(th) + v * math.cos(ps) + w * math.sin(ps) * math.sin(th),
            -u * math.sin(th) + w * math.cos(th),
            q,
            r / math.cos(th),
            (m22 * v * r - m33 * w * q - d11 * u + tu) / m11,
            (-m11 * u * r - d22 * v) / m22,
            (m11 * u * q - d33 * w) / m33,
            ((m33 - m11) * u * w - d55 * q - W * math.sin(th) + tq) / m55,
            ((m11 - m22) * u * v - d66 * r + tr) / m66,
        ]
    )


DEFAULTS = dict(
    m11=215.0, m22=265.0, m33=265.0, m55=80.0, m66=80.0,
    d11=70.0, d22=100.0, d33=100.0, d55=50.0, d66=50.0, W=10.0,
)  # fmt: skip

finite = st.floats(-5.0, 5.0, allow_nan=False)
states = st.tuples(
    st.floats(-500, 500),
    st.floats(-500, 500),
    st.floats(0, 100),
    st.floats(-1.4, 1.4),
    st.floats(-10, 10),
    finite,
    finite,
    finite,
    finite,
    finite,
)
controls = st.tuples(st.floats(-800, 800), st.floats(-400, 400), st.floats(-400, 400))
_MODEL = AUVModel()


@settings(max_examples=200, deadline=None)
@given(states, controls)
def test_casadi_model_matches_numpy_reference(x, tau):
    got = np.array(_MODEL.f(x, tau)).ravel()
    want = numpy_xdot(x, tau, **DEFAULTS)
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)


@settings(max_examples=50, deadline=None)
@given(states, controls, st.floats(50, 500), st.floats(0.1, 200), st.floats(0, 50))
def test_model_uses_given_parameters(x, tau, m11, d22, w_gml):
    params = AUVParams(m11=m11, d22=d22, rho_g_nabla_gm_l=w_gml)
    got = np.array(AUVModel(params).f(x, tau)).ravel()
    want = numpy_xdot(x, tau, **{**DEFAULTS, "m11": m11, "d22": d22, "W": w_gml})
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)


def test_function_signature_and_kinematics():
    f = _MODEL.f
    assert f.name() == "f"
    assert (f.n_in(), f.n_out()) == (2, 1)
    assert f.size_in(0) == (10, 1) and f.size_in(1) == (3, 1) and f.size_out(0) == (10, 1)
    x = np.array([1.0, 2.0, 30.0, 0.2, 0.7, 1.4, 0.1, -0.05, 0.01, 0.03])
    eta_dot = np.array(_MODEL.kinematics(x[:5], x[5:])).ravel()
    np.testing.assert_allclose(eta_dot, numpy_xdot(x, (0, 0, 0), **DEFAULTS)[:5], rtol=1e-14)
    # Climbing (θ > 0) at pure surge decreases the depth z (NED, z down).
    assert numpy_xdot([0, 0, 50, 0.3, 0, 1, 0, 0, 0, 0], (0, 0, 0), **DEFAULTS)[2] < 0


@pytest.mark.parametrize("field", ["m11", "m22", "m33", "m55", "m66"])
@pytest.mark.parametrize("value", [0.0, -1.0])
def test_non_positive_mass_rejected(field, value):
    with pytest.raises(ValueError, match=field):
        AUVParams(**{field: value})


@pytest.mark.parametrize(
    "kwargs", [{"d11": -1.0}, {"m22": float("nan")}, {"d55": float("inf")}, {"m11": "215"}]
)
def test_bad_parameters_rejected(kwargs):
    with pytest.raises(ParameterError):
        AUVParams(**kwargs)


def test_params_are_frozen_and_defaults_match_spec():
    p = AUVParams()
    assert (p.m11, p.m22, p.m33, p.m55, p.m66) == (215, 265, 265, 80, 80)
    assert (p.d11, p.d22, p.d33, p.d55, p.d66, p.rho_g_nabla_gm_l) == (70, 100, 100, 50, 50, 10)
    with pytest.raises(AttributeError):
        p.m11 = 1.0


def _open_loop_tau(t):
    """A smooth open-loop manoeuvre: varying surge thrust, weaving in yaw and pitch.

    The surge speed stays below ~0.65 m/s, where the (Munk-moment) yaw and pitch instability
    of the open-loop torpedo does not yet set in, so the manoeuvre stays bounded for 400 s.
    """
    return ca.vertcat(
        35.0 + 10.0 * ca.sin(0.05 * t),
        1.5 * ca.sin(0.11 * t),
        2.0 * ca.sin(0.043 * t) + 1.0 * ca.cos(0.17 * t),
    )


def _rk4_open_loop(dt: float, n: int) -> np.ndarray:
    xa = ca.SX.sym("xa", 11)  # state + time

    def rhs(y):
        return ca.vertcat(_MODEL.f(y[:10], _open_loop_tau(y[10])), 1.0)

    k1 = rhs(xa)
    k2 = rhs(xa + dt / 2 * k1)
    k3 = rhs(xa + dt / 2 * k2)
    k4 = rhs(xa + dt * k3)
    step = ca.Function("s", [xa], [xa + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)])
    x0 = np.zeros(11)
    x0[2] = 50.0
    return np.array(step.mapaccum("h", n)(x0)).T  # (n, 11): states at dt, 2dt, ...


def test_rk4_matches_cvodes_over_long_manoeuvre():
    """RK4 at dt = 0.05 s vs cvodes (rtol = atol = 1e-13) over a 400 s open-loop manoeuvre.

    The classic RK4 global error is C·dt⁴ in the asymptotic regime, which holds here: the
    fastest time constant of the model is about m55/d55 = 1.6 s, so dt·|λ| ≤ 0.25 for
    dt ≤ 0.4 s.  Halving dt from 0.4 s to 0.2 s must then cut the position error about 2⁴ = 16×
    (10–25× allowed).  The error at 0.4 s is a few 1e-6 m, so at dt = 0.05 s C·dt⁴ is
    ~(1/8)⁴ of it, below 1e-9 m, i.e. at the level of the cvodes reference itself; the bound
    asserted, 1e-7 m in position and 1e-8 in the other states, leaves that floor a margin.
    """
    T = 400.0
    xa = ca.SX.sym("xa", 11)
    ode = ca.vertcat(_MODEL.f(xa[:10], _open_loop_tau(xa[10])), 1.0)
    grid = np.arange(1, 41) * 10.0
    opts = {"abstol": 1e-13, "reltol": 1e-13, "max_num_steps": 100000}
    ref_int = ca.integrator("ref", "cvodes", {"x": xa, "ode": ode}, 0.0, grid, opts)
    x0 = np.zeros(11)
    x0[2] = 50.0
    ref = np.array(ref_int(x0=x0)["xf"]).T  # (40, 11)
    errors = {}
    for dt in (0.4, 0.2, 0.05):
        n = round(T / dt)
        traj = _rk4_open_loop(dt, n)
        idx = np.round(grid / dt).astype(int) - 1
        np.testing.assert_allclose(traj[idx, 10], grid, rtol=1e-12)
        errors[dt] = np.abs(traj[idx, :10] - ref[:, :10]).max(axis=0)
    # The manoeuvre is not trivial: it travels, turns several times over and pitches.
    assert np.ptp(ref[:, 0]) > 30 and np.ptp(ref[:, 4]) > 3.0
    assert np.abs(ref[:, 3]).max() > 0.1
    assert errors[0.05][:3].max() < 1e-7, errors[0.05]
    assert errors[0.05][3:].max() < 1e-8, errors[0.05]
    ratio = errors[0.4][:3].max() / errors[0.2][:3].max()
    assert 10.0 < ratio < 25.0, (ratio, errors)
