"""Zermelo's navigation problem in CasADi: the time- (or energy-) optimal trajectory in a current.

The vehicle moves at the speed ``u`` (m/s) through the water with heading ``ψ`` and pitch ``θ``
(rad, pitch positive nose up, so a positive ``θ`` climbs: ``ż < 0`` in NED) and is carried by the
current ``v_c(p, t)`` (:class:`~auvopt.planning.current.CurrentField`):

    ṗ = w + v_c(p, t),     w = u (cos ψ cos θ, sin ψ cos θ, −sin θ).

The controls are the water velocity ``w`` (m/s) itself, constant on each interval, rather than
the angles: an angle is defined modulo 2π, and the NLP in angles has spurious local optima where
the heading has wound by a turn between neighbouring intervals; ``ψ``, ``θ`` and ``u = |w|`` are
recovered from ``w`` afterwards.

:func:`zermelo_polish` solves, by direct multiple shooting (``n_intervals`` intervals of equal
duration ``T / n``, one RK4 step each, controls constant on an interval; Bock & Plitt 1984),
with IPOPT,

    minimise    T                                  (``objective="time"``)
                ∫ k u³ + P_hotel dt                (``objective="energy"``, ``u`` a control)
    subject to  p(t0) = start, p(t0 + T) = goal,
                the space's bounds, z >= min_depth, the seabed + min_altitude at every node,
                every node and every interval's midpoint outside every inflated sphere,
                both ends of every interval beyond a separating plane of every inflated box,
                |w_z| <= tan θ_max |w_h| (pitch through the water),
                u_min² <= |w|² <= u_max² (energy) or |w|² <= U² (time; the optimum is at U),
                t0 within the departure window (if one is given; else t0 fixed).

The current enters as a CasADi ``interpolant`` of the field's grid (axes on which the field does
not vary are dropped): a cubic B-spline through the grid values for a field on at most two axes
and :data:`BSPLINE_NODES` nodes, else multi-linear, as everywhere else in auvopt.  CasADi fits
the B-spline's coefficients by a global solve that takes seconds to minutes on a 3D or 4D
ocean-model grid; with the linear one IPOPT may cycle around the optimum without meeting its
tolerance (the caller judges the result by the independent checks, not by IPOPT's status).

Where the current is faster than the vehicle nothing is special: the dynamics carry the
vehicle, and a trajectory is feasible whenever the integrated motion reaches the goal (no
leg-following model is involved).

Boxes have corners, so, as in :mod:`auvopt.planning.polish`, each interval is kept beyond the face
of each nearby box that the current trajectory clears best, re-chosen from the solution in each
of ``rounds`` solves.  A sphere's constraint at the nodes and the interval midpoints carries the
chord's sagitta as a slack.  The result is checked independently: the controls are integrated
with an adaptive Runge-Kutta method (scipy's ``DOP853``) through the field's own numpy
interpolation, and the arrival error at the goal is reported (:attr:`Trajectory.arrival_error`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from auvopt.planning.distance import box_face_margins
from auvopt.planning.flow_numba import field_arrays, sample_point
from auvopt.planning.travel_time import travel_times
from auvopt.vehicle.library import cruise_speed, energy_params

__all__ = [
    "OBJECTIVES",
    "Trajectory",
    "ZermeloSettings",
    "current_interpolant",
    "resample",
    "water_velocity",
    "zermelo_polish",
]

OBJECTIVES = ("time", "energy")
BSPLINE_NODES = 50_000
"""A field that varies along at most two axes, with at most this many grid nodes (and >= 4
nodes on each axis), enters the NLP as a cubic B-spline (smooth: IPOPT converges); larger or
3-4 axis grids as the linear interpolant (CasADi's B-spline fit grows too costly there)."""


@dataclass(frozen=True)
class ZermeloSettings:
    """Settings of :func:`zermelo_polish` (module docstring)."""

    n_intervals: int = 64
    """Shooting intervals (each one RK4 step, constant controls)."""
    rounds: int = 2
    """Solves, the box planes re-chosen from the previous solution between them."""
    max_iter: int = 400
    """IPOPT's iteration limit per solve."""
    coarse_max_iter: int = 50
    """IPOPT's iteration limit of the coarse solve (``coarsen``): where it converges it takes
    a few dozen iterations (at most 18 on the flow benchmark's cases); in a gridded current
    that varies on the scale of a coarse interval its iterates cycle to the limit instead,
    and its last iterate only seeds the full count, after the initial path itself."""
    tol: float = 1e-8
    """IPOPT's tolerance."""
    acceptable_tol: float = 1e-3
    """IPOPT's acceptable tolerance: where the linear current's kinks keep the dual
    infeasibility from ``tol``, five iterations within this (with the constraints met to
    1e-3 m and the objective changing by less than 1e-6 relative) end the solve.  The kinks make
    the iterates hop by more than that near the optimum (the moving vortex: 389 iterations at
    1e-6 m / 1e-9, 149 here, the same time to 2e-6 relative); the arrival is then checked by
    the independent integration against its own tolerance."""
    hessian: str = "exact"
    """IPOPT's ``hessian_approximation``: ``"exact"`` (default; CasADi's exact Hessian of the
    Lagrangian) or ``"limited-memory"`` (L-BFGS: cheaper iterations, but in a gyre it wandered
    off to poor trajectories where the exact Hessian converged)."""
    smoothing: float = 1e-4
    """Weight of ``Σ |Δw|² / U²`` (relative to the objective's scale of 1): removes the
    controls' chatter where the optimum is flat, small enough not to move the optimum."""
    coarsen: int = 4
    """A first solve with ``n_intervals // coarsen`` intervals (at least 4) from the initial
    path, its solution the initial guess of the full count (1: none): the few-interval NLP
    moves the route's shape and time from a lattice's or a swarm's path to near the optimum
    where the full one, started far off, may not converge."""
    obstacle_reach: float = 0.25
    """Obstacles farther than this fraction of the path length from the initial trajectory
    are left out of the NLP (the exact check of the result still sees them)."""

    def __post_init__(self):
        for name in ("n_intervals", "rounds", "max_iter", "coarse_max_iter", "coarsen"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise ValueError(f"ZermeloSettings.{name} = {v!r}: must be an integer >= 1")
        if self.hessian not in ("limited-memory", "exact"):
            raise ValueError(f"ZermeloSettings.hessian = {self.hessian!r}: limited-memory or exact")
        for name in ("tol", "acceptable_tol", "smoothing", "obstacle_reach"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise ValueError(f"ZermeloSettings.{name} = {v!r}: must be a number >= 0")


def water_velocity(psi, theta, speed) -> np.ndarray:
    """The water velocity ``w = u (cos ψ cos θ, sin ψ cos θ, −sin θ)`` (m/s, NED) per interval,
    ``(n, 3)``, of headings ``psi``, pitches ``theta`` (rad), speeds ``speed`` (m/s), ``(n,)``."""
    psi, theta, speed = (np.asarray(a, dtype=float).reshape(-1) for a in (psi, theta, speed))
    c = np.cos(theta)
    return speed[:, None] * np.column_stack((c * np.cos(psi), c * np.sin(psi), -np.sin(theta)))


@dataclass(frozen=True)
class Trajectory:
    """A dense trajectory: node times ``t`` ``(n+1,)`` (s since the mission's start), positions
    ``p`` ``(n+1, 3)`` (m, NED), and per interval the heading ``psi``, pitch ``theta`` (rad) and
    speed through the water ``speed`` (m/s), each ``(n,)``."""

    t: np.ndarray
    p: np.ndarray
    psi: np.ndarray
    theta: np.ndarray
    speed: np.ndarray
    energy: float
    """``∫ P(u) dt`` (J) under the energy model of :func:`zermelo_polish`."""
    arrival_error: float
    """Distance (m) between the goal and the end of the controls integrated independently
    (adaptive RK, the field's numpy interpolation)."""
    success: bool
    """IPOPT converged and the constraints hold (to its tolerance)."""

    @property
    def departure(self) -> float:
        return float(self.t[0])

    @property
    def water_velocity(self) -> np.ndarray:
        """The controls as water velocities (m/s, NED), ``(n, 3)`` (:func:`water_velocity`)."""
        return water_velocity(self.psi, self.theta, self.speed)

    @property
    def duration(self) -> float:
        """Travel time ``T`` (s)."""
        return float(self.t[-1] - self.t[0])

    def to_dict(self) -> dict:
        return {
            "t": self.t.tolist(),
            "p": self.p.tolist(),
            "psi": self.psi.tolist(),
            "theta": self.theta.tolist(),
            "speed": self.speed.tolist(),
            "energy": self.energy,
            "arrival_error": self.arrival_error,
            "success": self.success,
        }


def current_interpolant(current, name: str = "v_c", linear: bool = False) -> ca.Function:
    """``(p[3], t) -> v_c[3]`` as a CasADi Function (MX-callable) of a ``CurrentField`` or None.

    Axes on which the field is constant are dropped; the rest are clamped to the grid and
    interpolated by a B-spline or multi-linearly (module docstring); ``linear`` always
    multi-linearly (the interpolation of ``CurrentField.velocity``).  Where both choices give
    the multi-linear interpolant, the same Function is returned for both.
    """
    cache = None if current is None else current.__dict__.setdefault("_casadi_interpolants", {})
    key = (name, linear)
    if cache is not None and key in cache:  # built once per field: the grid is copied in
        return cache[key]
    if linear:
        f = current_interpolant(current, name)
        if f.name() != f"{name}_bspline":
            return f
    method = "linear"
    p = ca.MX.sym("p", 3)
    t = ca.MX.sym("t")
    if current is None:
        v = ca.MX.zeros(3)
    elif current.kind == "uniform":
        v = ca.MX(ca.DM(np.asarray(current.values, dtype=float)))
    else:
        values = np.asarray(current.values)
        keep = [
            i
            for i in range(len(current.names))
            if not np.all(values == np.take(values, [0], axis=i))
        ]
        if not keep:
            v = ca.MX(ca.DM(values.reshape(-1, 3)[0]))
        else:
            index = tuple(slice(None) if i in keep else 0 for i in range(len(current.names)))
            values = values[index]
            axes = [np.asarray(current.axes[i]) for i in keep]
            inputs = {"x": p[0], "y": p[1], "z": p[2], "t": t}
            q = ca.vertcat(
                *(
                    ca.fmin(ca.fmax(inputs[current.names[i]], float(a[0])), float(a[-1]))
                    for i, a in zip(keep, axes, strict=True)
                )
            )
            data = np.moveaxis(values, -1, 0).ravel(order="F")
            small = len(axes) <= 2 and values.size // 3 <= BSPLINE_NODES
            if small and all(a.size >= 4 for a in axes):
                method = "bspline"
            if linear:
                method = "linear"
            lut_name = f"{name}_{current.digest}_{method}"
            if method == "bspline":
                lut = _interpolating_bspline(lut_name, axes, values)
            else:
                lut = ca.interpolant(lut_name, method, axes, data)
            v = lut(q)
    f = ca.Function(f"{name}_{method}", [p, t], [v], ["p", "t"], ["v_c"])
    if cache is not None:
        cache[key] = f
    return f


def _interpolating_bspline(name: str, axes, values) -> ca.Function:
    """The cubic tensor-product B-spline through ``values`` ``(*axis lengths, 3)`` on the grid
    ``axes`` as a CasADi Function of the stacked coordinates.

    The coefficients are solved axis by axis with scipy's ``make_interp_spline`` (not-a-knot
    ends; a tensor-product interpolant separates into one banded solve per axis) and handed to
    ``casadi.Function.bspline``: the spline that ``casadi.interpolant(..., "bspline", ...)``
    fits, to its fitting tolerance (1e-10 relative on a 41 x 31 grid), in milliseconds rather
    than the seconds that CasADi's own global fit takes."""
    from scipy.interpolate import make_interp_spline

    c = np.asarray(values, dtype=float)
    knots = []
    for i, a in enumerate(axes):
        spline = make_interp_spline(a, c, k=3, axis=i)
        c = spline.c
        knots.append(np.asarray(spline.t, dtype=float).tolist())
    return ca.Function.bspline(name, knots, c.ravel(order="C").tolist(), [3] * len(axes), 3)


def _rk4_step(vc: ca.Function) -> ca.Function:
    p, t, h = ca.MX.sym("p", 3), ca.MX.sym("t"), ca.MX.sym("h")
    w = ca.MX.sym("w", 3)  # the water velocity, m/s

    def f(pp, tt):
        return w + vc(pp, tt)

    k1 = f(p, t)
    k2 = f(p + 0.5 * h * k1, t + 0.5 * h)
    k3 = f(p + 0.5 * h * k2, t + 0.5 * h)
    k4 = f(p + h * k3, t + h)
    return ca.Function("rk4", [p, t, w, h], [p + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)])


def resample(points: np.ndarray, n: int) -> np.ndarray:
    """``n`` points at equal arc length along the polyline ``points`` ``(k, 3)`` (ends kept)."""
    P = np.asarray(points, dtype=float)
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(P, axis=0), axis=1))])
    if s[-1] <= 0:
        return np.repeat(P[:1], n, axis=0)
    q = np.linspace(0.0, s[-1], n)
    return np.column_stack([np.interp(q, s, P[:, i]) for i in range(3)])


def _initial_guess(current, W0, n, speed, t0):
    """Nodes at equal *time* along ``W0`` (the leg model's time at the vehicle's time), the
    water-velocity controls that join them, and the route's time ``T0``."""
    fine = resample(W0, 4 * n + 1)
    pieces = np.stack([fine[:-1], fine[1:]], axis=1)
    if current is None or current.is_steady:
        legs, _ = travel_times(pieces, current, speed)
    else:
        legs = np.zeros(4 * n)
        t = float(t0)
        for i in range(4 * n):  # walked in order: the field changes along the route
            dt, _ = travel_times(pieces[i : i + 1], current, speed, t0=t)
            legs[i] = dt[0]
            t += dt[0]
    clock = np.concatenate([[0.0], np.cumsum(legs)])
    T0 = float(clock[-1])
    h = T0 / n
    q = h * np.arange(n + 1)
    P = np.column_stack([np.interp(q, clock, fine[:, i]) for i in range(3)])
    t = t0 + q
    mid = 0.5 * (P[:-1] + P[1:])
    vc = np.zeros_like(mid) if current is None else current.velocity(mid, t[:-1] + 0.5 * h)
    w = np.diff(P, axis=0) / h - vc
    norm = np.linalg.norm(w, axis=1, keepdims=True)
    w = w * np.minimum(1.0, speed / np.maximum(norm, 1e-12))  # within the speed
    return P, w, T0


def _box_planes(P, lo, hi):
    """Per interval and box: the face (normal ``n``, offset ``b``, ``n·p >= b``) that both ends
    of the interval clear best (largest worst-end margin)."""
    A, B = P[:-1], P[1:]  # (n, 3)

    m = np.minimum(box_face_margins(A, lo, hi), box_face_margins(B, lo, hi))  # (n, nb, 6)
    face = np.argmax(m, axis=-1)  # (n, nb)
    axis = face % 3
    sign = np.where(face < 3, -1.0, 1.0)
    normal = np.zeros((*face.shape, 3))
    np.put_along_axis(normal, axis[..., None], sign[..., None], axis=-1)
    lo_b = np.broadcast_to(lo[None], (len(A), *lo.shape))
    hi_b = np.broadcast_to(hi[None], (len(A), *hi.shape))
    bound = np.where(
        face < 3,
        -np.take_along_axis(lo_b, axis[..., None], -1)[..., 0],
        np.take_along_axis(hi_b, axis[..., None], -1)[..., 0],
    )
    return normal, bound


def _near(points, centres, extent, reach):
    """Which obstacles (centres ``(k, 3)``, half-extent ``(k,)``) come within ``reach`` (m)."""
    if len(centres) == 0:
        return np.zeros(0, dtype=bool)
    d = np.min(np.linalg.norm(points[:, None] - centres[None], axis=-1), axis=0)
    return d <= extent + reach


def _integrate_independently(current, traj_t, W, start):
    """The end of the controls integrated by DOP853 through the compiled multi-linear field
    (:mod:`auvopt.planning.flow_numba`, the same interpolation as ``CurrentField.velocity``).
    Tolerances ``rtol`` 1e-8, ``atol`` 1e-6 m: the end moves by about a millimetre against
    tighter ones, well inside the arrival tolerance (>= 0.01 m,
    :func:`~auvopt.planning.flow_plan.flow_plan`)."""
    from scipy.integrate import solve_ivp

    fa = field_arrays(current)
    p = np.asarray(start, dtype=float)
    for k, w in enumerate(W):

        def rhs(t, y, w=w):
            return w + sample_point(fa, y, t)

        sol = solve_ivp(rhs, (traj_t[k], traj_t[k + 1]), p, method="DOP853", rtol=1e-8, atol=1e-6)
        p = sol.y[:, -1]
    return p


def zermelo_polish(
    scenario,
    W0,
    *,
    objective: str = "time",
    speed: float | None = None,
    energy=None,
    depart: float = 0.0,
    depart_window: tuple[float, float] | None = None,
    max_duration: float | None = None,
    settings: ZermeloSettings | None = None,
    arrival_tol: float | None = None,
) -> Trajectory:
    """The time- (or energy-) optimal trajectory from the initial path ``W0`` (module docstring).

    ``W0`` ``(k, 3)`` a path from the scenario's start to its goal (m, NED), e.g. the best path
    of the global stage; ``speed`` ``U`` (m/s) of the time objective (default the scenario's
    vehicle's cruise speed, :func:`~auvopt.vehicle.library.cruise_speed`); ``energy`` an
    :class:`~auvopt.vehicle.energy.EnergyParams` (default the scenario's vehicle's,
    :func:`~auvopt.vehicle.library.energy_params`; with ``"time"`` it only prices the
    result); ``depart`` the departure time (s), or
    ``depart_window = (t_lo, t_hi)`` to let the departure float in the window (from ``depart``).
    ``max_duration`` (s): with ``"energy"``, the least energy that arrives within this time (the
    points of the energy-time trade-off).  The initial guess places the nodes at equal times
    along ``W0`` (its leg-model time).
    """
    if objective not in OBJECTIVES:
        raise ValueError(f"objective = {objective!r}: unknown (known: {', '.join(OBJECTIVES)})")
    if energy is None:
        energy = energy_params(scenario.vehicle)
    settings = settings or ZermeloSettings()
    if speed is None:
        speed = cruise_speed(scenario.vehicle)
    current = scenario.current
    n = settings.n_intervals
    P0, w0, T0 = _initial_guess(current, W0, n, speed, depart)
    lower, upper = scenario.lower_array.copy(), scenario.upper_array.copy()
    lower[2] = max(lower[2], scenario.min_depth)
    length0 = float(np.sum(np.linalg.norm(np.diff(P0, axis=0), axis=1)))
    reach = settings.obstacle_reach * length0
    sc, sr = scenario.sphere_arrays()
    blo, bhi = scenario.box_arrays()
    sphere_on = _near(P0, sc, sr, reach)
    box_on = _near(P0, 0.5 * (blo + bhi), 0.5 * np.linalg.norm(bhi - blo, axis=1), reach)
    nlp = _Nlp(
        scenario=scenario,
        objective=objective,
        speed=speed,
        energy=energy,
        depart_window=depart_window,
        max_duration=max_duration,
        settings=settings,
        lower=lower,
        upper=upper,
        spheres=(sc[sphere_on], sr[sphere_on]),
        boxes=(blo[box_on], bhi[box_on]),
        chord=length0,
        T_ref=T0,
    )
    # coarse first: a few intervals find the route's time and shape, the full count refines it
    n_coarse = max(4, n // settings.coarsen) if settings.coarsen > 1 else n
    sol = None
    coarse_failed = False
    if n_coarse < n:
        Pc, wc, Tc = _initial_guess(current, W0, n_coarse, speed, depart)
        sol = nlp.solve(
            current_interpolant(current),
            n_coarse,
            Pc,
            wc,
            Tc,
            float(depart),
            max_iter=settings.coarse_max_iter,
        )
        coarse_failed = not (sol["finite"] and sol["success"])
        if not sol["finite"]:
            sol = None
    if sol is None:
        guess = (P0, w0, T0, float(depart))
    else:
        guess = _refine(sol, n)
    spline = current_interpolant(current)
    linear = current_interpolant(current, linear=True)
    if arrival_tol is None:
        arrival_tol = max(
            1e-3 * float(np.linalg.norm(scenario.goal_array - scenario.start_array)), 0.01
        )
    best = None

    def keep(sol):  # the best so far: arrives within the tolerance, then the least cost
        nonlocal best
        if not sol["finite"]:
            return False
        tr = _trajectory(scenario, current, energy, n, sol)
        cost = tr.energy if objective == "energy" else tr.duration
        key = (
            not tr.arrival_error <= arrival_tol,
            cost if tr.arrival_error <= arrival_tol else tr.arrival_error,
        )
        if best is None or key < best[0]:
            best = (key, tr, sol)
        return not key[0]

    def project(sol):  # the nearest controls and duration that arrive, in the flown field
        if sol["finite"]:
            keep(nlp.solve(linear, n, sol["P"], sol["w"], sol["T"], sol["t0"], 1e-6, True))

    def refined():  # the full count from the coarse solution
        sol = nlp.solve(spline, n, *guess)
        if not keep(sol) or spline is not linear:
            # where the NLP used the B-spline, its solution projected into the multi-linear
            # field the vehicle flies and the check integrates (the two differ between nodes)
            project(sol)
        return sol

    def from_path():  # the full count in the multi-linear field from the initial path itself
        sol = nlp.solve(linear, n, P0, w0, T0, float(depart))
        if not keep(sol):
            project(sol)
        return sol

    # where IPOPT failed on the coarse NLP, the initial path first; the other where IPOPT
    # fails or nothing arrives
    first, second = (from_path, refined) if coarse_failed else (refined, from_path)
    sol = first()
    if best is None or best[0][0] or not sol["success"]:
        sol = second()
    if best is None:  # non-finite throughout: a trajectory that fails every check
        return _trajectory(scenario, current, energy, n, sol)
    return best[1]


def _refine(sol, n):
    """The solution ``sol`` of fewer intervals as the initial guess of ``n``: nodes at equal
    times interpolated, each interval's control that of the coarse interval it lies in."""
    nc = sol["w"].shape[0]
    s = np.linspace(0.0, 1.0, n + 1)
    sc = np.linspace(0.0, 1.0, nc + 1)
    P = np.column_stack([np.interp(s, sc, sol["P"][:, i]) for i in range(3)])
    k = np.minimum((0.5 * (s[:-1] + s[1:]) * nc).astype(int), nc - 1)
    return P, sol["w"][k], sol["T"], sol["t0"]


def _trajectory(scenario, current, energy, n, sol) -> Trajectory:
    p_val, w_v, T_val, t_val = sol["P"], sol["w"], sol["T"], sol["t0"]
    u_v = np.linalg.norm(w_v, axis=1)
    psi_v = np.arctan2(w_v[:, 1], w_v[:, 0])
    th_v = np.arctan2(-w_v[:, 2], np.hypot(w_v[:, 0], w_v[:, 1]))
    times = t_val + T_val / n * np.arange(n + 1)
    if sol["finite"]:
        end = _integrate_independently(current, times, w_v, scenario.start_array)
    else:  # IPOPT failed on non-finite values: nothing to verify
        end = np.full(3, np.inf)
    e = float(np.sum(T_val / n * energy.power(u_v)))
    return Trajectory(
        t=times,
        p=p_val,
        psi=psi_v,
        theta=th_v,
        speed=u_v,
        energy=e,
        arrival_error=float(np.linalg.norm(end - scenario.goal_array)),
        success=sol["success"],
    )


@dataclass(frozen=True)
class _Nlp:
    """The multiple-shooting NLP of :func:`zermelo_polish` for one scenario; :meth:`solve`
    builds and solves it for an interpolant, an interval count and an initial guess.

    Scaled: positions ``P = start + L X`` (``L`` the initial path's length), the duration
    ``T = T_ref τ``, the controls ``w = U ω``, each constraint divided by its own scale, so
    IPOPT sees unknowns and residuals of order one whatever the scene's size."""

    scenario: object
    objective: str
    speed: float
    energy: object
    depart_window: tuple | None
    max_duration: float | None
    settings: ZermeloSettings
    lower: np.ndarray
    upper: np.ndarray
    spheres: tuple
    boxes: tuple
    chord: float
    T_ref: float

    def solve(
        self, vc, n, P0, w0, T0, t_dep0, mu_init: float = 0.1, project=False, max_iter=None
    ) -> dict:
        scenario, settings, speed, energy = self.scenario, self.settings, self.speed, self.energy
        L = max(self.chord, 1e-3)
        Ts = max(self.T_ref, 1e-6)
        origin = ca.DM(scenario.start_array)
        step = _rk4_step(vc).map(n)
        opti = ca.Opti()
        X = opti.variable(3, n + 1)
        om = opti.variable(3, n)
        tau = opti.variable()
        P = ca.repmat(origin, 1, n + 1) + L * X
        w = speed * om
        T = Ts * tau
        t_dep = opti.variable() if self.depart_window is not None else t_dep0
        om2 = ca.sum1(om * om)
        if self.objective == "energy":
            u_lo, u_hi = energy.speed_min / speed, energy.speed_max / speed
            opti.subject_to(opti.bounded(u_lo**2, om2, u_hi**2))
        else:
            opti.subject_to(om2 <= 1.0)
        # pitch through the water: |w_z| <= tan(theta_max) |w_h|
        tan2 = math.tan(scenario.max_pitch) ** 2
        opti.subject_to(om[2, :] ** 2 <= tan2 * (om[0, :] ** 2 + om[1, :] ** 2))
        h = T / n
        tk = t_dep + h * ca.DM(np.arange(n)).T
        nxt = step(P[:, :-1], tk, w, ca.repmat(h, 1, n))
        opti.subject_to((P[:, 1:] - nxt) / L == 0)
        opti.subject_to(X[:, 0] == 0)
        opti.subject_to(X[:, -1] == (scenario.goal_array - scenario.start_array) / L)
        opti.subject_to(tau >= 1e-3 * T0 / Ts)
        if self.max_duration is not None:
            opti.subject_to(tau <= float(self.max_duration) / Ts)
        if self.depart_window is not None:
            opti.subject_to(opti.bounded(self.depart_window[0], t_dep, self.depart_window[1]))
            opti.set_initial(t_dep, t_dep0)
        start = scenario.start_array
        for i in range(3):
            opti.subject_to(
                opti.bounded(
                    (self.lower[i] - start[i]) / L, X[i, 1:-1], (self.upper[i] - start[i]) / L
                )
            )
        if scenario.seabed is not None:
            bed = ca.interpolant(
                "seabed",
                "linear",
                [np.asarray(scenario.seabed.x), np.asarray(scenario.seabed.y)],
                np.asarray(scenario.seabed.depth).ravel(order="F"),
            )
            xy = ca.vertcat(P[0, 1:-1], P[1, 1:-1])
            depth = ca.reshape(bed(xy), 1, n - 1) - scenario.min_altitude
            opti.subject_to((P[2, 1:-1] - depth) / L <= 0)
        mids = 0.5 * (P[:, :-1] + P[:, 1:])
        chord = self.chord / n
        for c, r in zip(*self.spheres, strict=True):
            slack = chord**2 / (8.0 * r)
            for Q in (P[:, 1:-1], mids):
                d = (Q - ca.DM(c)) / (r + slack)
                opti.subject_to(ca.sum1(d * d) >= 1.0)
        blo, bhi = self.boxes
        n_box = len(blo)
        if n_box:
            normals = opti.parameter(3 * n_box, n)
            bounds = opti.parameter(n_box, n)
            for b in range(n_box):
                N_b = normals[3 * b : 3 * b + 3, :]
                opti.subject_to(ca.sum1(N_b * P[:, :-1]) / L >= bounds[b, :] / L)
                opti.subject_to(ca.sum1(N_b * P[:, 1:]) / L >= bounds[b, :] / L)
        if self.objective == "energy":
            u = speed * ca.sqrt(om2 + 1e-12)
            cost = ca.sum2(h * energy.power(u))
            scale = float(energy.power(speed) * Ts)
        else:
            cost = T
            scale = Ts
        dw = ca.diff(om, 1, 1)
        if project:  # the nearest controls and duration to the guess's
            opti.minimize(ca.sumsqr(om - (w0 / speed).T) / n + (tau - T0 / Ts) ** 2)
        else:
            opti.minimize(cost / scale + settings.smoothing * ca.sumsqr(dw))
        opti.set_initial(X, ((P0 - start) / L).T)
        opti.set_initial(om, (w0 / speed).T)
        opti.set_initial(tau, T0 / Ts)
        opti.solver(
            "ipopt",
            {"print_time": False},
            {
                "print_level": 0,
                "max_iter": settings.max_iter if max_iter is None else max_iter,
                "tol": settings.tol,
                "acceptable_tol": settings.acceptable_tol,
                "acceptable_iter": 5,
                "acceptable_constr_viol_tol": 1e-3 / L,
                "acceptable_obj_change_tol": 1e-6,
                "hessian_approximation": settings.hessian,
                "sb": "yes",
                "mu_init": mu_init,
            },
        )
        Pk = P0
        sol = None
        success = False
        for _ in range(settings.rounds if n_box else 1):
            if n_box:
                nrm, bnd = _box_planes(Pk, blo, bhi)  # (n, nb, 3), (n, nb)
                opti.set_value(normals, nrm.transpose(1, 2, 0).reshape(3 * n_box, n))
                opti.set_value(bounds, bnd.T)
            try:
                sol = opti.solve()
                success = True
            except RuntimeError:
                sol = opti.debug
                success = False
            Pk = np.asarray(sol.value(P)).T
            opti.set_initial(sol.value_variables())
        P_v = np.asarray(sol.value(P), dtype=float).reshape(3, n + 1).T
        w_v = np.asarray(sol.value(w), dtype=float).reshape(3, n).T
        T_v = float(sol.value(T))
        t_v = float(sol.value(t_dep)) if self.depart_window is not None else float(t_dep0)
        finite = bool(np.all(np.isfinite(w_v)) and np.isfinite(T_v) and T_v > 0)
        return {"P": P_v, "w": w_v, "T": T_v, "t0": t_v, "success": success, "finite": finite}
