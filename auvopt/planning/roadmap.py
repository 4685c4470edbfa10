"""Roadmap stage on OMPL: collision-free routes in distinct passages, and their n-waypoint encoding.

The swarms of §5 search the waypoint space blindly, and the obstacle penalty of §4 (a
length inside the inflated obstacles) is flat across a wall, so nothing pulls a swarm towards a gap
that lies off the straight line.  A sampling-based planner finds such a gap by construction.  This
module runs OMPL's geometric planners (``ompl.geometric``: RRT-Connect, BIT*, Informed RRT*, ...)
in the scenario's box with validity decided by auvopt's own exact geometry:

- a state is valid when it is inside the space and outside every inflated obstacle (and keeps the
  scene's ``min_depth`` and ``min_altitude``);
- a motion is valid when the straight segment between two states has zero length inside every
  inflated obstacle — the exact §4 inside length, computed by the compiled kernel of
  :mod:`auvopt.planning.kernel` (an OMPL ``MotionValidator``, so no discretisation of motions) —
  and zero length inside the surface and seabed margins (:mod:`auvopt.planning.hazards`);
- and (``RoadmapSettings.pitch_limited``, the default) the segment climbs or dives no steeper
  than the scene's ``max_pitch_deg``, so a climb is planned at the vehicle's limit rather than
  repaired after the conversion.

Every exact segment check is counted (:class:`RoadmapResult`), at ``n + 1`` checks an equivalent
evaluation (:func:`segment_check_evals`), so a planner can charge the roadmap in its budget.

Routes in **distinct passages** come from planning again with the passages already found blocked
(:func:`find_routes`): after each route, spheres are placed on its corners (where a shortened route
touches the obstacles it passes between), which closes that passage to the next call.

A route is then converted into the problem's encoding (:func:`convert_route`): its ``n``
waypoints are chosen among points along it by dynamic programming so that the path has the least
penalty fitness, every leg and turn within the limits wherever a choice allows it (legs may cut
the route's corners where the cut is free).  Every result is judged by the exact §4 evaluation of
the problem like any other solution.

Reproducibility: OMPL's generator is re-seeded from ``seed`` before every planner call and each
call ends after a fixed number of planner iterations (:attr:`RoadmapSettings.iterations`), so a
seed gives the same routes in every process; the wall-time cap
(:attr:`RoadmapSettings.time_limit`) bounds a call on a scene with no route (a sealed goal) and,
only when it binds, makes the result depend on the machine's speed.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace

import numpy as np

from auvopt.planning import hazards, kernel

__all__ = [
    "PLANNERS",
    "SPACES",
    "RoadmapResult",
    "RoadmapSettings",
    "CONVERSION_MAX_CHECKS",
    "convert_route",
    "find_routes",
    "fit_route",
    "pitch_ok",
    "plan_routes",
    "route_to_x",
    "segment_check_evals",
    "segments_free",
    "shorten",
    "turning_radius",
]

PLANNERS = ("rrtconnect", "bitstar", "informed-rrtstar", "rrtstar", "prmstar", "rrt")
"""OMPL geometric planners offered (``ompl.geometric`` classes RRTConnect, BITstar,
InformedRRTstar, RRTstar, PRMstar, RRT).  RRT-Connect and RRT stop at their first solution; the
others are asymptotically optimal and use their whole iteration budget to shorten the route.
RRT is the one that plans in the Dubins-airplane spaces (their curves are one-way: RRT-Connect's
goal tree and BIT*'s informed sampler do not apply)."""

SPACES = ("realvector", "owen", "vana-owen")
"""State spaces of the roadmap: OMPL's ``RealVectorStateSpace(3)`` (straight motions), or its
Dubins-airplane spaces ``OwenStateSpace`` and ``VanaOwenStateSpace`` (position and yaw; curves
of a minimum turning radius and a bounded climb angle)."""

CURVE_RESOLUTION = 0.002
"""Motion-check resolution of the curve spaces, as a fraction of the space's extent (OMPL's
discrete motion validator; a curve is checked as the chain of its short chords)."""

RELAXED_ITERATIONS = 16
"""Factor on :attr:`RoadmapSettings.iterations` for a second call without the pitch limit, made
when a failed pitch-limited first call is followed by a call without it that its iteration cap
ended without a route (not its wall time or check budget: then more iterations would not run):
that call is the evidence whether any route exists at all (a
sealed goal, or a route the pitch limit forbids as it stands: the switchback starts of
:mod:`auvopt.planning.switchback` start from it), and a narrow passage needs more samples than
the default iterations give (its segment checks are counted like every other call's)."""

_OMPL_CLASS = {
    "rrtconnect": "RRTConnect",
    "bitstar": "BITstar",
    "informed-rrtstar": "InformedRRTstar",
    "rrtstar": "RRTstar",
    "prmstar": "PRMstar",
    "rrt": "RRT",
}


@dataclass(frozen=True)
class RoadmapSettings:
    """Validated settings of the roadmap stage.

    planner
        One of :data:`PLANNERS` (default ``"bitstar"``: within its iterations BIT* shortens each
        route towards the shortest of its passage, which the polish then only has to refine, and,
        re-seeded, it gives the same routes in every call.  Measured on the shipped scenes, 8
        seeds, hybrid at the default budget, mean F with RRT-Connect routes / with BIT* routes:
        forest 1.014 / 1.006, survey 1.023 / 1.020, space1 1.038 / 1.037, the others equal
        within 0.1 %.  Informed RRT* did better still on forest (1.0015) but its routes change
        from one call to the next in a process even when re-seeded, so it is not the default).
    routes
        How many routes in distinct passages to look for (default 4).
    attempts
        Planner calls at most (default ``2 * routes``): a call may fail or find a passage already
        known, and the search stops at the first failing call.
    iterations
        Planner iterations per call (termination-condition checks; default 800).
    time_limit
        Wall-time cap per call (s, default 2.0: well above what the iteration cap takes on a loaded
        machine, so that the iterations, not the clock, end a call and a seed gives one result).
    block_radius
        Radius of the blocking spheres, as a fraction of the start–goal distance (default 0.08).
    seed
        Seed of OMPL's generator (default 0).
    pitch_limited
        Whether a motion steeper than the scene's ``max_pitch_deg`` is invalid (default True:
        the routes then climb no steeper than the vehicle may, so a climb that needs most of the
        approach at the limit is planned, not repaired after the fact).  When no pitch-limited
        route is found, one call plans without the limit (and, if it fails too, one more with
        :data:`RELAXED_ITERATIONS` times the iterations): a route that the switchback starts,
        the conversion's repair and the polish may still fit.
    space
        One of :data:`SPACES`: ``"realvector"`` (default; straight motions, exact validity) or
        OMPL's Dubins-airplane spaces ``"owen"`` / ``"vana-owen"`` (3D curves with a turning
        radius, :func:`turning_radius`, and a climb-angle limit, their motions checked at
        :data:`CURVE_RESOLUTION` of the space's extent).  Measured in ``docs/guide/roadmap.md``:
        the curve spaces find fewer routes within the same iterations, so they are not the
        default.
    max_checks
        Segment checks after which the planner calls stop (a work budget, checked between
        planner iterations; default None: no cap).  The shortening after a call adds its own.
    """

    planner: str = "bitstar"
    routes: int = 4
    attempts: int | None = None
    iterations: int = 800
    time_limit: float = 2.0
    block_radius: float = 0.08
    seed: int = 0
    pitch_limited: bool = True
    space: str = "realvector"
    max_checks: int | None = None

    def __post_init__(self):
        if self.planner not in PLANNERS:
            raise ValueError(f"planner = {self.planner!r}: unknown (known: {', '.join(PLANNERS)})")
        for name in ("routes", "iterations"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise ValueError(f"{name} = {v!r}: must be an integer >= 1")
        if self.attempts is None:
            object.__setattr__(self, "attempts", 2 * self.routes)
        if isinstance(self.attempts, bool) or not isinstance(self.attempts, int):
            raise ValueError(f"attempts = {self.attempts!r}: must be an integer >= 1")
        if self.attempts < 1:
            raise ValueError(f"attempts = {self.attempts!r}: must be an integer >= 1")
        for name in ("time_limit", "block_radius"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ValueError(f"{name} = {v!r}: must be a finite number > 0")
            if v <= 0:
                raise ValueError(f"{name} = {v!r}: must be > 0")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ValueError(f"seed = {self.seed!r}: must be an integer >= 0")
        if not isinstance(self.pitch_limited, bool):
            raise ValueError(f"pitch_limited = {self.pitch_limited!r}: must be True or False")
        if self.max_checks is not None and (
            isinstance(self.max_checks, bool)
            or not isinstance(self.max_checks, int)
            or self.max_checks < 1
        ):
            raise ValueError(f"max_checks = {self.max_checks!r}: must be None or an integer >= 1")
        if self.space not in SPACES:
            raise ValueError(f"space = {self.space!r}: unknown (known: {', '.join(SPACES)})")


# --- exact validity ----------------------------------------------------------------------------
def pitch_ok(A, B, max_pitch: float) -> np.ndarray:
    """Whether each segment ``A[i] -> B[i]`` ``(N, 3)`` climbs or dives no steeper than
    ``max_pitch`` (rad): ``|dz| <= tan(max_pitch) * hypot(dx, dy)`` (§4's pitch
    ``atan2(-dz, h)``; a limit of 90 degrees or more limits nothing), ``(N,)`` bool."""
    A, B = np.atleast_2d(np.asarray(A, float)), np.atleast_2d(np.asarray(B, float))
    if max_pitch >= 0.5 * math.pi:
        return np.ones(len(A), bool)
    D = B - A
    return np.abs(D[:, 2]) <= math.tan(max_pitch) * np.hypot(D[:, 0], D[:, 1]) * (1 + 1e-12)


def _inside_length(problem, A: np.ndarray, B: np.ndarray, extra=None) -> np.ndarray:
    """Length (m) of each segment ``A[i] -> B[i]`` inside the inflated obstacles (by the
    problem's broad phase when it has one) and inside ``extra`` spheres ``(centres, radii)``
    (the few blocking spheres, brute force), ``(N,)``."""
    inside = problem.segment_inside_length(A, B)
    if extra is not None and len(extra[1]):
        W = np.stack([A, B, B], axis=1)  # a zero-length second segment adds exactly 0
        no_box = np.empty((0, 3))
        inside = inside + kernel.evaluate_paths(W, *extra, no_box, no_box, 1.0, 1.0)[:, 2]
    return inside


def segments_free(problem, A, B, extra=None, pitch: bool = False) -> np.ndarray:
    """Whether each segment ``A[i] -> B[i]`` ``(N, 3)`` is inside the space, has zero length
    inside every inflated obstacle of ``problem`` (and of ``extra`` spheres) and, on a scene with
    a surface or seabed margin, zero length inside those (:mod:`auvopt.planning.hazards`), and,
    with ``pitch``, keeps the scene's pitch limit (:func:`pitch_ok`), ``(N,)`` bool."""
    A, B = np.atleast_2d(np.asarray(A, float)), np.atleast_2d(np.asarray(B, float))
    lo, hi = problem.scenario.lower_array, problem.scenario.upper_array
    free = np.all((A >= lo) & (A <= hi) & (B >= lo) & (B <= hi), axis=1)
    if pitch:
        free &= pitch_ok(A, B, problem.scenario.max_pitch)
    free &= _inside_length(problem, A, B, extra) <= 0.0
    if problem.obstacles.hazards is not None:
        free &= hazards.hazard_lengths(A, B, *problem.obstacles.hazards).sum(axis=1) <= 0.0
    return free


def segment_check_evals(problem, checks: int) -> int:
    """Equivalent evaluations (:mod:`auvopt.planning.effort`) of ``checks`` exact segment checks:
    an exact §4 evaluation checks the ``n + 1`` segments of one path, so ``n + 1`` segment
    checks (a state check is a segment check of zero length) count as one evaluation, rounded
    up."""
    return -(-int(checks) // (problem.n_waypoints + 1))


class MotionCheck:
    """:func:`segments_free` for one segment at a time, OMPL's per-motion callback.

    The same exact answer with the per-call overhead cut: the segment is written into one
    preallocated path, the space's bounds are compared as floats, and without a broad phase the
    ``extra`` spheres join the scene's in one kernel call (every inside length is >= 0, so their
    sum is 0 exactly when each is).  ``calls`` counts the checks made."""

    def __init__(self, problem, extra, pitch: bool = False):
        self.problem = problem
        self.calls = 0
        self.lo = tuple(float(v) for v in problem.scenario.lower_array)
        self.hi = tuple(float(v) for v in problem.scenario.upper_array)
        theta = problem.scenario.max_pitch
        self.slope = math.tan(theta) * (1 + 1e-12) if pitch and theta < 0.5 * math.pi else None
        self.W = np.zeros((1, 3, 3))  # A, B, B: a zero-length second segment adds exactly 0
        centres, radii = problem.obstacles.spheres
        self.extra = None
        if extra is not None and len(extra[1]):
            if problem.grid is None:
                centres = np.concatenate([centres, extra[0]])
                radii = np.concatenate([radii, extra[1]])
            else:
                self.extra = (extra[0], extra[1], np.empty((0, 3)), np.empty((0, 3)))
        # writable copies: numba dispatches on them fastest, and warm_up compiled that kernel
        self.obstacles = tuple(np.array(a) for a in (centres, radii, *problem.obstacles.boxes))

    def __call__(self, a, b, pitch: bool = True) -> bool:
        self.calls += 1
        lo, hi = self.lo, self.hi
        for d in range(3):
            if not (lo[d] <= a[d] <= hi[d] and lo[d] <= b[d] <= hi[d]):
                return False
        if pitch and self.slope is not None:
            if abs(b[2] - a[2]) > self.slope * math.hypot(b[0] - a[0], b[1] - a[1]):
                return False
        W = self.W
        W[0, 0] = a
        W[0, 1] = b
        W[0, 2] = b
        grid = self.problem.grid
        if grid is None:
            inside = kernel.evaluate_paths(W, *self.obstacles, 1.0, 1.0)[0, 2]
        else:
            inside = grid.path_inside_length(W[:, :2])[0]
            if self.extra is not None:
                inside += kernel.evaluate_paths(W, *self.extra, 1.0, 1.0)[0, 2]
        if inside > 0.0:
            return False
        hz = self.problem.obstacles.hazards
        return hz is None or bool(hazards.hazard_lengths(W[0, 0], W[0, 1], *hz).sum() <= 0.0)

    def point(self, p) -> bool:
        """Whether the point ``p`` is valid (a segment of (almost) zero length)."""
        return self(p, (p[0] + 1e-9, p[1] + 1e-9, p[2] + 1e-9), pitch=False)


# --- OMPL --------------------------------------------------------------------------------------
def _ompl():
    try:
        from ompl import base as ob
        from ompl import geometric as og
        from ompl import util as ou
    except ImportError as e:  # ompl is a dependency; a broken install gets one clear line
        raise ImportError(f"the roadmap stage needs OMPL ({e})", name="ompl") from e
    return ob, og, ou


def turning_radius(problem) -> float:
    """The turning radius (m) of a curve that ``n`` waypoints can follow within the turn limit.

    The ``n + 2`` points of a path split the start–goal distance into legs of about
    ``s = L_SE / (n + 1)``; a polyline of legs ``s`` turning by ``max_turn`` at each corner is
    inscribed in a circle of radius ``s / (2 sin(max_turn / 2))``, the radius given to the
    Dubins-airplane spaces."""
    s = problem.L_SE / (problem.n_waypoints + 1)
    return s / (2.0 * math.sin(0.5 * min(problem.scenario.max_turn, math.pi)))


def _space(problem, settings: RoadmapSettings, pitch: bool):
    """The OMPL state space of ``settings.space`` over the scenario's box."""
    ob, _, _ = _ompl()
    lo, hi = problem.scenario.lower_array, problem.scenario.upper_array
    bounds = ob.RealVectorBounds(3)
    for d in range(3):
        bounds.setLow(d, float(lo[d]))
        bounds.setHigh(d, float(hi[d]))
    if settings.space == "realvector":
        space = ob.RealVectorStateSpace(3)
    else:
        theta = min(problem.scenario.max_pitch, math.radians(89.0)) if pitch else 1.5
        kind = ob.OwenStateSpace if settings.space == "owen" else ob.VanaOwenStateSpace
        space = kind(turning_radius(problem), theta)
    space.setBounds(bounds)
    return space


def _plan_once(
    problem,
    extra,
    settings: RoadmapSettings,
    seed: int,
    pitch: bool,
    counter: list,
    ended: list | None = None,
) -> np.ndarray | None:
    """One OMPL planner call; the route ``(k, 3)`` start..goal, or None.  Adds the segment checks
    made to ``counter[0]``; appends to ``ended`` (when given) whether the iteration cap, rather
    than the wall time or the check budget, ended the call."""
    ob, og, ou = _ompl()
    space = _space(problem, settings, pitch)
    setup = og.SimpleSetup(space)
    si = setup.getSpaceInformation()
    free = MotionCheck(problem, extra, pitch)
    curved = settings.space != "realvector"

    def valid(s) -> bool:
        return free.point((s[0], s[1], s[2]))

    class ExactMotions(ob.MotionValidator):
        def checkMotion(self, s1, s2, *rest):  # noqa: N802 - OMPL's virtual method
            return free((s1[0], s1[1], s1[2]), (s2[0], s2[1], s2[2]))

    setup.setStateValidityChecker(valid)
    if curved:  # the curve's climb angle is bounded by the space; its points checked
        space.setLongestValidSegmentFraction(CURVE_RESOLUTION)
    else:
        si.setMotionValidator(ExactMotions(si))
    start, goal = space.allocState(), space.allocState()
    for d in range(3):
        start[d] = float(problem.start[d])
        goal[d] = float(problem.goal[d])
    if curved:
        yaw = math.atan2(*(problem.goal - problem.start)[1::-1])
        start.setYaw(yaw)
        goal.setYaw(yaw)
    setup.setStartAndGoalStates(start, goal, 1e-3 * problem.L_SE)
    setup.setOptimizationObjective(ob.PathLengthOptimizationObjective(si))
    setup.setPlanner(getattr(og, _OMPL_CLASS[settings.planner])(si))
    calls = [0]
    deadline = time.perf_counter() + settings.time_limit

    cap = math.inf if settings.max_checks is None else settings.max_checks - counter[0]

    def stop() -> bool:
        calls[0] += 1
        return calls[0] > settings.iterations or time.perf_counter() > deadline or free.calls >= cap

    level = ou.getLogLevel()
    ou.setLogLevel(ou.LOG_NONE)  # OMPL logs every call (and warns when re-seeded)
    try:
        ou.RNG.setSeed(int(seed) + 1)  # OMPL's seed must be > 0
        solved = setup.solve(ob.PlannerTerminationCondition(stop))
        if ended is not None:
            ended.append(calls[0] > settings.iterations)
        if not solved or not setup.haveExactSolutionPath():
            return None
        path = setup.getSolutionPath()
        if curved:  # the curves as chains of short chords
            path.interpolate(max(64, 4 * path.getStateCount()))
        route = np.array(
            [[path.getState(i)[d] for d in range(3)] for i in range(path.getStateCount())]
        )
    finally:
        ou.setLogLevel(level)
        counter[0] += free.calls
    route[0], route[-1] = problem.start, problem.goal
    return route


def shorten(
    problem, route: np.ndarray, extra=None, pitch: bool = False, counter=None
) -> np.ndarray:
    """Greedy string pulling: from each kept point, jump to the farthest later point reachable by
    a free straight segment (exact checks, one batch per kept point; with ``pitch``, also within
    the pitch limit).  Keeps the route valid.  Adds the segment checks made to ``counter[0]``."""
    route = np.asarray(route, float)
    kept, i = [0], 0
    while i < len(route) - 1:
        later = np.arange(i + 1, len(route))
        A = np.repeat(route[i][None], len(later), 0)
        free = segments_free(problem, A, route[later], extra, pitch)
        if counter is not None:
            counter[0] += len(later)
        j = int(later[np.flatnonzero(free)].max()) if free.any() else i + 1
        kept.append(j)
        i = j
    return route[kept]


def _blockers(problem, route: np.ndarray, radius: float) -> tuple[np.ndarray, np.ndarray]:
    """Spheres on the interior corners of a shortened route (its passages), kept off start/goal."""
    corners = route[1:-1]
    if len(corners) == 0:  # a straight route: block its middle
        corners = 0.5 * (route[:1] + route[-1:])
    d_end = np.minimum(
        np.linalg.norm(corners - problem.start, axis=1),
        np.linalg.norm(corners - problem.goal, axis=1),
    )
    r = np.minimum(radius, 0.9 * d_end)
    return corners, r


def _same_passage(a: np.ndarray, b: np.ndarray, tol: float) -> bool:
    """Whether two routes stay within ``tol`` of each other (sampled by arc length)."""
    return bool(np.max(np.linalg.norm(_resample(a, 64) - _resample(b, 64), axis=1)) < tol)


def _resample(route: np.ndarray, k: int) -> np.ndarray:
    """``k`` points evenly spaced by arc length along a polyline (its ends included)."""
    seg = np.linalg.norm(np.diff(route, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    t = np.linspace(0.0, s[-1], k)
    return np.column_stack([np.interp(t, s, route[:, d]) for d in range(3)])


@dataclass(frozen=True)
class RoadmapResult:
    """The routes of :func:`plan_routes` and the work that found them.

    routes
        ``(k, 3)`` polylines start..goal in distinct passages, shortest first.
    segment_checks
        Exact segment checks made (OMPL's state and motion checks, the shortening's), the
        currency of :func:`segment_check_evals`.
    calls
        OMPL planner calls made.
    pitch_limited
        Whether the routes keep the pitch limit (False: none was found with it, or the settings
        did not ask for it).
    """

    routes: list
    segment_checks: int
    calls: int
    pitch_limited: bool

    def evals(self, problem) -> int:
        """The work in equivalent evaluations (:func:`segment_check_evals`)."""
        return segment_check_evals(problem, self.segment_checks)


def plan_routes(problem, settings: RoadmapSettings | None = None) -> RoadmapResult:
    """Collision-free routes start -> goal in distinct passages, with the work counted.

    Each route is an ``(k, 3)`` polyline (start and goal included) whose every segment has zero
    length inside the inflated obstacles, stays in the space and (``settings.pitch_limited``)
    keeps the pitch limit; it is shortened by :func:`shorten` with the same checks.  The turn
    limit is the conversion's (:func:`route_to_x`).  No route: ``routes == []`` (a goal that
    cannot be reached: the calls end at their wall-time cap).
    """
    settings = settings or RoadmapSettings()
    kernel.warm_up()  # compiled before the planners' wall-time caps start
    hazards.warm_up()
    counter, calls = [0], 0
    routes: list[np.ndarray] = []
    pitch = settings.pitch_limited
    radius = settings.block_radius * problem.L_SE
    extra = (np.empty((0, 3)), np.empty(0))
    cap = math.inf if settings.max_checks is None else settings.max_checks
    for attempt in range(settings.attempts):
        if counter[0] >= cap:
            break
        raw = _plan_once(problem, extra, settings, settings.seed + 7919 * attempt, pitch, counter)
        calls += 1
        if raw is None and attempt == 0 and pitch:  # no route keeps the limit: plan without
            pitch = False
            by_iterations: list[bool] = []
            raw = _plan_once(problem, extra, settings, settings.seed, pitch, counter, by_iterations)
            calls += 1
            if raw is None and by_iterations[0]:  # a narrow passage may need more samples
                longer = replace(settings, iterations=RELAXED_ITERATIONS * settings.iterations)
                raw = _plan_once(problem, extra, longer, settings.seed, pitch, counter)
                calls += 1
        if raw is None:
            break
        route = shorten(problem, raw, pitch=pitch, counter=counter)  # the real obstacles only
        if not any(_same_passage(route, r, radius) for r in routes):
            routes.append(route)
            if len(routes) == settings.routes:
                break
        c, r = _blockers(problem, shorten(problem, raw, extra, pitch, counter), radius)
        extra = (np.concatenate([extra[0], c]), np.concatenate([extra[1], r]))
    routes.sort(key=lambda r: float(np.sum(np.linalg.norm(np.diff(r, axis=0), axis=1))))
    return RoadmapResult(routes, counter[0], calls, pitch and bool(routes))


def find_routes(problem, settings: RoadmapSettings | None = None) -> list[np.ndarray]:
    """The routes of :func:`plan_routes` (start -> goal, distinct passages, shortest first);
    ``[]`` when none is found."""
    return plan_routes(problem, settings).routes


# --- conversion into the problem's encoding ----------------------------------------------------
DENSE_PER_LEG = 4
"""Candidate points per leg of the path (``n + 1`` legs) placed along a route before the
conversion chooses its waypoints among them (the route's corners are candidates too)."""
DENSE_MAX = 64
"""Most candidate points of a conversion (its work grows as their cube)."""
LAZY_ROUNDS = 1
"""Rounds of the conversion's lazy leg checks before it checks every candidate leg at once."""
CONVERSION_MAX_CHECKS = (3 * DENSE_MAX // 2) * (3 * DENSE_MAX // 2 - 1) // 2
"""Most segment checks the waypoint choice of :func:`convert_route` makes (every leg between
its at most ``1.5 DENSE_MAX`` candidates)."""
INFEASIBLE_WEIGHT = 1e3
"""Weight of a violation (§4's ``V``) against the fitness in the conversion's choice: a path
that keeps every limit beats any that does not."""


def _candidates(route: np.ndarray, n: int) -> np.ndarray:
    """Points along a route: its corners and evenly spaced points on its legs, in order (at most
    about ``1.5 DENSE_MAX``; a route of many short legs, a curve's chords: ``DENSE_MAX`` points
    evenly spaced by arc length)."""
    if len(route) > DENSE_MAX // 2:
        return _resample(route, DENSE_MAX)
    m = min(DENSE_MAX, max(DENSE_PER_LEG * (n + 1), n + 2) + len(route))
    seg = np.linalg.norm(np.diff(route, axis=0), axis=1)
    share = np.maximum(1, np.round((m - len(route)) * seg / max(seg.sum(), 1e-12))).astype(int)
    pts = [route[:1]]
    for a, b, k in zip(route[:-1], route[1:], share + 1, strict=True):
        t = np.linspace(0.0, 1.0, k + 1)[1:, None]
        pts.append(a + t * (b - a))
    return np.concatenate(pts)


def _choose_waypoints(problem, P: np.ndarray) -> tuple[np.ndarray, float, int]:
    """The ``n`` waypoints among candidates ``P`` ``(M, 3)`` (kept in order) whose path
    start -> ... -> goal has the least penalty fitness (§4's ``F1``, ``F2`` and violations, a
    violation weighted by :data:`INFEASIBLE_WEIGHT`), by dynamic programming over the last leg:
    exact over the candidates, since every term is a sum over legs (length, inside lengths,
    pitch) or over corners (turn, smoothness).

    The legs' obstacle and hazard lengths are checked lazily: the programme first assumes every
    unchecked leg free (a lower bound of its cost), checks the legs of the path it chooses, and
    runs again until the chosen path's legs are all checked, which makes that path the best
    (every other path's cost is bounded below by what the programme saw); after
    :data:`LAZY_ROUNDS` rounds that still met unchecked legs, every leg is checked in one batch
    (a route among many obstacles: fewer programme runs).  Returns the waypoints
    ``(n, 3)``, the chosen path's violation (0: every leg and turn within the limits) and the
    segment checks made."""
    n, M = problem.n_waypoints, len(P)
    sc = problem.scenario
    w1, w2, _ = problem.weights
    big = INFEASIBLE_WEIGHT
    I, J = np.triu_indices(M, 1)
    D = P[J] - P[I]
    length = np.linalg.norm(D, axis=1)
    theta = np.arctan2(-D[:, 2], np.hypot(D[:, 0], D[:, 1]))
    base = np.full((M, M), np.inf)
    base[I, J] = w1 * length / problem.L_SE + big * np.maximum(np.abs(theta) - sc.max_pitch, 0.0)
    legv = np.zeros((M, M))  # the violation of each leg: pitch, then inside lengths once known
    legv[I, J] = np.maximum(np.abs(theta) - sc.max_pitch, 0.0)
    checked = np.zeros((M, M), bool)
    psi = np.zeros((M, M))
    psi[I, J] = np.arctan2(D[:, 1], D[:, 0])
    th = np.zeros((M, M))
    th[I, J] = theta
    # corner[i, j, k]: the turn at j between legs i -> j and j -> k
    dpsi = np.abs((psi[None, :, :] - psi[:, :, None] + np.pi) % (2 * np.pi) - np.pi)
    dth = np.abs(th[None, :, :] - th[:, :, None])
    corner = w2 * (dpsi + dth) / (n * np.pi) + big * np.maximum(dpsi - sc.max_turn, 0.0)
    checks = 0
    for lazy in range(LAZY_ROUNDS + 1):
        idx = _best_sequence(base, corner, n)
        a, b = idx[:-1], idx[1:]
        new = ~checked[a, b]
        if not new.any():
            break
        a, b = a[new], b[new]
        if lazy == LAZY_ROUNDS - 1:  # still finding blocked legs: check every leg at once
            a, b = np.nonzero(np.triu(~checked, 1))
        inside = problem.segment_inside_length(P[a], P[b])
        inside = inside + hazards.segment_hazard_length(P[a], P[b], sc)
        checks += len(a)
        checked[a, b] = True
        legv[a, b] += inside / problem.L_SE
        base[a, b] += big * inside / problem.L_SE
    v = float(legv[idx[:-1], idx[1:]].sum())
    turns = dpsi[idx[:-2], idx[1:-1], idx[2:]]
    v += float(np.maximum(turns - sc.max_turn, 0.0).sum())
    return P[idx[1:-1]], v, checks


def _best_sequence(leg: np.ndarray, corner: np.ndarray, n: int) -> np.ndarray:
    """Indices ``0 = i_0 < i_1 < ... < i_{n+1} = M - 1`` minimising the sum of ``leg[i, j]``
    over the legs and ``corner[i, j, k]`` over the corners (dynamic programming over the last
    leg, ``n`` steps of an ``(M, M, M)`` minimum), ``(n + 2,)``."""
    M = len(leg)
    cost = np.full((M, M), np.inf)
    cost[0] = leg[0]  # cost[i, j]: best path start..i -> j with the hops so far
    back = []
    for _ in range(n):
        total = cost[:, :, None] + corner + leg[None, :, :]  # [i, j, k]
        arg = np.argmin(total, axis=0)  # (j, k)
        cost = np.take_along_axis(total, arg[None], axis=0)[0]
        back.append(arg)
    j = int(np.argmin(cost[:, M - 1]))
    seq = [M - 1, j]
    k = M - 1
    for arg in reversed(back):
        i = int(arg[j, k])
        seq.append(i)
        k, j = j, i
    return np.array(seq[::-1])


def _fit_count(problem, route: np.ndarray, n: int, counter: list) -> np.ndarray:
    """The route with exactly ``n`` interior points, by splitting and chamfering (the fallback
    of a route the candidates cannot fit).

    Fewer corners than ``n``: the spare points first chamfer corners that turn more than the
    limit (the corner is replaced by two points on its legs, a quarter or a tenth of the shorter
    leg away, when the cut is collision-free: one sharp turn becomes two of about half), then split
    the longest legs (halves of a free segment are free).  More corners than ``n``: ``n`` points
    resampled by arc length."""
    if len(route) - 2 > n:
        return _resample(route, n + 2)
    pts = list(route)
    while len(pts) - 2 < n:
        P = np.array(pts)
        turn, _ = _angles(P)
        done = False
        for i in np.argsort(-turn) + 1:
            if turn[i - 1] <= problem.scenario.max_turn:
                break
            before, after = P[i - 1] - P[i], P[i + 1] - P[i]
            short = min(np.linalg.norm(before), np.linalg.norm(after))
            for f in (0.25, 0.1):
                a = P[i] + f * short * before / np.linalg.norm(before)
                b = P[i] + f * short * after / np.linalg.norm(after)
                counter[0] += 1
                if segments_free(problem, a[None], b[None])[0]:
                    pts[i : i + 1] = [a, b]
                    done = True
                    break
            if done:
                break
        if not done:
            legs = np.linalg.norm(np.diff(P, axis=0), axis=1)
            k = int(np.argmax(legs))
            pts.insert(k + 1, 0.5 * (pts[k] + pts[k + 1]))
    return np.array(pts)


def _angles(W: np.ndarray):
    d = np.diff(W, axis=0)
    h = np.hypot(d[:, 0], d[:, 1])
    psi = np.arctan2(d[:, 1], d[:, 0])
    theta = np.arctan2(-d[:, 2], h)
    turn = np.abs((np.diff(psi) + np.pi) % (2 * np.pi) - np.pi)
    return turn, theta


def _repair(problem, W: np.ndarray, counter: list) -> np.ndarray:
    """Cut corners that turn more than the limit (move the corner point towards the midpoint of
    its neighbours while that removes violation and stays collision-free), and spread the climb
    of over-steep legs over their neighbours (same move on the depth only)."""
    psi_max, theta_max = problem.scenario.max_turn, problem.scenario.max_pitch
    W = W.copy()
    for _ in range(8):
        turn, theta = _angles(W)
        bad = np.flatnonzero(turn > psi_max) + 1
        steep = np.flatnonzero(np.abs(theta) > theta_max)
        bad = np.unique(np.concatenate([bad, np.clip(steep, 1, len(W) - 2)]))
        if len(bad) == 0:
            break
        for i in bad:
            target = 0.5 * (W[i - 1] + W[i + 1])
            for a in (0.5, 0.25, 0.1):
                P = W[i] + a * (target - W[i])
                A = np.array([W[i - 1], P])
                B = np.array([P, W[i + 1]])
                counter[0] += 2
                if np.all(segments_free(problem, A, B)):
                    W[i] = P
                    break
    return W


def convert_route(problem, route: np.ndarray) -> tuple[np.ndarray, int]:
    """A route ``(k, 3)`` start..goal -> ``(x, segment_checks)``: the problem's decision vector
    ``(n_var,)`` and the exact segment checks the conversion made.

    The ``n`` waypoints are chosen among points along the route (its corners and
    :data:`DENSE_PER_LEG` points a leg) so that the path through them has the least penalty
    fitness, every leg and turn within the limits when the candidates allow it
    (:func:`_choose_waypoints`: the legs may cut the route's corners where the cut is free).
    When no choice keeps every limit, the route is also fitted by splitting and chamfering with a
    repair of the limits (the method before the choice existed) and the better of the two, by
    the exact §4 fitness, is kept.  With more than ``DENSE_MAX / 2 - 2`` waypoints, the fit alone
    (:func:`fit_route`).  The waypoints are then encoded by ``problem.encode`` (for the
    corridor encoding: the nearest representable point).
    """
    route = np.asarray(route, float)
    if problem.n_waypoints + 2 > DENSE_MAX // 2:  # too many waypoints to choose among few points
        return fit_route(problem, route)
    P = _candidates(route, problem.n_waypoints)
    W, violation, checks = _choose_waypoints(problem, P)
    x = problem.encode(np.concatenate([route[:1], W, route[-1:]]))
    if violation > 0.0:
        x2, checks2 = fit_route(problem, route)
        F = problem.fitness(np.stack([x, x2]))
        checks += checks2 + 2 * (problem.n_waypoints + 1)  # two exact evaluations
        if F[1] < F[0]:
            x = x2
    return x, checks


def fit_route(problem, route: np.ndarray) -> tuple[np.ndarray, int]:
    """A route ``(k, 3)`` start..goal -> ``(x, segment_checks)`` by the fit that keeps its corners:
    chamfer the corners that turn more than the limit and split the longest legs (or, with more
    corners than ``n``, resample by arc length), then repair the turn and pitch limits by moving
    points towards their neighbours' midpoint where the new legs stay free.  The method before
    :func:`convert_route` chose its waypoints; kept as a second start, since a start on the
    route's corners can polish into another local optimum than one that cuts them."""
    counter = [0]
    W = _fit_count(problem, np.asarray(route, float), problem.n_waypoints, counter)
    W = _repair(problem, W, counter)
    return problem.encode(W), counter[0]


def route_to_x(problem, route: np.ndarray) -> np.ndarray:
    """A route ``(k, 3)`` start..goal -> the problem's decision vector, ``(n_var,)``
    (:func:`convert_route` without its work count).  Not every route converts into a feasible
    path (the limits may need more waypoints than ``n``); judge the result with
    ``problem.report``."""
    return convert_route(problem, route)[0]
