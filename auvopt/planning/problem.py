"""The 3D AUV path-planning problem as a pymoo ``Problem`` (§3–4, §11).

One class, three forms:

- ``"penalty"`` — the paper's single objective
  ``F = w1 F1 + w2 F2 + w3 (F3 + V_O + V_psi + V_theta)``, no constraints;
- ``"constrained"`` — objective ``w1 F1 + w2 F2`` and inequality constraints
  ``G = [V_O, V_psi, V_theta] <= 0`` (pymoo's feasibility-first handling), plus
  ``[V_D, V_A]`` for a scene with surface/seabed hazards (:mod:`~auvopt.planning.hazards`;
  V includes them too);
- ``"multi"`` — objectives ``(F1, F2)`` (and, with ``clearance=True``, minus the smallest
  clearance to an inflated obstacle, m), same ``G``.

``_evaluate`` is vectorised over the whole population (compiled kernel, see
:mod:`auvopt.planning.kernel`); ``backend="numpy"`` selects the readable reference of
:mod:`auvopt.planning.geometry` instead.  ``report`` uses the very same code for one solution.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
from pymoo.core.problem import Problem

from auvopt.planning import broadphase as broadphase_mod
from auvopt.planning import geometry, hazards, kernel
from auvopt.planning.encoding import ENCODINGS, AbsoluteEncoding, CorridorEncoding
from auvopt.planning.obstacles import Obstacles
from auvopt.planning.plausibility import warn_implausible
from auvopt.planning.scenario import Scenario, load_scenario
from auvopt.planning.travel_time import travel_times
from auvopt.vehicle.library import cruise_speed

__all__ = ["FORMS", "AUVPathProblem", "PathReport"]

FORMS = ("penalty", "constrained", "multi")
OBJECTIVES = ("length", "time")
"""``F1``: path length ratio (§4) or travel-time ratio in the current."""
BACKENDS = ("numba", "numpy")
BROADPHASES = ("auto", "grid", "none")


@dataclass(frozen=True)
class PathReport:
    """Every §4 term of one path (see :meth:`AUVPathProblem.report`)."""

    F: float
    """This form's scalar fitness (the penalty fitness for the multi-objective form)."""
    length: float
    """L (m)."""
    F1: float
    """Length ratio L / L_SE."""
    F2: float
    """Smoothness."""
    F3: float
    """Binary safety: 0 if feasible, else 1."""
    V_O: float
    """Collision violation: length inside inflated obstacles / L_SE."""
    V_psi: float
    """Heading-change violation (rad)."""
    V_theta: float
    """Pitch violation (rad)."""
    V: float
    """Total violation V_O + V_psi + V_theta."""
    feasible: bool
    """V <= 1e-9."""
    clearance: float
    """*Planned clearance, inflated*: the smallest distance (m) from the planned polyline to an
    inflated obstacle surface (0 if it enters one); ``inf`` without obstacles."""
    V_depth: float = 0.0
    """Depth violation V_D: length shallower than ``min_depth`` / L_SE."""
    V_altitude: float = 0.0
    """Altitude violation V_A: length closer than ``min_altitude`` to the seabed / L_SE."""
    time: float | None = None
    """Travel time (s) at the speed through the water in the scenario's current
    (:mod:`auvopt.planning.travel_time`); None if a leg cannot be made good."""

    @property
    def planned_clearance_inflated(self) -> float:
        """:attr:`clearance` by its unambiguous name (see docs/guide/comparisons.md)."""
        return self.clearance

    def to_dict(self) -> dict:
        d = {k: getattr(self, k) for k in self.__dataclass_fields__}
        d["clearance"] = None if math.isinf(self.clearance) else self.clearance
        d["planned_clearance_inflated_m"] = d["clearance"]
        return d


class AUVPathProblem(Problem):
    """The AUV path-planning problem of a scenario (§4).

    Parameters
    ----------
    scenario
        A :class:`~auvopt.planning.scenario.Scenario`, or a path / shipped name for
        :func:`~auvopt.planning.scenario.load_scenario`.
    form
        ``"penalty"`` (default), ``"constrained"`` or ``"multi"``.
    weights
        ``(w1, w2, w3)`` of the penalty fitness, default ``(1.0, 0.1, 100.0)``; w1 and w2 also
        weight the constrained objective.
    clearance
        Multi form only: add a third objective, minus the planned clearance to the inflated
        obstacles (m), as :attr:`PathReport.clearance`.
    backend
        ``"numba"`` (compiled, default) or ``"numpy"`` (the reference implementation).
    encoding
        ``"absolute"`` (default, §3: ``X = [x1, y1, z1, …, xn, yn, zn]``, bounded by the
        space) or ``"corridor"`` (offsets from stations along a reference route, see
        :mod:`auvopt.planning.encoding`).
    reference
        Corridor only: the reference route ``(k, 3)`` start -> goal, or ``"roadmap"`` for the
        shortest route of :func:`auvopt.planning.roadmap.find_routes` (default settings, so
        deterministic); default the straight line.
    corridor_width
        Corridor only: half-width of the corridor (m; default 0.3 x start–goal distance).
    n_waypoints
        Number n of free waypoints, overriding the scenario's ``mission.waypoints`` (§3);
        :attr:`scenario` is then the scenario with that count.
    broadphase
        Numba backend: ``"grid"`` (uniform grid over the inflated obstacles, built once:
        :mod:`auvopt.planning.broadphase`), ``"none"`` (brute force over every obstacle) or
        ``"auto"`` (default: the grid from ``broadphase.BROADPHASE_FROM`` obstacles on).  The
        answers are the same; only the speed differs.
    objective
        ``"length"`` (default, §4: ``F1 = L / L_SE``) or ``"time"``: ``F1 = T U / L_SE``,
        the travel time ``T`` at the speed ``U`` through the water in the scenario's current
        over the still-water time of the straight line (:mod:`auvopt.planning.travel_time`); a
        leg that cannot be made good adds its violation ``V_C`` to ``V`` (and to the first
        constraint, with ``V_O``).
    speed
        ``U``, the speed through the water (m/s) of ``objective="time"`` and of ``report``'s
        ``time``; default the scenario's vehicle speed (``[vehicle] speed``), else the paper's
        1.5 (§6's ``u_d``; :func:`auvopt.vehicle.library.cruise_speed`).
    depart
        The departure time (s since the mission's start) of the travel time in a current that
        changes in time; default 0.
    """

    def __init__(
        self,
        scenario: Scenario | str | Path,
        form: str = "penalty",
        weights: tuple[float, float, float] = (1.0, 0.1, 100.0),
        clearance: bool = False,
        backend: str = "numba",
        encoding: str = "absolute",
        reference=None,
        corridor_width: float | None = None,
        n_waypoints: int | None = None,
        broadphase: str = "auto",
        objective: str = "length",
        speed: float | None = None,
        depart: float = 0.0,
    ):
        if not isinstance(scenario, Scenario):
            scenario = load_scenario(scenario)
        if n_waypoints is not None:
            if isinstance(n_waypoints, bool) or not isinstance(n_waypoints, int) or n_waypoints < 1:
                raise ValueError(f"n_waypoints = {n_waypoints!r}: must be an integer >= 1")
            scenario = replace(scenario, n_waypoints=n_waypoints, toml_text="")
        if form not in FORMS:
            raise ValueError(f"form = {form!r}: unknown problem form (known: {', '.join(FORMS)})")
        if backend not in BACKENDS:
            raise ValueError(f"backend = {backend!r}: unknown (known: {', '.join(BACKENDS)})")
        if broadphase not in BROADPHASES:
            raise ValueError(
                f"broadphase = {broadphase!r}: unknown (known: {', '.join(BROADPHASES)})"
            )
        w = tuple(weights)
        if len(w) != 3 or not all(
            isinstance(v, (int, float)) and math.isfinite(v) and v >= 0 for v in w
        ):
            raise ValueError(f"weights = {weights!r}: must be three finite numbers >= 0")
        if encoding not in ENCODINGS:
            raise ValueError(f"encoding = {encoding!r}: unknown (known: {', '.join(ENCODINGS)})")
        if encoding == "absolute" and (reference is not None or corridor_width is not None):
            raise ValueError("reference, corridor_width: only for encoding='corridor'")
        if objective not in OBJECTIVES:
            raise ValueError(f"objective = {objective!r}: unknown (known: {', '.join(OBJECTIVES)})")
        if speed is None:
            speed = cruise_speed(scenario.vehicle)
        if isinstance(speed, bool) or not isinstance(speed, (int, float)) or not speed > 0:
            raise ValueError(f"speed = {speed!r}: must be a number > 0 (m/s)")
        if isinstance(depart, bool) or not isinstance(depart, (int, float)) or not depart >= 0:
            raise ValueError(f"depart = {depart!r}: must be a number >= 0 (s)")
        if clearance and form != "multi":
            raise ValueError("clearance = True: the clearance objective exists in form='multi'")
        self.scenario = scenario
        self.form = form
        self.weights = tuple(float(v) for v in w)
        self.clearance = bool(clearance)
        self.backend = backend
        self.objective = objective
        self.speed = float(speed)
        self.depart = float(depart)
        warn_implausible(scenario, self.speed)  # a unit typed wrong: one line, not an error
        self.n_waypoints = scenario.n_waypoints
        self.start = scenario.start_array
        self.goal = scenario.goal_array
        self.L_SE = float(np.linalg.norm(self.goal - self.start))
        self._obstacles = Obstacles.from_scenario(scenario)
        use_grid = broadphase == "grid" or (
            broadphase == "auto" and scenario.n_obstacles >= broadphase_mod.BROADPHASE_FROM
        )
        self.broadphase = "grid" if use_grid else "none"
        ob = self.obstacles
        self.grid = broadphase_mod.build_grid(*ob.spheres, *ob.boxes) if use_grid else None
        n = scenario.n_waypoints
        if encoding == "absolute":
            self.encoding = AbsoluteEncoding(scenario, n)
        else:
            if isinstance(reference, str):
                if reference != "roadmap":
                    raise ValueError(f"reference = {reference!r}: a route array or 'roadmap'")
                reference = _roadmap_reference(self)
            self.encoding = CorridorEncoding(scenario, n, reference, corridor_width)
        n_obj = 1 if form != "multi" else (3 if clearance else 2)
        super().__init__(
            n_var=3 * n,
            n_obj=n_obj,
            n_ieq_constr=0 if form == "penalty" else (3 if self.obstacles.hazards is None else 5),
            xl=self.encoding.xl,
            xu=self.encoding.xu,
        )

    @property
    def obstacles(self) -> Obstacles:
        """The inflated spheres and boxes and the surface / seabed hazards this problem scores
        against (:class:`~auvopt.planning.obstacles.Obstacles`, read-only, derived from the
        scenario once)."""
        return self._obstacles

    # --- encoding (§3) ------------------------------------------------------------------
    def decode_population(self, X) -> np.ndarray:
        """``(N, 3n)`` decision vectors -> ``(N, n + 2, 3)`` waypoints, start and goal included."""
        X = np.asarray(X, dtype=float)
        if X.ndim != 2 or X.shape[1] != self.n_var:
            raise ValueError(f"X has shape {X.shape}: expected (N, {self.n_var})")
        N = X.shape[0]
        W = np.empty((N, self.n_waypoints + 2, 3))
        W[:, 0] = self.start
        W[:, -1] = self.goal
        W[:, 1:-1] = self.encoding.decode(X)
        return W

    def decode(self, x) -> np.ndarray:
        """One decision vector -> the ``(n + 2, 3)`` waypoint array, start and goal included."""
        x = np.asarray(x, dtype=float)
        if x.shape != (self.n_var,):
            raise ValueError(f"x has shape {x.shape}: expected ({self.n_var},)")
        return self.decode_population(x[None])[0]

    def encode(self, waypoints) -> np.ndarray:
        """The inverse of :meth:`decode`: ``(n + 2, 3)`` waypoints (or the ``(n, 3)`` free ones).

        For the corridor encoding a waypoint outside the corridor is moved to the nearest
        representable point."""
        P = np.asarray(waypoints, dtype=float)
        n = self.n_waypoints
        if P.shape == (n + 2, 3):
            P = P[1:-1]
        if P.shape != (n, 3):
            raise ValueError(f"waypoints have shape {P.shape}: expected ({n + 2}, 3) or ({n}, 3)")
        return self.encoding.encode(P)

    def absolute(self) -> AUVPathProblem:
        """This problem in the absolute encoding (§3: the waypoint coordinates themselves).

        ``self`` if it is absolute already; otherwise a shallow copy that shares the scenario,
        the obstacle arrays and the broad phase, with the absolute encoding's bounds.  Its
        ``decode(x)`` of ``x = self.decode(y)[1:-1].ravel()`` is ``self.decode(y)``.
        """
        if self.encoding.name == "absolute":
            return self
        twin = copy.copy(self)
        twin.encoding = AbsoluteEncoding(self.scenario, self.n_waypoints)
        twin.xl, twin.xu = twin.encoding.xl, twin.encoding.xu
        return twin

    # --- evaluation (§4) ----------------------------------------------------------------
    def terms(self, X) -> dict[str, np.ndarray]:
        """Every §4 term for a population ``X`` ``(N, 3n)``, each an ``(N,)`` array."""
        W = self.decode_population(X)
        (sc, sr), (blo, bhi) = self.obstacles.spheres, self.obstacles.boxes
        psi_max, theta_max = self.scenario.max_turn, self.scenario.max_pitch
        if self.backend == "numba" and self.grid is not None:
            length, F2, inside, v_psi, v_theta = self.grid.path_terms(W, psi_max, theta_max).T
        elif self.backend == "numba":
            length, F2, inside, v_psi, v_theta = kernel.evaluate_paths(
                W, sc, sr, blo, bhi, psi_max, theta_max
            ).T
        else:
            length, F2, inside, v_psi, v_theta = geometry.path_terms(
                W, sc, sr, blo, bhi, psi_max, theta_max
            )
        F1 = length / self.L_SE
        V_O = inside / self.L_SE
        V = V_O + v_psi + v_theta
        V_D = V_A = np.zeros_like(V)
        if self.obstacles.hazards is not None:  # scenes without the hazards score as before
            hz = hazards.path_hazards(W, self.obstacles.hazards, self.backend) / self.L_SE
            V_D, V_A = hz[:, 0], hz[:, 1]
            V = V + V_D + V_A
        extra = {}
        if self.objective == "time":
            # F1 is the travel time over the still-water time of the straight line
            T, V_C = travel_times(W, self.scenario.current, self.speed, t0=self.depart)
            F1 = T * self.speed / self.L_SE
            V = V + V_C
            extra = {"time": T, "V_C": V_C}
        feasible = V <= geometry.FEASIBILITY_TOL
        F3 = np.where(feasible, 0.0, 1.0)
        w1, w2, w3 = self.weights
        penalty = w1 * F1 + w2 * F2 + w3 * (F3 + V)
        return {
            "length": length,
            "F1": F1,
            "F2": F2,
            "F3": F3,
            "V_O": V_O,
            "V_psi": v_psi,
            "V_theta": v_theta,
            "V_depth": V_D,
            "V_altitude": V_A,
            "V": V,
            "feasible": feasible,
            "penalty": penalty,
            "weighted": w1 * F1 + w2 * F2,
            **extra,
        }

    def segment_inside_length(self, A, B) -> np.ndarray:
        """Length (m) of each segment ``A[i] -> B[i]`` inside the inflated obstacles, ``(N,)``.

        ``A``, ``B``: ``(N, 3)``; the §4 inside length summed over obstacles (0 exactly when
        the segment is collision-free), by the broad phase when this problem has one — the batch
        query for motion validity checks (roadmaps)."""
        A = np.ascontiguousarray(A, dtype=float)
        B = np.ascontiguousarray(B, dtype=float)
        if A.ndim != 2 or A.shape[1] != 3 or A.shape != B.shape:
            raise ValueError(f"A {A.shape}, B {B.shape}: expected two (N, 3) arrays")
        if self.grid is not None:
            return self.grid.segment_inside_length(A, B)
        W = np.stack([A, B, B], axis=1)  # a zero-length second segment adds exactly 0
        ob = self.obstacles
        return kernel.evaluate_paths(W, *ob.spheres, *ob.boxes, 1.0, 1.0)[:, 2]

    def clearances(self, X) -> np.ndarray:
        """Smallest distance (m) from each path to an inflated obstacle surface, ``(N,)``."""
        W = self.decode_population(X)
        if self.grid is not None:
            return self.grid.path_clearance(W)
        return geometry.path_clearance(W, *self.obstacles.spheres, *self.obstacles.boxes)

    def _evaluate(self, x, out, *args, **kwargs):
        t = self.terms(x)
        if self.form == "penalty":
            out["F"] = t["penalty"][:, None]
            return
        G = np.column_stack([t["V_O"] + t.get("V_C", 0.0), t["V_psi"], t["V_theta"]])
        if self.obstacles.hazards is not None:
            G = np.column_stack([G, t["V_depth"], t["V_altitude"]])
        # one feasibility tolerance everywhere: within it, pymoo must see a feasible point too
        out["G"] = np.where(t["feasible"][:, None], 0.0, G)
        if self.form == "constrained":
            out["F"] = t["weighted"][:, None]
        elif self.clearance:
            out["F"] = np.column_stack([t["F1"], t["F2"], -self.clearances(x)])
        else:
            out["F"] = np.column_stack([t["F1"], t["F2"]])

    def fitness(self, X) -> np.ndarray:
        """This form's scalar fitness (the penalty fitness for ``"multi"``), ``(N,)``."""
        t = self.terms(X)
        return t["weighted"] if self.form == "constrained" else t["penalty"]

    def report(self, x) -> PathReport:
        """Every §4 term of one solution ``x`` ``(3n,)``, by the code of ``_evaluate``."""
        x = np.asarray(x, dtype=float)
        if x.shape != (self.n_var,):
            raise ValueError(f"x has shape {x.shape}: expected ({self.n_var},)")
        t = {k: v[0] for k, v in self.terms(x[None]).items()}
        F = t["weighted"] if self.form == "constrained" else t["penalty"]
        return PathReport(
            F=float(F),
            length=float(t["length"]),
            F1=float(t["F1"]),
            F2=float(t["F2"]),
            F3=float(t["F3"]),
            V_O=float(t["V_O"]),
            V_psi=float(t["V_psi"]),
            V_theta=float(t["V_theta"]),
            V=float(t["V"]),
            feasible=bool(t["feasible"]),
            clearance=float(self.clearances(x[None])[0]),
            V_depth=float(t["V_depth"]),
            V_altitude=float(t["V_altitude"]),
            time=self._report_time(x),
        )

    def _report_time(self, x) -> float | None:
        T, V_C = travel_times(
            self.decode(x)[None], self.scenario.current, self.speed, t0=self.depart
        )
        return float(T[0]) if V_C[0] == 0 else None

    def __repr__(self) -> str:
        return (
            f"AUVPathProblem({self.scenario.name!r}, form={self.form!r}, "
            f"weights={self.weights}, encoding={self.encoding.name!r}, n_var={self.n_var})"
        )


def _roadmap_reference(problem: AUVPathProblem) -> np.ndarray:
    """The shortest roadmap route of the problem's scene (the straight line if none is found)."""
    from auvopt.planning.roadmap import find_routes

    routes = find_routes(problem)
    return routes[0] if routes else None
