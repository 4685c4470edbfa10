"""Closed-loop verification of a planned path: :func:`simulate` (§9, §11)."""

from __future__ import annotations

import math
import time
from dataclasses import replace

import numpy as np

from auvopt.errors import InputError
from auvopt.guidance.lookahead import segment_angles
from auvopt.planning.broadphase import BROADPHASE_FROM, build_grid
from auvopt.planning.distance import box_signed_distance, sphere_signed_distance
from auvopt.sim.integrator import N_Z, OUTPUT_NAMES, closed_loop
from auvopt.sim.margins import margin_checks, obstacle_distances
from auvopt.sim.noise import SensorNoise, SensorNoiseError, noise_generator
from auvopt.sim.report import TrackingReport
from auvopt.sim.settings import SettingsError, TrackingSettings
from auvopt.sim.vehicle_settings import settings_for_vehicle
from auvopt.sim.verify import Verifier
from auvopt.vehicle.model import N_STATES

__all__ = [
    "WaypointsError",
    "check_noise",
    "check_waypoints",
    "resolve_scenario",
    "resolve_current",
    "split_current",
    "initial_state",
    "obstacle_clearance",
    "polyline_offsets",
    "simulate",
]

SCHEDULE_STEPS = 20
"""Steps between updates of the surge set point when ``simulate`` flies a speed schedule
(1 s at the default ``dt`` of 0.05 s: short against a trajectory's intervals)."""
_SEGMENT_ROW = OUTPUT_NAMES.index("segment")

MAX_LINEAR_SPEED = 50.0
"""A state with |u|, |v| or |w| above this (m/s) counts as diverged."""
MAX_ANGULAR_RATE = 20.0
"""A state with |q| or |r| above this (rad/s) counts as diverged."""
MAX_PITCH = math.radians(85.0)
"""A state with |θ| above this (rad) counts as diverged (ψ̇ = r / cos θ is singular at 90°)."""


class WaypointsError(InputError):
    """The waypoints (or the initial state) given to :func:`simulate` are invalid."""


def check_waypoints(waypoints) -> np.ndarray:
    """The waypoints as a float ``(N, 3)`` array (NED, m) without repeated points, else
    :class:`WaypointsError` naming the problem (shared by the single and batched flights)."""
    try:
        W = np.array(waypoints, dtype=float)
    except (TypeError, ValueError) as exc:
        raise WaypointsError(f"waypoints must be an (N, 3) array of numbers ({exc})") from None
    if W.ndim != 2 or W.shape[1] != 3:
        raise WaypointsError(f"waypoints must have shape (N, 3), got {W.shape}")
    if not np.all(np.isfinite(W)):
        bad = int(np.flatnonzero(~np.all(np.isfinite(W), axis=1))[0])
        raise WaypointsError(f"waypoint {bad} = {W[bad].tolist()} is not finite")
    keep = np.concatenate([[True], np.linalg.norm(np.diff(W, axis=0), axis=1) > 1e-9])
    W = W[keep]
    if W.shape[0] < 2:
        raise WaypointsError(
            f"need at least two distinct waypoints (start and goal), got {W.shape[0]}"
        )
    return W


def _check_x0(x0) -> np.ndarray:
    try:
        x = np.array(x0, dtype=float).reshape(-1)
    except (TypeError, ValueError) as exc:
        raise WaypointsError(f"x0 must be 10 numbers ({exc})") from None
    if x.shape != (N_STATES,) or not np.all(np.isfinite(x)):
        raise WaypointsError(f"x0 must be 10 finite numbers, got {x.tolist()}")
    return x


def initial_state(waypoints: np.ndarray) -> np.ndarray:
    """§6 initial state: at the start, pointing at the first waypoint, at rest."""
    W = np.asarray(waypoints, dtype=float)
    alpha, beta = segment_angles(W[0], W[1])
    x0 = np.zeros(N_STATES)
    x0[0:3] = W[0]
    x0[3], x0[4] = beta, alpha
    return x0


def polyline_offsets(points: np.ndarray, waypoints: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Horizontal and vertical offset (m) of each point from its nearest polyline point.

    ``points`` ``(N, 3)``; the nearest point is the 3D-closest point on any segment; the offset
    ``p − nearest`` is split into ``hypot(dx, dy)`` and ``|dz|``.
    """
    P = np.asarray(points, dtype=float)[:, None, :]
    A = waypoints[:-1][None]
    D = np.diff(waypoints, axis=0)[None]
    dd = np.sum(D * D, axis=-1)
    s = np.clip(np.sum((P - A) * D, axis=-1) / dd, 0.0, 1.0)
    off = P - (A + s[..., None] * D)
    best = np.argmin(np.sum(off * off, axis=-1), axis=1)
    o = off[np.arange(off.shape[0]), best]
    return np.hypot(o[:, 0], o[:, 1]), np.abs(o[:, 2])


def obstacle_clearance(points: np.ndarray, scenario) -> float:
    """Smallest signed distance (m) of ``points`` ``(N, 3)`` to the non-inflated obstacles.

    Sphere: ``‖p − c‖ − r``; box: the exact signed distance of an axis-aligned box (negative
    inside).  ``inf`` without obstacles.  From ``BROADPHASE_FROM`` obstacles on, the same
    formulas on the candidates of a grid (:mod:`auvopt.planning.broadphase`).
    """
    P = np.asarray(points, dtype=float)
    if scenario.n_obstacles >= BROADPHASE_FROM:
        # broad phase: O(obstacles) memory, no array of size points x obstacles
        grid = build_grid(*scenario.sphere_arrays(inflated=False), *scenario.box_arrays(False))
        return grid.min_signed_distance(P)
    best = math.inf
    centres, radii = scenario.sphere_arrays(inflated=False)
    if len(radii):
        best = min(best, float(sphere_signed_distance(P, centres, radii).min()))
    lo, hi = scenario.box_arrays(inflated=False)
    if len(lo):
        best = min(best, float(box_signed_distance(P, lo, hi).min()))
    return best


def _first_bad(Z: np.ndarray, start: np.ndarray, reach: float) -> int | None:
    """Index of the first non-finite or absurd state column of ``Z`` (12 × n), or None."""
    X = Z[:N_STATES]
    bad = ~np.all(np.isfinite(X), axis=0)
    with np.errstate(invalid="ignore"):
        bad |= np.any(np.abs(X[5:8]) > MAX_LINEAR_SPEED, axis=0)
        bad |= np.any(np.abs(X[8:10]) > MAX_ANGULAR_RATE, axis=0)
        bad |= np.abs(X[3]) > MAX_PITCH
        bad |= np.linalg.norm(X[0:3] - start[:, None], axis=0) > reach
    idx = np.flatnonzero(bad)
    return int(idx[0]) if idx.size else None


def resolve_scenario(scenario):
    """A scenario from a name or path (loaded), or the given ``Scenario`` / None unchanged."""
    if scenario is None or not isinstance(scenario, (str, bytes)) and hasattr(scenario, "lower"):
        return scenario
    from auvopt.planning.scenario import load_scenario

    return load_scenario(scenario)


def simulate(
    waypoints,
    scenario=None,
    settings=None,
    *,
    x0=None,
    current=None,
    plant=None,
    sensor_noise=None,
    noise_seed=0,
    start_time=0.0,
    speed_schedule=None,
    reference=None,
    **overrides,
) -> TrackingReport:
    """Fly the planned polyline in closed loop and report whether it is verified (§9).

    Parameters
    ----------
    waypoints : array_like, shape (N, 3)
        The planned path, start and goal included (m, NED, z down).  Consecutive duplicate
        points are merged.  At least two distinct finite points.
    scenario : Scenario or str, optional
        When given (or its name/path), the clearance to its non-inflated obstacles and the
        containment in its space are checked.
    settings : TrackingSettings, optional
        Defaults to ``TrackingSettings()`` flying the scenario's ``[vehicle]``
        (:func:`~auvopt.sim.vehicle_settings.settings_for_vehicle`).
    x0 : array_like, shape (10,), optional
        Initial state ``[x, y, z, θ, ψ, u, v, w, q, r]``; default :func:`initial_state` (§6).
    current : CurrentField or [u_N, u_E, u_D], optional
        The ocean current (m/s, NED); default the scenario's ``[current]`` (still water without
        one).  With a current, ``ν`` in the states is the velocity through the water
        (:mod:`auvopt.vehicle.current`).
    plant : AUVParams, optional
        The simulated vehicle when it differs from the controller's model ``settings.vehicle``
        (model mismatch); its parameters are run-time inputs of the generated loop.
    sensor_noise : SensorNoise, optional
        Gaussian noise on the navigation solution that guidance and controller see
        (:mod:`auvopt.sim.noise`); default none.  All deviations zero is no noise.
    noise_seed : int, SeedSequence or Generator
        The seed of the noise (``numpy.random.default_rng(noise_seed)``), default 0.
    start_time : float
        The departure time (s since the mission's start) at which a time-varying current is
        first sampled (the report's times stay relative to the departure); default 0.
    speed_schedule : array_like, shape (N - 1,), optional
        A surge set point ``u_d`` (m/s) per segment of ``waypoints`` (a time- or energy-optimal
        trajectory's speed through the water per interval), replacing ``settings.u_d``: the
        loop runs in pieces of :data:`SCHEDULE_STEPS` steps and each piece flies the set point
        of the segment the guidance is on.  ``t_max`` is taken at the slowest set point.
    reference : (array_like (N,), array_like (N - 1, 3)), optional
        With ``guidance="trajectory"`` (:mod:`auvopt.guidance.trajectory`; required there):
        the planned time of every waypoint (s since the mission's start, increasing, the first
        ``start_time``) and the planned water velocity of every interval (m/s, NED): the
        waypoints are then a trajectory's nodes, flown in time at the speeds the law sets
        (``speed_schedule`` is not used).  ``t_max`` is at least ``t_max_factor`` times the
        planned duration.
    **overrides
        Fields of :class:`TrackingSettings` to replace (an unknown name raises
        :class:`~auvopt.sim.settings.SettingsError`).

    The vehicle starts at rest at ``waypoints[0]`` pointing at ``waypoints[1]`` and runs until it
    is within ``R_acc`` of the goal on the last segment or until ``t_max = t_max_factor · L / u_d``.
    A non-finite or absurd state stops the run as diverged (not verified).  "Verified" is the rule
    of :mod:`auvopt.sim.verify`: arrival on the true position, no contact between samples or on
    the final approach to the goal, margins kept.
    """
    scenario = resolve_scenario(scenario)
    if settings is None:
        settings = settings_for_vehicle(getattr(scenario, "vehicle", None))
    if not isinstance(settings, TrackingSettings):
        raise SettingsError(f"settings must be a TrackingSettings, got {type(settings).__name__}")
    settings = settings.with_overrides(**overrides)
    W = check_waypoints(waypoints)
    schedule = _check_schedule(speed_schedule, W)
    if schedule is not None:
        settings = settings.with_overrides(
            u_d=float(schedule[0]), chunk=min(settings.chunk, SCHEDULE_STEPS)
        )

    timed = settings.guidance == "trajectory"
    if timed:
        reference = _check_reference(reference, W, start_time)
        schedule = None
    elif reference is not None:
        raise WaypointsError("reference: only with guidance='trajectory'")
    field = resolve_current(current, scenario)
    built, offset = split_current(field)
    noise = check_noise(sensor_noise)
    rng = None if noise is None else noise_generator(noise_seed)
    loop = closed_loop(
        settings.vehicle,
        W.shape[0],
        settings.chunk,
        settings.backend,
        current=built,
        guidance=settings.guidance,
        runtime_plant=plant is not None,
        sensor_noise=noise is not None,
    )
    p = loop.parameter_vector(settings, W, current_offset=offset, plant=plant, reference=reference)
    length = float(np.linalg.norm(np.diff(W, axis=0), axis=1).sum())
    u_slow = settings.u_d if schedule is None else float(schedule.min())
    t_max = settings.t_max_factor * length / u_slow
    if timed:
        t_max = max(t_max, settings.t_max_factor * float(reference[0][-1] - start_time))
    n_max = math.ceil(t_max / settings.dt - 1e-9)
    reach = 10.0 * length + 1000.0

    if not (isinstance(start_time, (int, float)) and math.isfinite(start_time)):
        raise WaypointsError(f"start_time = {start_time!r}: must be a finite number (s)")
    z = np.zeros(N_Z)
    z[:N_STATES] = initial_state(W) if x0 is None else _check_x0(x0)
    if timed and x0 is None:  # pointing along the planned water velocity, not the first chord
        w0 = reference[1][0]
        z[3], z[4] = math.atan2(-w0[2], math.hypot(w0[0], w0[1])), math.atan2(w0[1], w0[0])
    z[N_STATES + 2] = float(start_time)  # the loop's clock: the current's time
    Zs, Os = [z[:, None]], []
    n_done = 0
    end = None
    diverged = False
    tic = time.perf_counter()
    runner = loop.runner(p)
    while n_done < n_max:
        if schedule is not None:  # the set point of the segment the guidance is on
            seg = 0 if not Os else int(round(Os[-1][_SEGMENT_ROW, -1]))
            runner.set_surge_setpoint(float(schedule[min(max(seg, 0), len(schedule) - 1)]))
        Zc, Oc = runner.run(z, None if noise is None else noise.draw(rng, loop.chunk))
        Zc, Oc = Zc.copy(), Oc.copy()
        Zs.append(Zc)
        Os.append(Oc)
        bad = _first_bad(Zc, W[0], reach)
        hit = np.flatnonzero(Oc[-1] > 0.5)  # the goal flag, last output row
        if hit.size and (bad is None or hit[0] <= bad):
            end = n_done + int(hit[0])
            break
        if bad is not None:
            end, diverged = n_done + bad, True
            break
        n_done += loop.chunk
        z = Zc[:, -1]
    Z = np.hstack(Zs)
    O = np.hstack(Os)
    reached = end is not None and not diverged
    if end is None:
        end = n_max
    Z = Z[:, : end + 1]
    if O.shape[1] < Z.shape[1]:
        last = (Z[:, -1], p) if noise is None else (Z[:, -1], p, np.zeros(N_STATES))
        O = np.hstack([O, loop.step(*last)[1].full()])
    O = O[:, : Z.shape[1]]
    wall = time.perf_counter() - tic

    report = _make_report(W, Z, O, settings, scenario, reached, diverged, t_max, length, loop, wall)
    if field is not None:
        report = replace(report, current=field.describe())
    if noise is not None:
        seed = noise_seed if isinstance(noise_seed, (int, np.integer)) else repr(noise_seed)
        report = replace(report, sensor_noise={**noise.to_dict(), "seed": seed})
    return report


def _check_schedule(speed_schedule, W) -> np.ndarray | None:
    """The per-segment surge set points (m/s) of ``simulate``, checked against ``W``."""
    if speed_schedule is None:
        return None
    try:
        u = np.asarray(speed_schedule, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise WaypointsError(f"speed_schedule = {speed_schedule!r}: must be numbers") from None
    if u.shape != (W.shape[0] - 1,) or not np.all(np.isfinite(u)) or not np.all(u > 0):
        raise WaypointsError(
            f"speed_schedule: {u.size} values for {W.shape[0] - 1} segments; need one finite "
            "speed > 0 (m/s) per segment"
        )
    return u


def _check_reference(reference, W, start_time):
    """``(t (N,), w (N - 1, 3))`` of ``simulate``'s ``reference``, checked against ``W``."""
    if reference is None:
        raise WaypointsError(
            "guidance='trajectory' needs reference=(times, water velocities) of the trajectory"
        )
    try:
        t, w = reference
        t = np.asarray(t, dtype=float).reshape(-1)
        w = np.asarray(w, dtype=float)
    except (TypeError, ValueError):
        raise WaypointsError("reference: expected (times, water velocities) of numbers") from None
    n = W.shape[0]
    if t.shape != (n,) or w.shape != (n - 1, 3):
        raise WaypointsError(
            f"reference: {t.size} times and {w.shape} water velocities for {n} waypoints (after "
            "merging duplicates); need one time per waypoint and one [N, E, D] per interval"
        )
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(w)) and np.all(np.diff(t) > 0)):
        raise WaypointsError("reference: times must increase and every value be finite")
    if not np.all(np.linalg.norm(w, axis=1) > 0):
        raise WaypointsError("reference: every interval's water velocity must be non-zero")
    if abs(t[0] - float(start_time)) > 1e-6 * max(1.0, abs(t[0])):
        raise WaypointsError(f"reference: first time {t[0]:g} s is not start_time {start_time:g} s")
    return t, w


def check_noise(sensor_noise) -> SensorNoise | None:
    """The :class:`SensorNoise` to fly with, None when off (absent or all deviations zero)."""
    if sensor_noise is None:
        return None
    if not isinstance(sensor_noise, SensorNoise):
        raise SensorNoiseError(
            f"sensor_noise = {sensor_noise!r}: must be a SensorNoise (auvopt.sim.noise)"
        )
    return sensor_noise if sensor_noise.enabled else None


def split_current(field):
    """``(field built into the loop, uniform run-time offset)``: a uniform current is a run-time
    parameter (one compiled loop serves every uniform current), a gridded one is built in."""
    if field is not None and field.kind == "uniform":
        return None, np.asarray(field.values, dtype=float)
    return field, np.zeros(3)


def resolve_current(current, scenario):
    """The :class:`CurrentField` of ``current`` (a field or 3 numbers), else the scenario's."""
    from auvopt.planning.current import CurrentField

    if current is None:
        return getattr(scenario, "current", None)
    if isinstance(current, CurrentField):
        return current
    try:
        return CurrentField.uniform(list(np.asarray(current, dtype=float).reshape(-1)))
    except (TypeError, ValueError) as exc:
        raise WaypointsError(f"current = {current!r}: {exc}") from None


def _readonly(a: np.ndarray) -> np.ndarray:
    a = np.ascontiguousarray(a)
    a.setflags(write=False)
    return a


def _rms(a: np.ndarray) -> float:
    return float(np.sqrt(np.mean(a * a))) if a.size else 0.0


def _make_report(W, Z, O, settings, scenario, reached, diverged, t_max, length, loop, wall):
    n = Z.shape[1]
    t = np.arange(n) * settings.dt
    X = Z[:N_STATES].T
    taus = O[0:3].T
    taus_raw = O[3:6].T
    cross, vert = polyline_offsets(X[:, 0:3], W)
    tau_max = np.array(settings.tau_max)
    effort = float(np.trapezoid(np.sum((taus / tau_max) ** 2, axis=1), t)) if n > 1 else 0.0
    if scenario is not None:
        # the per-sample distances once, for the clearance (their least value, the same as
        # obstacle_clearance's) and for the margin checks
        distances = obstacle_distances(X[:, 0:3], scenario)
        clearance = float(distances.min(initial=math.inf))
        lo, hi = np.array(scenario.lower), np.array(scenario.upper)
        inside = bool(np.all((X[:, 0:3] >= lo) & (X[:, 0:3] <= hi)))
        name = scenario.name
        checks = margin_checks(X[:, 0:3], settings.dt, scenario, clearance, distances)
    else:
        clearance, inside, name, checks = math.inf, True, None, {}
    lost = [c for c in checks.values() if not c.kept(settings.margin_keep)]
    verdict = Verifier(W, scenario, settings).check(
        X[:, 0:3], reached, diverged, clearance, inside, not lost
    )
    reached, verified = verdict.reached_goal, verdict.verified
    if diverged:
        status = f"diverged at t = {t[-1] + settings.dt:.2f} s (non-finite or absurd state)"
    elif reached:
        status = f"goal reached at t = {t[-1]:.2f} s"
    elif verdict.arrival_error is not None:
        status = f"goal flag at t = {t[-1]:.2f} s on the navigation estimate only"
    else:
        status = f"goal not reached by t_max = {t_max:.2f} s"
    if verdict.arrival_error is not None and not verified:
        reasons = list(verdict.reasons) + [
            f"{c.hazard} clearance {c.clearance:.2f} m < {settings.margin_keep:g} x "
            f"margin {c.margin:g} m"
            for c in lost
            if c.clearance > 0
        ]
        status += "; not verified: " + ", ".join(reasons)
    return TrackingReport(
        t=_readonly(t),
        states=_readonly(X),
        taus=_readonly(taus),
        taus_raw=_readonly(taus_raw),
        psi_d=_readonly(O[6]),
        theta_d=_readonly(O[7]),
        psi=_readonly(X[:, 4]),
        theta=_readonly(X[:, 3]),
        q_d=_readonly(O[8]),
        r_d=_readonly(O[9]),
        velocity_errors=_readonly(O[10:13].T),
        path_errors=_readonly(O[13:16].T),
        segment=_readonly(np.rint(O[16]).astype(int)),
        saturated=_readonly(np.any(np.abs(taus_raw - taus) > 1e-12, axis=1)),
        cross_track=_readonly(cross),
        vertical=_readonly(vert),
        waypoints=_readonly(W),
        cross_track_rms=_rms(cross),
        cross_track_max=float(cross.max()),
        vertical_rms=_rms(vert),
        vertical_max=float(vert.max()),
        control_effort=effort,
        time_to_goal=float(t[-1]) if reached else None,
        reached_goal=bool(reached),
        min_clearance=float(clearance),
        inside_space=inside,
        diverged=bool(diverged),
        verified=verified,
        status=status,
        t_max=float(t_max),
        path_length=length,
        scenario=name,
        settings=settings.to_dict(),
        backend=loop.backend,
        wall_time_s=float(wall),
        swept_inside_length=verdict.swept_inside_length,
        arrival_error=verdict.arrival_error,
        **_margin_fields(checks),
    )


def _margin_fields(checks) -> dict:
    """The TrackingReport margin fields from :func:`~auvopt.sim.margins.margin_checks`."""
    if not checks:
        return {}
    ob, su, sb = checks["obstacles"], checks["surface"], checks["seabed"]
    return {
        "min_depth_clearance": su.clearance,
        "min_seabed_clearance": sb.clearance,
        "obstacle_intrusion": ob.intrusion,
        "obstacle_intrusion_time": ob.intrusion_time,
        "surface_intrusion": su.intrusion,
        "surface_intrusion_time": su.intrusion_time,
        "seabed_intrusion": sb.intrusion,
        "seabed_intrusion_time": sb.intrusion_time,
        "margins": {k: c.to_dict() for k, c in checks.items()},
    }
