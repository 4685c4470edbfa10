"""Integral line-of-sight (ILOS) guidance, horizontal and vertical.

Børhaug, Pavlov and Pettersen (2008), "Integral LOS control for path following of underactuated
marine surface vessels in the presence of constant ocean currents", IEEE CDC; Fossen (2011),
*Handbook of Marine Craft Hydrodynamics and Motion Control*, §10.4.  In the path frame of §7
(``y_e > 0`` right of the path, ``z_e > 0`` below it)::

    ψ_d = α_k + atan(−(y_e + σ_h y_int) / Δ_h),    ẏ_int = Δ_h y_e / ((y_e + σ_h y_int)² + Δ_h²)
    θ_d = β_k + atan( (z_e + σ_v z_int) / Δ_v),    ż_int = Δ_v z_e / ((z_e + σ_v z_int)² + Δ_v²)

``σ_h``, ``σ_v`` (m/s) are the integral gains; the integral states ``y_int``, ``z_int`` have units
of seconds.  Anti-windup: (i) Børhaug's rate law itself, whose denominator shrinks the integration
rate while the corrected error is large (the integral only builds up close to the path), and
(ii) a clamp ``|σ y_int| ≤ Δ_h``, ``|σ z_int| ≤ Δ_v`` (an integral crab angle of at most 45°),
applied after every integration step.  The integral states are kept across segment switches: the
current does not change when the path turns, and the crab correction built up on one segment is
close to the one the next needs (on space1 in a 0.3 m/s cross current, resetting them at every
switch doubles the cross-track RMS).

Why it is needed — the standing offset of the lookahead law (§7, §8).  On a straight,
level segment (``α = β = 0`` without loss of generality) in a constant current with the cross
component ``V_c`` (m/s, positive to the right of the path) and the speed through the water
``U = u_d``, a steady state has ``r = 0``; the sway dynamics ``m22 v̇_r = −m11 u_r r − d22 v_r``
then give ``v_r = 0``, and zero cross-track rate ``U sin ψ + V_c = 0`` fixes the crab angle
``ψ = −asin(V_c / U)``.  The Lyapunov controller drives ``ė_r = ṙ_d − k_r e_r`` with ``ṙ_d``
computed along the *still-water* model (it does not know the current): there the vehicle is
believed to move across the path at ``ẏ_e = U sin ψ = −V_c``, so with
``r_d = −k_ψ (ψ − ψ_d)``, ``ψ_d = atan(−y_e / Δ_h)``, ``∂ψ_d/∂y_e = −1 / (Δ_h (1 + y_e²/Δ_h²))``,

    ṙ_d = k_ψ V_c / (Δ_h (1 + y_e²/Δ_h²)),

and ``r = 0`` needs ``k_r e_r = k_r (−r_d) = ṙ_d``, i.e.
``ψ − ψ_d = V_c / (k_r Δ_h (1 + y_e²/Δ_h²))``.
Together, the standing cross-track error of the lookahead law is the root of

    y_e = Δ_h tan( asin(V_c / U) + V_c / (k_r Δ_h (1 + y_e²/Δ_h²)) )

(3.21 m for Δ_h = 15 m, V_c = 0.3 m/s, U = 1.5 m/s, k_r = 2 1/s; the first term alone, the pure
kinematic offset ``Δ_h V_c / √(U² − V_c²)``, is 3.06 m).  Vertically, with a current ``V_d``
(m/s, positive down) the same steps give ``z_e = Δ_v tan(asin(V_d/U) + V_d / (k_q Δ_v (1 +
z_e²/Δ_v²)))``, and ``U`` in the horizontal equation becomes ``U cos θ = √(U² − V_d²)`` (the
pitch ``θ = asin(V_d/U)`` that rides the vertical current).  :func:`lookahead_offset` solves
the equation by fixed-point iteration.  ILOS
holds the same crab angle with ``y_e = 0``: the integral state takes up the whole right-hand
side, ``σ_h y_int = Δ_h tan(…)`` at ``y_e = 0``.

Pure functions of explicit arguments; numpy or CasADi alike (as :mod:`auvopt.guidance.lookahead`).
"""

from __future__ import annotations

import math

from auvopt.guidance.lookahead import ops_for

__all__ = ["GUIDANCE_LAWS", "ilos_angles", "ilos_integral_rates", "lookahead_offset"]

GUIDANCE_LAWS = ("lookahead", "ilos", "trajectory")
"""Guidance laws of :class:`auvopt.sim.TrackingSettings` ``guidance``."""


def ilos_angles(alpha, beta, y_e, z_e, y_int, z_int, delta_h, delta_v, sigma_h, sigma_v):
    """Desired heading and pitch (rad) of ILOS (see the module docstring)."""
    o = ops_for(alpha, beta, y_e, z_e, y_int, z_int)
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


def lookahead_offset(cross_current, speed, delta, k_rate, iterations: int = 100):
    """Standing offset (m) of the lookahead law + Lyapunov controller in a constant current.

    The root of ``e = Δ tan(asin(V_c/U) + V_c / (k Δ (1 + e²/Δ²)))`` (module docstring):
    ``cross_current`` ``V_c`` (m/s across the path, ``|V_c| < U``; or the vertical current),
    ``speed`` ``U`` (m/s through the water), ``delta`` Δ (m), ``k_rate`` the rate-loop gain
    ``k_r`` (or ``k_q``) (1/s).  Fixed-point iteration (a contraction for these magnitudes).
    """
    e = 0.0
    for _ in range(iterations):
        e = delta * math.tan(
            math.asin(cross_current / speed)
            + cross_current / (k_rate * delta * (1.0 + (e / delta) ** 2))
        )
    return e
