"""Trajectory-tracking guidance: fly a time- or energy-optimal plan *in time*, not along a path.

A time-optimal plan through a strong current is a trajectory ``p*(t)`` with its water-velocity
control ``w*(t)`` (:mod:`auvopt.planning.zermelo`): where the current is faster than the
vehicle, the optimal vehicle drifts sideways, and following the *path* (ILOS, lookahead) means
holding a line against a current it cannot stem.  This law instead asks for the water velocity
that keeps the vehicle on the planned *position at the planned time*::

    e   = p*(t) − p                                   (position error, m, NED)
    w_d = w*(t) + (v̂_c(p*, t) − v̂_c(p, t)) + sat(K e, w_fb)

``w*`` the planned water velocity of the active interval (feed-forward), ``v̂_c`` the current
the plan was made for (the forecast; the simulated ocean may differ from it), ``K`` (1/s) the
position gain and ``sat`` a bound ``w_fb`` (m/s) on the feedback's magnitude.  With the vehicle
moving at ``ṗ = w + v_c(p, t)`` and the plan at ``ṗ* = w* + v̂_c(p*, t)``, a vehicle that holds
``w = w_d`` in the forecast ocean has ``ė = −sat(K e)``: the error decays at the rate ``K``
(exponentially inside the bound, at ``w_fb`` outside it) whatever the current's shear.  The
set points of the velocity controller (§8) are the speed and direction of ``w_d``::

    u_d = min(|w_d|, u_max),   ψ_d = atan2(w_d,E, w_d,N),   θ_d = atan2(−w_d,D, |w_d,h|)

(``θ_d`` clipped to ``±θ_max``, ``θ > 0`` nose up: a climb).  The interval is chosen by time
(:func:`reference_point`), not by a switching rule: the reference moves on whether the vehicle
keeps up or not.  After the last node the reference rests at the goal with the last
interval's feed-forward.  The flight arrives (:mod:`auvopt.sim.integrator`) at the plan's
arrival time or later, once the vehicle is within ``R_acc`` of the goal: a vehicle on time
arrives when the plan does, and the flown time over the planned one measures how late it is
(path-following guidance stops ``R_acc`` before the goal instead).

Pure functions of explicit arguments; numpy or CasADi alike (as :mod:`auvopt.guidance.lookahead`).
"""

from __future__ import annotations

from auvopt.guidance.lookahead import ops_for

__all__ = ["reference_point", "trajectory_setpoints"]


def reference_point(t, t0, t1, P0, P1):
    """The planned position ``p*`` (m) and velocity ``ṗ*`` (m/s) at time ``t`` (s) on the
    interval from ``(t0, P0)`` to ``(t1, P1)``: linear in time, held at ``P1`` after ``t1`` (its
    velocity then zero) and at ``P0`` before ``t0``."""
    o = ops_for(t, t0, t1, P0, P1)
    h = t1 - t0
    s = (t - t0) / h
    inside = o.if_else(s < 0, 0 * s, o.if_else(s > 1, 0 * s + 1, s))
    moving = o.if_else(s < 0, 0 * s, o.if_else(s > 1, 0 * s, 0 * s + 1))
    p_ref = P0 + inside * (P1 - P0)
    v_ref = moving * (P1 - P0) / h
    return p_ref, v_ref


def trajectory_setpoints(p, p_ref, w_ff, vc_ref, vc_here, gain, feedback_max, u_max, theta_max):
    """``(ψ_d, θ_d, u_d)`` of the trajectory-tracking law (module docstring).

    ``p``, ``p_ref`` (m), ``w_ff`` the planned water velocity, ``vc_ref``, ``vc_here`` the
    forecast current at ``p_ref`` and at ``p`` (m/s), 3-vectors each; ``gain`` ``K`` (1/s),
    ``feedback_max`` ``w_fb`` (m/s), ``u_max`` (m/s) the speed cap, ``theta_max`` (rad)."""
    o = ops_for(p, p_ref, w_ff, vc_ref, vc_here)
    fb = [gain * (p_ref[i] - p[i]) for i in range(3)]
    norm = o.sqrt(fb[0] * fb[0] + fb[1] * fb[1] + fb[2] * fb[2])
    scale = feedback_max / o.if_else(norm > feedback_max, norm, 0 * norm + feedback_max)
    w = [w_ff[i] + vc_ref[i] - vc_here[i] + scale * fb[i] for i in range(3)]
    horizontal = o.sqrt(w[0] * w[0] + w[1] * w[1])
    speed = o.sqrt(horizontal * horizontal + w[2] * w[2])
    u_d = o.if_else(speed > u_max, 0 * speed + u_max, speed)
    psi_d = o.atan2(w[1], w[0])
    theta = o.atan2(-w[2], horizontal)
    low = o.if_else(theta < -theta_max, 0 * theta - theta_max, theta)
    theta_d = o.if_else(theta > theta_max, 0 * theta + theta_max, low)
    return psi_d, theta_d, u_d
