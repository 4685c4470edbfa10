"""3D lookahead guidance: the paper's Algorithm 1 (§7).

Every function is a pure function of explicit arguments and works on numpy scalars/arrays and
on CasADi ``SX``/``MX``/``DM`` expressions alike (the operations are taken from CasADi as soon as
one argument is a CasADi type), so the same code gives numbers and builds the symbolic closed
loop.

Frames and sign convention (NED, z down, §1).  For the active segment ``P_k -> P_(k+1)``
with azimuth ``α_k = atan2(Δy, Δx)`` and elevation ``β_k = atan2(−Δz, √(Δx² + Δy²))`` (positive
when the segment climbs), the path frame is the NED frame rotated by ``R_z(α_k)`` then
``R_y(β_k)`` (standard right-handed rotations)::

    [x_e, y_e, z_e]ᵀ = R_y(β_k)ᵀ R_z(α_k)ᵀ (p − P_k)

so ``x_e`` is the distance travelled along the segment, ``y_e > 0`` means the vehicle is to the
**right** of the path (looking along it) and ``z_e > 0`` that it is **below** the path (deeper).
The lookahead angles then steer back: right of the path → ``ψ_d < α_k`` (turn left), below the
path → ``θ_d > β_k`` (nose up, climb).
"""

from __future__ import annotations

from types import SimpleNamespace

import casadi as ca
import numpy as np

__all__ = [
    "desired_rates",
    "ops_for",
    "lookahead_angles",
    "path_frame_errors",
    "segment_angles",
    "should_switch",
    "wrap",
]

_CASADI_TYPES = (ca.SX, ca.MX, ca.DM)


_NUMPY_OPS = SimpleNamespace(
    sin=np.sin, cos=np.cos, atan=np.arctan, sqrt=np.sqrt, atan2=np.arctan2,
    logical_or=np.logical_or, if_else=np.where,
)  # fmt: skip
_CASADI_OPS = SimpleNamespace(
    sin=ca.sin, cos=ca.cos, atan=ca.atan, sqrt=ca.sqrt, atan2=ca.atan2,
    logical_or=ca.logic_or, if_else=ca.if_else,
)  # fmt: skip
"""The operations a guidance formula uses, numpy's and CasADi's under the same names."""


def ops_for(*args):
    """The operations (sin, cos, atan2, ... , if_else) for the arguments' types: CasADi's if any
    argument is symbolic or a ``DM``, else numpy's, so one guidance formula serves both."""
    for a in args:
        if isinstance(a, _CASADI_TYPES):
            return _CASADI_OPS
    return _NUMPY_OPS


def wrap(a):
    """Angle ``a`` (rad) wrapped into [−π, π] as ``atan2(sin a, cos a)``.

    Smooth (derivative 1) away from ±π, so CasADi can differentiate through it.
    """
    o = ops_for(a)
    return o.atan2(o.sin(a), o.cos(a))


def segment_angles(P0, P1):
    """Azimuth ``α_k`` and elevation ``β_k`` (rad) of the segment ``P0 -> P1`` (§7).

    ``P0``, ``P1``: 3-vectors (m, NED).  ``β_k > 0`` for a climbing segment (z decreasing).
    """
    o = ops_for(P0, P1)
    dx, dy, dz = P1[0] - P0[0], P1[1] - P0[1], P1[2] - P0[2]
    alpha = o.atan2(dy, dx)
    beta = o.atan2(-dz, o.sqrt(dx * dx + dy * dy))
    return alpha, beta


def path_frame_errors(p, P0, P1):
    """Along-, cross- and vertical-track errors ``(x_e, y_e, z_e)`` (m) of position ``p``.

    ``[x_e, y_e, z_e]ᵀ = R_y(β_k)ᵀ R_z(α_k)ᵀ (p − P0)``; ``y_e > 0`` right of the path,
    ``z_e > 0`` below it (see the module docstring).
    """
    o = ops_for(p, P0, P1)
    alpha, beta = segment_angles(P0, P1)
    ca_, sa = o.cos(alpha), o.sin(alpha)
    cb, sb = o.cos(beta), o.sin(beta)
    ex, ey, ez = p[0] - P0[0], p[1] - P0[1], p[2] - P0[2]
    # R_z(α)ᵀ: rotate the NED offset into the segment's horizontal frame.
    hx = ca_ * ex + sa * ey
    hy = -sa * ex + ca_ * ey
    # R_y(β)ᵀ with R_y(β) = [[cβ, 0, sβ], [0, 1, 0], [−sβ, 0, cβ]].
    x_e = cb * hx - sb * ez
    y_e = hy
    z_e = sb * hx + cb * ez
    return x_e, y_e, z_e


def lookahead_angles(alpha, beta, y_e, z_e, delta_h, delta_v):
    """Desired heading and pitch (rad) of the lookahead law.

    ``ψ_d = α_k + atan(−y_e / Δ_h)``, ``θ_d = β_k + atan(z_e / Δ_v)``.
    ``delta_h``, ``delta_v``: horizontal and vertical lookahead distances Δ_h, Δ_v (m).
    """
    o = ops_for(alpha, beta, y_e, z_e)
    psi_d = alpha + o.atan(-y_e / delta_h)
    theta_d = beta + o.atan(z_e / delta_v)
    return psi_d, theta_d


def desired_rates(psi, theta, psi_d, theta_d, k_psi, k_theta):
    """Desired yaw and pitch rates (rad/s): ``r_d = −k_ψ wrap(ψ − ψ_d)``, ``q_d = −k_θ (θ − θ_d)``.

    ``k_psi``, ``k_theta``: guidance gains (1/s).  Returns ``(q_d, r_d)``.
    """
    q_d = -k_theta * (theta - theta_d)
    r_d = -k_psi * wrap(psi - psi_d)
    return q_d, r_d


def should_switch(x_e, segment_length, dist_to_next, R_acc, is_last):
    """Switching rule of §7: leave segment k (or, on the last one, declare the goal reached).

    Switch when ``x_e ≥ ‖P_(k+1) − P_k‖ − R_acc`` or ``‖p − P_(k+1)‖ ≤ R_acc``; on the last
    segment only the second test counts.  ``is_last`` may be a bool or a CasADi expression;
    the result is a boolean (numpy) or a 0/1 expression (CasADi).
    """
    o = ops_for(x_e, segment_length, dist_to_next, is_last)
    near = dist_to_next <= R_acc
    passed = x_e >= segment_length - R_acc
    return o.logical_or(near, o.if_else(is_last, near, passed))
