"""The current field as a CasADi Function, and its place in the kinematics.

Fossen's marine-craft equations with an ocean current (Fossen 2011, *Handbook of Marine Craft
Hydrodynamics and Motion Control*, §8.3 and §10.3): with the relative velocity
``ν_r = ν − ν_c`` the rigid-body, added-mass, Coriolis and damping terms act on ``ν_r`` and the
kinematics add the current,

    M ν̇_r + C(ν_r) ν_r + D ν_r + g(η) = τ,      η̇ = J(η) ν_r + [v_c^n; 0],

where ``v_c^n = [u_N, u_E, u_D]`` is the current in NED.  (Property 8.1: for an irrotational,
constant current ``M_RB ν̇ + C_RB(ν) ν = M_RB ν̇_r + C_RB(ν_r) ν_r``; for a slowly varying field
the same form is the usual approximation.)  So with a current the velocity part of the state
``x = [η, ν_r]`` is the velocity *through the water*; the dynamics of §6 are unchanged and
only the first three kinematic rows gain ``v_c^n(p, t)``.  A zero current adds exact zeros.

The field is a CasADi ``interpolant`` (linear) over the grid of the
:class:`~auvopt.planning.current.CurrentField`, called inside the SX closed loop, so the
generated RK4 horizon stays one compiled C function.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

__all__ = ["current_function"]


def current_function(field=None) -> ca.Function:
    """``"current"``: ``(p[3], t) -> v_c[3]`` (m, s -> m/s, NED) for a ``CurrentField`` or None.

    ``None`` and a uniform field give a constant; a gridded field (layers or NetCDF) a linear
    ``casadi.interpolant`` with the inputs clamped to the grid.
    """
    p = ca.SX.sym("p", 3)
    t = ca.SX.sym("t")
    if field is None:
        v = ca.SX.zeros(3)
    elif field.kind == "uniform":
        v = ca.SX(ca.DM(np.asarray(field.values, dtype=float)))
    else:
        inputs = {"x": p[0], "y": p[1], "z": p[2], "t": t}
        q = ca.vertcat(
            *(
                ca.fmin(ca.fmax(inputs[n], float(a[0])), float(a[-1]))
                for n, a in zip(field.names, field.axes, strict=True)
            )
        )
        values = np.moveaxis(np.asarray(field.values), -1, 0).ravel(order="F")
        lut = ca.interpolant(
            f"current_{field.digest}", "linear", [np.asarray(a) for a in field.axes], values
        )
        v = lut(q)
    return ca.Function("current", [p, t], [v], ["p", "t"], ["v_c"])
