"""Narrow phase of §4: the exact inside length of one segment in one obstacle (numba).

One compiled helper per obstacle kind, shared by the brute-force kernel
(:mod:`auvopt.planning.kernel`, every obstacle) and the broad phase
(:mod:`auvopt.planning.broadphase`, the obstacles of the cells a segment passes), so both run the
very same floating-point expressions — which is what makes their sums bit-identical.  The segment
is ``P(t) = A + t D``, ``t ∈ [0, 1]``, with ``A = (ax, ay, az)``, ``D = (dx, dy, dz)`` (m),
``a = D · D`` (m²) and ``seg = sqrt(a)`` (m); see [formulas §4](../reference/formulas.md#spec-4).

Both return ``+0.0`` exactly for a segment that misses the obstacle (never ``-0.0``), so a caller
may skip adding zeros without changing a sum.
"""

from __future__ import annotations

import math

import numba

__all__ = ["box_chord", "sphere_chord"]


@numba.njit(cache=True, inline="always")
def sphere_chord(ax, ay, az, dx, dy, dz, a, seg, cx, cy, cz, r):
    """Length (m) of the segment inside the ball of centre ``(cx, cy, cz)`` and radius ``r`` (m):
    the chord of the line clipped to ``t ∈ [0, 1]``.  Needs ``a > 0``."""
    mx, my, mz = ax - cx, ay - cy, az - cz
    b = dx * mx + dy * my + dz * mz
    c = mx * mx + my * my + mz * mz - r * r
    disc = b * b - a * c
    if disc > 0.0:
        root = math.sqrt(disc)
        t1 = min(max((-b - root) / a, 0.0), 1.0)
        t2 = min(max((-b + root) / a, 0.0), 1.0)
        return (t2 - t1) * seg
    return 0.0


@numba.njit(cache=True, inline="always")
def box_chord(ax, ay, az, dx, dy, dz, seg, lox, loy, loz, hix, hiy, hiz):
    """Length (m) of the segment inside the open axis-aligned box ``(lo, hi)`` (m): the slab
    method, axis by axis, stopping as soon as the interval is empty."""
    t0 = 0.0
    t1 = 1.0
    for d in range(3):
        if d == 0:
            p, q, lo, hi = ax, dx, lox, hix
        elif d == 1:
            p, q, lo, hi = ay, dy, loy, hiy
        else:
            p, q, lo, hi = az, dz, loz, hiz
        if q == 0.0:
            if p <= lo or p >= hi:
                return 0.0
        else:
            ta = (lo - p) / q
            tb = (hi - p) / q
            if ta > tb:
                ta, tb = tb, ta
            t0 = max(t0, ta)
            t1 = min(t1, tb)
        if t1 <= t0:
            return 0.0
    if t1 > t0:  # False for NaN coordinates, as in the loop above
        return (t1 - t0) * seg
    return 0.0
