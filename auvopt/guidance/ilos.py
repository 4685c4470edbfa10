"""Integral line-of-sight (ILOS) guidance, horizontal and vertical (issue 13).

Børhaug, Pavlov and Pettersen (2008), "Integral LOS control for path following of underactuated
marine surface vessels in the presence of constant ocean currents", IEEE CDC; Fossen (2011),
*Handbook of Marine Craft Hydrodynamics and Motion Control*, §10.4.  In the path frame of SPEC §7
(``y_e > 0`` right of the path, ``z_e > 0`` below it)::

    ψ_d = α_k + atan(−(y_e + σ_h y_int) / Δ_h),    ẏ_int = Δ_h y_e / ((y_e + σ_h y_int)² + Δ_h²)
    θ_d = β_k + atan( (z_e + σ_v z_int) / Δ_v),    ż_int = Δ_v z_e / ((z_e + σ_v z_int)² + Δ_v²)

``σ_h``, ``σ_v`` (m/s) are the integral gains; the integral states ``y_int``, ``z_int`` have units
of seconds.  Anti-windup: (i) Børhaug's rate law itself, whose denominator shrinks the integration
rate while the corrected error is large (the integral only builds up close to the path), and
(ii) a clamp ``|σ y_int| ≤ Δ_h``, ``|σ z_int| ≤ Δ_v`` (an integral crab angle of at most 45°),
applied after every integration step.  The integral states restart at zero on every segment switch
(a new segment has a new path frame).

Why it is needed — the standing offset of the lookahead law (SPEC §7).  On a straight segment in
a constant current with the cross component ``V_c`` (m/s, positive to the right) and the speed
through the water ``U = u_d``, a steady state has ``r = 0``; then the sway dynamics give
``v_r = 0`` and the controller ``r = r_d = −k_ψ wrap(ψ − ψ_d)`` gives ``ψ = ψ_d``.  Zero cross-track
rate, ``U sin(ψ − α) + V_c = 0``, needs ``tan(ψ − α) = −V_c / √(U² − V_c²)``, and the lookahead
law ``ψ_d − α = atan(−y_e / Δ_h)`` holds that heading only at

    y_e = Δ_h V_c / √(U² − V_c²)          (e.g. 3.06 m for Δ_h = 15 m, V_c = 0.3, U = 1.5 m/s),

and likewise ``z_e = Δ_v V_d / √(U² − V_d²)`` for a vertical current ``V_d`` (positive down).  ILOS
holds the same heading with ``y_e = 0`` and ``σ_h y_int = Δ_h V_c / √(U² − V_c²)``.

Pure functions of explicit arguments; numpy or CasADi alike (as :mod:`auvopt.guidance.lookahead`).
"""

from __future__ import annotations

from auvopt.guidance.lookahead import _ops

__all__ = ["GUIDANCE_LAWS", "ilos_angles", "ilos_integral_rates", "lookahead_offset"]

GUIDANCE_LAWS = ("lookahead", "ilos")
"""Guidance laws of :class:`auvopt.sim.TrackingSettings` ``guidance``."""


def ilos_angles(alpha, beta, y_e, z_e, y_int, z_int, delta_h, delta_v, sigma_h, sigma_v):
    """Desired heading and pitch (rad) of ILOS (see the module docstring)."""
    o = _ops(alpha, beta, y_e, z_e, y_int, z_int)
    psi_d = alpha + o.atan(-(y_e + sigma_h * y_int) / delta_h)
    theta_d = beta + o.atan((z_e + sigma_v * z_int) / delta_v)
    return psi_d, theta_d


def ilos_integral_rates(y_e, z_e, y_int, z_int, delta_h, delta_v, sigma_h, sigma_v):
    """``(ẏ_int, ż_int)`` of Børhaug et al. (2008), dimensionless (s/s)."""
    ch = y_e + sigma_h * y_int
    cv = z_e + sigma_v * z_int
    return delta_h * y_e / (ch * ch + delta_h * delta_h), delta_v * z_e / (
        cv * cv + delta_v * delta_v
    )


def lookahead_offset(cross_current, speed, delta):
    """Standing offset ``Δ V_c / √(U² − V_c²)`` (m) of the lookahead law in a constant current.

    ``cross_current`` ``V_c`` (m/s, across the path), ``speed`` ``U`` (m/s, through the water,
    ``|V_c| < U``), ``delta`` the lookahead distance Δ (m).
    """
    o = _ops(cross_current, speed, delta)
    return delta * cross_current / o.sqrt(speed * speed - cross_current * cross_current)
