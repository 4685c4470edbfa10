"""Planning runs and the paper's comparison (§10–11).

:func:`plan` runs one seeded planner on one scenario and returns a :class:`PlanResult`, whose
:meth:`~PlanResult.to_dict` is the ``auvopt plan`` JSON (schema of §11).  :func:`compare` runs
several planners over R seeded runs (run r uses seed S + r), each run independent so any row can be
re-run alone with :func:`plan`.
"""

from __future__ import annotations

import dataclasses
import datetime as _dt
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import casadi
import numpy as np
import pymoo
from pymoo.core.callback import Callback
from pymoo.optimize import minimize
from pymoo.termination import get_termination

import auvopt
from auvopt.algorithms.hybrid import Hybrid
from auvopt.errors import InputError
from auvopt.experiments.output import json_safe
from auvopt.experiments.registry import (
    COMPARE_ALGORITHMS,
    DEFAULT_ALGORITHM,
    algorithm_keywords,
    make_algorithm,
)
from auvopt.planning import hazards, kernel
from auvopt.planning.datafiles import embed_data_files
from auvopt.planning.defaults import DEFAULT_POP_SIZE
from auvopt.planning.effort import WithinBudget
from auvopt.planning.flow_plan import FlowPlan, flow_plan
from auvopt.planning.polish import PolishResult, polish
from auvopt.planning.problem import AUVPathProblem, PathReport
from auvopt.planning.sampling import RoadmapSampling
from auvopt.planning.scenario import Scenario, load_scenario

__all__ = ["SAMPLINGS", "SCHEMA", "CompareResult", "PlanResult", "Budget", "compare", "plan"]

SAMPLINGS = ("uniform", "roadmap")
"""Initial populations :func:`plan` offers: pymoo's/§5's uniform one, or roadmap routes."""

SCHEMA = 1
"""Version of the plan JSON layout."""


@dataclass(frozen=True)
class Budget:
    """A run's termination: ``n_evals`` evaluations or ``n_gen`` generations (exactly one)."""

    n_evals: int | None = 10_000
    n_gen: int | None = None

    def __post_init__(self):
        if (self.n_evals is None) == (self.n_gen is None):
            raise InputError("budget: give exactly one of n_evals and n_gen")
        for key in ("n_evals", "n_gen"):
            v = getattr(self, key)
            if v is not None and (isinstance(v, bool) or not isinstance(v, int) or v < 1):
                raise InputError(f"budget: {key} = {v!r} must be an integer >= 1")

    @property
    def termination(self) -> tuple[str, int]:
        return ("n_evals", self.n_evals) if self.n_evals is not None else ("n_gen", self.n_gen)

    def pymoo_termination(self):
        """The pymoo termination: an evaluation budget stops before a generation that would
        overrun it (:class:`~auvopt.planning.effort.WithinBudget`)."""
        if self.n_evals is not None:
            return WithinBudget(self.n_evals)
        return get_termination("n_gen", self.n_gen)


@dataclass(frozen=True)
class PlanResult:
    """The outcome of one planning run (§11 ``auvopt plan`` JSON)."""

    scenario: Scenario
    algorithm: str
    seed: int
    params: dict
    x: np.ndarray = field(repr=False)
    waypoints: np.ndarray = field(repr=False)
    report: PathReport
    history: np.ndarray = field(repr=False)
    """Best-so-far fitness after each generation."""
    history_evals: np.ndarray = field(repr=False)
    """Work done by then, in equivalent evaluations (exact ones plus the NLP's, see
    :mod:`auvopt.planning.effort`)."""
    time_s: float
    """Planning time (s), start-up excluded."""
    history_time_s: np.ndarray = field(default=None, repr=False)
    """Wall time (s) since the start of the run after each generation."""
    objective: str = "length"
    """What ``F1`` measured: ``"length"`` (§4) or ``"time"`` (the travel time in the scenario's
    current, :mod:`auvopt.planning.travel_time`); ``"energy"``: the plan is the energy-optimal
    trajectory (:mod:`auvopt.planning.flow_plan`)."""
    flow: FlowPlan | None = field(default=None, repr=False)
    """For ``"time"`` and ``"energy"``: the flow stage's outcome (its dense, verified
    trajectory, flown by ``auvopt track``), None if it found no verified trajectory whose
    waypoints are feasible."""
    stages: dict | None = None
    """A staged planner's record (the hybrid's: ``{"found_by": ..., "stages": [...]}``, see
    :class:`~auvopt.algorithms.hybrid.Hybrid`), else None."""

    @property
    def fitness(self) -> float:
        return self.report.F

    @property
    def length(self) -> float:
        return self.report.length

    @property
    def feasible(self) -> bool:
        """§4's verdict on the waypoints; with a flow stage's trajectory, its verification and
        §4's geometric checks of the waypoints (a leg the vehicle drifts along is feasible)."""
        return self.flow is not None or self.report.feasible

    def to_dict(self, plan_dir: str | Path | None = None) -> dict:
        """The plan JSON; ``data_files`` carries the scenario's data files
        (:func:`auvopt.planning.datafiles.embed_data_files`; a large file's path relative to
        ``plan_dir``, the folder the JSON is written to)."""
        from auvopt.mission.plan_fields import geographic_fields

        return {
            "schema": SCHEMA,
            "scenario": self.scenario.name,
            "scenario_toml": self.scenario.to_toml(),
            "data_files": embed_data_files(self.scenario, plan_dir),
            "algorithm": self.algorithm,
            "objective": self.objective,
            "seed": self.seed,
            "params": json_safe(self.params),
            "waypoints": self.waypoints.tolist(),
            **geographic_fields(self.scenario, self.waypoints),
            "fitness": self.fitness,
            "length": self.length,
            "feasible": self.feasible,
            "report": self.report.to_dict(),
            "history": self.history.tolist(),
            "history_evals": self.history_evals.tolist(),
            "history_time_s": None if self.history_time_s is None else self.history_time_s.tolist(),
            "time_s": self.time_s,
            **({} if self.stages is None else {"stages": json_safe(self.stages)}),
            "auvopt_version": auvopt.__version__,
            "pymoo_version": pymoo.__version__,
            "casadi_version": casadi.__version__,
            "created": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
            **({} if self.flow is None else {"trajectory": self._flow_dict()}),
        }

    def _flow_dict(self) -> dict:
        traj = self.flow.trajectory
        return {
            **traj.to_dict(),
            "departure": traj.departure,
            "time": traj.duration,
            "seed": self.flow.seed,
            "candidates": self.flow.candidates,
            "waypoints_from_trajectory": self.flow.resampled,
        }


class _History(Callback):
    """Records the best-so-far fitness and the evaluation count after every generation."""

    def __init__(self, on_generation: Callable[[int], None] | None):
        super().__init__()
        self.best: list[float] = []
        self.evals: list[int] = []
        self.times: list[float] = []
        self.t0 = time.perf_counter()
        self.on_generation = on_generation
        self._seen = 0

    def notify(self, algorithm):
        opt = algorithm.opt
        # the penalty form's F is the fitness itself: no re-evaluation
        f = float(np.min(opt.get("F")[:, 0])) if len(opt) else math.inf
        self.best.append(min(f, self.best[-1]) if self.best else f)
        self.evals.append(int(algorithm.evaluator.n_eval))
        self.times.append(time.perf_counter() - self.t0)
        if self.on_generation is not None:
            self.on_generation(self.evals[-1] - self._seen)
            self._seen = self.evals[-1]


def plan(
    scenario: Scenario | str,
    algorithm: str = DEFAULT_ALGORITHM,
    *,
    budget: Budget | None = None,
    pop_size: int = DEFAULT_POP_SIZE,
    seed: int = 1,
    params: dict | None = None,
    encoding: str = "absolute",
    sampling: str = "uniform",
    n_waypoints: int | None = None,
    objective: str = "length",
    on_generation: Callable[[int], None] | None = None,
    energy=None,
    depart: float = 0.0,
    depart_window: tuple[float, float] | None = None,
) -> PlanResult:
    """Plan a path for ``scenario`` with the planner called ``algorithm`` (§11).

    The penalty form of the problem is optimised, in the decision-vector ``encoding``
    (``"absolute"``, ``"corridor"`` along the straight line, or ``"corridor-roadmap"`` along the
    shortest roadmap route; :mod:`auvopt.planning.encoding`); ``params`` are the algorithm's
    keywords; ``sampling="roadmap"`` starts a quarter of the population on OMPL roadmap routes
    (:class:`~auvopt.planning.sampling.RoadmapSampling`, for every planner that takes
    ``sampling=``); ``n_waypoints`` overrides the scenario's waypoint count; ``objective``:
    ``"length"`` (§4's ``F1``) or ``"time"`` (the travel time through the scenario's current,
    ``AUVPathProblem(objective="time")``) or ``"energy"``; ``on_generation(new_evals)`` is
    called after every generation (progress bars).

    For ``"time"`` and ``"energy"`` the flow lattice's route and the straight line seed the
    Zermelo polish first (:func:`~auvopt.planning.flow_plan.flow_plan`; ``energy`` an
    :class:`~auvopt.vehicle.energy.EnergyParams`, default the scenario's vehicle's; ``depart``
    (s) the departure time, or ``depart_window = (T0, T1)`` to choose it); its verified
    trajectory, resampled into the waypoints, is the plan when those waypoints pass §4's
    geometric checks, and the swarm does not run (the history is that one path, at no
    evaluations).  Otherwise the swarm runs on the budget and its best path is polished too.
    """
    if objective not in ("length", "time", "energy"):
        raise ValueError(f"objective = {objective!r}: unknown (known: length, time, energy)")
    if not isinstance(scenario, Scenario):
        scenario = load_scenario(scenario)
    if n_waypoints is not None:
        scenario = AUVPathProblem(scenario, n_waypoints=n_waypoints).scenario
    budget = budget or Budget()
    params = dict(params or {})
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise InputError(f"seed = {seed!r}: must be an integer >= 0")
    if sampling not in SAMPLINGS:
        raise InputError(f"sampling = {sampling!r}: unknown (known: {', '.join(SAMPLINGS)})")
    built = dict(params)
    if sampling == "roadmap":
        if "sampling" not in algorithm_keywords(algorithm):
            raise InputError(f"sampling = 'roadmap': {algorithm} takes no sampling")
        built["sampling"] = RoadmapSampling()
    algo = make_algorithm(algorithm, pop_size=pop_size, **built)
    swarm_objective = "time" if objective == "energy" else objective
    t_dep = float(depart_window[0]) if depart_window is not None else float(depart)
    if encoding == "corridor-roadmap":
        problem = AUVPathProblem(
            scenario,
            encoding="corridor",
            reference="roadmap",
            objective=swarm_objective,
            depart=t_dep,
        )
    else:
        problem = AUVPathProblem(
            scenario, encoding=encoding, objective=swarm_objective, depart=t_dep
        )
    kernel.warm_up()
    hazards.warm_up()
    history = _History(on_generation)
    t0 = history.t0 = time.perf_counter()
    first = flow = None
    if objective in ("time", "energy"):  # the flow stage first: the swarm only where it fails
        first = _flow_plan(problem, None, objective, energy, t_dep, depart_window)
    if first is not None and _waypoints_pass(problem, first.waypoints):
        x, flow, stages = problem.encode(first.waypoints), first, None
        elapsed = time.perf_counter() - t0
        history.best, history.evals, history.times = [problem.fitness(x[None])[0]], [0], [elapsed]
    else:
        term = budget.pymoo_termination()
        res = minimize(problem, algo, term, seed=seed, callback=history, verbose=False)
        X = np.atleast_2d(res.pop.get("X") if res.X is None else res.X)
        x = X[int(np.argmin(problem.fitness(X)))]
        stages = _stages(res.algorithm)
        if first is not None:
            x, flow = _flow_stage(problem, x, objective, energy, t_dep, depart_window, first)
        elapsed = time.perf_counter() - t0
    rep = problem.report(x)
    return PlanResult(
        scenario=scenario,
        algorithm=algorithm,
        seed=seed,
        params={
            **_algorithm_params(algo),
            "pop_size": pop_size,
            **params,
            budget.termination[0]: budget.termination[1],
            "encoding": encoding,
            "sampling": sampling,
        },
        x=x,
        waypoints=problem.decode(x),
        report=rep,
        history=np.array(history.best),
        history_evals=np.array(history.evals),
        time_s=elapsed,
        history_time_s=np.array(history.times),
        objective=objective,
        flow=flow,
        stages=stages,
    )


def _flow_plan(problem, seeds, objective, energy, depart, depart_window, own_seeds=True):
    return flow_plan(
        problem,
        seeds,
        objective=objective,
        speed=problem.speed,
        energy=energy,
        depart=depart,
        depart_window=depart_window,
        own_seeds=own_seeds,
    )


def _waypoints_pass(problem, W) -> bool:
    """A verified trajectory's waypoints ``W`` pass §4's geometric checks (the current aside:
    a leg the vehicle drifts along is feasible)."""
    geometric = AUVPathProblem(problem.scenario, n_waypoints=problem.n_waypoints)
    return bool(geometric.report(geometric.encode(np.asarray(W))).feasible)


def _flow_stage(problem, x, objective, energy, depart, depart_window, first):
    """The flow stage after the swarm: ``(x, FlowPlan or None)`` (see :func:`plan`).

    ``first``: the flow plan from the lattice's route and the straight line, made before the
    swarm ran (its trajectory is unverified, or its waypoints fail §4's geometric checks); the
    swarm's best path is polished too and the better verified trajectory kept.  It is the plan
    when it beats the swarm's path (time: its travel time, or the swarm's path is infeasible;
    energy: always).  Its resampled waypoints replace the swarm's when they pass §4's geometric
    checks; with few waypoints around an obstacle the chords of a smooth trajectory may cut the
    margin, and the swarm's waypoints stay (the trajectory is then the plan that ``auvopt
    track`` flies)."""
    fp = _flow_plan(
        problem, {"global": problem.decode(x)}, objective, energy, depart, depart_window, False
    )

    def key(f):
        tr = f.trajectory
        return (not f.feasible, tr.energy if objective == "energy" else tr.duration)

    if key(first) <= key(fp):
        fp = dataclasses.replace(first, candidates={**first.candidates, **fp.candidates})
    else:
        fp = dataclasses.replace(fp, candidates={**first.candidates, **fp.candidates})
    if not fp.feasible:
        return x, None
    rep = problem.report(x)
    if objective == "time" and rep.feasible and rep.time <= fp.trajectory.duration:
        return x, None
    xf = problem.encode(fp.waypoints)
    if not _waypoints_pass(problem, problem.decode(xf)):
        return x, dataclasses.replace(fp, waypoints=problem.decode(x), resampled=False)
    return xf, fp


def _stages(algo) -> dict | None:
    """The stage record of a staged planner (``algo.stages``), else None."""
    stages = getattr(algo, "stages", None)
    if not stages:
        return None
    return {"found_by": algo.data.get("found_by"), "stages": list(stages)}


def _algorithm_params(algo) -> dict:
    """Every parameter of an auvopt algorithm (its validated settings dataclass), else {}."""
    settings = getattr(algo, "params", None)
    return dataclasses.asdict(settings) if dataclasses.is_dataclass(settings) else {}


@dataclass(frozen=True)
class CompareResult:
    """All runs of :func:`compare`, by algorithm, in run order."""

    scenario: Scenario
    runs: dict[str, list[PlanResult]]
    seeds: list[int]
    budget: Budget
    pop_size: int
    polished: dict[str, list[PolishResult]] = field(default_factory=dict)
    """The post-hoc polish of every run's result, outside the budget, by algorithm (not for
    ``hybrid`` and ``line-polish``, whose results are polished already)."""

    def best(self) -> PlanResult:
        """The overall best run (lowest fitness; feasible first)."""
        every = [r for rs in self.runs.values() for r in rs]
        return min(every, key=lambda r: (not r.feasible, r.fitness))


def compare(
    scenario: Scenario | str,
    algorithms: Sequence[str] = COMPARE_ALGORITHMS,
    *,
    runs: int = 8,
    budget: Budget | None = None,
    pop_size: int = DEFAULT_POP_SIZE,
    seed: int = 1,
    polish_results: bool = True,
    params: dict | None = None,
    n_waypoints: int | None = None,
    on_generation: Callable[[int], None] | None = None,
) -> CompareResult:
    """The paper's experiment (§10): every algorithm, ``runs`` runs, run r with seed S + r.

    ``polish_results``: also polish every run's result (:func:`auvopt.polish`), so that the raw and
    polished results stand side by side (the gain of the polish and of the swarm).
    ``params[name]``: keywords of algorithm ``name``; ``n_waypoints`` as in :func:`plan`.
    """
    if not isinstance(scenario, Scenario):
        scenario = load_scenario(scenario)
    if n_waypoints is not None:
        scenario = AUVPathProblem(scenario, n_waypoints=n_waypoints).scenario
    params = dict(params or {})
    for name in params:
        if name not in algorithms:
            raise InputError(f"params: {name!r} is not one of the algorithms compared")
    if isinstance(runs, bool) or not isinstance(runs, int) or runs < 1:
        raise InputError(f"runs = {runs!r}: must be an integer >= 1")
    for name in algorithms:
        make_algorithm(name, pop_size=pop_size, **params.get(name, {}))  # fail before any run
    budget = budget or Budget()
    seeds = [seed + r for r in range(runs)]
    results = {
        name: [
            plan(
                scenario,
                name,
                budget=budget,
                pop_size=pop_size,
                seed=s,
                params=params.get(name),
                on_generation=on_generation,
            )
            for s in seeds
        ]
        for name in algorithms
    }
    polished = {}
    if polish_results:
        problem = AUVPathProblem(scenario)
        polished = {
            name: [polish(problem, r.x) for r in rs]
            for name, rs in results.items()
            if not isinstance(make_algorithm(name), Hybrid)  # polished already
        }
    return CompareResult(scenario, results, seeds, budget, pop_size, polished)
