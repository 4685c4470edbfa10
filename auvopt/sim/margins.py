"""Safety margins of a flown trajectory: obstacles, surface and seabed.

A plan promises margins: ``safety_margin`` to every obstacle, ``min_depth`` below the surface and
``min_altitude`` above the seabed (§2).  A flight may eat into them — the vehicle
does not follow the polyline exactly — and :func:`margin_checks` measures by how much, from the
sampled trajectory: for each hazard the smallest clearance, the deepest intrusion into the margin
(m), the time spent inside the margin (s) and where the tightest pass happened.  The verification
(:func:`auvopt.simulate`) requires every clearance to keep ``margin_keep`` times its margin
(:class:`~auvopt.sim.TrackingSettings`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from auvopt.planning.broadphase import BROADPHASE_FROM, build_grid
from auvopt.planning.distance import obstacle_signed_distance

__all__ = [
    "HAZARDS",
    "MarginCheck",
    "margin_checks",
    "margins_kept",
    "obstacle_distances",
    "point_distances",
    "seabed_clearances",
    "surface_clearances",
]

HAZARDS = ("obstacles", "surface", "seabed")
"""The hazards checked, in report order."""


@dataclass(frozen=True)
class MarginCheck:
    """How one flown trajectory kept one safety margin."""

    hazard: str
    """``"obstacles"``, ``"surface"`` or ``"seabed"``."""
    margin: float
    """The margin promised by the plan (m): safety_margin, min_depth or min_altitude."""
    clearance: float
    """Smallest clearance of the trajectory (m): signed distance to the nearest non-inflated
    obstacle, depth below the surface, or altitude above the seabed; ``inf`` if none."""
    intrusion: float
    """Deepest intrusion into the margin, ``max(0, margin − clearance)`` (m)."""
    intrusion_time: float
    """Time spent with clearance < margin (s): samples inside times dt."""
    tightest_t: float | None
    """Time of the smallest clearance (s); None without the hazard."""
    tightest_point: tuple[float, float, float] | None
    """Position of the vehicle there (m, NED); None without the hazard."""

    def kept(self, fraction: float) -> bool:
        """Whether the clearance keeps ``fraction`` of the margin: ``clearance >= fraction ·
        margin`` (and, for obstacles, ``clearance > 0`` as §9: touching one is a hit)."""
        kept = self.clearance >= fraction * self.margin
        return kept and (self.clearance > 0.0 or self.hazard != "obstacles")

    def to_dict(self) -> dict:
        d = {k: getattr(self, k) for k in self.__dataclass_fields__}
        d["clearance"] = None if math.isinf(self.clearance) else self.clearance
        d["tightest_point"] = None if self.tightest_point is None else list(self.tightest_point)
        return d


@numba.njit(cache=True, parallel=True)
def point_distances(P, centres, radii, lo, hi, out):
    """Write into ``out[i]`` the signed distance (m) from point ``P[i]`` to the nearest of the
    spheres ``(centres, radii)`` and boxes ``(lo, hi)`` (negative inside), in parallel."""
    n = radii.shape[0] + lo.shape[0]
    for i in numba.prange(P.shape[0]):
        best = math.inf
        for o in range(n):  # spheres, then boxes: the broad phase's exact signed distance
            best = min(
                best, obstacle_signed_distance(P[i, 0], P[i, 1], P[i, 2], centres, radii, lo, hi, o)
            )
        out[i] = best


def obstacle_distances(points: np.ndarray, scenario) -> np.ndarray:
    """Signed distance (m) of every point ``(N, 3)`` to the nearest non-inflated obstacle.

    Negative inside one; ``inf`` without obstacles.  A compiled loop over points and obstacles
    (the formulas of :func:`auvopt.sim.simulate.obstacle_clearance`): memory O(N), no
    samples x obstacles array, so a 100,000-obstacle scene stays within the memory bound.  From
    ``BROADPHASE_FROM`` obstacles on, the same formulas on a grid's candidates
    (:meth:`~auvopt.planning.broadphase.ObstacleGrid.signed_distances`), the same values.
    """
    P = np.ascontiguousarray(points, dtype=np.float64).reshape(-1, 3)
    out = np.full(len(P), np.inf)
    centres, radii = scenario.sphere_arrays(inflated=False)
    lo, hi = scenario.box_arrays(inflated=False)
    if len(P) and scenario.n_obstacles >= BROADPHASE_FROM:
        return build_grid(centres, radii, lo, hi).signed_distances(P)
    if len(P) and (len(radii) or len(lo)):
        point_distances(
            P,
            np.ascontiguousarray(centres, dtype=np.float64).reshape(-1, 3),
            np.ascontiguousarray(radii, dtype=np.float64),
            np.ascontiguousarray(lo, dtype=np.float64).reshape(-1, 3),
            np.ascontiguousarray(hi, dtype=np.float64).reshape(-1, 3),
            out,
        )
    return out


def surface_clearances(points: np.ndarray) -> np.ndarray:
    """Depth below the surface (m) of every point ``(N, 3)``: its z (NED, z down)."""
    return np.asarray(points, dtype=float)[:, 2].copy()


def seabed_clearances(points: np.ndarray, scenario) -> np.ndarray:
    """Altitude above the seabed (m) of every point: ``b(x, y) − z``.

    ``b`` is the scenario's bilinear ``[seabed]``, or the space's floor ``z = upper[2]`` without
    one (negative below it).
    """
    P = np.asarray(points, dtype=float)
    if scenario.seabed is None:
        return scenario.upper[2] - P[:, 2]
    return scenario.seabed.depth_at(P[:, 0], P[:, 1]) - P[:, 2]


def _check(hazard, margin, clearance, points, dt, min_clearance=None) -> MarginCheck:
    if not np.isfinite(clearance).any():
        return MarginCheck(hazard, float(margin), math.inf, 0.0, 0.0, None, None)
    k = int(np.argmin(clearance))
    c = float(clearance[k]) if min_clearance is None else float(min_clearance)
    return MarginCheck(
        hazard,
        float(margin),
        c,
        max(0.0, float(margin) - c),
        float(np.count_nonzero(clearance < margin)) * dt,
        k * dt,
        tuple(float(v) for v in points[k]),
    )


def margins_kept(points, scenario, obstacle_clearance: float, fraction: float) -> bool:
    """Whether samples ``points`` ``(N, 3)`` keep ``fraction`` of every margin of ``scenario``
    (the rule of :meth:`MarginCheck.kept`), given their smallest obstacle clearance (m) — the
    verdict of :func:`margin_checks` without its per-sample obstacle distances (for batches)."""
    P = np.asarray(points, dtype=float)
    return bool(
        obstacle_clearance > 0.0
        and obstacle_clearance >= fraction * scenario.safety_margin
        and surface_clearances(P).min(initial=math.inf) >= fraction * scenario.min_depth
        and seabed_clearances(P, scenario).min(initial=math.inf) >= fraction * scenario.min_altitude
    )


def margin_checks(
    points, dt: float, scenario, obstacle_clearance=None, distances=None
) -> dict[str, MarginCheck]:
    """The :class:`MarginCheck` of every hazard of ``scenario`` for samples ``points`` ``(N, 3)``
    taken every ``dt`` seconds, keyed by :data:`HAZARDS`.

    ``obstacle_clearance`` (m), if given, is the smallest obstacle clearance already computed by
    :func:`auvopt.sim.simulate.obstacle_clearance`; it is the one reported (the per-sample
    distances here give the time inside the margin and the tightest pass).  ``distances``, if
    given, are those per-sample distances, :func:`obstacle_distances` of ``points``, already
    computed.
    """
    P = np.asarray(points, dtype=float)
    if distances is None:
        distances = obstacle_distances(P, scenario)
    return {
        "obstacles": _check(
            "obstacles",
            scenario.safety_margin,
            distances,
            P,
            dt,
            obstacle_clearance,
        ),
        "surface": _check("surface", scenario.min_depth, surface_clearances(P), P, dt),
        "seabed": _check("seabed", scenario.min_altitude, seabed_clearances(P, scenario), P, dt),
    }
