"""Compiled flight metrics (numba): the verification numbers of §9 for one trajectory.

The same quantities as :func:`auvopt.sim.simulate.polyline_offsets` (nearest point of the
planned polyline, split into horizontal and vertical offsets), :func:`obstacle_clearance` (the
signed distance to the non-inflated spheres and boxes, by the formulas of
:mod:`auvopt.planning.distance`) and the containment in the space, in one
loop over the samples without temporary arrays — the batched Monte Carlo evaluates thousands of
flights of ~9 000 samples each.  Tests compare it with the numpy functions.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from auvopt.planning.distance import point_box_signed_distance, point_sphere_signed_distance

__all__ = ["flight_metrics"]


@numba.njit(cache=True)
def _metrics(X, W, sc, sr, blo, bhi, lo, hi):
    n = X.shape[0]
    n_seg = W.shape[0] - 1
    ct_sq = 0.0
    ct_max = 0.0
    v_sq = 0.0
    v_max = 0.0
    clear = math.inf
    inside = True
    for i in range(n):
        px, py, pz = X[i, 0], X[i, 1], X[i, 2]
        best = math.inf
        bx = by = bz = 0.0
        for s in range(n_seg):
            ax, ay, az = W[s, 0], W[s, 1], W[s, 2]
            dx, dy, dz = W[s + 1, 0] - ax, W[s + 1, 1] - ay, W[s + 1, 2] - az
            dd = dx * dx + dy * dy + dz * dz
            t = ((px - ax) * dx + (py - ay) * dy + (pz - az) * dz) / dd
            t = min(max(t, 0.0), 1.0)
            ox, oy, oz = px - (ax + t * dx), py - (ay + t * dy), pz - (az + t * dz)
            d2 = ox * ox + oy * oy + oz * oz
            if d2 < best:
                best, bx, by, bz = d2, ox, oy, oz
        h = math.hypot(bx, by)
        v = abs(bz)
        ct_sq += h * h
        v_sq += v * v
        ct_max = max(ct_max, h)
        v_max = max(v_max, v)
        for k in range(sc.shape[0]):
            d = point_sphere_signed_distance(px, py, pz, sc[k, 0], sc[k, 1], sc[k, 2], sr[k])
            clear = min(clear, d)
        for k in range(blo.shape[0]):
            d = point_box_signed_distance(
                px, py, pz, blo[k, 0], blo[k, 1], blo[k, 2], bhi[k, 0], bhi[k, 1], bhi[k, 2]
            )
            clear = min(clear, d)
        if not (lo[0] <= px <= hi[0] and lo[1] <= py <= hi[1] and lo[2] <= pz <= hi[2]):
            inside = False
    return math.sqrt(ct_sq / n), ct_max, math.sqrt(v_sq / n), v_max, clear, inside


def flight_metrics(X, waypoints, scenario) -> dict:
    """``cross_track_rms``, ``cross_track_max``, ``vertical_rms``, ``vertical_max`` (m),
    ``min_clearance`` (m, ``inf`` without obstacles) and ``inside_space`` of positions ``X``
    ``(N, 3)`` against the polyline ``waypoints`` and the scenario (§9)."""
    X = np.ascontiguousarray(X, dtype=float)
    W = np.ascontiguousarray(waypoints, dtype=float)
    sc, sr = scenario.sphere_arrays(inflated=False)
    blo, bhi = scenario.box_arrays(inflated=False)
    lo, hi = scenario.lower_array, scenario.upper_array
    ct_rms, ct_max, v_rms, v_max, clear, inside = _metrics(X, W, sc, sr, blo, bhi, lo, hi)
    return {
        "cross_track_rms": ct_rms,
        "cross_track_max": ct_max,
        "vertical_rms": v_rms,
        "vertical_max": v_max,
        "min_clearance": clear,
        "inside_space": bool(inside),
    }
