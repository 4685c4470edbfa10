"""Broad phase for large scenes: a uniform grid over the obstacles (§4).

Every obstacle (sphere or axis-aligned box, given already inflated) is binned by its
axis-aligned bounding box (AABB) into the cells of one uniform grid, stored in compressed
(CSR) form: ``cell_start`` (``n_cells + 1``) and ``cell_items`` (obstacle indices, spheres first
``0 … n_s - 1``, then boxes ``n_s …``).  An obstacle whose AABB would cover more than
``MAX_SPAN`` cells goes to a short ``big`` list that every query checks, so the item count is at
most ``MAX_SPAN`` x the obstacle count whatever the sizes.

A query walks the cells a segment ``A -> B`` passes (nested slab intervals x, then y, then z,
each widened by ``pad``), collects each obstacle once (a per-query stamp array), sorts the
candidates and applies the exact narrow phase of :mod:`auvopt.planning.kernel` to them in
index order.  An obstacle the segment enters lies in a visited cell, and a skipped obstacle
adds exactly ``0.0`` in the brute force, so the inside length is *bit-identical* to the brute
force.  Clearance queries widen the walk by a radius ``R`` and grow it (x4) until the nearest
surface found is within ``R`` (then nothing outside the walk can be nearer): exact as well.

Costs (K obstacles, cell size h): build O(K + cells); inside length of a segment of length L
O(L / h + candidates); memory O(cells + MAX_SPAN K) integers, no array of size paths x
obstacles.  See ``docs/guide/large-scenes.md``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from auvopt.planning.narrowphase import box_chord, sphere_chord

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
"""Default cell edge = this x ``max(cbrt(V / K), median AABB edge)``: measured best of
0.25–1 at 1,000, 10,000 and 100,000 random spheres (``docs/guide/large-scenes.md``)."""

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
    occupied: np.ndarray
    """uint8 bit set, bit c: cell c has items (a cache-resident test before the starts)."""
    sphere_start: np.ndarray
    """(n_cells + 1,) int32: the spheres of cell c are rows ``sphere_start[c]:sphere_start[c + 1]``
    of ``sphere_item`` and ``sphere_id``."""
    sphere_item: np.ndarray
    """(n_sphere_items, 4) copy of each binned sphere in cell order (centre, radius; m): a cell's
    spheres are read from contiguous memory, 32 B each."""
    sphere_id: np.ndarray
    """int32 sphere index of each row of ``sphere_item``."""
    box_start: np.ndarray
    """(n_cells + 1,) int32, as ``sphere_start`` for the boxes."""
    box_item: np.ndarray
    """(n_box_items, 6) copy of each binned box in cell order (lower, upper corner; m)."""
    box_id: np.ndarray
    """int32 box index of each row of ``box_item``."""

    @property
    def n_obstacles(self) -> int:
        return len(self.sphere_r) + len(self.box_lo)

    @property
    def nbytes(self) -> int:
        """Memory held by the grid's own arrays (bytes)."""
        return sum(a.nbytes for a in (self.cell_start, self.cell_items, self.big, *self._cells()))

    def _cells(self):
        """The arrays of the inside-length traversal (after :meth:`_arrays`)."""
        return (
            self.occupied,
            self.sphere_start,
            self.sphere_item,
            self.sphere_id,
            self.box_start,
            self.box_item,
            self.box_id,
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
        brute force (:func:`auvopt.planning.geometry.sphere_inside_length` + ``box_inside_length``).
        """
        A = np.ascontiguousarray(A, dtype=np.float64)
        B = np.ascontiguousarray(B, dtype=np.float64)
        if A.ndim != 2 or A.shape[1] != 3 or A.shape != B.shape:
            raise ValueError(f"A {A.shape}, B {B.shape}: expected two (N, 3) arrays")
        W = np.stack([A, B], axis=1)
        return self.path_inside_length(W)

    def path_inside_length(self, W) -> np.ndarray:
        """Inside length (m) of each path ``W`` ``(N, n_pts, 3)`` summed over its segments."""
        W, bad = _finite_rows(W)
        out = np.empty(W.shape[0])
        if self._parallel(W):
            n_chunks = 4 * numba.get_num_threads()
            _inside_parallel(W, *self._arrays(), *self._cells(), n_chunks, out)
        else:
            _inside_chunk(W, *self._arrays(), *self._cells(), 0, W.shape[0], out)
        out[bad] = np.nan
        return out

    def _parallel(self, W) -> bool:
        """Whether the traversal of ``W`` is worth splitting over the cores: at least
        ``PARALLEL_FROM`` paths, or about ``PARALLEL_CELLS`` cell steps (the segments' extents
        in cells, summed: the traversal's cost)."""
        if W.shape[0] >= PARALLEL_FROM:
            return True
        if W.shape[0] < 2 or numba.get_num_threads() < 2:
            return False
        return float(np.abs(np.diff(W, axis=1)).sum(axis=(0, 1)) @ (1.0 / self.cell)) >= (
            PARALLEL_CELLS
        )

    def path_clearance(self, W, iterations: int = 60) -> np.ndarray:
        """Smallest distance (m) from each path ``W`` ``(N, n_pts, 3)`` to an obstacle surface.

        0 when a path touches or enters one, ``inf`` without obstacles; the formulas of
        :func:`auvopt.planning.geometry.path_clearance` (golden section for boxes).
        """
        W, bad = _finite_rows(W)
        out = np.empty(W.shape[0])
        _clearance_paths(W, *self._arrays(), iterations, out)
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


def _finite_rows(W):
    """``W`` as C-contiguous float64 with its non-finite paths zeroed (their result is set to
    NaN afterwards — the brute force gives NaN or inf — as the walks need finite coordinates)."""
    W = np.ascontiguousarray(W, dtype=np.float64)
    bad = ~np.isfinite(W).reshape(W.shape[0], -1).all(axis=1)
    if bad.any():
        W = W.copy()
        W[bad] = 0.0
    return W, bad


PARALLEL_FROM = 2048
"""Batches at least this large are split over the cores (as in :mod:`auvopt.planning.kernel`)."""

PARALLEL_CELLS = 20_000
"""Smaller batches are split over the cores from about this many cell steps of traversal (a few
hundred µs of work: far more than the threads' start-up)."""


def _aabbs(sphere_c, sphere_r, box_lo, box_hi):
    lo = np.concatenate([sphere_c - sphere_r[:, None], box_lo]).reshape(-1, 3)
    hi = np.concatenate([sphere_c + sphere_r[:, None], box_hi]).reshape(-1, 3)
    return lo, hi


def build_grid(sphere_c, sphere_r, box_lo, box_hi, cell_size: float | None = None) -> ObstacleGrid:
    """Bin the obstacles into a uniform grid.

    ``cell_size`` (m) defaults to ``CELL_FACTOR * max(cbrt(V / K), median AABB edge)``, V the
    volume of the obstacles' joint bounding box and K their count — about one obstacle per
    cell, each over a few cells — enlarged if needed so there are at most
    ``MAX_CELLS_PER_OBSTACLE * K`` cells.
    """
    sc = np.ascontiguousarray(sphere_c, dtype=np.float64).reshape(-1, 3)
    sr = np.ascontiguousarray(sphere_r, dtype=np.float64).reshape(-1)
    blo = np.ascontiguousarray(box_lo, dtype=np.float64).reshape(-1, 3)
    bhi = np.ascontiguousarray(box_hi, dtype=np.float64).reshape(-1, 3)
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
    n_cells = len(start) - 1
    if start[-1] >= 2**31:
        raise ValueError(f"{start[-1]} grid items: too many for int32 (cell_size = {h!r} m)")
    occupied = np.packbits(np.diff(start) > 0, bitorder="little")
    cell_of = np.repeat(np.arange(n_cells), np.diff(start))
    is_sphere = items < len(sr)

    def split(mask, table, offset):
        counts = np.bincount(cell_of[mask], minlength=n_cells)
        first = np.concatenate([[0], np.cumsum(counts)]).astype(np.int32)
        ids = (items[mask] - offset).astype(np.int32)
        return first, np.ascontiguousarray(table[ids]), ids

    s_start, s_item, s_id = split(is_sphere, np.column_stack([sc, sr]), 0)
    b_start, b_item, b_id = split(~is_sphere, np.column_stack([blo, bhi]), len(sr))
    return ObstacleGrid(
        sc, sr, blo, bhi, org, cell, dims, start, items, big, occupied,
        s_start, s_item, s_id, b_start, b_item, b_id,
    )  # fmt: skip


# --- the walk ----------------------------------------------------------------------------------
@numba.njit(cache=True, inline="always")
def _slab(p, q, lo, hi, t0, t1):
    """Clip [t0, t1] to the parameters where p + t q is in [lo, hi]."""
    if q == 0.0:
        if p < lo or p > hi:
            return 1.0, 0.0
        return t0, t1
    ta = (lo - p) / q
    tb = (hi - p) / q
    if ta > tb:
        ta, tb = tb, ta
    return max(t0, ta), min(t1, tb)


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
    t0, t1 = _slab(ax, dx, org[0] - pad, gx1 + pad, 0.0, 1.0)
    t0, t1 = _slab(ay, dy, org[1] - pad, gy1 + pad, t0, t1)
    t0, t1 = _slab(az, dz, org[2] - pad, gz1 + pad, t0, t1)
    if t0 > t1:
        return n
    xa, xb = ax + t0 * dx, ax + t1 * dx
    i0, i1 = _irange(min(xa, xb) - pad, max(xa, xb) + pad, org[0], cell[0], nx)
    for ix in range(i0, i1 + 1):
        u0, u1 = _slab(
            ax, dx, org[0] + ix * cell[0] - pad, org[0] + (ix + 1) * cell[0] + pad, t0, t1
        )
        if u0 > u1:
            continue
        ya, yb = ay + u0 * dy, ay + u1 * dy
        j0, j1 = _irange(min(ya, yb) - pad, max(ya, yb) + pad, org[1], cell[1], ny)
        for iy in range(j0, j1 + 1):
            v0, v1 = _slab(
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


@numba.njit(cache=True)
def _dda(ax, ay, az, dx, dy, dz, org, cell, dims, occ, cells):
    """The occupied cells the segment passes, in order (Amanatides & Woo 1987) -> ``cells[:n]``;
    returns n.  Rounding at a cell boundary is covered by the binning pad (``_PAD``).  Only the
    bit set is read here, so the cells' item rows are then fetched in one batch of independent
    loads (which the processor overlaps) rather than one dependent miss per step."""
    nx, ny, nz = dims[0], dims[1], dims[2]
    t0, t1 = _slab(ax, dx, org[0], org[0] + nx * cell[0], 0.0, 1.0)
    t0, t1 = _slab(ay, dy, org[1], org[1] + ny * cell[1], t0, t1)
    t0, t1 = _slab(az, dz, org[2], org[2] + nz * cell[2], t0, t1)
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


@numba.njit(cache=True)
def _segment_inside(
    ax, ay, az, dx, dy, dz, sc, sr, blo, bhi, org, cell, dims, big,
    occ, s_start, s_item, s_id, b_start, b_item, b_id, cells, buf, val,
):  # fmt: skip
    """Distinct obstacles the segment enters, sorted by index, with their inside lengths (m)
    -> ``buf[:n]``, ``val[:n]`` (the brute force's order: spheres, then boxes); returns n."""
    a = dx * dx + dy * dy + dz * dz
    seg = math.sqrt(a)
    ns = sr.shape[0]
    n = 0
    for j in range(big.shape[0]):
        o = big[j]
        if o < ns:
            if a > 0.0:
                v = sphere_chord(
                    ax, ay, az, dx, dy, dz, a, seg, sc[o, 0], sc[o, 1], sc[o, 2], sr[o]
                )
                if v != 0.0:
                    n = _insert_sorted(buf, val, n, o, v)
        else:
            k = o - ns
            v = box_chord(ax, ay, az, dx, dy, dz, seg, blo[k, 0], blo[k, 1], blo[k, 2],
                          bhi[k, 0], bhi[k, 1], bhi[k, 2])  # fmt: skip
            if v != 0.0:
                n = _insert_sorted(buf, val, n, o, v)
    n_cells = _dda(ax, ay, az, dx, dy, dz, org, cell, dims, occ, cells)
    if a > 0.0:
        for j in range(n_cells):
            c = cells[j]
            for m in range(s_start[c], s_start[c + 1]):
                v = sphere_chord(
                    ax, ay, az, dx, dy, dz, a, seg, s_item[m, 0], s_item[m, 1], s_item[m, 2],
                    s_item[m, 3],
                )  # fmt: skip
                if v != 0.0:
                    n = _insert_sorted(buf, val, n, s_id[m], v)
    if b_item.shape[0] > 0:
        for j in range(n_cells):
            c = cells[j]
            for m in range(b_start[c], b_start[c + 1]):
                v = box_chord(
                    ax, ay, az, dx, dy, dz, seg, b_item[m, 0], b_item[m, 1], b_item[m, 2],
                    b_item[m, 3], b_item[m, 4], b_item[m, 5],
                )  # fmt: skip
                if v != 0.0:
                    n = _insert_sorted(buf, val, n, ns + b_id[m], v)
    return n


@numba.njit(cache=True)
def _inside_chunk(
    W, sc, sr, blo, bhi, org, cell, dims, cstart, citems, big,
    occ, s_start, s_item, s_id, b_start, b_item, b_id, i0, i1, out,
):  # fmt: skip
    K = sr.shape[0] + blo.shape[0]
    buf = np.empty(K, dtype=np.int32)
    val = np.empty(K)
    cells = np.empty(dims[0] + dims[1] + dims[2] + 1, dtype=np.int64)
    n_seg = W.shape[1] - 1
    for i in range(i0, i1):
        inside = 0.0
        for s in range(n_seg):
            ax, ay, az = W[i, s, 0], W[i, s, 1], W[i, s, 2]
            dx = W[i, s + 1, 0] - ax
            dy = W[i, s + 1, 1] - ay
            dz = W[i, s + 1, 2] - az
            n = _segment_inside(ax, ay, az, dx, dy, dz, sc, sr, blo, bhi, org, cell, dims, big,
                                occ, s_start, s_item, s_id, b_start, b_item, b_id, cells, buf,
                                val)  # fmt: skip
            for m in range(n):
                inside += val[m]
        out[i] = inside


@numba.njit(cache=True, parallel=True)
def _inside_parallel(
    W, sc, sr, blo, bhi, org, cell, dims, cstart, citems, big,
    occ, s_start, s_item, s_id, b_start, b_item, b_id, n_chunks, out,
):  # fmt: skip
    N = W.shape[0]
    for c in numba.prange(n_chunks):
        _inside_chunk(W, sc, sr, blo, bhi, org, cell, dims, cstart, citems, big,
                      occ, s_start, s_item, s_id, b_start, b_item, b_id,
                      c * N // n_chunks, (c + 1) * N // n_chunks, out)  # fmt: skip


# --- clearance ---------------------------------------------------------------------------------
@numba.njit(cache=True, inline="always")
def _box_point_dist(px, py, pz, blo, bhi, k):
    qx = min(max(px, blo[k, 0]), bhi[k, 0]) - px
    qy = min(max(py, blo[k, 1]), bhi[k, 1]) - py
    qz = min(max(pz, blo[k, 2]), bhi[k, 2]) - pz
    return math.sqrt(qx * qx + qy * qy + qz * qz)


@numba.njit(cache=True)
def _seg_dist(ax, ay, az, dx, dy, dz, sc, sr, blo, bhi, o, iterations):
    """Distance (>= 0) of segment to obstacle o's surface, as geometry.path_clearance."""
    ns = sr.shape[0]
    if o < ns:
        mx, my, mz = sc[o, 0] - ax, sc[o, 1] - ay, sc[o, 2] - az
        dd = dx * dx + dy * dy + dz * dz
        t = (mx * dx + my * dy + mz * dz) / (dd if dd > 0 else 1.0)
        t = min(max(t, 0.0), 1.0)
        ex, ey, ez = mx - t * dx, my - t * dy, mz - t * dz
        return max(math.sqrt(ex * ex + ey * ey + ez * ez) - sr[o], 0.0)
    k = o - ns
    lo, hi = 0.0, 1.0
    g = (math.sqrt(5.0) - 1.0) / 2.0
    for _ in range(iterations):
        m1, m2 = hi - g * (hi - lo), lo + g * (hi - lo)
        d1 = _box_point_dist(ax + m1 * dx, ay + m1 * dy, az + m1 * dz, blo, bhi, k)
        d2 = _box_point_dist(ax + m2 * dx, ay + m2 * dy, az + m2 * dz, blo, bhi, k)
        if d1 <= d2:
            hi = m2
        else:
            lo = m1
    t = 0.5 * (lo + hi)
    return _box_point_dist(ax + t * dx, ay + t * dy, az + t * dz, blo, bhi, k)


@numba.njit(cache=True, inline="always")
def _signed_dist(px, py, pz, sc, sr, blo, bhi, o):
    ns = sr.shape[0]
    if o < ns:
        ex, ey, ez = px - sc[o, 0], py - sc[o, 1], pz - sc[o, 2]
        return math.sqrt(ex * ex + ey * ey + ez * ez) - sr[o]
    k = o - ns
    out2 = 0.0
    qmax = -math.inf
    for d in range(3):
        p = px if d == 0 else (py if d == 1 else pz)
        q = max(blo[k, d] - p, p - bhi[k, d])
        qmax = max(qmax, q)
        if q > 0.0:
            out2 += q * q
    return math.sqrt(out2) + min(qmax, 0.0)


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
                best = min(best, _signed_dist(px, py, pz, sc, sr, blo, bhi, buf[m]))
        if best <= R or R > 2.0 * diag + far:
            return best
        R *= 4.0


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
                mx, my, mz = sc[o, 0] - ax, sc[o, 1] - ay, sc[o, 2] - az
                t = (mx * dx + my * dy + mz * dz) / (dd if dd > 0 else 1.0)
                t = min(max(t, 0.0), 1.0)
                ex, ey, ez = mx - t * dx, my - t * dy, mz - t * dz
                c = math.sqrt(ex * ex + ey * ey + ez * ez) - sr[o]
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
