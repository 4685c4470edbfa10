"""Time- and energy-optimal planning in a moving ocean: the lattice, the Zermelo polish, the plan.

:func:`flow_plan` is the flow stage of the default planner for ``objective="time"`` and
``"energy"``:

1. the flow-aware global stage (:func:`~auvopt.planning.flow_lattice.lattice_path`: the
   time-dependent shortest lattice route, tried at every departure of the window) gives one
   seed, the caller's global stage (the swarm's best path) others, the straight line from the
   start to the goal the last (where the lattice and the swarm both mislead the polish);
2. every seed is polished into a trajectory by :func:`~auvopt.planning.zermelo.zermelo_polish`
   (the departure floating in the window, if one is given);
3. each trajectory is verified independently: its controls integrated by an adaptive
   Runge-Kutta method end within ``arrival_tol`` of the goal, its dense polyline is
   collision-free (:meth:`AUVPathProblem.segment_inside_length`), inside the space, deep enough
   and above the seabed + ``min_altitude``;
4. the best verified trajectory (least time, or least energy) is the plan; its waypoints are
   the trajectory resampled at equal arc length into the scenario's waypoint count, or, where
   those chords cut an obstacle's margin (few waypoints around an obstacle), the trajectory's
   nodes pulled taut (:func:`taut_waypoints`).

A verified trajectory is feasible even where the current is faster than the vehicle: it is the
integrated motion, not a leg-following model, that reaches the goal.  IPOPT's own verdict is
not required: in a gridded (piecewise-linear) current its iterates may cycle around the optimum
within a fraction of a per cent of time without meeting its tolerance; the last iterate is
judged by the checks above like any other.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from auvopt.planning.flow_lattice import LatticeSettings, lattice_path
from auvopt.planning.zermelo import Trajectory, ZermeloSettings, resample, zermelo_polish

__all__ = ["FlowPlan", "flow_plan", "taut_waypoints", "verify_trajectory"]

_DEPARTURES = 9
"""Departures tried by the lattice across a departure window (evenly spaced, ends included)."""


@dataclass(frozen=True)
class FlowPlan:
    """The outcome of :func:`flow_plan`."""

    trajectory: Trajectory
    waypoints: np.ndarray
    """The trajectory's waypoints (start and goal included), ``(m, 3)``: resampled at equal
    arc length, or pulled taut (module docstring, step 4)."""
    feasible: bool
    """The trajectory passed :func:`verify_trajectory`."""
    seed: str
    """Which seed the trajectory was polished from (``"lattice"`` or a caller's name)."""
    candidates: dict
    """Per seed: ``{"time": s, "energy": J, "feasible": bool}`` of its trajectory."""
    resampled: bool = True
    """``waypoints`` are the trajectory resampled (False: a caller's replacement)."""


def verify_trajectory(problem, traj: Trajectory, arrival_tol: float) -> bool:
    """The independent checks of a trajectory (module docstring, step 3)."""
    sc = problem.scenario
    P = traj.p
    if not traj.arrival_error <= arrival_tol:
        return False
    lo, hi = sc.lower_array.copy(), sc.upper_array.copy()
    lo[2] = max(lo[2], sc.min_depth)
    inner = P[1:-1]
    if np.any(inner < lo - 1e-6) or np.any(inner > hi + 1e-6):
        return False
    if np.any(problem.segment_inside_length(P[:-1], P[1:]) > 0.0):
        return False
    if sc.seabed is not None:
        bed = sc.seabed.depth_at(inner[:, 0], inner[:, 1])
        if np.any(inner[:, 2] > bed - sc.min_altitude + 1e-6):
            return False
    return True


def taut_waypoints(problem, P: np.ndarray, m: int) -> np.ndarray | None:
    """``m`` waypoints on the dense path ``P`` whose legs are collision-free, or None.

    From the start, each waypoint is the farthest node of ``P`` that the previous one sees
    along a collision-free chord (:meth:`AUVPathProblem.segment_inside_length`); if that takes
    fewer than ``m`` points, the longest legs are split at their midpoints (on the chord, so
    still clear); if more, None."""
    idx = [0]
    while idx[-1] < len(P) - 1:
        i = idx[-1]
        rest = P[i + 1 :]
        clear = problem.segment_inside_length(np.repeat(P[i : i + 1], len(rest), 0), rest) == 0
        if not clear[0]:
            return None
        idx.append(i + 1 + int(np.flatnonzero(clear)[-1]))
        if len(idx) > m:
            return None
    W = list(P[idx])
    while len(W) < m:
        legs = np.linalg.norm(np.diff(W, axis=0), axis=1)
        k = int(np.argmax(legs))
        W.insert(k + 1, 0.5 * (W[k] + W[k + 1]))
    return np.array(W)


def flow_plan(
    problem,
    seeds: dict | None = None,
    *,
    objective: str = "time",
    speed: float | None = None,
    energy=None,
    depart: float = 0.0,
    depart_window: tuple[float, float] | None = None,
    lattice: LatticeSettings | None = None,
    settings: ZermeloSettings | None = None,
    arrival_tol: float | None = None,
    own_seeds: bool = True,
) -> FlowPlan:
    """The best verified trajectory from the lattice's route and ``seeds`` (module docstring).

    ``problem`` an :class:`~auvopt.planning.problem.AUVPathProblem` (its scenario, waypoint count
    and collision checks); ``speed`` (m/s) through the water, default ``problem.speed`` (the
    scenario's vehicle's); ``seeds`` ``{name: (k, 3) waypoints}`` from another global stage;
    ``energy`` an :class:`~auvopt.vehicle.energy.EnergyParams` (default the scenario's vehicle's);
    ``depart`` (s) the departure, or ``depart_window = (t_lo, t_hi)`` (s) to choose it;
    ``arrival_tol`` (m; default ``1e-3`` of the start-goal distance, at least 0.01 m: the
    NLP's B-spline current differs from the multi-linear field between grid nodes).
    ``own_seeds=False``: only ``seeds`` are polished (no lattice route, no straight line: a
    caller that has polished those already).
    """
    if depart_window is not None:
        lo, hi = (float(v) for v in depart_window)
        if not (math.isfinite(lo) and math.isfinite(hi) and 0 <= lo <= hi):
            raise ValueError(f"depart_window = {depart_window!r}: need 0 <= T0 <= T1 (s)")
        departures = np.linspace(lo, hi, _DEPARTURES)
    else:
        departures = (float(depart),)
    if speed is None:
        speed = problem.speed
    if arrival_tol is None:
        arrival_tol = max(1e-3 * problem.L_SE, 0.01)
    if own_seeds:
        route = lattice_path(problem, speed=speed, departures=departures, settings=lattice)
        all_seeds = {"lattice": route.waypoints} if math.isfinite(route.time) else {}
        all_seeds.update(seeds or {})
        all_seeds.setdefault("straight", np.array([problem.scenario.start, problem.scenario.goal]))
        lattice_departure = route.departure
    else:
        if not seeds:
            raise ValueError("flow_plan(own_seeds=False) needs seeds")
        all_seeds = dict(seeds)
        lattice_departure = departures[0]
    m = problem.n_waypoints + 2
    best, candidates = None, {}
    for name, W0 in all_seeds.items():
        traj = zermelo_polish(
            problem.scenario,
            np.asarray(W0, dtype=float),
            objective=objective,
            speed=speed,
            energy=energy,
            depart=lattice_departure if depart_window is not None else float(depart),
            depart_window=depart_window,
            settings=settings,
        )
        ok = verify_trajectory(problem, traj, arrival_tol)
        cost = traj.energy if objective == "energy" else traj.duration
        candidates[name] = {"time": traj.duration, "energy": traj.energy, "feasible": ok}
        key = (not ok, cost)
        if best is None or key < best[0]:
            best = (key, name, traj, ok)
    _, name, traj, ok = best
    W = resample(traj.p, m)
    if np.any(problem.segment_inside_length(W[:-1], W[1:]) > 0):
        taut = taut_waypoints(problem, traj.p, m)
        W = W if taut is None else taut
    return FlowPlan(traj, W, ok, name, candidates)
