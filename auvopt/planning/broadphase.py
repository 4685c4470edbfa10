"""Broad phase for large scenes: three tiers of grids over the obstacles (§4).

Every obstacle (sphere or axis-aligned box, given already inflated) lies in exactly one tier:

- the **big** list: an obstacle whose axis-aligned bounding box (AABB) would cover more than
  ``MAX_SPAN`` cells of the uniform grid; every query checks it;
- the **wide** tier: the other obstacles larger than half a centre-tier cell, binned by their
  AABB into the cells of one uniform grid, stored in compressed (CSR) form (``w_start``,
  ``w_id``) with a bit set of occupied cells; a query walks the cells the segment passes (a 3D
  DDA);
- the **centre** tier: the small obstacles (most of a large scene), each binned once by its
  *centre* into a grid of its own, wide in x and y and fine in z, its rows stored in cell order;
  a query visits the columns within ``reach`` (the largest half-extent of the tier) of the
  segment, one contiguous run of rows per (x, y) column, gathered in blocks before they are tested.

The candidates are collected once each (a per-query stamp), sorted, and the exact narrow phase
of :mod:`auvopt.planning.distance` is applied in index order. An obstacle the segment enters
lies in a visited cell, and a skipped obstacle adds exactly ``0.0`` in the brute force, so the
inside length is *bit-identical* to the brute force. Clearance queries widen the walk by a radius
``R`` and grow it (x4) until the nearest surface found is within ``R`` (then nothing outside the
walk can be nearer): exact as well.

Costs (K obstacles, cell size h): build O(K + cells); inside length of a segment of length L
O(L / h + candidates); memory O(cells + MAX_SPAN K) integers, no array of size paths x
obstacles. Measurements: ``docs/guide/large-scenes.md`` and the benchmark report.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from auvopt.planning.distance import (
    box_chord,
    obstacle_signed_distance,
    segment_box_distance,
    slab_clip,
    sphere_chord,
    sphere_clearance,
    sphere_discriminant,
)
from auvopt.planning.kernel import path_row
from auvopt.planning.prefetch import prefetch
from auvopt.planning.threads import work_stealing

__all__ = [
    "BROADPHASE_FROM",
    "MAX_SPAN",
    "ObstacleGrid",
    "build_grid",
]

BROADPHASE_FROM = 64
"""``broadphase="auto"`` uses the grid from this many obstacles on; below it the brute force
(nothing to gain on a handful of obstacles — and the shipped scenes keep their exact code path)."""

MAX_SPAN = 64
"""An obstacle covering more cells than this is kept in the grid's ``big`` list instead."""

MAX_CELLS_PER_OBSTACLE = 16
"""The grid has at most this many cells per obstacle (and at least 1 cell)."""

CELL_FACTOR = 0.7
"""Default cell edge = this x ``max(cbrt(V / K), median AABB edge)`` (chosen by measurement:
``docs/guide/large-scenes.md``)."""

CENTRE_XY = 5.0
"""Default x-y cell edge of the centre tier = this x ``cbrt(V / K)``, at least 4x the 99th
percentile of the half-extents (chosen by measurement: ``docs/guide/large-scenes.md``)."""

CENTRE_Z = 32.0
"""The centre tier's z cell edge is its x-y edge / this (a run of z cells costs one range)."""

REACH_CAP = 2.0
"""The centre tier takes the obstacles with a half-extent at most this x the 99th percentile of
all half-extents (and at most half its x-y cell): a few huge obstacles must not widen every
walk."""

_BLOCK = 64
"""A run of centre-tier spheres is tested in blocks of this many: first the discriminant of
every row (a branch-free loop), then the exact chord for the few with a positive one."""

_RUNS = 64
"""The centre tier's runs of a segment are gathered this many at a time before they are tested,
so that the rows of the next ones can be prefetched (:func:`auvopt.planning.prefetch.prefetch`)."""

PREFETCH_AHEAD = 2
"""While run ``j`` is tested, the first rows of run ``j + PREFETCH_AHEAD`` are prefetched."""

_PAD = 1e-7
"""Relative widening (of the cell size) of every walk: far above rounding, far below a cell."""


# --- the grid ----------------------------------------------------------------------------------
@numba.njit(cache=True)
def _bin(lo, hi, org, cell, dims, max_span, pad):
    K = lo.shape[0]
    nx, ny, nz = dims[0], dims[1], dims[2]
    rng = np.empty((K, 6), dtype=np.int64)
    counts = np.zeros(nx * ny * nz + 1, dtype=np.int64)
    is_big = np.zeros(K, dtype=np.bool_)
    for o in range(K):
        span = 1
        for d in range(3):
            i0 = int(math.floor((lo[o, d] - pad - org[d]) / cell[d]))
            i1 = int(math.floor((hi[o, d] + pad - org[d]) / cell[d]))
            i0 = min(max(i0, 0), dims[d] - 1)
            i1 = min(max(i1, 0), dims[d] - 1)
            rng[o, 2 * d] = i0
            rng[o, 2 * d + 1] = i1
            span *= i1 - i0 + 1
        if span > max_span:
            is_big[o] = True
            continue
        for ix in range(rng[o, 0], rng[o, 1] + 1):
            for iy in range(rng[o, 2], rng[o, 3] + 1):
                for iz in range(rng[o, 4], rng[o, 5] + 1):
                    counts[(ix * ny + iy) * nz + iz + 1] += 1
    start = np.cumsum(counts)
    items = np.empty(start[-1], dtype=np.int32)
    fill = start[:-1].copy()
    for o in range(K):
        if is_big[o]:
            continue
        for ix in range(rng[o, 0], rng[o, 1] + 1):
            for iy in range(rng[o, 2], rng[o, 3] + 1):
                for iz in range(rng[o, 4], rng[o, 5] + 1):
                    c = (ix * ny + iy) * nz + iz
                    items[fill[c]] = o
                    fill[c] += 1
    big = np.flatnonzero(is_big).astype(np.int32)
    return start, items, big


@dataclass(frozen=True, eq=False)
class ObstacleGrid:
    """A uniform grid over inflated spheres and boxes, built once (see :func:`build_grid`).

    Obstacle index ``o < n_spheres`` is sphere ``o``, else box ``o - n_spheres``.
    """

    sphere_c: np.ndarray
    """(n_s, 3) sphere centres (m)."""
    sphere_r: np.ndarray
    """(n_s,) radii (m)."""
    box_lo: np.ndarray
    """(n_b, 3) lower corners (m)."""
    box_hi: np.ndarray
    """(n_b, 3) upper corners (m)."""
    origin: np.ndarray
    """(3,) lower corner of cell (0, 0, 0) (m)."""
    cell: np.ndarray
    """(3,) cell edge lengths (m)."""
    dims: np.ndarray
    """(3,) int64 cells per axis."""
    cell_start: np.ndarray
    """(n_cells + 1,) int64: items of cell c are ``cell_items[cell_start[c]:cell_start[c + 1]]``."""
    cell_items: np.ndarray
    """int32 obstacle indices."""
    big: np.ndarray
    """int32 obstacles checked by every query (AABB over ``MAX_SPAN`` cells)."""
    reach: float
    """Pad (m) of the centre tier's walk: the largest half-extent of its obstacles, widened."""
    centre_cell: np.ndarray
    """(3,) the centre tier's cell edges (m), its own grid from ``origin``: wide in x and y,
    thin in z (a run of z cells is one contiguous block of rows, so thin z cells cost nothing
    to walk and keep a segment's candidates to its depth band)."""
    centre_dims: np.ndarray
    """(3,) int64 the centre tier's cells per axis."""
    sphere_start: np.ndarray
    """(n_cells + 1,) int32, centre tier: the spheres whose *centre* lies in cell c are rows
    ``sphere_start[c]:sphere_start[c + 1]`` of ``sphere_item`` and ``sphere_id``."""
    sphere_item: np.ndarray
    """(4, n_centre_spheres) each centre-tier sphere once, in cell order: rows x, y, z of the
    centre and the radius (m); structure of arrays, so a run's first pass vectorises."""
    sphere_id: np.ndarray
    """int32 sphere index of each row of ``sphere_item``."""
    box_start: np.ndarray
    """(n_cells + 1,) int32, as ``sphere_start`` for the centre-tier boxes."""
    box_item: np.ndarray
    """(n_centre_boxes, 6) each centre-tier box once, in cell order (lower, upper corner; m)."""
    box_id: np.ndarray
    """int32 box index of each row of ``box_item``."""
    wide_occupied: np.ndarray
    """uint8 bit set, bit c: cell c holds wide-tier obstacles."""
    wide_start: np.ndarray
    """(n_cells + 1,) int32, wide tier (binned by AABB): obstacles of cell c are
    ``wide_id[wide_start[c]:wide_start[c + 1]]``."""
    wide_id: np.ndarray
    """int32 obstacle indices of the wide tier."""

    @property
    def n_obstacles(self) -> int:
        return len(self.sphere_r) + len(self.box_lo)

    @property
    def nbytes(self) -> int:
        """Memory held by the grid's own arrays (bytes)."""
        arrays = (self.cell_start, self.cell_items, self.big, *self._cells()[3:])
        return sum(a.nbytes for a in arrays)

    def _cells(self):
        """The arrays of the inside-length traversal (after :meth:`_arrays`)."""
        return (
            self.reach,
            self.centre_cell,
            self.centre_dims,
            self.sphere_start,
            self.sphere_item,
            self.sphere_id,
            self.box_start,
            self.box_item,
            self.box_id,
            self.wide_occupied,
            self.wide_start,
            self.wide_id,
        )

    def _arrays(self):
        return (
            self.sphere_c,
            self.sphere_r,
            self.box_lo,
            self.box_hi,
            self.origin,
            self.cell,
            self.dims,
            self.cell_start,
            self.cell_items,
            self.big,
        )

    def segment_inside_length(self, A, B) -> np.ndarray:
        """Length (m) of each segment ``A[i] -> B[i]`` inside the obstacles, ``(N,)``.

        ``A``, ``B``: ``(N, 3)``.  The sum over obstacles of §4's exact inside length, as the
        brute force (:func:`auvopt.planning.distance.sphere_inside_length` + ``box_inside_length``).
        """
        A = np.ascontiguousarray(A, dtype=np.float64)
        B = np.ascontiguousarray(B, dtype=np.float64)
        if A.ndim != 2 or A.shape[1] != 3 or A.shape != B.shape:
            raise ValueError(f"A {A.shape}, B {B.shape}: expected two (N, 3) arrays")
        W = np.stack([A, B], axis=1)
        return self.path_inside_length(W)

    def path_inside_length(self, W) -> np.ndarray:
        """Inside length (m) of each path ``W`` ``(N, n_pts, 3)`` summed over its segments."""
        return self._walk(W, np.empty((len(W), 1)), 0.0, 0.0)[:, 0]

    def path_terms(self, W, psi_max: float, theta_max: float) -> np.ndarray:
        """Every raw §4 term of each path ``W`` ``(N, n_pts, 3)``: the ``(N, 5)`` array of
        :func:`auvopt.planning.kernel.evaluate_paths` (length (m), F2, inside length (m), V_psi,
        V_theta (rad)), the inside length by the grid; one pass over the batch."""
        return self._walk(W, np.empty((len(W), 5)), float(psi_max), float(theta_max))

    def _walk(self, W, out, psi_max, theta_max):
        """Fill ``out`` ``(N, 1 | 5)`` by :func:`_inside_chunk`, over the cores from
        ``PARALLEL_FROM`` paths on; a path with a non-finite coordinate gets NaN."""
        W, bad = _finite_rows(W)
        N = W.shape[0]
        if N >= (PARALLEL_FROM if work_stealing() else PARALLEL_FROM_BARRIER):
            n_chunks = min(N, 4 * numba.get_num_threads())
            _inside_parallel(W, *self._arrays(), *self._cells(), psi_max, theta_max, n_chunks,
                             out)  # fmt: skip
        else:
            _inside_chunk(W, *self._arrays(), *self._cells(), psi_max, theta_max, 0, N, out)
        if bad is not None:
            out[bad] = np.nan
        return out

    def path_clearance(self, W, iterations: int = 60) -> np.ndarray:
        """Smallest distance (m) from each path ``W`` ``(N, n_pts, 3)`` to an obstacle surface.

        0 when a path touches or enters one, ``inf`` without obstacles; the formulas of
        :func:`auvopt.planning.geometry.path_clearance` (golden section for boxes).
        """
        W, bad = _finite_rows(W)
        out = np.empty(W.shape[0])
        _clearance_paths(W, *self._arrays(), iterations, out)
        if bad is not None:
            out[bad] = np.nan
        return out

    def nearest_spheres(self, W, k: int) -> np.ndarray:
        """Indices ``(n_seg, k)`` of the ``k`` spheres nearest each segment of the path ``W``
        ``(n_seg + 1, 3)``, by clearance ``|closest segment point - c| - r`` (negative inside),
        nearest first, ties by index: ``argsort(clearance, kind="stable")[:, :k]`` over every
        sphere, found among the grid's candidates (the polish's re-selected NLP constraints)."""
        W = np.ascontiguousarray(W, dtype=np.float64)
        if not np.isfinite(W).all():
            raise ValueError("nearest_spheres: the path has non-finite coordinates")
        k = min(int(k), len(self.sphere_r))
        out = np.empty((W.shape[0] - 1, k), dtype=np.int64)
        if k > 0:
            _nearest_spheres(W, *self._arrays(), k, out)
        return out

    def min_signed_distance(self, points) -> float:
        """Smallest signed distance (m) of ``points`` ``(N, 3)`` to the obstacles (negative
        inside): the formulas of :func:`auvopt.sim.simulate.obstacle_clearance`."""
        P = np.ascontiguousarray(points, dtype=np.float64).reshape(-1, 3)
        if self.n_obstacles == 0 or len(P) == 0:
            return math.inf
        if not np.isfinite(P).all():
            return math.nan
        return float(_min_signed(P, *self._arrays()))

    def signed_distances(self, points) -> np.ndarray:
        """Signed distance (m) of each point ``(N, 3)`` to its nearest obstacle (negative inside;
        ``inf`` without obstacles, NaN for a non-finite point): the formulas of
        :meth:`min_signed_distance`, point by point.  Each search starts at the previous point's
        distance plus the step between them, so a densely sampled trajectory costs a few cells
        per sample."""
        P = np.ascontiguousarray(points, dtype=np.float64).reshape(-1, 3)
        out = np.full(len(P), math.inf)
        if self.n_obstacles and len(P):
            ok = np.isfinite(P).all(axis=1)
            _signed_each(np.ascontiguousarray(P[ok]), *self._arrays(), out_ok := out[ok])
            out[ok] = out_ok
            out[~ok] = math.nan
        return out


def _finite_rows(W):
    """``W`` as C-contiguous float64 with its non-finite paths zeroed (their result is set to
    NaN afterwards — the brute force gives NaN or inf — as the walks need finite coordinates)."""
    W = np.ascontiguousarray(W, dtype=np.float64)
    if np.isfinite(W).all():
        return W, None
    bad = ~np.isfinite(W).reshape(W.shape[0], -1).all(axis=1)
    W = W.copy()
    W[bad] = 0.0
    return W, bad


PARALLEL_FROM = 8
"""On numba's TBB layer (:func:`auvopt.planning.threads.work_stealing`), batches of at least
this many paths are split over the cores (``prange``, at most 4 chunks a thread): below it,
starting the threads costs more than the walks it shares (``docs/guide/large-scenes.md``)."""

PARALLEL_FROM_BARRIER = 2048
"""On the other layers (OpenMP, workqueue), whose parallel regions wait for every thread, only
batches this large are split: a swarm's batch of 40 stays serial."""


def _aabbs(sphere_c, sphere_r, box_lo, box_hi):
    lo = np.concatenate([sphere_c - sphere_r[:, None], box_lo]).reshape(-1, 3)
    hi = np.concatenate([sphere_c + sphere_r[:, None], box_hi]).reshape(-1, 3)
    return lo, hi


def build_grid(
    sphere_c, sphere_r, box_lo, box_hi, cell_size: float | None = None, centre_size=None
) -> ObstacleGrid:
    """Bin the obstacles into a uniform grid.

    ``cell_size`` (m) defaults to ``CELL_FACTOR * max(cbrt(V / K), median AABB edge)``, V the
    volume of the obstacles' joint bounding box and K their count — about one obstacle per
    cell, each over a few cells — enlarged if needed so there are at most
    ``MAX_CELLS_PER_OBSTACLE * K`` cells.
    """
    # writable arrays (a copy of read-only ones): the one specialisation warm_up compiles
    sc = _writable(sphere_c).reshape(-1, 3)
    sr = _writable(sphere_r).reshape(-1)
    blo = _writable(box_lo).reshape(-1, 3)
    bhi = _writable(box_hi).reshape(-1, 3)
    lo, hi = _aabbs(sc, sr, blo, bhi)
    K = len(lo)
    if K == 0:
        org, ext = np.zeros(3), np.ones(3)
    else:
        org, ext = lo.min(axis=0), np.maximum(hi.max(axis=0) - lo.min(axis=0), 1e-9)
    if cell_size is None:
        edge = float(np.median((hi - lo).max(axis=1))) if K else 1.0
        cell_size = CELL_FACTOR * max(float(np.cbrt(np.prod(ext) / max(K, 1))), edge)
    if not (math.isfinite(cell_size) and cell_size > 0):
        raise ValueError(f"cell_size = {cell_size!r}: must be a finite number > 0")
    h = float(cell_size)
    cap = max(MAX_CELLS_PER_OBSTACLE * K, 1)
    while np.prod(np.maximum(np.ceil(ext / h), 1)) > cap:
        h *= 1.25
    dims = np.maximum(np.ceil(ext / h), 1).astype(np.int64)
    cell = np.maximum(ext / dims, 1e-9)
    start, items, big = _bin(lo, hi, org, cell, dims, MAX_SPAN, _PAD * float(cell.max()))
    if centre_size is None:
        spacing = float(np.cbrt(np.prod(ext) / max(K, 1)))
        big_half = float(np.quantile(_half(sc, sr, blo, bhi), 0.99)) if K else 0.0
        h_xy = max(CENTRE_XY * spacing, 4.0 * big_half)
        centre_size = (h_xy, h_xy / CENTRE_Z)
    if start[-1] >= 2**31:
        raise ValueError(f"{start[-1]} grid items: too many for int32 (cell_size = {h!r} m)")
    return ObstacleGrid(
        sc, sr, blo, bhi, org, cell, dims, start, items, big,
        *_tiers(sc, sr, blo, bhi, org, ext, start, items, big, centre_size),
    )  # fmt: skip


def _writable(a) -> np.ndarray:
    a = np.ascontiguousarray(a, dtype=np.float64)
    return a if a.flags.writeable else a.copy()


def _half(sc, sr, blo, bhi):
    """Largest half-extent (m) of each obstacle (sphere: radius)."""
    return np.concatenate([sr, 0.5 * (bhi - blo).max(axis=1)])


def _tiers(sc, sr, blo, bhi, org, ext, start, items, big, centre_size):
    """The inside-length structures: the centre tier (obstacles of half-extent at most half the
    centre grid's x-y cell, each binned once, by its centre, in a grid of its own) and the wide
    tier (the others, binned by AABB, out of ``start``/``items``)."""
    n_s, n_cells = len(sr), len(start) - 1
    K = len(sr) + len(blo)
    half = _half(sc, sr, blo, bhi)
    centre = np.concatenate([sc, 0.5 * (blo + bhi)]).reshape(-1, 3)
    h_xy, h_z = centre_size
    cap = max(MAX_CELLS_PER_OBSTACLE * K, 1)
    while True:
        c_dims = np.maximum(np.ceil(ext / np.array([h_xy, h_xy, h_z])), 1).astype(np.int64)
        if np.prod(c_dims) <= cap:
            break
        h_z = min(h_z * 1.25, h_xy)
        if h_z == h_xy:
            h_xy *= 1.25
    c_cell = np.maximum(ext / c_dims, 1e-9)
    cap_half = REACH_CAP * float(np.quantile(half, 0.99)) if K else 0.0
    small = half <= min(0.5 * float(min(c_cell[0], c_cell[1])), cap_half)
    small[big] = False
    reach = (float(half[small].max()) if small.any() else 0.0) + _PAD * float(c_cell.max())
    idx = np.clip(np.floor((centre - org) / c_cell).astype(np.int64), 0, c_dims - 1)
    flat = (idx[:, 0] * c_dims[1] + idx[:, 1]) * c_dims[2] + idx[:, 2]
    n_centre = int(np.prod(c_dims))

    def centre_rows(ids, table, offset):
        key = flat[ids + offset]
        order = np.argsort(key, kind="stable")
        counts = np.bincount(key, minlength=n_centre)
        first = np.concatenate([[0], np.cumsum(counts)]).astype(np.int32)
        rows = ids[order]
        return first, np.ascontiguousarray(table[rows]), rows.astype(np.int32)

    s_tier = centre_rows(np.flatnonzero(small[:n_s]), np.column_stack([sc, sr]).reshape(-1, 4), 0)
    s_tier = (s_tier[0], np.ascontiguousarray(s_tier[1].T), s_tier[2])  # rows of x, y, z, r
    b_tier = centre_rows(
        np.flatnonzero(small[n_s:]), np.column_stack([blo, bhi]).reshape(-1, 6), n_s
    )
    wide = ~small[items]
    counts = np.bincount(np.repeat(np.arange(n_cells), np.diff(start))[wide], minlength=n_cells)
    w_start = np.concatenate([[0], np.cumsum(counts)]).astype(np.int32)
    w_occ = np.packbits(counts > 0, bitorder="little")
    w_id = items[wide].astype(np.int32)
    return (reach, c_cell, c_dims, *s_tier, *b_tier, w_occ, w_start, w_id)


# --- the walk ----------------------------------------------------------------------------------
@numba.njit(cache=True, inline="always")
def _irange(u, v, o, c, n):
    i0 = int(math.floor((u - o) / c))
    i1 = int(math.floor((v - o) / c))
    return min(max(i0, 0), n - 1), min(max(i1, 0), n - 1)


@numba.njit(cache=True, inline="always")
def _insert_sorted(buf, val, n, o, v):
    """Insert obstacle ``o`` with inside length ``v`` into the first ``n`` entries of ``buf``
    and ``val``, kept sorted by obstacle index (the brute force's summation order); a zero
    length or an obstacle already there adds nothing.  Returns the new count."""
    if v == 0.0:
        return n
    j = n
    while j > 0 and buf[j - 1] > o:
        j -= 1
    if j > 0 and buf[j - 1] == o:
        return n
    for m in range(n, j, -1):
        buf[m] = buf[m - 1]
        val[m] = val[m - 1]
    buf[j] = o
    val[j] = v
    return n + 1


@numba.njit(cache=True, inline="always")
def _stamp(o, stamp, sid, buf, n):
    """Append obstacle ``o`` to ``buf[:n]`` unless this query (``sid``) met it already."""
    if stamp[o] != sid:
        stamp[o] = sid
        buf[n] = o
        n += 1
    return n


@numba.njit(cache=True)
def _collect(ax, ay, az, dx, dy, dz, pad, sc, sr, blo, bhi, org, cell, dims, cstart, citems, big,
             stamp, sid, buf):  # fmt: skip
    """Obstacles binned in cells within ``pad`` of the segment, each once -> ``buf[:n]``; the
    cells are walked by nested slab intervals (x, then y, then z, each widened by ``pad``)."""
    n = 0
    for j in range(big.shape[0]):
        n = _stamp(big[j], stamp, sid, buf, n)
    nx, ny, nz = dims[0], dims[1], dims[2]
    gx1 = org[0] + nx * cell[0]
    gy1 = org[1] + ny * cell[1]
    gz1 = org[2] + nz * cell[2]
    t0, t1 = slab_clip(ax, dx, org[0] - pad, gx1 + pad, 0.0, 1.0)
    t0, t1 = slab_clip(ay, dy, org[1] - pad, gy1 + pad, t0, t1)
    t0, t1 = slab_clip(az, dz, org[2] - pad, gz1 + pad, t0, t1)
    if t0 > t1:
        return n
    xa, xb = ax + t0 * dx, ax + t1 * dx
    i0, i1 = _irange(min(xa, xb) - pad, max(xa, xb) + pad, org[0], cell[0], nx)
    for ix in range(i0, i1 + 1):
        u0, u1 = slab_clip(
            ax, dx, org[0] + ix * cell[0] - pad, org[0] + (ix + 1) * cell[0] + pad, t0, t1
        )
        if u0 > u1:
            continue
        ya, yb = ay + u0 * dy, ay + u1 * dy
        j0, j1 = _irange(min(ya, yb) - pad, max(ya, yb) + pad, org[1], cell[1], ny)
        for iy in range(j0, j1 + 1):
            v0, v1 = slab_clip(
                ay, dy, org[1] + iy * cell[1] - pad, org[1] + (iy + 1) * cell[1] + pad, u0, u1
            )
            if v0 > v1:
                continue
            za, zb = az + v0 * dz, az + v1 * dz
            k0, k1 = _irange(min(za, zb) - pad, max(za, zb) + pad, org[2], cell[2], nz)
            for iz in range(k0, k1 + 1):
                c = (ix * ny + iy) * nz + iz
                for m in range(cstart[c], cstart[c + 1]):
                    n = _stamp(citems[m], stamp, sid, buf, n)
    return n


@numba.njit(cache=True, inline="always")
def _dda_axis(p, q, o, c, i):
    """Step, parameter of the first cell boundary and parameter per cell along one axis."""
    if q > 0.0:
        return 1, (o + (i + 1) * c - p) / q, c / q
    if q < 0.0:
        return -1, (o + i * c - p) / q, -c / q
    return 0, math.inf, math.inf


@numba.njit(cache=True, inline="always")
def _dda(ax, ay, az, dx, dy, dz, org, cell, dims, occ, cells):
    """The occupied cells the segment passes, in order (Amanatides & Woo 1987) -> ``cells[:n]``;
    returns n.  Rounding at a cell boundary is covered by the binning pad (``_PAD``).  Only the
    bit set is read here, so the cells' item rows are then fetched in one batch of independent
    loads (which the processor overlaps) rather than one dependent miss per step."""
    nx, ny, nz = dims[0], dims[1], dims[2]
    t0, t1 = slab_clip(ax, dx, org[0], org[0] + nx * cell[0], 0.0, 1.0)
    t0, t1 = slab_clip(ay, dy, org[1], org[1] + ny * cell[1], t0, t1)
    t0, t1 = slab_clip(az, dz, org[2], org[2] + nz * cell[2], t0, t1)
    if t0 > t1:
        return 0
    ix = min(max(int(math.floor((ax + t0 * dx - org[0]) / cell[0])), 0), nx - 1)
    iy = min(max(int(math.floor((ay + t0 * dy - org[1]) / cell[1])), 0), ny - 1)
    iz = min(max(int(math.floor((az + t0 * dz - org[2]) / cell[2])), 0), nz - 1)
    sx, tx, ddx = _dda_axis(ax, dx, org[0], cell[0], ix)
    sy, ty, ddy = _dda_axis(ay, dy, org[1], cell[1], iy)
    sz, tz, ddz = _dda_axis(az, dz, org[2], cell[2], iz)
    n = 0
    while True:
        c = (ix * ny + iy) * nz + iz
        if occ[c >> 3] & (1 << (c & 7)):
            cells[n] = c
            n += 1
        if tx <= ty and tx <= tz:
            if tx > t1:
                break
            ix += sx
            if ix < 0 or ix >= nx:
                break
            tx += ddx
        elif ty <= tz:
            if ty > t1:
                break
            iy += sy
            if iy < 0 or iy >= ny:
                break
            ty += ddy
        else:
            if tz > t1:
                break
            iz += sz
            if iz < 0 or iz >= nz:
                break
            tz += ddz
    return n


@numba.njit(cache=True, inline="always")
def _run(pa, pb, pad, o, inv_c, n):
    """First and last cell (clamped to 0 … n - 1) of the interval between ``pa`` and ``pb``
    widened by ``pad``, along an axis with cells from ``o`` of edge ``1 / inv_c``."""
    i0 = int(math.floor((min(pa, pb) - pad - o) * inv_c))
    i1 = int(math.floor((max(pa, pb) + pad - o) * inv_c))
    return min(max(i0, 0), n - 1), min(max(i1, 0), n - 1)


@numba.njit(cache=True, inline="always")
def _clip(p, q, inv_q, lo, width, t0, t1):
    """[t0, t1] clipped to the parameters where ``p + t q`` is in ``[lo, lo + width]``
    (unchanged for ``q = 0``: the cell range was found from ``p`` itself)."""
    if q == 0.0:
        return t0, t1
    ta = (lo - p) * inv_q
    tb = (lo + width - p) * inv_q
    return max(t0, min(ta, tb)), min(t1, max(ta, tb))


@numba.njit(cache=True, inline="always")
def _insert_chord(o, ax, ay, az, dx, dy, dz, a, seg, sc, sr, blo, bhi, buf, val, n):
    """Insert obstacle ``o``'s inside length (read from the obstacle arrays) into the buffer."""
    ns = sr.shape[0]
    if o < ns:
        if a > 0.0:
            v = sphere_chord(ax, ay, az, dx, dy, dz, a, seg, sc[o, 0], sc[o, 1], sc[o, 2], sr[o])
            if v != 0.0:
                n = _insert_sorted(buf, val, n, o, v)
        return n
    k = o - ns
    v = box_chord(ax, ay, az, dx, dy, dz, seg, blo[k, 0], blo[k, 1], blo[k, 2],
                  bhi[k, 0], bhi[k, 1], bhi[k, 2])  # fmt: skip
    if v != 0.0:
        n = _insert_sorted(buf, val, n, o, v)
    return n


@numba.njit(cache=True, inline="always")
def _runs_inside(runs, n_runs, ax, ay, az, dx, dy, dz, a, seg, ns, s_start, s_item, s_id,
                 b_start, b_item, b_id, buf, val, n, disc):  # fmt: skip
    """The centre tier's runs ``runs[:n_runs]`` (first cell, end cell) of a segment: insert the
    inside lengths of their spheres and boxes into ``buf``, ``val``; returns the new count.  The
    first rows of run ``j + PREFETCH_AHEAD`` are prefetched while run ``j`` is tested."""
    for j in range(n_runs):
        if j + PREFETCH_AHEAD < n_runs:
            q = s_start[runs[j + PREFETCH_AHEAD, 0]]
            for k in range(4):
                prefetch(s_item, k, q)
        c0, c1 = runs[j, 0], runs[j, 1]
        if a > 0.0:
            for q0 in range(s_start[c0], s_start[c1], _BLOCK):
                q1 = min(q0 + _BLOCK, s_start[c1])
                for m in range(q0, q1):
                    disc[m - q0] = sphere_discriminant(
                        ax, ay, az, dx, dy, dz, a, s_item[0, m], s_item[1, m], s_item[2, m],
                        s_item[3, m],
                    )[1]  # fmt: skip
                for m in range(q0, q1):
                    if disc[m - q0] > 0.0:
                        v = sphere_chord(
                            ax, ay, az, dx, dy, dz, a, seg, s_item[0, m], s_item[1, m],
                            s_item[2, m], s_item[3, m],
                        )  # fmt: skip
                        if v != 0.0:
                            n = _insert_sorted(buf, val, n, s_id[m], v)
        for m in range(b_start[c0], b_start[c1]):
            v = box_chord(
                ax, ay, az, dx, dy, dz, seg, b_item[m, 0], b_item[m, 1], b_item[m, 2],
                b_item[m, 3], b_item[m, 4], b_item[m, 5],
            )  # fmt: skip
            if v != 0.0:
                n = _insert_sorted(buf, val, n, ns + b_id[m], v)
    return n


@numba.njit(cache=True, inline="always")
def _segment_inside(
    ax, ay, az, dx, dy, dz, sc, sr, blo, bhi, org, cell, dims, big,
    reach, c_cell, c_dims, s_start, s_item, s_id, b_start, b_item, b_id, w_occ, w_start, w_id,
    scratch,
):  # fmt: skip
    """Distinct obstacles the segment enters, sorted by index, with their inside lengths (m)
    -> ``buf[:n]``, ``val[:n]`` (the brute force's order: spheres, then boxes); returns n.

    The ``big`` list; the wide tier along the cells the segment passes; the centre tier in the
    cells within ``reach`` of it, one contiguous run of rows per (x, y) column.  ``scratch``:
    the work arrays ``(cells, buf, val, disc, runs)`` of :func:`_inside_chunk`."""
    cells, buf, val, disc, runs = scratch
    a = dx * dx + dy * dy + dz * dz
    seg = math.sqrt(a)
    ns = sr.shape[0]
    n = 0
    for j in range(big.shape[0]):
        n = _insert_chord(big[j], ax, ay, az, dx, dy, dz, a, seg, sc, sr, blo, bhi, buf, val, n)
    if w_id.shape[0] > 0:
        n_cells = _dda(ax, ay, az, dx, dy, dz, org, cell, dims, w_occ, cells)
        for j in range(n_cells):
            c = cells[j]
            for m in range(w_start[c], w_start[c + 1]):
                n = _insert_chord(w_id[m], ax, ay, az, dx, dy, dz, a, seg, sc, sr, blo, bhi,
                                  buf, val, n)  # fmt: skip
    if s_item.shape[1] == 0 and b_item.shape[0] == 0:
        return n
    nx, ny, nz = c_dims[0], c_dims[1], c_dims[2]
    pad = reach
    n_runs = 0
    t0, t1 = slab_clip(ax, dx, org[0] - pad, org[0] + nx * c_cell[0] + pad, 0.0, 1.0)
    t0, t1 = slab_clip(ay, dy, org[1] - pad, org[1] + ny * c_cell[1] + pad, t0, t1)
    t0, t1 = slab_clip(az, dz, org[2] - pad, org[2] + nz * c_cell[2] + pad, t0, t1)
    if t0 > t1:
        return n
    # the nested slab walk of _collect, with reciprocals instead of divisions (their rounding,
    # ~1e-16 relative, is far inside the pad's widening of 1e-7 cell)
    inv_x = 1.0 / dx if dx != 0.0 else 0.0
    inv_y = 1.0 / dy if dy != 0.0 else 0.0
    ic0, ic1, ic2 = 1.0 / c_cell[0], 1.0 / c_cell[1], 1.0 / c_cell[2]
    i0, i1 = _run(ax + t0 * dx, ax + t1 * dx, pad, org[0], ic0, nx)
    for ix in range(i0, i1 + 1):
        u0, u1 = _clip(ax, dx, inv_x, org[0] + ix * c_cell[0] - pad, c_cell[0] + 2 * pad, t0, t1)
        if u0 > u1:
            continue
        j0, j1 = _run(ay + u0 * dy, ay + u1 * dy, pad, org[1], ic1, ny)
        for iy in range(j0, j1 + 1):
            v0, v1 = _clip(
                ay, dy, inv_y, org[1] + iy * c_cell[1] - pad, c_cell[1] + 2 * pad, u0, u1
            )
            if v0 > v1:
                continue
            k0, k1 = _run(az + v0 * dz, az + v1 * dz, pad, org[2], ic2, nz)
            c0 = (ix * ny + iy) * nz + k0
            runs[n_runs, 0] = c0
            runs[n_runs, 1] = c0 + (k1 - k0) + 1
            n_runs += 1
            if n_runs == runs.shape[0]:
                n = _runs_inside(runs, n_runs, ax, ay, az, dx, dy, dz, a, seg, ns,
                                 s_start, s_item, s_id, b_start, b_item, b_id, buf, val, n,
                                 disc)  # fmt: skip
                n_runs = 0
    n = _runs_inside(runs, n_runs, ax, ay, az, dx, dy, dz, a, seg, ns, s_start, s_item, s_id,
                     b_start, b_item, b_id, buf, val, n, disc)  # fmt: skip
    return n


@numba.njit(cache=True)
def _inside_chunk(
    W, sc, sr, blo, bhi, org, cell, dims, cstart, citems, big,
    reach, c_cell, c_dims, s_start, s_item, s_id, b_start, b_item, b_id, w_occ, w_start, w_id,
    psi_max, theta_max, i0, i1, out,
):  # fmt: skip
    """Paths ``i0 … i1 - 1``: with ``out`` ``(N, 1)`` their inside length; with ``out``
    ``(N, 5)`` every term of :func:`auvopt.planning.kernel.evaluate_paths` (its per-path loop
    without obstacles for the length, F2 and the angles, then the inside length in column 2)."""
    K = sr.shape[0] + blo.shape[0]
    buf = np.empty(K, dtype=np.int32)
    val = np.empty(K)
    cells = np.empty(dims[0] + dims[1] + dims[2] + 1, dtype=np.int64)
    disc = np.empty(_BLOCK)
    scratch = (cells, buf, val, disc, np.empty((_RUNS, 2), dtype=np.int64))
    none3, none1 = np.empty((0, 3)), np.empty(0)
    col = 2 if out.shape[1] == 5 else 0
    n_seg = W.shape[1] - 1
    for i in range(i0, i1):
        if col == 2:
            path_row(W, none3, none1, none3, none3, psi_max, theta_max, out, i)
        inside = 0.0
        for s in range(n_seg):
            ax, ay, az = W[i, s, 0], W[i, s, 1], W[i, s, 2]
            dx = W[i, s + 1, 0] - ax
            dy = W[i, s + 1, 1] - ay
            dz = W[i, s + 1, 2] - az
            n = _segment_inside(ax, ay, az, dx, dy, dz, sc, sr, blo, bhi, org, cell, dims, big,
                                reach, c_cell, c_dims, s_start, s_item, s_id, b_start, b_item,
                                b_id, w_occ, w_start, w_id, scratch)  # fmt: skip
            for m in range(n):
                inside += val[m]
        out[i, col] = inside


@numba.njit(cache=True, parallel=True)
def _inside_parallel(
    W, sc, sr, blo, bhi, org, cell, dims, cstart, citems, big,
    reach, c_cell, c_dims, s_start, s_item, s_id, b_start, b_item, b_id, w_occ, w_start, w_id,
    psi_max, theta_max, n_chunks, out,
):  # fmt: skip
    N = W.shape[0]
    for c in numba.prange(n_chunks):
        _inside_chunk(W, sc, sr, blo, bhi, org, cell, dims, cstart, citems, big,
                      reach, c_cell, c_dims, s_start, s_item, s_id, b_start, b_item, b_id,
                      w_occ, w_start, w_id, psi_max, theta_max, c * N // n_chunks,
                      (c + 1) * N // n_chunks, out)  # fmt: skip


# --- clearance ---------------------------------------------------------------------------------
@numba.njit(cache=True)
def _seg_dist(ax, ay, az, dx, dy, dz, sc, sr, blo, bhi, o, iterations):
    """Distance (>= 0) of the segment to obstacle o's surface, as geometry.path_clearance."""
    ns = sr.shape[0]
    if o < ns:
        dd = dx * dx + dy * dy + dz * dz
        c = sphere_clearance(ax, ay, az, dx, dy, dz, dd, sc[o, 0], sc[o, 1], sc[o, 2], sr[o])
        return max(c, 0.0)
    return segment_box_distance(ax, ay, az, dx, dy, dz, blo, bhi, o - ns, iterations)


@numba.njit(cache=True)
def _reach(org, cell, dims):
    return math.sqrt((dims[0] * cell[0]) ** 2 + (dims[1] * cell[1]) ** 2 + (dims[2] * cell[2]) ** 2)


@numba.njit(cache=True)
def _clearance_paths(W, sc, sr, blo, bhi, org, cell, dims, cstart, citems, big, iterations, out):
    K = sr.shape[0] + blo.shape[0]
    stamp = np.full(K, -1, dtype=np.int64)
    buf = np.empty(K, dtype=np.int32)
    h = max(cell[0], max(cell[1], cell[2]))
    diag = _reach(org, cell, dims)
    n_seg = W.shape[1] - 1
    sid = 0
    for i in range(W.shape[0]):
        best = math.inf
        if K > 0:
            R = h
            while True:
                best = math.inf
                for s in range(n_seg):
                    ax, ay, az = W[i, s, 0], W[i, s, 1], W[i, s, 2]
                    dx = W[i, s + 1, 0] - ax
                    dy = W[i, s + 1, 1] - ay
                    dz = W[i, s + 1, 2] - az
                    n = _collect(
                        ax, ay, az, dx, dy, dz, R * (1.0 + _PAD), sc, sr, blo, bhi, org, cell,
                        dims, cstart, citems, big, stamp, sid, buf,
                    )  # fmt: skip
                    sid += 1
                    for m in range(n):
                        d = _seg_dist(ax, ay, az, dx, dy, dz, sc, sr, blo, bhi, buf[m], iterations)
                        best = min(best, d)
                if best <= R or R > 2.0 * diag + _far(W, i, org, cell, dims):
                    break
                R *= 4.0
        out[i] = best


@numba.njit(cache=True)
def _far(W, i, org, cell, dims):
    """Largest distance of path i's points from the grid's lower corner (m)."""
    f = 0.0
    for s in range(W.shape[1]):
        dx, dy, dz = W[i, s, 0] - org[0], W[i, s, 1] - org[1], W[i, s, 2] - org[2]
        f = max(f, math.sqrt(dx * dx + dy * dy + dz * dz))
    return f


@numba.njit(cache=True)
def _min_signed(P, sc, sr, blo, bhi, org, cell, dims, cstart, citems, big):
    K = sr.shape[0] + blo.shape[0]
    stamp = np.full(K, -1, dtype=np.int64)
    buf = np.empty(K, dtype=np.int32)
    h = max(cell[0], max(cell[1], cell[2]))
    diag = _reach(org, cell, dims)
    far = 0.0
    for p in range(P.shape[0]):
        dx, dy, dz = P[p, 0] - org[0], P[p, 1] - org[1], P[p, 2] - org[2]
        far = max(far, math.sqrt(dx * dx + dy * dy + dz * dz))
    sid = 0
    R = h
    while True:
        best = math.inf
        for p in range(P.shape[0]):
            px, py, pz = P[p, 0], P[p, 1], P[p, 2]
            n = _collect(
                px, py, pz, 0.0, 0.0, 0.0, R * (1.0 + _PAD), sc, sr, blo, bhi, org, cell, dims,
                cstart, citems, big, stamp, sid, buf,
            )  # fmt: skip
            sid += 1
            for m in range(n):
                best = min(best, obstacle_signed_distance(px, py, pz, sc, sr, blo, bhi, buf[m]))
        if best <= R or R > 2.0 * diag + far:
            return best
        R *= 4.0


@numba.njit(cache=True)
def _signed_each(P, sc, sr, blo, bhi, org, cell, dims, cstart, citems, big, out):
    K = sr.shape[0] + blo.shape[0]
    stamp = np.full(K, -1, dtype=np.int64)
    buf = np.empty(K, dtype=np.int32)
    h = max(cell[0], max(cell[1], cell[2]))
    diag = _reach(org, cell, dims)
    sid = 0
    prev = math.inf
    for p in range(P.shape[0]):
        px, py, pz = P[p, 0], P[p, 1], P[p, 2]
        R = h
        if p > 0 and prev < math.inf:
            ex, ey, ez = px - P[p - 1, 0], py - P[p - 1, 1], pz - P[p - 1, 2]
            R = max(prev + math.sqrt(ex * ex + ey * ey + ez * ez), 1e-3 * h)
        ex, ey, ez = px - org[0], py - org[1], pz - org[2]
        far = math.sqrt(ex * ex + ey * ey + ez * ez)
        while True:
            n = _collect(
                px, py, pz, 0.0, 0.0, 0.0, R * (1.0 + _PAD), sc, sr, blo, bhi, org, cell, dims,
                cstart, citems, big, stamp, sid, buf,
            )  # fmt: skip
            sid += 1
            best = math.inf
            for m in range(n):
                best = min(best, obstacle_signed_distance(px, py, pz, sc, sr, blo, bhi, buf[m]))
            if best <= R or R > 2.0 * diag + far:
                break
            R *= 4.0
        out[p] = best
        prev = best


@numba.njit(cache=True)
def _nearest_spheres(W, sc, sr, blo, bhi, org, cell, dims, cstart, citems, big, k, out):
    K = sr.shape[0] + blo.shape[0]
    ns = sr.shape[0]
    stamp = np.full(K, -1, dtype=np.int64)
    buf = np.empty(K, dtype=np.int32)
    keys = np.empty(K)
    h = max(cell[0], max(cell[1], cell[2]))
    far = _far(W[None], 0, org, cell, dims) + 2.0 * _reach(org, cell, dims)
    sid = 0
    for s in range(W.shape[0] - 1):
        ax, ay, az = W[s, 0], W[s, 1], W[s, 2]
        dx, dy, dz = W[s + 1, 0] - ax, W[s + 1, 1] - ay, W[s + 1, 2] - az
        dd = dx * dx + dy * dy + dz * dz
        R = h
        while True:
            n = _collect(
                ax, ay, az, dx, dy, dz, R * (1.0 + _PAD), sc, sr, blo, bhi, org, cell, dims,
                cstart, citems, big, stamp, sid, buf,
            )  # fmt: skip
            sid += 1
            m = 0
            within = 0
            for j in range(n):
                o = buf[j]
                if o >= ns:
                    continue
                c = sphere_clearance(
                    ax, ay, az, dx, dy, dz, dd, sc[o, 0], sc[o, 1], sc[o, 2], sr[o]
                )
                buf[m] = o
                keys[m] = c
                m += 1
                if c <= R:
                    within += 1
            if within >= k or R > far:
                break
            R *= 2.0
        # the k smallest (clearance, index) pairs, in order
        idx = buf[:m].copy()
        key = keys[:m].copy()
        order = np.argsort(idx, kind="mergesort")
        idx, key = idx[order], key[order]
        order = np.argsort(key, kind="mergesort")
        for j in range(k):
            out[s, j] = idx[order[j]]


def warm_up() -> None:
    """Compile (or load from the on-disk cache) the grid kernels."""
    g = build_grid(np.zeros((1, 3)), np.ones(1), np.full((1, 3), 2.0), np.full((1, 3), 3.0))
    W = np.array([[[0.0, 0.0, 0.0], [1.0, 1.0, 0.0], [2.0, 0.0, 1.0]]])
    g.path_inside_length(W)
    g.path_clearance(W)
    g.min_signed_distance(W[0])
