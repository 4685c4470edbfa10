"""Why a planned path is infeasible, and what would help: the closing line of a failed plan.

:func:`diagnose` takes the best path a planner returned and answers three questions:

1. **What stands in the way** — the path's violation split into its parts, each from the very
   §4 terms the problem adds into ``V`` (:meth:`AUVPathProblem.terms`): the length inside each
   inflated obstacle (its share ``length / L_SE`` of ``V_O``), each turn beyond ``max_turn_deg``
   (of ``V_psi``), each leg steeper than ``max_pitch_deg`` (of ``V_theta``), the lengths above
   ``min_depth`` and closer than ``min_altitude`` to the seabed (``V_D``, ``V_A``), and for the
   travel-time objective the legs that cannot be made good against the current (``V_C``).  The
   parts add up to the report's ``V``.
2. **Is there a route at all** — the OMPL roadmap (:func:`auvopt.planning.roadmap.find_routes`)
   is asked for collision-free routes, to which the straight line and the path itself are added
   when they are collision-free (:func:`~auvopt.planning.roadmap.segments_free`); none (with
   the pitch limit nor without it) means the goal may be sealed off.  Routes found only without
   the pitch limit come with how much horizontal run they lack for it
   (:func:`~auvopt.planning.switchback.run_shortfall`).
3. **How many waypoints would do** — each route is converted to ``n`` waypoints
   (:func:`~auvopt.planning.roadmap.route_to_x`) for ``n`` from the path's count up to
   ``max_waypoints`` and judged by the exact evaluation; from the smallest count whose
   conversion is feasible, a few smaller counts are tried with the least violating conversion
   polished (:func:`~auvopt.planning.polish.polish`, which keeps only an exactly feasible
   result), and the smallest count found to give a feasible path is suggested
   (``try --waypoints 8``).

It runs only after a failed plan (a roadmap search and a few conversions), never inside a
planner's budget.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from auvopt.planning import distance, geometry, hazards
from auvopt.planning.polish import polish
from auvopt.planning.problem import AUVPathProblem
from auvopt.planning.roadmap import RoadmapSettings, plan_routes, route_to_x, segments_free
from auvopt.planning.scenario import Scenario
from auvopt.planning.switchback import run_shortfall
from auvopt.planning.travel_time import travel_times

__all__ = ["Diagnosis", "Obstruction", "diagnose", "obstructions"]

_POLISH_PROBES = 3
"""Polishes at most per diagnosis (each builds the NLP of one waypoint count)."""
_OBSTACLE_CHUNK = 65_536
"""Obstacles measured at once against the path's segments (bounds the memory on large scenes)."""


@dataclass(frozen=True)
class Obstruction:
    """One part of a path's violation."""

    kind: str
    """``"obstacle"``, ``"turn"``, ``"pitch"``, ``"depth"``, ``"altitude"`` or ``"current"``."""
    what: str
    """What is violated, in words (``"sphere 2"``, ``"max_turn_deg = 60 at waypoint 3"``)."""
    amount: float
    """By how much, in :attr:`unit`: metres inside, degrees beyond the limit (for the current,
    the leg's share of V_C, dimensionless)."""
    unit: str
    """``"m"``, ``"deg"`` or ``""``."""
    violation: float
    """This part's contribution to the report's ``V`` (dimensionless or rad, as §4)."""

    def phrase(self) -> str:
        """The obstruction in a few words, e.g. ``12.3 m inside box 1 (inflated)``."""
        if self.kind == "obstacle":
            return f"{self.amount:.3g} m inside {self.what} (inflated by the safety margin)"
        if self.kind in ("turn", "pitch"):
            return f"{self.amount:.3g} deg beyond {self.what}"
        if self.kind == "current":
            return f"{self.what} cannot be made good against the current (V_C {self.amount:.3g})"
        return f"{self.amount:.3g} m {self.what}"

    def to_dict(self) -> dict:
        return {
            "kind": self.kind,
            "what": self.what,
            "amount": self.amount,
            "unit": self.unit,
            "violation": self.violation,
        }


@dataclass(frozen=True, eq=False)
class Diagnosis:
    """The answer of :func:`diagnose` for one infeasible path."""

    n_waypoints: int
    """The path's free waypoints."""
    V: float
    """The path's total violation (the report's ``V``)."""
    obstructions: tuple[Obstruction, ...]
    """The parts of ``V``, largest first."""
    routes: int | None
    """Collision-free routes known: the roadmap's, and the straight line and the path itself
    when collision-free (0: none; None: the roadmap was not asked)."""
    feasible_waypoints: int | None
    """The smallest waypoint count, from :attr:`n_waypoints` up to :attr:`max_waypoints`, found
    to give a feasible path from a roadmap route (question 3 of the module docstring; None: no
    count tried did)."""
    max_waypoints: int
    """The largest waypoint count tried."""
    path: np.ndarray | None = None
    """The feasible path ``(feasible_waypoints + 2, 3)`` (m, start and goal included) that
    question 3 found, or None: a start for another planner run or the path itself."""
    run_shortfall: float | None = None
    """When every known route breaks the pitch limit as it stands (the roadmap found none that
    keeps it): the least horizontal run (m) a route lacks for ``max_pitch_deg``
    (:func:`~auvopt.planning.switchback.run_shortfall`); None otherwise."""
    max_pitch_deg: float | None = None
    """The scene's pitch limit (deg), named in :meth:`line` with :attr:`run_shortfall`."""

    def line(self) -> str:
        """The one-line diagnosis printed by ``auvopt plan`` when the plan is infeasible."""
        shown = [o.phrase() for o in self.obstructions[:2]]
        more = len(self.obstructions) - len(shown)
        what = "; ".join(shown) + (f" (and {more} more)" if more > 0 else "")
        head = f"in the way (V = {self.V:.3g}): {what or 'nothing measurable'}"
        if self.routes is None:
            return head
        if self.routes == 0:
            tail = "no collision-free route found (OMPL roadmap): the goal may be sealed off"
        elif self.feasible_waypoints is None and self.run_shortfall:
            tail = (
                f"{self.routes} collision-free route(s) known, but each needs at least "
                f"{self.run_shortfall:.3g} m more horizontal run than max_pitch_deg = "
                f"{self.max_pitch_deg:.4g} allows (a switchback or a longer detour), and none "
                f"converts to a feasible path with {self.n_waypoints} to {self.max_waypoints} "
                "waypoints"
            )
        elif self.feasible_waypoints is None:
            tail = (
                f"{self.routes} collision-free route(s) known, but none converts to a feasible "
                f"path with {self.n_waypoints} to {self.max_waypoints} waypoints"
            )
        elif self.feasible_waypoints == self.n_waypoints:
            tail = (
                f"a collision-free route converts to a feasible path with {self.n_waypoints} "
                "waypoints: try a larger --evals or another --seed"
            )
        else:
            tail = (
                f"a collision-free route converts to a feasible path with "
                f"{self.feasible_waypoints} waypoints: try --waypoints {self.feasible_waypoints}"
            )
        return f"{head}; {tail}"

    def to_dict(self) -> dict:
        return {
            "line": self.line(),
            "n_waypoints": self.n_waypoints,
            "V": self.V,
            "obstructions": [o.to_dict() for o in self.obstructions],
            "routes": self.routes,
            "feasible_waypoints": self.feasible_waypoints,
            "max_waypoints": self.max_waypoints,
            "path": None if self.path is None else self.path.tolist(),
            "run_shortfall": self.run_shortfall,
        }


def _obstacle_parts(problem: AUVPathProblem, W: np.ndarray) -> list[Obstruction]:
    """Length of the path inside each inflated obstacle (the parts of ``V_O``)."""
    A, B = W[:-1], W[1:]
    parts = []
    (sc, sr), (blo, bhi) = problem.obstacles.spheres, problem.obstacles.boxes
    for kind, count, measure in (
        ("sphere", len(sr), lambda s: distance.sphere_inside_length(A, B, sc[s], sr[s])),
        ("box", len(blo), lambda s: distance.box_inside_length(A, B, blo[s], bhi[s])),
    ):
        for first in range(0, count, _OBSTACLE_CHUNK):
            inside = measure(slice(first, first + _OBSTACLE_CHUNK)).sum(axis=0)
            for j in np.flatnonzero(inside > 0):
                parts.append(
                    Obstruction(
                        "obstacle",
                        f"{kind} {first + j}",
                        float(inside[j]),
                        "m",
                        float(inside[j] / problem.L_SE),
                    )
                )
    return parts


def _angle_parts(problem: AUVPathProblem, W: np.ndarray) -> list[Obstruction]:
    """Turns beyond ``max_turn_deg`` and legs beyond ``max_pitch_deg`` (parts of V_psi, V_theta)."""
    sc = problem.scenario
    psi, theta = geometry.segment_angles(W[None])
    dpsi = np.abs(geometry.wrap_angle(np.diff(psi[0])))
    parts = []
    for i in np.flatnonzero(dpsi > sc.max_turn):
        excess = float(dpsi[i] - sc.max_turn)
        limit = f"max_turn_deg = {math.degrees(sc.max_turn):.4g} at waypoint {i + 1}"
        parts.append(Obstruction("turn", limit, math.degrees(excess), "deg", excess))
    for i in np.flatnonzero(np.abs(theta[0]) > sc.max_pitch):
        excess = float(abs(theta[0][i]) - sc.max_pitch)
        limit = f"max_pitch_deg = {math.degrees(sc.max_pitch):.4g} on leg {i + 1}"
        parts.append(Obstruction("pitch", limit, math.degrees(excess), "deg", excess))
    return parts


def _hazard_parts(problem: AUVPathProblem, W: np.ndarray) -> list[Obstruction]:
    """Lengths above ``min_depth`` and too near the seabed (the parts V_D and V_A)."""
    hz = hazards.scenario_hazards(problem.scenario)
    if hz is None:
        return []
    shallow, deep = hazards.hazard_lengths_numpy(
        W[:-1], W[1:], hz.gx, hz.gy, hz.gd, hz.min_depth, hz.min_altitude
    ).sum(axis=0)
    parts = []
    if shallow > 0:
        what = f"shallower than min_depth = {hz.min_depth:g} m"
        parts.append(Obstruction("depth", what, float(shallow), "m", shallow / problem.L_SE))
    if deep > 0:
        what = f"closer than min_altitude = {hz.min_altitude:g} m to the seabed (or below it)"
        parts.append(Obstruction("altitude", what, float(deep), "m", deep / problem.L_SE))
    return parts


def _current_parts(problem: AUVPathProblem, W: np.ndarray) -> list[Obstruction]:
    """For the travel-time objective: the legs that cannot be made good (the parts of V_C)."""
    if problem.objective != "time":
        return []
    legs = np.stack([W[:-1], W[1:]], axis=1)  # each leg a path of its own: V_C is a sum over legs
    _, V_C = travel_times(legs, problem.scenario.current, problem.speed)
    return [
        Obstruction("current", f"leg {i + 1}", float(V_C[i]), "", float(V_C[i]))
        for i in np.flatnonzero(V_C > 0)
    ]


def obstructions(problem: AUVPathProblem, x) -> tuple[Obstruction, ...]:
    """The parts of the violation of ``x`` (``problem``'s encoding), largest first."""
    W = problem.decode(x)
    parts = (
        _obstacle_parts(problem, W)
        + _angle_parts(problem, W)
        + _hazard_parts(problem, W)
        + _current_parts(problem, W)
    )
    return tuple(sorted(parts, key=lambda o: -o.violation))


def diagnose(
    scenario: Scenario,
    waypoints,
    *,
    objective: str = "length",
    max_waypoints: int | None = None,
    settings: RoadmapSettings | None = None,
    roadmap: bool = True,
) -> Diagnosis:
    """Why the path ``waypoints`` ``(n + 2, 3)`` (start and goal included) is infeasible.

    ``objective`` as :class:`AUVPathProblem`'s; ``max_waypoints``: the largest waypoint count
    tried for the conversion of a roadmap route (default ``max(2 n, n + 8)``, at most 40 unless
    ``n`` is more);
    ``settings``: the roadmap's (default :class:`RoadmapSettings` with two routes);
    ``roadmap=False`` skips questions 2 and 3 (see the module docstring).
    """
    W = np.asarray(waypoints, dtype=float)
    if W.ndim != 2 or W.shape[1] != 3 or len(W) < 3 or not np.all(np.isfinite(W)):
        raise ValueError(f"waypoints has shape {W.shape}: expected (n + 2, 3) finite, n >= 1")
    n = len(W) - 2
    problem = AUVPathProblem(scenario, n_waypoints=n, objective=objective)
    x = W[1:-1].ravel()
    V = problem.report(x).V
    if max_waypoints is None:
        max_waypoints = max(n, min(max(2 * n, n + 8), 40))
    if isinstance(max_waypoints, bool) or not isinstance(max_waypoints, int) or max_waypoints < n:
        raise ValueError(f"max_waypoints = {max_waypoints!r}: must be an integer >= {n}")
    parts = obstructions(problem, x)
    if not roadmap:
        return Diagnosis(n, V, parts, None, None, max_waypoints)
    result = plan_routes(problem, settings or RoadmapSettings(routes=2))
    routes = result.routes
    shortfall = None
    if routes and not result.pitch_limited:  # the routes were planned without the pitch limit
        shortfall = min(run_shortfall(r, scenario.max_pitch) for r in routes) or None
    # a sampling-based search can miss a route that is plain to see: the straight line, or the
    # planner's own path when only the angle limits fail it
    line = np.array([problem.start, problem.goal])
    for known in (line, W):
        if np.all(segments_free(problem, known[:-1], known[1:])):
            routes.append(known)
    fits, path = None, None
    if routes:
        fits, path = _smallest_count(scenario, objective, routes, n, max_waypoints)
    pitch = math.degrees(scenario.max_pitch)
    return Diagnosis(n, V, parts, len(routes), fits, max_waypoints, path, shortfall, pitch)


def _converts(scenario, objective, routes, k: int, polished: bool) -> np.ndarray | None:
    """A feasible path ``(k + 2, 3)`` converted from a route with ``k`` waypoints (with
    ``polished``: else the polish of the least violating conversion), or None."""
    trial = AUVPathProblem(scenario, n_waypoints=k, objective=objective)
    X = np.array([route_to_x(trial, r) for r in routes])
    t = trial.terms(X)
    ok = np.flatnonzero(t["feasible"])
    if len(ok):
        return trial.decode(X[ok[np.argmin(t["penalty"][ok])]])
    if polished:
        r = polish(trial, X[np.argmin(t["V"])])
        if r.report.feasible:
            return trial.decode(r.x)
    return None


def _smallest_count(scenario, objective, routes, n: int, max_waypoints: int):
    """The smallest waypoint count in ``n..max_waypoints`` found to give a feasible path, and
    that path: ``(k, W)``, or ``(None, None)``.

    Every count's plain conversions first (cheap); then, as a polish builds an NLP per count,
    at most :data:`_POLISH_PROBES` polishes: at ``max_waypoints`` when no conversion is
    feasible, then downwards from the smallest count found, while they succeed."""
    found, path = None, None
    for k in range(n, max_waypoints + 1):
        path = _converts(scenario, objective, routes, k, False)
        if path is not None:
            found = k
            break
    probes = 0
    if found is None:
        probes += 1
        path = _converts(scenario, objective, routes, max_waypoints, True)
        if path is None:
            return None, None
        found = max_waypoints
    while found > n and probes < _POLISH_PROBES:
        probes += 1
        smaller = _converts(scenario, objective, routes, found - 1, True)
        if smaller is None:
            break
        found, path = found - 1, smaller
    return found, path
