"""Compiled per-path kernel of §4 (numba), the fast path behind ``AUVPathProblem``.

The formulas are those of :mod:`auvopt.planning.geometry` (the numpy reference, which the tests
compare this kernel against), written as one loop per path so that no temporary arrays are
allocated; the inside lengths are the shared chords of :mod:`auvopt.planning.distance` (the
broad phase runs the same ones).  Compilation is cached on disk (``cache=True``), so only the
very first import on a machine pays for it; :func:`warm_up` compiles eagerly.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from auvopt.planning.distance import box_chord, sphere_chord

__all__ = ["evaluate_paths", "read_only", "warm_up"]

_TWO_PI = 2.0 * math.pi


@numba.njit(cache=True, inline="always")
def _wrap(a):
    return a - _TWO_PI * math.ceil((a - math.pi) / _TWO_PI)


@numba.njit(cache=True)
def path_row(W, sc, sr, blo, bhi, psi_max, theta_max, out, i):
    """The five terms of :func:`evaluate_paths` for path ``i`` of ``W`` -> ``out[i, :5]`` (the
    broad phase calls it without obstacles, then writes its own inside length)."""
    n_pts = W.shape[1]
    n_seg = n_pts - 1
    length = 0.0
    inside = 0.0
    smooth = 0.0
    v_psi = 0.0
    v_theta = 0.0
    psi_prev = 0.0
    theta_prev = 0.0
    for s in range(n_seg):
        ax, ay, az = W[i, s, 0], W[i, s, 1], W[i, s, 2]
        dx = W[i, s + 1, 0] - ax
        dy = W[i, s + 1, 1] - ay
        dz = W[i, s + 1, 2] - az
        a = dx * dx + dy * dy + dz * dz
        seg = math.sqrt(a)
        length += seg
        # spheres: chord of the clipped segment; boxes: slab method on the open box
        if a > 0.0:
            for k in range(sr.shape[0]):
                v = sphere_chord(
                    ax, ay, az, dx, dy, dz, a, seg, sc[k, 0], sc[k, 1], sc[k, 2], sr[k]
                )
                if v != 0.0:
                    inside += v
        for k in range(blo.shape[0]):
            v = box_chord(ax, ay, az, dx, dy, dz, seg, blo[k, 0], blo[k, 1], blo[k, 2],
                          bhi[k, 0], bhi[k, 1], bhi[k, 2])  # fmt: skip
            if v != 0.0:
                inside += v
        # angles (a zero horizontal segment keeps the previous heading)
        h = math.sqrt(dx * dx + dy * dy)
        psi = math.atan2(dy, dx) if h > 0.0 else psi_prev
        theta = math.atan2(-dz, h)
        v_theta += max(abs(theta) - theta_max, 0.0)
        if s > 0:
            dpsi = abs(_wrap(psi - psi_prev))
            smooth += dpsi + abs(theta - theta_prev)
            v_psi += max(dpsi - psi_max, 0.0)
        psi_prev = psi
        theta_prev = theta
    out[i, 0] = length
    out[i, 1] = smooth / ((n_seg - 1) * math.pi)
    out[i, 2] = inside
    out[i, 3] = v_psi
    out[i, 4] = v_theta


@numba.njit(cache=True)
def _paths_serial(W, sc, sr, blo, bhi, psi_max, theta_max, out):
    for i in range(W.shape[0]):
        path_row(W, sc, sr, blo, bhi, psi_max, theta_max, out, i)


@numba.njit(cache=True, parallel=True)
def _paths_parallel(W, sc, sr, blo, bhi, psi_max, theta_max, out):
    for i in numba.prange(W.shape[0]):
        path_row(W, sc, sr, blo, bhi, psi_max, theta_max, out, i)


PARALLEL_FROM = 2048
"""Batches at least this large are split over the cores (numba prange); smaller ones run
serially, where thread start-up would cost more than it saves."""


def read_only(a) -> np.ndarray:
    """A read-only, C-contiguous float64 view of ``a`` (a copy only if ``a`` is not one already).

    Numba compiles a kernel once for writable and once for read-only arrays (the problem's
    :class:`~auvopt.planning.obstacles.Obstacles`); :func:`warm_up` uses this to load both before
    any timed stage."""
    v = np.ascontiguousarray(a, dtype=np.float64).view()
    v.setflags(write=False)
    return v


def evaluate_paths(W, sphere_c, sphere_r, box_lo, box_hi, psi_max, theta_max) -> np.ndarray:
    """Raw §4 terms for paths ``W`` ``(N, n + 2, 3)``, inflated obstacles given.

    Returns ``(N, 5)``: length (m), F2, inside length (m), V_psi (rad), V_theta (rad) — the
    fields of :class:`auvopt.planning.geometry.PathTerms` in order.
    """
    W = np.ascontiguousarray(W, dtype=np.float64)
    out = np.empty((W.shape[0], 5))
    fn = _paths_parallel if W.shape[0] >= PARALLEL_FROM else _paths_serial
    fn(W, sphere_c, sphere_r, box_lo, box_hi, float(psi_max), float(theta_max), out)
    return out


def warm_up() -> None:
    """Compile (or load from the on-disk cache) both kernels, for writable obstacle arrays and for
    read-only ones (:func:`read_only`)."""
    W = np.array([[[0.0, 0.0, 0.0], [1.0, 1.0, 0.0], [2.0, 0.0, 1.0]]])
    obstacles = (np.zeros((1, 3)), np.ones(1), np.zeros((1, 3)), np.ones((1, 3)))
    out = np.empty((1, 5))
    for arrays in (obstacles, tuple(read_only(a) for a in obstacles)):
        _paths_serial(W, *arrays, 1.0, 1.0, out)
        _paths_parallel(W, *arrays, 1.0, 1.0, out)
