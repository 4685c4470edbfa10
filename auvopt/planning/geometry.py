"""Path geometry of §3–4 in plain numpy: the readable reference implementation.

Everything is vectorised over a population of paths and over segments and obstacles
(broadcasting, no Python loop); the per-obstacle formulas are those of
:mod:`auvopt.planning.distance`.  The fast compiled kernel in :mod:`auvopt.planning.kernel`
implements the same formulas and is tested against this module.

Shapes: ``W`` is ``(N, n + 2, 3)`` — N paths of n + 2 waypoints (start and goal included),
NED metres.  Segments ``s_i = P(i+1) - P(i)``, i = 0…n.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from auvopt.planning.distance import (
    box_inside_length,
    segment_box_closest,
    segment_sphere_clearance,
    sphere_inside_length,
)

__all__ = [
    "FEASIBILITY_TOL",
    "PathTerms",
    "path_clearance",
    "path_terms",
    "segment_angles",
    "wrap_angle",
]

CHUNK_ELEMENTS = 1 << 18
""":func:`path_clearance` handles obstacles in chunks of at most this many (segment, obstacle)
pairs, so its memory is bounded whatever the obstacle count."""

FEASIBILITY_TOL = 1e-9
"""A path is feasible when its total violation V is at most this (§4), everywhere."""


class PathTerms(NamedTuple):
    """Raw per-path terms of §4 (each of shape ``(N,)``)."""

    length: np.ndarray
    """L = sum of segment lengths (m)."""
    smoothness: np.ndarray
    """F2 = (1/n) sum (|dpsi_i| + |dtheta_i|) / pi."""
    collision_length: np.ndarray
    """Sum over segments and inflated obstacles of the length inside (m); V_O = this / L_SE."""
    v_psi: np.ndarray
    """V_psi = sum max(0, |dpsi_i| - psi_max) (rad)."""
    v_theta: np.ndarray
    """V_theta = sum max(0, |theta_i| - theta_max) (rad)."""


def wrap_angle(a):
    """Wrap angles into (-pi, pi]."""
    return a - 2.0 * np.pi * np.ceil((a - np.pi) / (2.0 * np.pi))


def segment_angles(W):
    """Heading ``psi_i`` and pitch ``theta_i`` of every segment, shapes ``(N, n + 1)``.

    ``psi = atan2(dy, dx)``; ``theta = atan2(-dz, hypot(dx, dy))`` (nose-up positive, z down).
    A segment of zero horizontal length takes the previous segment's heading (the first: 0).
    """
    S = np.diff(W, axis=1)
    horizontal = np.hypot(S[..., 0], S[..., 1])
    psi = np.arctan2(S[..., 1], S[..., 0])
    has_heading = horizontal > 0.0
    idx = np.where(has_heading, np.arange(psi.shape[-1]), -1)
    idx = np.maximum.accumulate(idx, axis=-1)
    psi = np.where(idx >= 0, np.take_along_axis(psi, np.maximum(idx, 0), axis=-1), 0.0)
    theta = np.arctan2(-S[..., 2], horizontal)
    return psi, theta


def path_terms(W, sphere_c, sphere_r, box_lo, box_hi, psi_max, theta_max) -> PathTerms:
    """All raw §4 terms for a population of paths ``W`` ``(N, n + 2, 3)``.

    Obstacles are given already inflated by the safety margin.
    """
    W = np.asarray(W, dtype=float)
    A, B = W[:, :-1], W[:, 1:]
    length = np.linalg.norm(B - A, axis=-1).sum(axis=-1)
    inside = sphere_inside_length(A, B, sphere_c, sphere_r).sum(axis=(-1, -2))
    inside = inside + box_inside_length(A, B, box_lo, box_hi).sum(axis=(-1, -2))
    psi, theta = segment_angles(W)
    dpsi = np.abs(wrap_angle(np.diff(psi, axis=-1)))
    dtheta = np.abs(np.diff(theta, axis=-1))
    n = dpsi.shape[-1]
    smooth = (dpsi + dtheta).sum(axis=-1) / (n * np.pi)
    v_psi = np.maximum(dpsi - psi_max, 0.0).sum(axis=-1)
    v_theta = np.maximum(np.abs(theta) - theta_max, 0.0).sum(axis=-1)
    return PathTerms(length, smooth, inside, v_psi, v_theta)


def path_clearance(W, sphere_c, sphere_r, box_lo, box_hi, iterations: int = 60):
    """Smallest distance (m) from each path to the surface of the given obstacles, ``(N,)``.

    0 when a path touches or enters an obstacle; ``inf`` without obstacles.  Sphere: exact
    point-segment distance minus the radius.  Box: the distance to a convex set along a segment
    is convex in the segment parameter (:func:`~auvopt.planning.distance.segment_box_closest`).
    Obstacles are taken in chunks of ``CHUNK_ELEMENTS`` (segment, obstacle) pairs (bounded
    memory); the broad-phase version is
    :meth:`auvopt.planning.broadphase.ObstacleGrid.path_clearance`.
    """
    W = np.asarray(W, dtype=float)
    A, B = W[:, :-1], W[:, 1:]
    best = np.full(W.shape[0], np.inf)
    # obstacles in chunks: temporaries of at most about CHUNK_ELEMENTS x 3 floats
    step = max(1, CHUNK_ELEMENTS // max(A.shape[0] * A.shape[1], 1))
    for k in range(0, len(sphere_r), step):
        dist = segment_sphere_clearance(A, B, sphere_c[k : k + step], sphere_r[k : k + step])
        best = np.minimum(best, np.maximum(dist, 0.0).min(axis=(-1, -2)))
    for k in range(0, len(box_lo), step):
        q, p = segment_box_closest(A, B, box_lo[k : k + step], box_hi[k : k + step], iterations)
        best = np.minimum(best, np.linalg.norm(q - p, axis=-1).min(axis=(-1, -2)))
    return best
