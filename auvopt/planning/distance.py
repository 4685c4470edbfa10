"""Distances and segment intersections with spheres and axis-aligned boxes: every formula once.

The planner's kernel (:mod:`auvopt.planning.kernel`), the broad phase
(:mod:`auvopt.planning.broadphase`), the numpy reference (:mod:`auvopt.planning.geometry`), the
polish, the roadmap, the flown margins (:mod:`auvopt.sim.margins`), the certifier's and the
viewer's clearances all take these formulas from here.  Each formula comes twice at most:
vectorised numpy (whole populations x obstacles, broadcasting) and, where a compiled loop needs
it, a numba scalar function (``cache=True, inline="always"``: the callers' loops compile it in
place).  Every compiled caller runs the same scalar expressions, which is what makes the broad
phase's sums bit-identical to the brute-force kernel's; numpy and numba agree to rounding.

Conventions: a segment is ``P(t) = A + t D``, ``t ∈ [0, 1]``, ``D = B − A`` (m); a sphere is a
centre ``c`` and a radius ``r``; a box is its lower and upper corners ``lo < hi`` (m).  "Inside
length" is the length of the segment inside the *open* obstacle (a tangent or a segment in a face
plane adds 0); a signed distance is negative inside.  See
[formulas §4](../reference/formulas.md#spec-4).

The numba chords return ``+0.0`` exactly for a segment that misses the obstacle (never ``-0.0``),
so a caller may skip adding zeros without changing a sum.
"""

from __future__ import annotations

import math

import numba
import numpy as np

__all__ = [
    "box_chord",
    "box_face_margins",
    "box_face_offsets",
    "box_inside_length",
    "box_point_distance",
    "box_signed_distance",
    "obstacle_signed_distance",
    "point_box_signed_distance",
    "point_sphere_signed_distance",
    "segment_box_closest",
    "segment_box_distance",
    "segment_sphere_clearance",
    "slab_clip",
    "slab_interval",
    "sphere_chord",
    "sphere_clearance",
    "sphere_discriminant",
    "sphere_inside_length",
    "sphere_signed_distance",
]

GOLDEN_ITERATIONS = 60
"""Golden-section steps of the segment–box closest point (the bracket shrinks by 0.618^60, about
3e-13 of the segment)."""


# --- numba scalar functions ----------------------------------------------------------------------
@numba.njit(cache=True, inline="always")
def sphere_discriminant(ax, ay, az, dx, dy, dz, a, cx, cy, cz, r):
    """``(b, disc)`` of the line ``A + t D`` and the sphere ``(c, r)``: with ``a = D · D``,
    ``b = D · (A − c)``, the line enters the open ball iff ``disc = b² − a (|A − c|² − r²) > 0``,
    at ``t = (−b ∓ √disc) / a``."""
    mx, my, mz = ax - cx, ay - cy, az - cz
    b = dx * mx + dy * my + dz * mz
    c = mx * mx + my * my + mz * mz - r * r
    return b, b * b - a * c


@numba.njit(cache=True, inline="always")
def sphere_chord(ax, ay, az, dx, dy, dz, a, seg, cx, cy, cz, r):
    """Length (m) of the segment inside the ball of centre ``(cx, cy, cz)`` and radius ``r`` (m):
    the chord of the line clipped to ``t ∈ [0, 1]``; ``a = D · D`` (m², needs ``a > 0``),
    ``seg = √a`` (m)."""
    b, disc = sphere_discriminant(ax, ay, az, dx, dy, dz, a, cx, cy, cz, r)
    if disc > 0.0:
        root = math.sqrt(disc)
        t1 = min(max((-b - root) / a, 0.0), 1.0)
        t2 = min(max((-b + root) / a, 0.0), 1.0)
        return (t2 - t1) * seg
    return 0.0


@numba.njit(cache=True, inline="always")
def slab_interval(p, q, lo, hi, t0, t1):
    """``[t0, t1]`` clipped to the parameters where ``p + t q`` lies between ``lo`` and ``hi``
    (one axis of the slab method); needs ``q != 0``."""
    ta = (lo - p) / q
    tb = (hi - p) / q
    if ta > tb:
        ta, tb = tb, ta
    return max(t0, ta), min(t1, tb)


@numba.njit(cache=True, inline="always")
def slab_clip(p, q, lo, hi, t0, t1):
    """:func:`slab_interval` on the *closed* slab ``[lo, hi]``, any ``q``: for ``q = 0`` the
    interval is kept if ``p`` is in the slab, else it is empty ``(1, 0)``."""
    if q == 0.0:
        if p < lo or p > hi:
            return 1.0, 0.0
        return t0, t1
    return slab_interval(p, q, lo, hi, t0, t1)


@numba.njit(cache=True, inline="always")
def box_chord(ax, ay, az, dx, dy, dz, seg, lox, loy, loz, hix, hiy, hiz):
    """Length (m) of the segment inside the open axis-aligned box ``(lo, hi)`` (m): the slab
    method, axis by axis, stopping as soon as the interval is empty; ``seg = |D|`` (m)."""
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
            t0, t1 = slab_interval(p, q, lo, hi, t0, t1)
        if t1 <= t0:
            return 0.0
    if t1 > t0:  # False for NaN coordinates, as in the loop above
        return (t1 - t0) * seg
    return 0.0


@numba.njit(cache=True, inline="always")
def point_sphere_signed_distance(px, py, pz, cx, cy, cz, r):
    """Signed distance (m) of the point ``p`` to the sphere ``(c, r)``: ``|p − c| − r``."""
    ex, ey, ez = px - cx, py - cy, pz - cz
    return math.sqrt(ex * ex + ey * ey + ez * ez) - r


@numba.njit(cache=True, inline="always")
def point_box_signed_distance(px, py, pz, lox, loy, loz, hix, hiy, hiz):
    """Exact signed distance (m) of the point ``p`` to the box ``(lo, hi)``: with the face
    offsets ``q = max(lo − p, p − hi)`` per axis, ``|max(q, 0)| + min(max_axis q, 0)``."""
    out2 = 0.0
    qmax = -math.inf
    for d in range(3):
        if d == 0:
            q = max(lox - px, px - hix)
        elif d == 1:
            q = max(loy - py, py - hiy)
        else:
            q = max(loz - pz, pz - hiz)
        qmax = max(qmax, q)
        if q > 0.0:
            out2 += q * q
    return math.sqrt(out2) + min(qmax, 0.0)


@numba.njit(cache=True, inline="always")
def obstacle_signed_distance(px, py, pz, sc, sr, blo, bhi, o):
    """Signed distance (m) of the point ``(px, py, pz)`` to obstacle ``o``: spheres first
    (centres ``sc``, radii ``sr``), then boxes (corners ``blo``, ``bhi``); negative inside."""
    ns = sr.shape[0]
    if o < ns:
        return point_sphere_signed_distance(px, py, pz, sc[o, 0], sc[o, 1], sc[o, 2], sr[o])
    k = o - ns
    return point_box_signed_distance(
        px, py, pz, blo[k, 0], blo[k, 1], blo[k, 2], bhi[k, 0], bhi[k, 1], bhi[k, 2]
    )


@numba.njit(cache=True, inline="always")
def box_point_distance(px, py, pz, blo, bhi, k):
    """Distance (m, 0 inside) of the point ``p`` to box ``k`` of ``(blo, bhi)``: to its nearest
    point ``clip(p, lo, hi)``."""
    qx = min(max(px, blo[k, 0]), bhi[k, 0]) - px
    qy = min(max(py, blo[k, 1]), bhi[k, 1]) - py
    qz = min(max(pz, blo[k, 2]), bhi[k, 2]) - pz
    return math.sqrt(qx * qx + qy * qy + qz * qz)


@numba.njit(cache=True, inline="always")
def sphere_clearance(ax, ay, az, dx, dy, dz, dd, cx, cy, cz, r):
    """Distance (m) from the segment to the centre ``c`` minus ``r``: the segment's clearance to
    the sphere (negative when it enters); ``dd = D · D`` (m²; a point for 0)."""
    mx, my, mz = cx - ax, cy - ay, cz - az
    t = (mx * dx + my * dy + mz * dz) / (dd if dd > 0 else 1.0)
    t = min(max(t, 0.0), 1.0)
    ex, ey, ez = mx - t * dx, my - t * dy, mz - t * dz
    return math.sqrt(ex * ex + ey * ey + ez * ez) - r


@numba.njit(cache=True)
def segment_box_distance(ax, ay, az, dx, dy, dz, blo, bhi, k, iterations):
    """Distance (m, 0 when it enters) from the segment to box ``k`` of ``(blo, bhi)``: the
    golden-section search of :func:`segment_box_closest` on the convex distance along it."""
    lo, hi = 0.0, 1.0
    g = (math.sqrt(5.0) - 1.0) / 2.0
    for _ in range(iterations):
        m1, m2 = hi - g * (hi - lo), lo + g * (hi - lo)
        d1 = box_point_distance(ax + m1 * dx, ay + m1 * dy, az + m1 * dz, blo, bhi, k)
        d2 = box_point_distance(ax + m2 * dx, ay + m2 * dy, az + m2 * dz, blo, bhi, k)
        if d1 <= d2:
            hi = m2
        else:
            lo = m1
    t = 0.5 * (lo + hi)
    return box_point_distance(ax + t * dx, ay + t * dy, az + t * dz, blo, bhi, k)


# --- numpy, vectorised -------------------------------------------------------------------------
def sphere_inside_length(A, B, centers, radii):
    """Length of each segment ``A -> B`` inside each open sphere.

    ``A``, ``B``: ``(..., 3)``; ``centers`` ``(k, 3)``, ``radii`` ``(k,)``.  Returns ``(..., k)``:
    the chord of the segment clipped to the sphere (0 for a tangent or a miss).
    """
    D = (B - A)[..., None, :]
    M = A[..., None, :] - centers
    a = np.sum(D * D, axis=-1)
    b = np.sum(D * M, axis=-1)
    c = np.sum(M * M, axis=-1) - radii**2
    disc = b * b - a * c
    ok = (disc > 0.0) & (a > 0.0)
    safe_a = np.where(ok, a, 1.0)
    root = np.sqrt(np.where(ok, disc, 0.0))
    t1 = np.clip((-b - root) / safe_a, 0.0, 1.0)
    t2 = np.clip((-b + root) / safe_a, 0.0, 1.0)
    return np.where(ok, (t2 - t1) * np.sqrt(a), 0.0)


def box_inside_length(A, B, lower, upper):
    """Length of each segment ``A -> B`` inside each open axis-aligned box (slab method).

    ``A``, ``B``: ``(..., 3)``; ``lower``, ``upper`` ``(m, 3)``.  Returns ``(..., m)``.  A segment
    lying in a face plane is outside the open box (length 0).
    """
    A = A[..., None, :]
    D = (B[..., None, :] - A) + np.zeros_like(lower)
    moving = D != 0.0
    safe_d = np.where(moving, D, 1.0)
    with np.errstate(over="ignore"):  # a subnormal component gives +-inf: the right limit
        t_a = (lower - A) / safe_d
        t_b = (upper - A) / safe_d
    inside_slab = (A > lower) & (A < upper)
    t_enter = np.where(moving, np.minimum(t_a, t_b), np.where(inside_slab, -np.inf, np.inf))
    t_exit = np.where(moving, np.maximum(t_a, t_b), np.where(inside_slab, np.inf, -np.inf))
    t0 = np.clip(np.max(t_enter, axis=-1), 0.0, 1.0)
    t1 = np.clip(np.min(t_exit, axis=-1), 0.0, 1.0)
    return np.maximum(t1 - t0, 0.0) * np.linalg.norm(D, axis=-1)


def sphere_signed_distance(P, centres, radii):
    """Signed distance (m) of each point ``P`` ``(..., 3)`` to each sphere, ``(..., k)``:
    ``|p − c| − r``."""
    return np.linalg.norm(P[..., None, :] - centres, axis=-1) - radii


def box_face_offsets(P, lower, upper):
    """Per point ``P`` ``(..., 3)``, box ``(m, 3)`` and axis, how far the point lies beyond the
    box's nearer face on that axis, ``max(lo − p, p − hi)`` (m, negative inside): ``(..., m, 3)``.
    """
    P = P[..., None, :]
    return np.maximum(lower - P, P - upper)


def box_face_margins(P, lower, upper):
    """Per point ``P`` ``(..., 3)`` and box ``(m, 3)``, how far the point lies beyond each of the
    six face planes, ``[lo − p, p − hi]`` (m, positive outside that face), ``(..., m, 6)``: face
    ``a`` is "coordinate a <= lo_a", face ``3 + a`` "coordinate a >= hi_a"."""
    P = P[..., None, :]
    return np.concatenate([lower - P, P - upper], axis=-1)


def box_signed_distance(P, lower, upper):
    """Exact signed distance (m) of each point ``P`` ``(..., 3)`` to each box, ``(..., m)``:
    ``|max(q, 0)| + min(max_axis q, 0)`` with ``q`` the :func:`box_face_offsets`."""
    q = box_face_offsets(P, lower, upper)
    return np.linalg.norm(np.maximum(q, 0.0), axis=-1) + np.minimum(q.max(axis=-1), 0.0)


def segment_sphere_clearance(A, B, centres, radii):
    """Distance (m) from each segment ``A -> B`` ``(..., 3)`` to each sphere's centre minus its
    radius, ``(..., k)``: the segment's clearance to the sphere (negative when it enters)."""
    D = (B - A)[..., None, :]
    M = centres - A[..., None, :]
    dd = np.sum(D * D, axis=-1)
    t = np.clip(np.sum(M * D, axis=-1) / np.where(dd > 0, dd, 1.0), 0.0, 1.0)
    return np.linalg.norm(M - t[..., None] * D, axis=-1) - radii


def segment_box_closest(A, B, lower, upper, iterations: int = GOLDEN_ITERATIONS):
    """The point ``q`` of each segment ``A -> B`` closest to each box and the box point ``p``
    nearest to it; ``A``, ``B`` ``(..., 3)``, boxes ``(m, 3)``; returns two ``(..., m, 3)``.

    The distance to a convex set along a segment is convex in the segment parameter t, so a
    vectorised golden-section search on [0, 1] finds its minimum.
    """
    A4, D4 = A[..., None, :], (B - A)[..., None, :]

    def dist(t):
        P = A4 + t[..., None] * D4
        return np.linalg.norm(P - np.clip(P, lower, upper), axis=-1)

    shape = A.shape[:-1] + (len(lower),)
    a, b = np.zeros(shape), np.ones(shape)
    g = (np.sqrt(5.0) - 1.0) / 2.0
    for _ in range(iterations):
        m1, m2 = b - g * (b - a), a + g * (b - a)
        left = dist(m1) <= dist(m2)
        b = np.where(left, m2, b)
        a = np.where(left, a, m1)
    q = A4 + (0.5 * (a + b))[..., None] * D4
    return q, np.clip(q, lower, upper)
