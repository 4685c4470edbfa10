"""The 5-DOF AUV model of §6 as CasADi expressions, built once into named Functions.

State ``x = [η, ν]`` with ``η = [x, y, z, θ, ψ]`` (m, m, m, rad, rad; NED, z down, θ nose-up
positive) and ``ν = [u, v, w, q, r]`` (m/s, m/s, m/s, rad/s, rad/s); control
``τ = [τ_u, τ_q, τ_r]`` (N, N·m, N·m).  Roll is neglected (φ = p = 0).

Kinematics ``η̇ = J(η) ν`` and dynamics ``M ν̇ = C(ν) ν − D ν − g(η) + τ`` with diagonal
``M = diag(m11, m22, m33, m55, m66)`` and ``D = diag(d11, d22, d33, d55, d66)``.
"""

from __future__ import annotations

import casadi as ca

from auvopt.vehicle.params import AUVParams

__all__ = ["CONTROL_NAMES", "N_CONTROLS", "N_STATES", "STATE_NAMES", "AUVModel", "auv_xdot"]

STATE_NAMES = ("x", "y", "z", "theta", "psi", "u", "v", "w", "q", "r")
"""State order of §11."""
CONTROL_NAMES = ("tau_u", "tau_q", "tau_r")
"""Control order of §11."""
N_STATES = 10
N_CONTROLS = 3


def auv_xdot(x, tau, params: AUVParams, v_c=None):
    """Symbolic state derivative ``ẋ = f(x, τ)`` of §6 for CasADi ``x`` (10) and ``τ`` (3).

    Works with ``SX`` or ``MX`` expressions; returns a 10-vector of the same type.  ``params``
    may be any object with the :class:`AUVParams` attributes (numbers or CasADi symbols).
    ``v_c``: an optional current ``[u_N, u_E, u_D]`` (m/s, NED) added to the position rates;
    then ``ν`` in ``x`` is the velocity relative to the water (see :mod:`auvopt.vehicle.current`).
    """
    p = params
    _, _, _, theta, psi, u, v, w, q, r = (x[i] for i in range(N_STATES))
    tau_u, tau_q, tau_r = tau[0], tau[1], tau[2]
    c_psi, s_psi = ca.cos(psi), ca.sin(psi)
    c_th, s_th = ca.cos(theta), ca.sin(theta)
    eta_dot = [
        u * c_psi * c_th - v * s_psi + w * c_psi * s_th,
        u * s_psi * c_th + v * c_psi + w * s_psi * s_th,
        -u * s_th + w * c_th,
        q,
        r / c_th,
    ]
    if v_c is not None:
        eta_dot[0] = eta_dot[0] + v_c[0]
        eta_dot[1] = eta_dot[1] + v_c[1]
        eta_dot[2] = eta_dot[2] + v_c[2]
    nu_dot = [
        (p.m22 * v * r - p.m33 * w * q - p.d11 * u + tau_u) / p.m11,
        (-p.m11 * u * r - p.d22 * v) / p.m22,
        (p.m11 * u * q - p.d33 * w) / p.m33,
        ((p.m33 - p.m11) * u * w - p.d55 * q - p.rho_g_nabla_gm_l * s_th + tau_q) / p.m55,
        ((p.m11 - p.m22) * u * v - p.d66 * r + tau_r) / p.m66,
    ]
    return ca.vertcat(*eta_dot, *nu_dot)


class AUVModel:
    """The AUV of §6 with its CasADi Functions, built once at construction.

    Attributes
    ----------
    params : AUVParams
        The parameters the Functions were built with.
    f : casadi.Function
        ``"f"``: ``(x[10], tau[3]) -> xdot[10]`` (§11 orders).
    kinematics : casadi.Function
        ``"kinematics"``: ``(eta[5], nu[5]) -> eta_dot[5]``.
    """

    def __init__(self, params: AUVParams | None = None):
        if params is None:
            params = AUVParams()
        if not isinstance(params, AUVParams):
            raise TypeError(f"params must be an AUVParams, got {type(params).__name__}")
        self.params = params
        x = ca.SX.sym("x", N_STATES)
        tau = ca.SX.sym("tau", N_CONTROLS)
        xdot = auv_xdot(x, tau, params)
        self.f = ca.Function("f", [x, tau], [xdot], ["x", "tau"], ["xdot"])
        eta = ca.SX.sym("eta", 5)
        nu = ca.SX.sym("nu", 5)
        eta_dot = auv_xdot(ca.vertcat(eta, nu), ca.SX.zeros(3), params)[:5]
        self.kinematics = ca.Function(
            "kinematics", [eta, nu], [eta_dot], ["eta", "nu"], ["eta_dot"]
        )

    def __repr__(self) -> str:
        return f"AUVModel({self.params!r})"
