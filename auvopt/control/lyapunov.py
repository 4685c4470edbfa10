"""Lyapunov-based velocity controller with actuator saturation (§8).

Errors ``e_u = u − u_d``, ``e_q = q − q_d``, ``e_r = r − r_d`` (``q_d``, ``r_d`` from the lookahead
guidance, §7).  The model-based law cancels the Coriolis, damping and restoring terms::

    τ_u = m11 (u̇_d − k_u e_u) − (m22 v r − m33 w q − d11 u)
    τ_q = m55 (q̇_d − k_q e_q) − ((m33 − m11) u w − d55 q − ρg∇GM_L sin θ)
    τ_r = m66 (ṙ_d − k_r e_r) − ((m11 − m22) u v − d66 r)

so that, unsaturated, ``V = ½ (e_u² + e_q² + e_r²)`` has ``V̇ = −k_u e_u² − k_q e_q² − k_r e_r²``
between segment switches.  ``u̇_d = 0``; ``q̇_d`` and ``ṙ_d`` are the exact time derivatives of
the guidance laws along the model, ``∂q_d/∂x · ẋ`` (CasADi ``jtimes``), with the active segment
held fixed.  Only the kinematic rows of ``ẋ`` enter (``q_d``, ``r_d`` depend on position and
attitude only) and those do not depend on ``τ``, so there is no algebraic loop.
"""

from __future__ import annotations

import casadi as ca

from auvopt.guidance.ilos import ilos_angles, ilos_integral_rates
from auvopt.guidance.lookahead import (
    desired_rates,
    lookahead_angles,
    path_frame_errors,
    segment_angles,
)
from auvopt.guidance.trajectory import trajectory_setpoints
from auvopt.vehicle.model import N_CONTROLS, N_STATES, auv_xdot
from auvopt.vehicle.params import AUVParams

__all__ = [
    "CONTROLLER_PARAMETERS",
    "TRAJECTORY_INPUTS",
    "controller_function",
    "lyapunov_function",
    "lyapunov_tau",
    "saturate",
    "trajectory_controller_function",
]

CONTROLLER_PARAMETERS = (
    "k_u",
    "k_q",
    "k_r",
    "k_psi",
    "k_theta",
    "delta_h",
    "delta_v",
    "u_d",
    "tau_u_max",
    "tau_q_max",
    "tau_r_max",
)
"""Order of the controller parameter vector ``c`` of :func:`controller_function`."""

TRAJECTORY_INPUTS = (
    *(f"p_ref_{a}" for a in "NED"),
    *(f"v_ref_{a}" for a in "NED"),
    *(f"w_ff_{a}" for a in "NED"),
    *(f"vc_ref_{a}" for a in "NED"),
    *(f"vc_here_{a}" for a in "NED"),
    "gain",
    "feedback_max",
    "u_max",
    "theta_max",
)
"""Order of the ``ref`` input of :func:`trajectory_controller_function` (the arguments of
:func:`~auvopt.guidance.trajectory.trajectory_setpoints`, and the reference's velocity)."""


def lyapunov_tau(x, u_d, q_d, r_d, q_d_dot, r_d_dot, k_u, k_q, k_r, params: AUVParams):
    """Unsaturated control ``[τ_u, τ_q, τ_r]`` of §8 (N, N·m, N·m) as a CasADi vector.

    ``x``: state (10); ``u_d`` (m/s), ``q_d``, ``r_d`` (rad/s) and their time derivatives
    (rad/s²); gains ``k_u``, ``k_q``, ``k_r`` (1/s).
    """
    p = params
    theta, u, v, w, q, r = x[3], x[5], x[6], x[7], x[8], x[9]
    e_u, e_q, e_r = u - u_d, q - q_d, r - r_d
    tau_u = p.m11 * (-k_u * e_u) - (p.m22 * v * r - p.m33 * w * q - p.d11 * u)
    tau_q = p.m55 * (q_d_dot - k_q * e_q) - (
        (p.m33 - p.m11) * u * w - p.d55 * q - p.rho_g_nabla_gm_l * ca.sin(theta)
    )
    tau_r = p.m66 * (r_d_dot - k_r * e_r) - ((p.m11 - p.m22) * u * v - p.d66 * r)
    return ca.vertcat(tau_u, tau_q, tau_r)


def saturate(tau, tau_max):
    """Clip each control to ``[−τ_max_i, τ_max_i]`` (elementwise ``fmin``/``fmax``)."""
    return ca.fmin(ca.fmax(tau, -tau_max), tau_max)


def lyapunov_function(e_u, e_q, e_r):
    """``V = ½ (e_u² + e_q² + e_r²)`` (§8); numpy or CasADi."""
    return 0.5 * (e_u * e_u + e_q * e_q + e_r * e_r)


def controller_function(
    params: AUVParams | None = None, guidance: str = "lookahead"
) -> ca.Function:
    """The guidance + controller ``κ`` as a CasADi SX Function named ``"kappa"``.

    Inputs: ``x`` (10, state), ``P0``, ``P1`` (3, the active segment's end points, m) and ``c``
    (the parameters :data:`CONTROLLER_PARAMETERS`).  Outputs: ``tau`` (saturated, 3),
    ``tau_raw`` (unsaturated, 3), ``guide`` = ``[ψ_d, θ_d, q_d, r_d]``,
    ``err`` = ``[e_u, e_q, e_r]`` and ``path_err`` = ``[x_e, y_e, z_e]``.

    ``guidance="ilos"`` (:mod:`auvopt.guidance.ilos`) adds the input ``ilos`` =
    ``[y_int, z_int, σ_h, σ_v]`` and the output ``ilos_rate`` = ``[ẏ_int, ż_int]``; ``q̇_d``,
    ``ṙ_d`` then also carry the integral states' rates.
    """
    if params is None:
        params = AUVParams()
    if guidance not in ("lookahead", "ilos"):
        raise ValueError(f"guidance = {guidance!r}: must be lookahead or ilos")
    x = ca.SX.sym("x", N_STATES)
    P0 = ca.SX.sym("P0", 3)
    P1 = ca.SX.sym("P1", 3)
    c = ca.SX.sym("c", len(CONTROLLER_PARAMETERS))
    k = dict(zip(CONTROLLER_PARAMETERS, (c[i] for i in range(c.numel())), strict=True))
    tau_sym = ca.SX.sym("tau", N_CONTROLS)

    alpha, beta = segment_angles(P0, P1)
    x_e, y_e, z_e = path_frame_errors(x[0:3], P0, P1)
    if guidance == "ilos":
        g = ca.SX.sym("ilos", 4)
        args = (y_e, z_e, g[0], g[1], k["delta_h"], k["delta_v"], g[2], g[3])
        psi_d, theta_d = ilos_angles(alpha, beta, *args)
        g_dot = ca.vertcat(*ilos_integral_rates(*args))
    else:
        psi_d, theta_d = lookahead_angles(alpha, beta, y_e, z_e, k["delta_h"], k["delta_v"])
    q_d, r_d = desired_rates(x[4], x[3], psi_d, theta_d, k["k_psi"], k["k_theta"])

    xdot = auv_xdot(x, tau_sym, params)
    q_d_dot = ca.jtimes(q_d, x, xdot)
    r_d_dot = ca.jtimes(r_d, x, xdot)
    if guidance == "ilos":
        q_d_dot = q_d_dot + ca.jtimes(q_d, g[0:2], g_dot)
        r_d_dot = r_d_dot + ca.jtimes(r_d, g[0:2], g_dot)
    if ca.depends_on(ca.vertcat(q_d_dot, r_d_dot), tau_sym):
        raise RuntimeError("desired-rate derivatives depend on tau: algebraic loop")

    tau_raw = lyapunov_tau(
        x, k["u_d"], q_d, r_d, q_d_dot, r_d_dot, k["k_u"], k["k_q"], k["k_r"], params
    )
    tau_max = ca.vertcat(k["tau_u_max"], k["tau_q_max"], k["tau_r_max"])
    tau = saturate(tau_raw, tau_max)
    errors = ca.vertcat(x[5] - k["u_d"], x[8] - q_d, x[9] - r_d)
    if guidance == "ilos":
        return ca.Function(
            "kappa",
            [x, P0, P1, c, g],
            [tau, tau_raw, ca.vertcat(psi_d, theta_d, q_d, r_d), errors]
            + [ca.vertcat(x_e, y_e, z_e), g_dot],
            ["x", "P0", "P1", "c", "ilos"],
            ["tau", "tau_raw", "guide", "err", "path_err", "ilos_rate"],
        )
    return ca.Function(
        "kappa",
        [x, P0, P1, c],
        [tau, tau_raw, ca.vertcat(psi_d, theta_d, q_d, r_d), errors, ca.vertcat(x_e, y_e, z_e)],
        ["x", "P0", "P1", "c"],
        ["tau", "tau_raw", "guide", "err", "path_err"],
    )


def trajectory_controller_function(params: AUVParams | None = None) -> ca.Function:
    """The trajectory-tracking guidance (:mod:`auvopt.guidance.trajectory`) + the controller of
    §8 as a CasADi SX Function named ``"kappa_trajectory"``.

    Inputs: ``x`` (10), ``c`` (:data:`CONTROLLER_PARAMETERS`; its ``u_d`` is not used: the
    guidance sets the speed) and ``ref`` (:data:`TRAJECTORY_INPUTS`).  Outputs as
    :func:`controller_function`'s (``path_err`` = the position error ``p* − p``, NED, m) and
    ``u_d`` (m/s).  ``q̇_d``, ``ṙ_d`` are the derivatives of the guidance along the model *in
    the forecast current* ``vc_here`` (the position moves at ``R ν + v_c``; in a current several
    times the vehicle's speed the still-water rate would be far off) and along the reference's
    motion ``v_ref``; the currents and the feed-forward are held fixed over the derivative.
    """
    if params is None:
        params = AUVParams()
    x = ca.SX.sym("x", N_STATES)
    c = ca.SX.sym("c", len(CONTROLLER_PARAMETERS))
    ref = ca.SX.sym("ref", len(TRAJECTORY_INPUTS))
    k = dict(zip(CONTROLLER_PARAMETERS, (c[i] for i in range(c.numel())), strict=True))
    tau_sym = ca.SX.sym("tau", N_CONTROLS)
    p_ref, v_ref, w_ff, vc_ref, vc_here = (ref[3 * i : 3 * i + 3] for i in range(5))
    gain, fb_max, u_max, theta_max = (ref[15 + i] for i in range(4))
    psi_d, theta_d, u_d = trajectory_setpoints(
        x[0:3], p_ref, w_ff, vc_ref, vc_here, gain, fb_max, u_max, theta_max
    )
    q_d, r_d = desired_rates(x[4], x[3], psi_d, theta_d, k["k_psi"], k["k_theta"])
    xdot = auv_xdot(x, tau_sym, params, vc_here)
    rates = ca.vertcat(q_d, r_d)
    rates_dot = ca.jtimes(rates, x, xdot) + ca.jtimes(rates, p_ref, v_ref)
    if ca.depends_on(rates_dot, tau_sym):
        raise RuntimeError("desired-rate derivatives depend on tau: algebraic loop")
    tau_raw = lyapunov_tau(
        x, u_d, q_d, r_d, rates_dot[0], rates_dot[1], k["k_u"], k["k_q"], k["k_r"], params
    )
    tau_max = ca.vertcat(k["tau_u_max"], k["tau_q_max"], k["tau_r_max"])
    tau = saturate(tau_raw, tau_max)
    errors = ca.vertcat(x[5] - u_d, x[8] - q_d, x[9] - r_d)
    return ca.Function(
        "kappa_trajectory",
        [x, c, ref],
        [tau, tau_raw, ca.vertcat(psi_d, theta_d, q_d, r_d), errors, p_ref - x[0:3], u_d],
        ["x", "c", "ref"],
        ["tau", "tau_raw", "guide", "err", "path_err", "u_d"],
    )
