"""Many closed-loop flights of one path at once: a CasADi ``map`` over samples.

Each sample has its own initial state, its own simulated vehicle (the *plant* parameters,
:data:`~auvopt.sim.integrator.PLANT_PARAMETERS`, while the controller keeps the nominal model of
``settings.vehicle``: model mismatch) and its own uniform current offset added to the field.
The closed loop is the one of :func:`auvopt.simulate` built with ``runtime_plant=True``; its
state-only horizon (the per-step outputs dropped, so one controller evaluation per step less)
is compiled once and called through ``Function.map(n, "serial")`` on all samples together.

The end of each flight and its verification follow :func:`auvopt.simulate` exactly (goal flag,
divergence test, clearance to the non-inflated obstacles, containment in the space); a test
checks the rows against one-by-one ``simulate`` calls.
"""

from __future__ import annotations

import math
import threading
from dataclasses import dataclass

import casadi as ca
import numpy as np

from auvopt.sim.integrator import DONE, N_Z, _compile, closed_loop
from auvopt.sim.margins import margins_kept
from auvopt.sim.metrics import flight_metrics
from auvopt.sim.settings import TrackingSettings
from auvopt.sim.simulate import (
    MAX_ANGULAR_RATE,
    MAX_LINEAR_SPEED,
    MAX_PITCH,
    _check_waypoints,
    _first_bad,
    resolve_current,
    split_current,
)
from auvopt.vehicle.model import N_STATES

__all__ = ["BatchKernel", "BatchResult", "prepare_batch", "simulate_batch"]

_lock = threading.Lock()
_lean: dict[int, tuple] = {}
_maps: dict[tuple, ca.Function] = {}


@dataclass(frozen=True)
class BatchResult:
    """Per-sample outcome of :func:`simulate_batch` (arrays of length ``n``)."""

    verified: np.ndarray
    reached_goal: np.ndarray
    diverged: np.ndarray
    collision: np.ndarray
    """The trajectory touched a non-inflated obstacle (min clearance <= 0)."""
    inside_space: np.ndarray
    min_clearance: np.ndarray
    cross_track_rms: np.ndarray
    cross_track_max: np.ndarray
    vertical_max: np.ndarray
    time_to_goal: np.ndarray
    """Arrival time (s); NaN when the goal was not reached."""
    paths: list[np.ndarray]
    """Flown positions ``(m_i, 3)`` of each sample, every ``stride``-th step (and the last)."""


def _lean_horizon(loop) -> ca.Function:
    """``(z0[15], p) -> Z[15 × chunk]`` without the per-step outputs, compiled if possible."""
    key = id(loop.step)
    with _lock:
        hit = _lean.get(key)
        if hit is not None:
            return hit[1]
        z = ca.SX.sym("z", N_Z)
        p = ca.SX.sym("p", loop.step.size1_in(1))
        step = ca.Function("auv_zstep", [z, p], [loop.step(z, p)[0]], ["z", "p"], ["z_next"])
        z0 = ca.MX.sym("z0", N_Z)
        pm = ca.MX.sym("p", step.size1_in(1))
        Z = step.mapaccum("auv_zsteps", loop.chunk)(z0, ca.repmat(pm, 1, loop.chunk))
        horizon = ca.Function("auv_zhorizon", [z0, pm], [Z], ["z0", "p"], ["Z"])
        if loop.backend == "compiled":
            compiled = _compile(horizon)
            if compiled is not None:
                horizon = compiled
        _lean[key] = (loop, horizon)  # keep loop alive so id() stays unique
        return horizon


def _loop_for(W, settings, field):
    return closed_loop(
        settings.vehicle,
        W.shape[0],
        settings.chunk,
        settings.backend,
        current=field,
        guidance=settings.guidance,
        runtime_plant=True,
    )


@dataclass(frozen=True)
class BatchKernel:
    """What a worker needs to fly a batch without building any CasADi graph: the compiled
    state-only horizon (picklable), its chunk, a cache key and the per-sample parameters."""

    horizon: ca.Function
    chunk: int
    key: int
    parameters: np.ndarray
    """``(n, n_p)`` run-time parameter vectors, one row per sample."""


def prepare_batch(
    waypoints, scenario, settings: TrackingSettings, plants, current_offsets, current=None
) -> BatchKernel:
    """Build (compile, or load from the disk cache) the batched loop and the parameters."""
    W = _check_waypoints(waypoints)
    field, base = split_current(resolve_current(current, scenario))
    offsets = np.asarray(current_offsets, dtype=float).reshape(-1, 3) + base
    loop = _loop_for(W, settings, field)
    P = np.ascontiguousarray(
        [
            loop.parameter_vector(settings, W, current_offset=offsets[i], plant=plants[i])
            for i in range(len(plants))
        ]
    ).reshape(len(plants), -1)
    key = hash((settings.vehicle, loop.capacity, loop.chunk, loop.backend, field, loop.guidance))
    return BatchKernel(_lean_horizon(loop), loop.chunk, key, P)


def simulate_batch(
    waypoints,
    scenario,
    settings: TrackingSettings,
    x0s: np.ndarray,
    plants: list,
    current_offsets: np.ndarray,
    *,
    current=None,
    stride: int = 20,
    kernel: BatchKernel | None = None,
) -> BatchResult:
    """Fly ``waypoints`` once per sample (``len(x0s)`` samples) and verify each flight.

    ``x0s`` ``(n, 10)`` initial states; ``plants`` ``n`` :class:`~auvopt.vehicle.AUVParams` of
    the simulated vehicles; ``current_offsets`` ``(n, 3)`` uniform currents (m/s, NED) added to
    the field (``current`` or the scenario's).  ``stride``: keep every stride-th position.
    ``kernel``: the :func:`prepare_batch` of these inputs, when already made (then ``plants``,
    ``current_offsets`` and ``current`` are not used again).
    """
    W = _check_waypoints(waypoints)
    x0s = np.atleast_2d(np.asarray(x0s, dtype=float))
    n = x0s.shape[0]
    if kernel is None:
        kernel = prepare_batch(W, scenario, settings, plants, current_offsets, current)
    P_all = kernel.parameters
    length = float(np.linalg.norm(np.diff(W, axis=0), axis=1).sum())
    t_max = settings.t_max_factor * length / settings.u_d
    n_max = math.ceil(t_max / settings.dt - 1e-9)
    reach = 10.0 * length + 1000.0
    z0 = np.zeros((n, N_Z))
    z0[:, :N_STATES] = x0s
    history = [[z0[i][None].copy()] for i in range(n)]  # per sample: (steps, N_Z) blocks
    active = np.arange(n)
    z = z0
    steps = 0
    runner = None
    while steps < n_max and active.size:
        if runner is None:
            runner = _MapRunner(kernel, active.size, P_all[active])
        Z = runner.run(z)
        steps += kernel.chunk
        for j, i in enumerate(active):
            history[i].append(Z[j].copy())
        # a cheap test on the chunk's last state decides who goes on; the exact end (first
        # arrival or first bad state) is found afterwards by _evaluate, as in simulate()
        last = Z[:, -1, :]
        with np.errstate(invalid="ignore"):
            going = (last[:, DONE] < 0.5) & np.all(np.isfinite(last[:, :N_STATES]), axis=1)
            going &= np.all(np.abs(last[:, 5:8]) <= MAX_LINEAR_SPEED, axis=1)
            going &= np.all(np.abs(last[:, 8:10]) <= MAX_ANGULAR_RATE, axis=1)
            going &= np.abs(last[:, 3]) <= MAX_PITCH
        still = np.flatnonzero(going)
        # the finished flights leave the map; the others go on (in a smaller one)
        z = Z[still, -1, :]
        if still.size != active.size:
            runner = None
            active = active[still]
    Zs = [np.concatenate(h, axis=0).T for h in history]
    return _evaluate(Zs, W, scenario, settings, n_max, reach, stride)


class _MapRunner:
    """``lean.map(m)`` called through CasADi's buffer interface on ``m`` samples."""

    def __init__(self, kernel, m, P):
        chunk = kernel.chunk
        with _lock:
            fun = _maps.get((kernel.key, m))
            if fun is None:
                fun = _maps[(kernel.key, m)] = kernel.horizon.map(m, "serial")
        # CasADi buffers are column-major: a C-ordered (m, rows) array is the (rows, m) matrix
        self._P = np.ascontiguousarray(P)
        self._z = np.zeros((m, N_Z))
        self._Z = np.zeros((m, chunk, N_Z))
        self._buf, self._trigger = fun.buffer()
        self._buf.set_arg(0, memoryview(self._z))
        self._buf.set_arg(1, memoryview(self._P))
        self._buf.set_res(0, memoryview(self._Z))

    def run(self, z):
        self._z[:] = z
        self._trigger()
        return self._Z


def _evaluate(Zs, W, scenario, settings, n_max, reach, stride) -> BatchResult:
    n = len(Zs)
    cols = ("verified", "reached", "diverged", "inside")
    out = {k: np.zeros(n, dtype=bool) for k in cols}
    num = {k: np.full(n, np.nan) for k in ("clear", "ct_rms", "ct_max", "v_max", "ttg")}
    paths = []
    for i in range(n):
        Zi = Zs[i]
        # as in simulate(): the flag in column c + 1 means arrival at state c, and a bad state
        # in column c + 1 ends the run at state c
        hit = np.flatnonzero(Zi[DONE, 1:] > 0.5)
        bad = _first_bad(Zi[:, 1:], W[0], reach)
        end, diverged = None, False
        if hit.size and (bad is None or hit[0] <= bad):
            end = int(hit[0])
        elif bad is not None:
            end, diverged = bad, True
        reached = end is not None and not diverged
        if end is None:
            end = n_max
        P = Zi[0:3, : end + 1].T
        m = flight_metrics(P, W, scenario)
        clearance, inside = m["min_clearance"], m["inside_space"]
        kept = scenario is None or margins_kept(P, scenario, clearance, settings.margin_keep)
        out["verified"][i] = reached and not diverged and clearance > 0 and inside and kept
        out["reached"][i], out["diverged"][i], out["inside"][i] = reached, diverged, inside
        num["clear"][i] = clearance
        num["ct_rms"][i] = m["cross_track_rms"]
        num["ct_max"][i] = m["cross_track_max"]
        num["v_max"][i] = m["vertical_max"]
        if reached:
            num["ttg"][i] = end * settings.dt
        keep = np.unique(np.r_[np.arange(0, P.shape[0], stride), P.shape[0] - 1])
        paths.append(P[keep].copy())
    return BatchResult(
        verified=out["verified"],
        reached_goal=out["reached"],
        diverged=out["diverged"],
        collision=num["clear"] <= 0,
        inside_space=out["inside"],
        min_clearance=num["clear"],
        cross_track_rms=num["ct_rms"],
        cross_track_max=num["ct_max"],
        vertical_max=num["v_max"],
        time_to_goal=num["ttg"],
        paths=paths,
    )
