"""Local refinement of a planned path by a CasADi NLP solved with IPOPT.

A global planner (the swarm) decides *which side* of every obstacle the path passes; it is slow to
settle the last metres.  :func:`polish` takes one decision vector ``x`` (§3) and solves, from
it, the nonlinear programme over the ``3 n`` waypoint coordinates

    minimise    w1 F1~ + w2 F2~                            (smooth surrogate of §4)
    subject to  space bounds on every waypoint,
                |Δψ_i| <= ψ_max − δ_ψ,  |θ_i| <= θ_max − δ_θ  (§4 angle limits),
                every segment outside every inflated sphere (exact, C¹ constraint),
                every segment on a fixed side of a plane separating it from each inflated box,
                every waypoint at least min_depth deep, and points sampled along every segment
                at least min_altitude above the seabed.

Surrogates (used inside the NLP only):

- ``F1~``: segment lengths ``sqrt(|s|² + ε_L²)``;
- headings change by the *vector angle* of the horizontal projections ``h``, in half-angle form
  ``Δψ_i = 2 atan2(h_{i-1} × h_i, |h_{i-1}| |h_i| + h_{i-1} · h_i)`` with ``|h| = sqrt(h² + ε_h²)``
  (equal to §4's ``wrap(ψ_i − ψ_{i-1})`` up to ε_h, without atan2's branch cut, and with a
  denominator > 0 even for a zero-length segment); pitch ``θ_i = atan2(−Δz, |h_i|)``; ``|·|`` in
  F2 is ``sqrt(x² + ε_a²)``.

Obstacle constraints:

- sphere (centre c, inflated radius R): the squared distance from c to the closest point of the
  segment, ``|A + t*(B − A) − c|²`` with ``t* = clamp(((c − A)·(B − A)) / |B − A|², 0, 1)``, must be
  at least ``(R + slack)²``.  The minimum of a strictly convex function over a fixed interval is C¹
  in the endpoints (envelope theorem), so this is the *exact* distance, smooth enough for IPOPT;
- box (inflated, open): boxes have sharp corners, so the constraint is a separating plane
  ``n · A >= b + slack`` and ``n · B >= b + slack`` with ``n · v <= b`` for every box corner ``v``:
  both endpoints beyond the plane keep the whole segment (a convex combination) out of the box.
  The plane is chosen from the current path — the box face with both endpoints outside it and the
  largest margin; failing that the support plane through the box point closest to the segment;
  for a segment that cuts the box, the face that is cheapest to move both endpoints beyond — and
  re-chosen from the new path in each of ``rounds`` re-linearisations.

Surface and seabed (scenes with hazards only): ``z >= min_depth`` is a bound on every
waypoint's z — z is linear along a segment, so the endpoints keep the whole segment deep enough;
the seabed ``b(x, y)`` is a CasADi ``interpolant``, the smooth cubic B-spline through the grid's
depths (:data:`_BED_INTERPOLANT`; the exact check uses the bilinear seabed of
:mod:`auvopt.planning.seabed`; on a grid too coarse for the spline the bilinear seabed itself,
a constant for a flat one: :func:`seabed_interpolant`), and
``b(p) − z(p) >= min_altitude + seabed_slack`` at ``seabed_samples`` evenly spaced points of
every segment (its start included, the fixed start excluded).  Between samples the bilinear
seabed may rise by more than the slack; the exact check then rejects the candidate like any
other.

The NLP is built once per problem structure (scenario, weights, surrogate settings) and thread,
and cached;
the planes are parameters.  Whatever IPOPT returns is clipped to the bounds and judged by the
EXACT §4 evaluation (:meth:`AUVPathProblem.terms`), never by the surrogate: a candidate is
kept only if it is feasible (``V <= 1e-9``) and strictly better than the best path so far; if no
candidate qualifies the input is returned unchanged (``improved=False``).  A candidate that fails
the exact check is salvaged, if possible, by a short backtracking line search between the best
path and it.  Everything is deterministic (no random numbers).
"""

from __future__ import annotations

import dataclasses
import math
import threading
import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from auvopt.planning.distance import (
    box_face_margins,
    box_inside_length,
    segment_box_closest,
    segment_sphere_clearance,
)
from auvopt.planning.effort import NLP_COUNTERS, nlp_equivalent_evals
from auvopt.planning.feasibility import deb_better
from auvopt.planning.geometry import FEASIBILITY_TOL
from auvopt.planning.problem import AUVPathProblem, PathReport

__all__ = [
    "HESSIANS",
    "PolishResult",
    "nlp_constraints",
    "polish",
    "polish_eval_cap",
    "seabed_interpolant",
]

HESSIANS = ("exact", "limited-memory")
"""The Hessians :func:`polish` can give IPOPT (its ``hessian_approximation`` option)."""

_EPS_LENGTH = 1e-6
"""ε_L (m) of the smooth segment length."""
_EPS_HORIZONTAL = 1e-6
"""ε_h (m) of the smooth horizontal length in the pitch angle."""
_BED_INTERPOLANT = "bspline"
"""CasADi ``interpolant`` of the seabed inside the NLP on a grid of at least
:data:`_BSPLINE_NODES` nodes an axis: the cubic B-spline through the grid's depths.  The exact
check's bilinear seabed has kinks along every grid line, where IPOPT's derivatives jump and its
iterations stall (on the survey scene most polishes ended at the iteration limit with no
improvement); the spline is C².  Between the nodes it differs from the bilinear surface (on the
survey grid by at most 1.18 m, 99 % of points within 0.93 m); where it lies deeper than
``seabed_slack`` covers, the exact check rejects the candidate as any other."""
_BSPLINE_NODES = 4
"""Fewest nodes an axis for which CasADi builds a cubic B-spline interpolant."""
_LINE_SEARCH = (0.5, 0.25, 0.125)
"""Step fractions tried, in one exact batch, when an NLP solution fails the exact check."""


@dataclass(frozen=True)
class PolishResult:
    """The outcome of :func:`polish`."""

    x: np.ndarray
    """The returned decision vector ``(3n,)``: the polished path, or the input if not improved."""
    report: PathReport
    """The exact §4 report of ``x``."""
    improved: bool
    """True when ``x`` is feasible and its fitness is strictly lower than the input's."""
    n_evals: int
    """Number of decision vectors evaluated by the exact §4 evaluation (input included)."""
    nlp_status: str
    """IPOPT's return status of the last NLP solved (``"not solved"`` if none was)."""
    nlp_iterations: int
    """IPOPT iterations summed over all NLP solves."""
    rounds: int
    """NLP solves done (each one after re-choosing the box planes from the current path)."""
    time_s: float
    """Wall time of the call (s), NLP construction included when it was not cached."""
    input_report: PathReport
    """The exact report of the input path."""
    nlp_calls: dict = field(default_factory=dict)
    """IPOPT's call counters summed over all NLP solves (keys
    :data:`~auvopt.planning.effort.NLP_COUNTERS`)."""

    @property
    def nlp_evals(self) -> int:
        """The NLP's work in equivalent exact evaluations (:mod:`auvopt.planning.effort`)."""
        return nlp_equivalent_evals(self.nlp_calls, len(self.x))

    @property
    def work(self) -> int:
        """All the call's work in equivalent exact evaluations: ``n_evals + nlp_evals``."""
        return self.n_evals + self.nlp_evals


def polish_eval_cap(rounds: int = 3) -> int:
    """Upper bound on :attr:`PolishResult.n_evals` for ``polish(..., rounds=rounds)``.

    The input, per round the NLP solution and its line search, the final report, and for an
    encoding other than the absolute one the check of the encoded result.
    """
    return 3 + rounds * (1 + len(_LINE_SEARCH))


# ---------------------------------------------------------------------------------------------
# The NLP (built once per problem structure)
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class _NLP:
    solver: ca.Function
    constraints: ca.Function
    lbg: np.ndarray
    ubg: np.ndarray
    n_slots: int


_CACHE = threading.local()
"""The built NLPs, one dict per thread: CasADi releases the GIL inside IPOPT and a solver
Function is not reentrant (its work memory and ``stats()`` are shared), so threads that polish
at once (a dask worker's, a ThreadPoolExecutor's) each build and keep their own solver."""
_MU_INIT = 1e-3
"""IPOPT's initial barrier parameter: small, as the start (a planner's path) is mostly near a
local optimum already; IPOPT's default 0.1 first pushes it far into the interior."""


def _smooth_abs(a, eps):
    return ca.sqrt(a * a + eps * eps)


def seabed_interpolant(gx, gy, gd) -> str:
    """How the polish NLP models the seabed grid ``(gx (nx,), gy (ny,), gd (nx, ny))``.

    ``"constant"`` for a flat seabed (every node at the same depth: exact), the cubic
    :data:`_BED_INTERPOLANT` on a grid of at least :data:`_BSPLINE_NODES` nodes an axis, else
    CasADi's ``"linear"`` interpolant, which is the exact check's bilinear seabed (boundary cells
    continued outside the grid alike): a flat seabed's two-node grid and small inline grids such
    as 3 x 2 are too coarse for the spline.
    """
    gd = np.asarray(gd, dtype=float)
    if np.all(gd == gd.flat[0]):
        return "constant"
    if min(len(gx), len(gy)) >= _BSPLINE_NODES:
        return _BED_INTERPOLANT
    return "linear"


def _build_nlp(
    problem: AUVPathProblem,
    obstacle_slack: float,
    angle_slack: float,
    eps_angle: float,
    max_iter: int,
    sphere_slots: int,
    tol: float,
    seabed_samples: int = 16,
    seabed_slack: float = 0.5,
    hessian: str = "exact",
    corridor=None,
) -> _NLP:
    """The CasADi/IPOPT NLP of the module docstring for ``problem`` (box planes as parameters);
    with a ``corridor``, ``xl <= (t_i · (P_i − O_i), n_i · (P_i − O_i)) <= xu`` on every free
    waypoint's horizontal offsets from its station (:mod:`auvopt.planning.encoding`)."""
    sc = problem.scenario
    n = problem.n_waypoints
    n_seg = n + 1
    w1, w2, _ = problem.weights
    _, radii = problem.obstacles.spheres
    box_lo, _ = problem.obstacles.boxes
    n_boxes = len(box_lo)

    x = ca.SX.sym("x", 3 * n)
    n_slots = min(sphere_slots, len(radii))
    n_plane = 4 * n_seg * n_boxes
    params = ca.SX.sym("p", n_plane + 4 * n_seg * n_slots)
    pts = [ca.DM(problem.start)] + [x[3 * i : 3 * i + 3] for i in range(n)] + [ca.DM(problem.goal)]
    seg = [pts[i + 1] - pts[i] for i in range(n_seg)]

    length = sum(ca.sqrt(ca.sumsqr(s) + _EPS_LENGTH**2) for s in seg)
    horizontal = [ca.sqrt(s[0] ** 2 + s[1] ** 2 + _EPS_HORIZONTAL**2) for s in seg]
    theta = [ca.atan2(-s[2], h) for s, h in zip(seg, horizontal, strict=True)]
    dpsi = [
        2.0
        * ca.atan2(
            seg[i - 1][0] * seg[i][1] - seg[i - 1][1] * seg[i][0],
            horizontal[i - 1] * horizontal[i]
            + seg[i - 1][0] * seg[i][0]
            + seg[i - 1][1] * seg[i][1],
        )
        for i in range(1, n_seg)
    ]
    dtheta = [theta[i] - theta[i - 1] for i in range(1, n_seg)]
    smooth = sum(
        _smooth_abs(a, eps_angle) + _smooth_abs(b, eps_angle)
        for a, b in zip(dpsi, dtheta, strict=True)
    )
    objective = w1 * length / problem.L_SE + w2 * smooth / (n * math.pi)

    g, lbg, ubg = [], [], []
    psi_lim = sc.max_turn - angle_slack
    theta_lim = sc.max_pitch - angle_slack
    g += dpsi
    lbg += [-psi_lim] * n
    ubg += [psi_lim] * n
    g += theta
    lbg += [-theta_lim] * n_seg
    ubg += [theta_lim] * n_seg
    for s_idx in range(n_seg):
        a, d = pts[s_idx], seg[s_idx]
        for k in range(n_slots):
            base = n_plane + 4 * (s_idx * n_slots + k)
            c, need = params[base : base + 3], params[base + 3]
            t = ca.fmin(ca.fmax(ca.dot(c - a, d) / (ca.sumsqr(d) + 1e-12), 0.0), 1.0)
            g.append((ca.sumsqr(a + t * d - c) - need) / need)
            lbg.append(0.0)
            ubg.append(ca.inf)
    for s_idx in range(n_seg):
        for j in range(n_boxes):
            base = 4 * (s_idx * n_boxes + j)
            normal, offset = params[base : base + 3], params[base + 3]
            for p in (pts[s_idx], pts[s_idx + 1]):
                g.append(ca.dot(normal, p) - offset)
                lbg.append(obstacle_slack)
                ubg.append(ca.inf)

    if corridor is not None:
        for i in range(n):
            rel = pts[i + 1][:2] - ca.DM(corridor.origin[i, :2])
            g += [ca.dot(ca.DM(corridor.t[i]), rel), ca.dot(ca.DM(corridor.nrm[i]), rel)]
            lbg += [corridor.xl[3 * i], corridor.xl[3 * i + 1]]
            ubg += [corridor.xu[3 * i], corridor.xu[3 * i + 1]]

    hz = problem.obstacles.hazards
    if hz is not None:
        samples = [
            pts[s_idx] + (k / seabed_samples) * seg[s_idx]
            for s_idx in range(n_seg)
            for k in range(int(s_idx == 0), seabed_samples)
        ]
        S = ca.horzcat(*samples)  # 3 x K, one vectorised interpolant call for all of them
        kind = seabed_interpolant(hz.gx, hz.gy, hz.gd)
        if kind == "constant":  # a flat seabed: b - z is linear in the waypoints
            depth = ca.DM.ones(1, S.shape[1]) * float(hz.gd.flat[0])
        else:
            bed = ca.interpolant("auvopt_seabed", kind, [hz.gx, hz.gy], hz.gd.ravel(order="F"))
            depth = bed.map(S.shape[1])(S[:2, :])
        g += ca.vertsplit(ca.transpose(depth - S[2, :]))
        lbg += [hz.min_altitude + seabed_slack] * S.shape[1]
        ubg += [ca.inf] * S.shape[1]
    g_all = ca.vertcat(*g)
    nlp = {"x": x, "p": params, "f": objective, "g": g_all}
    opts = {
        "print_time": False,
        "ipopt.print_level": 0,
        "ipopt.sb": "yes",
        "ipopt.max_iter": int(max_iter),
        "ipopt.tol": float(tol),
        "ipopt.constr_viol_tol": 1e-9,
        "ipopt.acceptable_tol": 100.0 * float(tol),
        "ipopt.acceptable_iter": 3,
        "ipopt.mu_init": _MU_INIT,
        "ipopt.hessian_approximation": hessian,
    }
    solver = ca.nlpsol("auvopt_polish", "ipopt", nlp, opts)
    constraints = ca.Function("auvopt_polish_g", [x, params], [g_all])
    return _NLP(solver, constraints, np.array(lbg, float), np.array(ubg, float), n_slots)


def _nlp_for(
    problem,
    obstacle_slack,
    angle_slack,
    eps_angle,
    max_iter,
    sphere_slots,
    tol=1e-6,
    seabed_samples=16,
    seabed_slack=0.5,
    hessian="exact",
    corridor=None,
) -> _NLP:
    shape = None
    if corridor is not None:
        shape = tuple(a.tobytes() for a in (corridor.origin, corridor.t, corridor.xl, corridor.xu))
    key = (
        problem.scenario,
        problem.weights,
        float(obstacle_slack),
        float(angle_slack),
        float(eps_angle),
        int(max_iter),
        int(sphere_slots),
        float(tol),
        int(seabed_samples),
        float(seabed_slack),
        hessian,
        shape,
    )
    cache = getattr(_CACHE, "nlps", None)
    if cache is None:
        cache = _CACHE.nlps = {}
    nlp = cache.get(key)
    if nlp is None:
        nlp = _build_nlp(
            problem,
            obstacle_slack,
            angle_slack,
            eps_angle,
            max_iter,
            sphere_slots,
            tol,
            seabed_samples,
            seabed_slack,
            hessian,
            corridor,
        )
        cache[key] = nlp
    return nlp


# ---------------------------------------------------------------------------------------------
# Separating planes for the boxes (chosen from the current path)
# ---------------------------------------------------------------------------------------------


def _box_planes(problem: AUVPathProblem, W: np.ndarray, slack: float) -> np.ndarray:
    """Plane parameters ``[n, b]`` for every (segment, box) pair of the path ``W`` ``(n + 2, 3)``.

    Returns the flat parameter vector of the NLP, ordered segment-major.  For a segment clear of
    the box: the face with both endpoints beyond it and the largest margin, else the support plane
    through the closest box point.  For a segment cutting the box: the face that is cheapest to
    move both (free) endpoints beyond, never one across an axis along which the segment, or the
    mission from start to goal, passes the box (that would turn the path back: it must go round).
    A segment that cuts some box keeps only the other boxes' faces compatible with the faces
    chosen for the cut ones (see :func:`_cutting_segment_planes`), so that a plane on the wrong
    side of a neighbouring box cannot block its repair; the other segments keep every box on
    their current side, so that the cut cannot move to them.
    """
    lo, hi = problem.obstacles.boxes
    if len(lo) == 0:
        return np.zeros(0)
    A, B = W[:-1], W[1:]
    space_lo, space_hi = problem.scenario.lower_array, problem.scenario.upper_array
    # signed distance of each endpoint beyond each of the 6 faces: (s, m, 2 endpoints, 6 faces)
    beyond = box_face_margins(np.stack([A, B], axis=1), lo, hi).swapaxes(1, 2)
    # a face is usable only if the space leaves room beyond it; fixed endpoints can't move
    room = np.concatenate([lo - slack > space_lo, hi + slack < space_hi], axis=-1)[None]
    margin = np.where(room, beyond.min(axis=2), -np.inf)
    fixed = np.zeros((len(A), 2), bool)
    fixed[0, 0] = fixed[-1, 1] = True
    shortfall = np.maximum(slack - beyond, 0.0)
    cost = np.where(fixed[:, None, :, None] & (shortfall > 0), np.inf, shortfall).sum(axis=2)

    def crosses(P, Q):
        return ((P <= lo) & (Q >= hi)) | ((Q <= lo) & (P >= hi))

    straddle = crosses(A[:, None], B[:, None]) | crosses(W[0], W[-1])[None]
    cost = np.where(room, cost, np.inf)
    cost_cut = np.where(np.concatenate([straddle, straddle], axis=-1), np.inf, cost)
    cost_cut = np.where(np.isfinite(cost_cut).any(axis=-1, keepdims=True), cost_cut, cost)

    inside = box_inside_length(A, B, lo, hi) > 0.0
    normals6 = np.concatenate([-np.eye(3), np.eye(3)])
    face_best = np.argmax(margin, axis=-1)
    has_face = np.take_along_axis(margin, face_best[..., None], -1)[..., 0] >= 0.0
    face = np.where(inside, np.argmin(cost_cut, axis=-1), face_best)
    normal = normals6[face]
    offsets6 = np.broadcast_to(np.concatenate([-lo, hi], axis=-1), margin.shape)
    offset = np.take_along_axis(offsets6, face[..., None], -1)[..., 0]

    q, p = segment_box_closest(A, B, lo, hi)
    gap = q - p
    gap_norm = np.linalg.norm(gap, axis=-1)
    use_cp = ~inside & ~has_face & (gap_norm > 1e-9)
    normal_cp = gap / np.where(use_cp, gap_norm, 1.0)[..., None]
    corners = np.stack(
        [np.where(np.array(bits, bool), hi, lo) for bits in np.ndindex(2, 2, 2)], axis=1
    )
    offset_cp = np.einsum("smk,mck->smc", normal_cp, corners).max(axis=-1)
    normal = np.where(use_cp[..., None], normal_cp, normal)
    offset = np.where(use_cp, offset_cp, offset)
    for s_idx in np.flatnonzero(inside.any(axis=1)):
        normal[s_idx], offset[s_idx] = _cutting_segment_planes(
            face[s_idx], inside[s_idx], margin[s_idx], lo, hi, slack
        )
    return np.concatenate([normal, offset[..., None]], axis=-1).reshape(-1)


def _cutting_segment_planes(face, inside, margin, lo, hi, slack):
    """Planes ``(m, 3)``, offsets ``(m,)`` of one segment that cuts the boxes where ``inside``.

    The cut boxes get their chosen ``face`` (index: ``a`` = "coordinate a <= lo_a", ``3 + a`` =
    "coordinate a >= hi_a"), which together confine the segment's endpoints to a box of intervals.
    Every other box keeps, of the faces that both endpoints are already beyond (``margin >= 0``),
    the one with the largest margin that leaves those intervals non-empty (so that, e.g., the two
    sides of a window stay constrained together); a box with no such face is left out this round.
    """
    normals6 = np.concatenate([-np.eye(3), np.eye(3)])
    low, high = np.full(3, -np.inf), np.full(3, np.inf)
    for j in np.flatnonzero(inside):
        a = face[j] % 3
        if face[j] < 3:
            high[a] = min(high[a], lo[j, a])
        else:
            low[a] = max(low[a], hi[j, a])
    normal = np.zeros((len(lo), 3))
    offset = np.full(len(lo), -1.0)
    for j in range(len(lo)):
        if inside[j]:
            f = face[j]
        else:
            f = None
            for cand in np.argsort(-margin[j], kind="stable"):
                if margin[j, cand] < 0.0:
                    break
                a = cand % 3
                ok = lo[j, a] > low[a] + 2 * slack if cand < 3 else hi[j, a] < high[a] - 2 * slack
                if ok:
                    f = cand
                    break
            if f is None:
                continue
        normal[j] = normals6[f]
        offset[j] = -lo[j, f] if f < 3 else hi[j, f - 3]
    return normal, offset


def _sphere_slots(problem: AUVPathProblem, W: np.ndarray, n_slots: int, slack: float) -> np.ndarray:
    """Sphere parameters ``[c, (R + slack)²]`` of the ``n_slots`` nearest spheres of each segment.

    "Nearest" is by clearance (distance from the segment to the centre minus the inflated
    radius) on the path ``W``; returns the flat parameter vector, ordered segment-major.
    """
    centres, radii = problem.obstacles.spheres
    if n_slots == 0:
        return np.zeros(0)
    if problem.grid is not None:  # broad phase: only the candidates near the path
        nearest = problem.grid.nearest_spheres(W, n_slots)
        return np.concatenate(
            [centres[nearest], ((radii[nearest] + slack) ** 2)[..., None]], axis=-1
        ).reshape(-1)
    clearance = segment_sphere_clearance(W[:-1], W[1:], centres, radii)
    nearest = np.argsort(clearance, axis=-1, kind="stable")[:, :n_slots]
    return np.concatenate(
        [centres[nearest], ((radii[nearest] + slack) ** 2)[..., None]], axis=-1
    ).reshape(-1)


def _parameters(problem: AUVPathProblem, x: np.ndarray, nlp: _NLP, slack: float) -> np.ndarray:
    """The NLP's parameter vector (box planes, then sphere slots) chosen from the path ``x``."""
    W = problem.decode(x)
    return np.concatenate(
        [_box_planes(problem, W, slack), _sphere_slots(problem, W, nlp.n_slots, slack)]
    )


def nlp_constraints(
    problem: AUVPathProblem,
    x,
    obstacle_slack: float = 1e-3,
    angle_slack: float = 1e-6,
    sphere_slots: int = 8,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The polish NLP's constraints ``g(x)`` and bounds ``(lbg, ubg)`` at ``x`` (planes from ``x``).

    For checking that the NLP is conservative: when ``lbg <= g <= ubg`` and ``x`` is within the
    bounds, the exact §4 evaluation of ``x`` must find no violation.
    """
    x = np.asarray(x, dtype=float)
    if x.shape != (problem.n_var,):
        raise ValueError(f"x has shape {x.shape}: expected ({problem.n_var},)")
    nlp = _nlp_for(problem, obstacle_slack, angle_slack, 1e-2, 100, sphere_slots)
    params = _parameters(problem, x, nlp, obstacle_slack)
    g = np.asarray(nlp.constraints(x, params), dtype=float).reshape(-1)
    return g, nlp.lbg, nlp.ubg


# ---------------------------------------------------------------------------------------------
# The polish
# ---------------------------------------------------------------------------------------------


def _fitness(problem: AUVPathProblem, terms: dict) -> np.ndarray:
    """The problem's scalar fitness from its :meth:`AUVPathProblem.terms` (no re-evaluation)."""
    return terms["weighted"] if problem.form == "constrained" else terms["penalty"]


_INTERRUPTED = ("User_Requested_Stop", "NonIpopt_Exception_Thrown")
"""IPOPT statuses with which CasADi reports a Ctrl-C (SIGINT) during the solve."""


def polish(
    problem: AUVPathProblem,
    x,
    rounds: int = 3,
    max_iter: int = 100,
    obstacle_slack: float = 1e-3,
    angle_slack: float = 1e-6,
    eps_angle: float = 1e-2,
    sphere_slots: int = 8,
    tol: float = 1e-6,
    boundary_margin: float | None = None,
    seabed_samples: int = 16,
    seabed_slack: float = 0.5,
    hessian: str = "exact",
) -> PolishResult:
    """Refine the path ``x`` locally with IPOPT and keep the result only if it is exactly better.

    Parameters
    ----------
    problem
        The :class:`AUVPathProblem` (any form; single-objective fitness of that form decides).
    x
        Decision vector ``(3n,)`` (§3); it may be infeasible.
    rounds
        Number of NLP solves, the box planes being re-chosen from the current path before each.
    max_iter
        IPOPT iteration limit per solve.
    obstacle_slack
        Distance (m) the NLP keeps between every segment and every inflated obstacle.
    angle_slack
        Margin (rad) the NLP keeps below ``ψ_max`` and ``θ_max``.
    eps_angle
        ε_a (rad) of the smooth ``|·|`` in the smoothness surrogate.
    sphere_slots
        Spheres constrained per segment in each round: the nearest ones on the current path (the
        exact check of the result covers all of them; a sphere missed is picked up next round).
    tol
        IPOPT's convergence tolerance (``acceptable_tol`` is 100 times it); a loose one makes a
        cheap first pass, a tight one a refinement.
    boundary_margin
        Distance (m) the NLP keeps every waypoint inside the faces of the space — the surface
        and the seabed among them — default the scenario's safety margin (at most a quarter of
        the space's extent on each axis).  The exact check does not ask for it; it keeps the
        tracked vehicle, which overshoots a turn by up to about a metre, inside the space, so
        that a polished path also passes the closed-loop verification (§9).
    seabed_samples
        Points per segment at which the NLP keeps ``min_altitude`` above the seabed (scenes with
        surface/seabed hazards only).
    seabed_slack
        Extra altitude (m) the NLP keeps above ``min_altitude`` at those points (and extra depth
        below ``min_depth``), so that the seabed between samples rarely cuts the exact margin.
    hessian
        IPOPT's ``hessian_approximation``: ``"exact"`` (CasADi's Hessian of the Lagrangian, by
        automatic differentiation) or ``"limited-memory"`` (IPOPT's L-BFGS update from the
        gradients; no Hessian is evaluated, so an iteration costs ``n_var (n_var + 1) / 2``
        fewer equivalent evaluations in :mod:`auvopt.planning.effort`'s currency, at a slower
        final convergence).

    Returns
    -------
    PolishResult
        The best exactly feasible path found that beats the input, or the input unchanged.
    """
    t0 = time.perf_counter()
    if not isinstance(problem, AUVPathProblem):
        raise ValueError(f"problem = {problem!r}: polish needs an AUVPathProblem")
    x0 = np.asarray(x, dtype=float)
    if x0.shape != (problem.n_var,) or not np.all(np.isfinite(x0)):
        raise ValueError(f"x has shape {x0.shape}: expected ({problem.n_var},) finite numbers")
    if not isinstance(rounds, int) or rounds < 1:
        raise ValueError(f"rounds = {rounds!r}: must be an integer >= 1")
    if not isinstance(max_iter, int) or max_iter < 1:
        raise ValueError(f"max_iter = {max_iter!r}: must be an integer >= 1")
    for name, value in (
        ("obstacle_slack", obstacle_slack),
        ("angle_slack", angle_slack),
        ("eps_angle", eps_angle),
        ("tol", tol),
    ):
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
            raise ValueError(f"{name} = {value!r}: must be a finite number > 0")
    if not isinstance(sphere_slots, int) or sphere_slots < 1:
        raise ValueError(f"sphere_slots = {sphere_slots!r}: must be an integer >= 1")
    if type(seabed_samples) is not int or seabed_samples < 1:
        raise ValueError(f"seabed_samples = {seabed_samples!r}: must be an integer >= 1")
    if not (isinstance(seabed_slack, (int, float)) and 0 <= seabed_slack < math.inf):
        raise ValueError(f"seabed_slack = {seabed_slack!r}: must be a finite number >= 0")
    if hessian not in HESSIANS:
        raise ValueError(f"hessian = {hessian!r}: must be one of {', '.join(HESSIANS)}")
    if boundary_margin is None:
        boundary_margin = problem.scenario.safety_margin
    if not (isinstance(boundary_margin, (int, float)) and 0 <= boundary_margin < math.inf):
        raise ValueError(f"boundary_margin = {boundary_margin!r}: must be a finite number >= 0")
    options = dict(
        rounds=rounds,
        max_iter=max_iter,
        obstacle_slack=obstacle_slack,
        angle_slack=angle_slack,
        eps_angle=eps_angle,
        sphere_slots=sphere_slots,
        tol=tol,
        boundary_margin=boundary_margin,
        seabed_samples=seabed_samples,
        seabed_slack=seabed_slack,
        hessian=hessian,
    )
    if problem.encoding.name == "absolute":
        return _solve(problem, x0, t0, None, **options)
    return _polish_encoded(problem, x0, t0, **options)


def _solve(
    problem: AUVPathProblem,
    x0: np.ndarray,
    t0: float,
    corridor,
    *,
    rounds,
    max_iter,
    obstacle_slack,
    angle_slack,
    eps_angle,
    sphere_slots,
    tol,
    boundary_margin,
    seabed_samples,
    seabed_slack,
    hessian,
) -> PolishResult:
    """The rounds of NLP solves and exact checks of :func:`polish`, on an absolute ``problem``;
    ``corridor`` (a :class:`~auvopt.planning.encoding.CorridorEncoding` or None) adds its
    offset bounds to the NLP as linear constraints on the waypoints."""
    nlp = _nlp_for(
        problem,
        obstacle_slack,
        angle_slack,
        eps_angle,
        max_iter,
        sphere_slots,
        tol,
        seabed_samples,
        seabed_slack,
        hessian,
        corridor,
    )
    inset = np.minimum(boundary_margin, 0.25 * (problem.xu - problem.xl))
    xl, xu = problem.xl + inset, problem.xu - inset
    if problem.obstacles.hazards is not None:  # z >= min_depth (+ slack) on every waypoint
        z_min = min(problem.obstacles.hazards.min_depth + seabed_slack, xu[2])
        xl[2::3] = np.maximum(xl[2::3], z_min)
    x_in = np.clip(x0, xl, xu)
    input_report = problem.report(x0)
    n_evals = 1
    best_x, best_F, best_V = x0, input_report.F, input_report.V
    current = x_in
    status, iterations, done = "not solved", 0, 0
    calls = dict.fromkeys(NLP_COUNTERS, 0)
    for _ in range(rounds):
        params = _parameters(problem, current, nlp, obstacle_slack)
        sol = nlp.solver(x0=current, p=params, lbx=xl, ubx=xu, lbg=nlp.lbg, ubg=nlp.ubg)
        stats = nlp.solver.stats()
        status = str(stats.get("return_status", "unknown"))
        if status in _INTERRUPTED:  # CasADi turns a Ctrl-C inside IPOPT into a failed solve
            raise KeyboardInterrupt
        iterations += int(stats.get("iter_count", 0))
        for key in NLP_COUNTERS:
            calls[key] += int(stats.get(key, 0))
        done += 1
        cand = np.clip(np.asarray(sol["x"], dtype=float).reshape(-1), xl, xu)
        if not np.all(np.isfinite(cand)):
            break
        t = problem.terms(cand[None])
        n_evals += 1
        F, V = _fitness(problem, t)[0], t["V"][0]
        if not t["feasible"][0] and best_V <= FEASIBILITY_TOL:
            steps = np.array(_LINE_SEARCH)[:, None]
            trial = best_x[None] + steps * (cand - best_x)[None]
            tt = problem.terms(trial)
            n_evals += len(trial)
            ok = np.flatnonzero(tt["feasible"])
            if len(ok):
                i = ok[np.argmin(_fitness(problem, tt)[ok])]
                cand, F, V = trial[i], _fitness(problem, tt)[i], tt["V"][i]
        if deb_better(F, V, best_F, best_V) and V <= FEASIBILITY_TOL:
            moved = np.max(np.abs(cand - best_x))
            best_x, best_F, best_V = cand, F, V
            current = cand
            if moved < 1e-6:
                break
        elif V > FEASIBILITY_TOL and best_V > FEASIBILITY_TOL:
            current = cand
        else:
            break
    improved = best_x is not x0
    report = problem.report(best_x) if improved else input_report
    n_evals += int(improved)
    return PolishResult(
        x=np.array(best_x, dtype=float),
        report=report,
        improved=bool(improved),
        n_evals=n_evals,
        nlp_status=status,
        nlp_iterations=iterations,
        rounds=done,
        time_s=time.perf_counter() - t0,
        input_report=input_report,
        nlp_calls=calls,
    )


def _polish_encoded(problem: AUVPathProblem, x0: np.ndarray, t0: float, **options) -> PolishResult:
    """:func:`polish` for an encoding other than the absolute one (the corridor's offsets).

    The NLP's variables are waypoint coordinates, so the path is polished in
    :meth:`AUVPathProblem.absolute` with the corridor's offset bounds as linear constraints
    (every NLP solution is then exactly representable) and the result encoded back
    (``problem.encode``); the encoded result is judged
    by the exact evaluation in ``problem``'s own encoding and kept only if it is feasible and
    strictly better than the input, as in the absolute case."""
    flat = problem.absolute()
    inner = _solve(flat, problem.decode(x0)[1:-1].ravel(), t0, problem.encoding, **options)
    input_report = inner.input_report  # the same path: decode(x0)
    x, report, n_evals = x0, input_report, inner.n_evals
    if inner.improved:
        cand = problem.encode(flat.decode(inner.x))
        cand_report = problem.report(cand)
        n_evals += 1
        if cand_report.feasible and deb_better(
            cand_report.F, cand_report.V, input_report.F, input_report.V
        ):
            x, report = cand, cand_report
    return dataclasses.replace(
        inner,
        x=np.array(x, dtype=float),
        report=report,
        improved=x is not x0,
        n_evals=n_evals,
        time_s=time.perf_counter() - t0,
        input_report=input_report,
    )
