"""Switchback starts: a route's too-steep legs replaced by spirals that keep the pitch limit.

A route found without the pitch limit (the roadmap's fallback), or a swarm's best path, may reach
its passage along a leg steeper than ``max_pitch_deg``: the passage is nearer than the depth
change allows at the limit (a deep gap close to a shallow start).  Such a leg cannot be repaired
by moving its ends: the path must lengthen its horizontal run by a lateral detour.
:func:`~auvopt.planning.helix.helix_waypoints` builds that detour for the start-goal line; this
module applies it to every too-steep leg of a polyline:

1. the polyline is shortened (free straight segments, :func:`~auvopt.planning.roadmap.shorten`;
   exact checks, counted), so that its corners are the passages it must go through;
2. its ``n + 1`` legs are shared among the polyline's segments: a segment whose
   ``|dz| > tan(f theta_max) h`` (``f``: the pitch slack, :data:`PITCH_SLACK`) gets the
   fewest legs whose spiral keeps the turn limit, then every spare leg goes to the segment whose
   legs are longest (its run ``max(h, |dz| / tan(f theta_max))`` over its legs); when a
   too-steep segment fits no spiral in the legs left (or the segments need more legs than
   ``n + 1``), an interior corner of it is dropped (the segments on either side merge) and the
   sharing starts again;
3. each too-steep segment becomes a spiral of its legs between its ends (every leg at pitch
   ``f theta_max``, equal turns within ``max_turn_deg``), each other segment is split evenly;
4. of the two senses of every spiral (all combinations, at most :data:`MAX_COMBINATIONS`), the
   best by one exact evaluation each (Deb's rules, counted) are the starts.

The corners kept (the passages) and the spirals' own turns keep the limits; the turns where a
spiral meets the next segment are left to the polish, which also moves a spiral clear of the
obstacles.  The starts apply only where a too-steep leg exists; elsewhere there are none.

:func:`run_shortfall` measures how much horizontal run a route lacks for the pitch limit (the
diagnosis of a route that exists but cannot be flown as it is).
"""

from __future__ import annotations

import itertools
import math

import numpy as np

from auvopt.planning import geometry
from auvopt.planning.feasibility import deb_rank
from auvopt.planning.helix import helix_waypoints
from auvopt.planning.roadmap import segment_check_evals, shorten

__all__ = [
    "MAX_COMBINATIONS",
    "PITCH_SLACK",
    "STARTS",
    "run_shortfall",
    "switchback_starts",
    "switchback_waypoints",
]

PITCH_SLACK = (0.97, 0.9, 0.75)
"""Fractions ``f`` of the pitch limit the spirals' legs climb at, one per call index (a rescue
round tries the next).  The first is close to the limit: a switchback needs only the run the
route lacks, and a spiral much flatter than the limit is much longer than the path the polish
should reach (measured on QA climbs: after a full polish, 0.97 gave both starts feasible and the
shortest paths; 0.9 left one start infeasible on 3 of 4 routes)."""
STARTS = 2
"""Switchback starts returned at most per call (the best by Deb's rules)."""
MAX_COMBINATIONS = 16
"""Most sense combinations tried per polyline (beyond: all left, all right, the two alternating)."""


def run_shortfall(route, max_pitch: float) -> float:
    """The horizontal run (m) that the polyline ``route`` ``(k, 3)`` lacks for ``max_pitch``
    (rad): the largest ``|z_j - z_i| / tan(max_pitch) - H_ij`` over its point pairs ``i < j``,
    ``H_ij`` the horizontal length along the route between them; 0 when every pair keeps it (a
    path through the same points must then be at least this much longer horizontally)."""
    P = np.asarray(route, float)
    if max_pitch >= 0.5 * math.pi or len(P) < 2:
        return 0.0
    H = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(P[:, :2], axis=0).T))])
    need = np.abs(P[:, 2][None] - P[:, 2][:, None]) / math.tan(max_pitch)
    lack = need - np.abs(H[None] - H[:, None])
    return float(max(0.0, lack.max()))


def _legs_for(A, B, max_pitch, max_turn, slack, n_max):
    """The fewest legs (2..n_max) whose spiral from ``A`` to ``B`` keeps the turn limit, or None."""
    for m in range(2, n_max + 1):
        if helix_waypoints(A, B, m - 1, max_pitch, max_turn, slack, 1.0) is not None:
            return m
    return None


def switchback_waypoints(route, n: int, max_pitch: float, max_turn: float, slack: float, senses):
    """The ``(n + 2, 3)`` points (the route's ends included) of the switchback path of step 2-3 of
    the module docstring through the corners of ``route`` ``(k, 3)``, its spirals turning by
    ``senses[i]`` (+1 left, -1 right; one per too-steep segment, in order); None when no segment
    is too steep for ``slack * max_pitch``, the route has more segments than ``n + 1`` legs, or
    the legs cannot give every too-steep segment a spiral within ``max_turn`` (rad).  Corners
    dropped (step 2) may leave no too-steep segment: the rest is then split evenly."""
    P = np.asarray(route, float)
    slope = math.tan(slack * max_pitch)
    legs = n + 1
    dropped = False
    while True:
        D = np.diff(P, axis=0)
        h = np.hypot(D[:, 0], D[:, 1])
        steep = np.abs(D[:, 2]) > slope * h
        if not steep.any() and not dropped:
            return None
        m = np.ones(len(D), int)
        short = None  # a too-steep segment that no spiral within the spare legs fits
        for i in np.flatnonzero(steep):
            need = _legs_for(P[i], P[i + 1], max_pitch, max_turn, slack, legs - len(D) + 1)
            if need is None:
                short = i
                break
            m[i] = need
        if short is None and m.sum() <= legs:
            break
        if len(P) == 2:
            return None
        i = len(D) - 1 if short is None else short  # drop an interior corner of that segment
        P = np.delete(P, i + 1 if i + 1 < len(P) - 1 else i, axis=0)
        dropped = True
    run = np.maximum(h, np.abs(D[:, 2]) / slope)
    while m.sum() < legs:
        m[int(np.argmax(run / m))] += 1
    out, sense = [P[:1]], iter(senses)
    for i in range(len(D)):
        if steep[i]:
            Q = helix_waypoints(P[i], P[i + 1], m[i] - 1, max_pitch, max_turn, slack, next(sense))
            if Q is None:  # more legs than the fewest: the spiral is flatter, never sharper
                return None
        else:
            Q = P[i] + np.linspace(0.0, 1.0, m[i] + 1)[:, None] * D[i]
        out.append(Q[1:])
    return np.concatenate(out)


def _sense_sets(k: int) -> list[tuple[float, ...]]:
    if 2**k <= MAX_COMBINATIONS:
        return list(itertools.product((1.0, -1.0), repeat=k))
    alt = tuple(1.0 if i % 2 == 0 else -1.0 for i in range(k))
    return [(1.0,) * k, (-1.0,) * k, alt, tuple(-s for s in alt)]


def _too_steep(P: np.ndarray, max_pitch: float) -> bool:
    _, theta = geometry.segment_angles(P[None])
    return bool(np.any(np.abs(theta) > max_pitch))


def switchback_starts(problem, routes, index: int = 0) -> tuple[np.ndarray, int]:
    """Switchback starts ``(k, n_var)`` (``k`` <= :data:`STARTS`) in the problem's encoding from
    the polylines ``routes`` (start..goal, e.g. roadmap routes and decoded swarm paths) that have
    a leg steeper than the pitch limit, at the pitch slack ``PITCH_SLACK[index]``; and the work
    in equivalent evaluations (the shortening's segment checks and one exact evaluation per
    candidate).  None (``(0, n_var)``, 0) when no polyline has a too-steep leg or ``index`` is
    past the slacks."""
    sc = problem.scenario
    empty = np.empty((0, problem.n_var))
    steep = [np.asarray(r, float) for r in routes if _too_steep(np.asarray(r, float), sc.max_pitch)]
    if index >= len(PITCH_SLACK) or not steep:
        return empty, 0
    slack = PITCH_SLACK[index]
    counter = [0]
    lo, hi = sc.lower_array, sc.upper_array
    X = []
    for r in steep:
        S = shorten(problem, r, counter=counter)
        D = np.diff(S, axis=0)
        k = int(
            np.sum(np.abs(D[:, 2]) > math.tan(slack * sc.max_pitch) * np.hypot(D[:, 0], D[:, 1]))
        )
        if k == 0:
            continue
        for senses in _sense_sets(k):
            W = switchback_waypoints(
                S, problem.n_waypoints, sc.max_pitch, sc.max_turn, slack, senses
            )
            if W is not None:
                X.append(problem.encode(np.clip(W, lo, hi)))
    work = segment_check_evals(problem, counter[0])
    if not X:
        return empty, work
    X = np.clip(np.array(X).reshape(len(X), problem.n_var), problem.xl, problem.xu)
    t = problem.terms(X)
    work += len(X)
    F = problem.fitness(X)
    order = np.argsort(deb_rank(F, np.where(t["feasible"], 0.0, t["V"])), kind="stable")
    chosen: list[np.ndarray] = []
    for i in order:
        if all(np.max(np.abs(X[i] - c)) > 1e-9 for c in chosen):
            chosen.append(X[i])
            if len(chosen) == STARTS:
                break
    return np.array(chosen), work
