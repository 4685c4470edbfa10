"""Surface and seabed as hazards: exact inside-lengths of path segments.

For a segment ``P(t) = A + t (B − A)``, ``t ∈ [0, 1]``, of length ``ℓ = ‖B − A‖``:

- **surface** — the length shallower than the minimum depth ``d_min`` (``mission.min_depth``):
  ``ℓ · |{t : z(t) < d_min}|``; ``z`` is linear in ``t``, so this is one root;
- **seabed** — the length closer than the minimum altitude ``h_min`` (``mission.min_altitude``) to
  the bilinear seabed ``b(x, y)`` (:mod:`auvopt.planning.seabed`), or below it:
  ``ℓ · |{t : z(t) + h_min − b(x(t), y(t)) > 0}|``.  Inside one grid cell ``b`` is bilinear in
  ``(x, y)``, and ``x``, ``y`` are linear in ``t``, so ``f(t) = z(t) + h_min − b`` is a quadratic
  in ``t``: the segment is split where it crosses the grid lines and, on each piece, the roots of
  that quadratic bound the intervals where ``f > 0`` — exact up to rounding.

Divided by ``L_SE`` they are the violations ``V_D`` (depth) and ``V_A`` (altitude) that
:class:`~auvopt.planning.problem.AUVPathProblem` adds to ``V`` like ``V_O`` (§4): both are
0 exactly when the path keeps the margins, and grow continuously with the intrusion.

Two implementations, tested equal to 1e-10: :func:`hazard_lengths_numpy` (plain vectorised numpy,
every segment against every grid line) and :func:`hazard_lengths` (a numba kernel walking only the
cells each segment crosses).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numba
import numpy as np

from auvopt.planning.kernel import read_only
from auvopt.planning.seabed import Seabed

__all__ = [
    "Hazards",
    "hazard_lengths",
    "hazard_lengths_numpy",
    "path_hazards",
    "scenario_hazards",
    "segment_hazard_length",
    "warm_up",
]


class Hazards(NamedTuple):
    """The surface and seabed hazards of a scenario, ready for the kernels."""

    gx: np.ndarray
    """Seabed grid nodes along x (m), ``(nx,)``."""
    gy: np.ndarray
    """Seabed grid nodes along y (m), ``(ny,)``."""
    gd: np.ndarray
    """Seabed depth at the nodes (m, positive down), ``(nx, ny)``."""
    min_depth: float
    """d_min (m): the path must stay at least this deep."""
    min_altitude: float
    """h_min (m): the path must stay at least this far above the seabed."""


def scenario_hazards(scenario) -> Hazards | None:
    """The hazards of ``scenario``, or ``None`` for a scene without them.

    A scene has hazards when it has a ``[seabed]`` table or a ``min_depth`` or ``min_altitude``
    above 0.  Without ``[seabed]`` the seabed is the floor of the space (``z = space.upper[2]``).
    """
    seabed = scenario.seabed
    if seabed is None and scenario.min_depth == 0.0 and scenario.min_altitude == 0.0:
        return None
    if seabed is None:
        seabed = Seabed.flat(scenario.upper[2], scenario.lower, scenario.upper)
    return Hazards(
        np.ascontiguousarray(seabed.x),
        np.ascontiguousarray(seabed.y),
        np.ascontiguousarray(seabed.depth),
        float(scenario.min_depth),
        float(scenario.min_altitude),
    )


# --- numpy reference ---------------------------------------------------------------------------
def _positive_measure(c0, c1, c2, t0, t1):
    """Measure of ``{t ∈ [t0, t1] : c0 + c1 t + c2 t² > 0}``, elementwise (numpy)."""
    lin = c2 == 0.0
    disc = c1 * c1 - 4.0 * c2 * c0
    sq = np.sqrt(np.maximum(disc, 0.0))
    q = -0.5 * (c1 + np.copysign(sq, c1))
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):  # inf roots clip
        r_lin = np.where(c1 != 0.0, -c0 / np.where(c1 != 0.0, c1, 1.0), np.nan)
        r1 = np.where(lin, r_lin, q / np.where(lin, 1.0, c2))
        r2 = np.where(lin, r_lin, np.where(q != 0.0, c0 / np.where(q != 0.0, q, 1.0), r1))
    none = ~lin & (disc < 0.0)
    r1 = np.where(none | np.isnan(r1), t0, np.clip(r1, t0, t1))
    r2 = np.where(none | np.isnan(r2), t0, np.clip(r2, t0, t1))
    lo, hi = np.minimum(r1, r2), np.maximum(r1, r2)
    total = np.zeros_like(t0)
    for a, b in ((t0, lo), (lo, hi), (hi, t1)):
        m = 0.5 * (a + b)
        total = total + np.where(c0 + m * (c1 + m * c2) > 0.0, b - a, 0.0)
    return total


def hazard_lengths_numpy(A, B, gx, gy, gd, min_depth, min_altitude) -> np.ndarray:
    """Surface and seabed inside-lengths (m) of segments ``A -> B`` (each ``(M, 3)``): ``(M, 2)``.

    The plain numpy reference: every segment is split at every interior grid line (pieces of
    zero length where it does not cross one), the cell of each piece found from its midpoint.
    """
    A, B = np.asarray(A, dtype=float), np.asarray(B, dtype=float)
    D = B - A
    seg = np.linalg.norm(D, axis=-1)
    # surface: z(t) = az + t dz < d_min
    dz = D[:, 2]
    moving = dz != 0.0
    with np.errstate(over="ignore"):  # a tiny dz: an infinite parameter, clipped
        t_s = np.clip((min_depth - A[:, 2]) / np.where(moving, dz, 1.0), 0.0, 1.0)
    shallow = np.where(moving, np.where(dz > 0.0, t_s, 1.0 - t_s), A[:, 2] < min_depth)
    # seabed: split at the interior grid lines
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):  # inf: no crossing
        tx = (gx[1:-1][None] - A[:, :1]) / D[:, :1]
        ty = (gy[1:-1][None] - A[:, 1:2]) / D[:, 1:2]
    tx = np.where(np.isfinite(tx), np.clip(tx, 0.0, 1.0), 1.0)
    ty = np.where(np.isfinite(ty), np.clip(ty, 0.0, 1.0), 1.0)
    M = len(A)
    ts = np.sort(np.concatenate([np.zeros((M, 1)), tx, ty, np.ones((M, 1))], axis=1), axis=1)
    t0, t1 = ts[:, :-1], ts[:, 1:]
    tm = 0.5 * (t0 + t1)
    px = A[:, :1] + tm * D[:, :1]
    py = A[:, 1:2] + tm * D[:, 1:2]
    i = np.clip(np.searchsorted(gx, px, side="right") - 1, 0, len(gx) - 2)
    j = np.clip(np.searchsorted(gy, py, side="right") - 1, 0, len(gy) - 2)
    wx, wy = gx[i + 1] - gx[i], gy[j + 1] - gy[j]
    u0, u1 = (A[:, :1] - gx[i]) / wx, D[:, :1] / wx
    v0, v1 = (A[:, 1:2] - gy[j]) / wy, D[:, 1:2] / wy
    b00, b10, b01, b11 = gd[i, j], gd[i + 1, j], gd[i, j + 1], gd[i + 1, j + 1]
    e, f, g = b10 - b00, b01 - b00, b00 - b10 - b01 + b11
    c2 = -g * u1 * v1
    c1 = D[:, 2:3] - e * u1 - f * v1 - g * (u0 * v1 + u1 * v0)
    c0 = A[:, 2:3] + min_altitude - b00 - e * u0 - f * v0 - g * u0 * v0
    deep = _positive_measure(c0, c1, c2, t0, t1).sum(axis=1)
    return np.column_stack([shallow * seg, deep * seg])


# --- numba kernel ------------------------------------------------------------------------------
@numba.njit(cache=True, inline="always")
def _measure(c0, c1, c2, t0, t1):
    """Measure of ``{t ∈ [t0, t1] : c0 + c1 t + c2 t² > 0}`` (same algorithm as the numpy one)."""
    r1 = t0
    r2 = t0
    if c2 == 0.0:
        if c1 != 0.0:
            r1 = min(max(-c0 / c1, t0), t1)
            r2 = r1
    else:
        disc = c1 * c1 - 4.0 * c2 * c0
        if disc >= 0.0:
            q = -0.5 * (c1 + math.copysign(math.sqrt(disc), c1))
            a = q / c2
            b = c0 / q if q != 0.0 else a
            r1 = min(max(a, t0), t1)
            r2 = min(max(b, t0), t1)
    lo, hi = min(r1, r2), max(r1, r2)
    total = 0.0
    m = 0.5 * (t0 + lo)
    if c0 + m * (c1 + m * c2) > 0.0:
        total += lo - t0
    m = 0.5 * (lo + hi)
    if c0 + m * (c1 + m * c2) > 0.0:
        total += hi - lo
    m = 0.5 * (hi + t1)
    if c0 + m * (c1 + m * c2) > 0.0:
        total += t1 - hi
    return total


@numba.njit(cache=True, inline="always")
def _cell(g, p):
    """Index of the grid cell containing ``p`` (clamped to the boundary cells)."""
    k = np.searchsorted(g, p, side="right") - 1
    return min(max(k, 0), g.shape[0] - 2)


@numba.njit(cache=True)
def _segment(A, B, gx, gy, gd, min_depth, h, out, s):
    ax, ay, az = A[s, 0], A[s, 1], A[s, 2]
    dx, dy, dz = B[s, 0] - ax, B[s, 1] - ay, B[s, 2] - az
    seg = math.sqrt(dx * dx + dy * dy + dz * dz)
    if dz != 0.0:
        t_s = min(max((min_depth - az) / dz, 0.0), 1.0)
        shallow = t_s if dz > 0.0 else 1.0 - t_s
    else:
        shallow = 1.0 if az < min_depth else 0.0
    nx, ny = gx.shape[0], gy.shape[0]
    i = _cell(gx, ax)
    j = _cell(gy, ay)
    t = 0.0
    deep = 0.0
    while True:
        tx = math.inf
        if dx > 0.0 and i < nx - 2:
            tx = (gx[i + 1] - ax) / dx
        elif dx < 0.0 and i > 0:
            tx = (gx[i] - ax) / dx
        ty = math.inf
        if dy > 0.0 and j < ny - 2:
            ty = (gy[j + 1] - ay) / dy
        elif dy < 0.0 and j > 0:
            ty = (gy[j] - ay) / dy
        tn = min(max(min(tx, ty), 0.0), 1.0)
        if tn > t:
            b00, b10, b01, b11 = gd[i, j], gd[i + 1, j], gd[i, j + 1], gd[i + 1, j + 1]
            wx, wy = gx[i + 1] - gx[i], gy[j + 1] - gy[j]
            u0, u1 = (ax - gx[i]) / wx, dx / wx
            v0, v1 = (ay - gy[j]) / wy, dy / wy
            ua, ub = u0 + u1 * t, u0 + u1 * tn
            va, vb = v0 + v1 * t, v0 + v1 * tn
            in_cell = min(ua, ub) >= 0.0 and max(ua, ub) <= 1.0
            in_cell = in_cell and min(va, vb) >= 0.0 and max(va, vb) <= 1.0
            z_hi = az + h + max(t * dz, tn * dz)
            # inside its cell a bilinear patch lies between its corner values: most pieces are
            # clear of it (outside the grid the continued polynomial is not bounded so)
            if not in_cell or z_hi > min(min(b00, b10), min(b01, b11)):
                e, f, g = b10 - b00, b01 - b00, b00 - b10 - b01 + b11
                c2 = -g * u1 * v1
                c1 = dz - e * u1 - f * v1 - g * (u0 * v1 + u1 * v0)
                c0 = az + h - b00 - e * u0 - f * v0 - g * u0 * v0
                deep += _measure(c0, c1, c2, t, tn)
            t = tn
        if tn >= 1.0:
            break
        if tx <= ty:
            i += 1 if dx > 0.0 else -1
        if ty <= tx:
            j += 1 if dy > 0.0 else -1
    out[s, 0] = shallow * seg
    out[s, 1] = deep * seg


@numba.njit(cache=True)
def _segments_serial(A, B, gx, gy, gd, min_depth, h, out):
    for s in range(A.shape[0]):
        _segment(A, B, gx, gy, gd, min_depth, h, out, s)


@numba.njit(cache=True, parallel=True)
def _segments_parallel(A, B, gx, gy, gd, min_depth, h, out):
    for s in numba.prange(A.shape[0]):
        _segment(A, B, gx, gy, gd, min_depth, h, out, s)


PARALLEL_FROM = 8192
"""Segment batches at least this large are split over the cores (numba prange)."""


def hazard_lengths(A, B, gx, gy, gd, min_depth, min_altitude) -> np.ndarray:
    """Surface and seabed inside-lengths (m) of segments ``A -> B`` (each ``(M, 3)``): ``(M, 2)``.

    The compiled kernel: a walk through the grid cells each segment crosses (no temporaries).
    """
    A = np.ascontiguousarray(A, dtype=np.float64).reshape(-1, 3)
    B = np.ascontiguousarray(B, dtype=np.float64).reshape(-1, 3)
    out = np.empty((A.shape[0], 2))
    fn = _segments_parallel if A.shape[0] >= PARALLEL_FROM else _segments_serial
    fn(A, B, gx, gy, gd, float(min_depth), float(min_altitude), out)
    return out


def path_hazards(W, hazards: Hazards, backend: str = "numba") -> np.ndarray:
    """Summed surface and seabed inside-lengths (m) of paths ``W`` ``(N, n + 2, 3)``: ``(N, 2)``."""
    W = np.asarray(W, dtype=float)
    N, n_pts = W.shape[0], W.shape[1]
    A = W[:, :-1].reshape(-1, 3)
    B = W[:, 1:].reshape(-1, 3)
    fn = hazard_lengths if backend == "numba" else hazard_lengths_numpy
    return fn(A, B, *hazards).reshape(N, n_pts - 1, 2).sum(axis=1)


def segment_hazard_length(A, B, scenario) -> np.ndarray:
    """Surface + seabed inside-length (m) of each segment ``A (M, 3) -> B (M, 3)`` of a scenario.

    0 for a segment that keeps ``min_depth`` and ``min_altitude`` (and for every segment of a scene
    without these hazards) — e.g. for a sampling-based planner to reject motions.
    """
    A = np.asarray(A, dtype=float).reshape(-1, 3)
    B = np.asarray(B, dtype=float).reshape(-1, 3)
    if A.shape != B.shape:
        raise ValueError(f"A has shape {A.shape}, B {B.shape}: expected two (M, 3) arrays")
    hz = scenario_hazards(scenario)
    if hz is None:
        return np.zeros(A.shape[0])
    return hazard_lengths(A, B, *hz).sum(axis=1)


def warm_up() -> None:
    """Compile (or load from the on-disk cache) both kernels, for writable seabed grids and for
    read-only ones (the problem's :class:`~auvopt.planning.obstacles.Obstacles`)."""
    A, B = np.zeros((1, 3)), np.ones((1, 3))
    g, d, out = np.array([0.0, 1.0]), np.ones((2, 2)), np.empty((1, 2))
    for gg, dd in ((g, d), (read_only(g), read_only(d))):
        _segments_serial(A, B, gg, gg, dd, 0.5, 0.5, out)
        _segments_parallel(A, B, gg, gg, dd, 0.5, 0.5, out)
