"""Three-stage planner: OMPL roadmap routes, a global swarm search started on them, then the
CasADi/IPOPT polish of the best candidates.

``minimize(problem, Hybrid(), ("n_evals", 10000), seed=1)`` first looks for collision-free
routes in distinct passages with OMPL (:func:`~auvopt.planning.roadmap.find_routes`, seeded from
the run's seed), starts part of the swarm on them
(:class:`~auvopt.planning.sampling.RoadmapSampling`) and adds the best ``route_starts``
converted routes to the polish's starts.  Then it runs the inner algorithm
(:class:`~auvopt.algorithms.ImprovedSPSO` by default) on the evaluation budget minus what the
polish stage may need for its exact checks, then :func:`~auvopt.planning.polish.polish` on the
best ``n_polish`` distinct solutions of the final population (for a swarm: the personal bests),
ranked by Deb's rules (§5), on the best ``route_starts`` roadmap routes, on two spirals when
the line is steeper than the pitch limit (:func:`~auvopt.planning.helix.helix_starts`), on two
switchbacks when a route or the swarm's best has a leg steeper than the limit
(:func:`~auvopt.planning.switchback.switchback_starts`), and on
``line_starts`` deterministic starts near the straight
line (:func:`line_starts`) — a cheap first pass (one NLP solve each, IPOPT tolerance
:data:`FIRST_PASS_TOL`; a start repeated is polished once) — then refines the best of these
by the exact §4 evaluation (tolerance :data:`REFINE_TOL`, ``polish_rounds`` re-linearisations),
in a chain of calls each started on the one before's result: L-BFGS, then CasADi's exact Hessian
(``refine_hessians``), and returns the end of the chain.  The polish is
deterministic, so a run is reproducible from its seed.  While the result is infeasible and the
budget lasts, rescue rounds plan other routes, restart the swarm and polish again (see
:class:`Hybrid`).
"""

from __future__ import annotations

import copy
import dataclasses
import math
import time

import numpy as np
from pymoo.core.algorithm import Algorithm
from pymoo.core.population import Population
from pymoo.termination.max_eval import MaximumFunctionCallTermination

from auvopt.algorithms.base import BatchEvaluator
from auvopt.algorithms.common import check_pymoo_kwargs, deb_rank
from auvopt.planning.effort import WithinBudget
from auvopt.planning.geometry import FEASIBILITY_TOL
from auvopt.planning.helix import helix_starts
from auvopt.planning.polish import HESSIANS, polish, polish_eval_cap
from auvopt.planning.problem import AUVPathProblem
from auvopt.planning.roadmap import (
    PLANNERS,
    RoadmapSettings,
    convert_route,
    fit_route,
    plan_routes,
    segment_check_evals,
)
from auvopt.planning.sampling import RoadmapSampling
from auvopt.planning.switchback import switchback_starts

__all__ = ["FIRST_PASS_TOL", "REFINE_TOL", "RESCUE_PLANNERS", "Hybrid", "line_starts"]

FIRST_PASS_TOL = 1e-6
"""IPOPT tolerance of the cheap first polish of every start."""
REFINE_TOL = 1e-8
"""IPOPT tolerance of the refinement of the best first-pass result."""
FIRST_PASS_MAX_ITER = 25
"""IPOPT iteration limit of a first-pass polish call (a budget may lower it): enough to tell the
starts' passages apart.  Measured with L-BFGS at 40,000 evaluations, seeds 1-3, limits 25/50
against 100/100 (first pass/refinement): mean fitness within 0.02 % on space1, forest, survey
and wall, 0.24 % higher on narrow; the polish stage about half as long."""
FIRST_PASS_ROUNDS = 1
"""NLP solves of a first-pass polish call: one, the box planes and sphere slots chosen from the
start.  Every further round restarts IPOPT (its barrier and its L-BFGS memory) to gain what the
refinement of the winner gains anyway.  Measured at 40,000 evaluations, 8 seeds, every shipped
scene, one round against three (with ``polish_share`` 0.75 and a two-round refinement): mean
fitness within 0.01 % on every scene (narrow 0.07 % lower), the first pass a third as long."""
REFINE_MAX_ITER = 50
"""IPOPT iteration limit per round of the refinement (a budget may lower it)."""
EXACT_REFINE_MIN_ITER = 20
"""Exact-Hessian IPOPT iterations a round that an ``"exact"`` call of the refinement
(``Hybrid(refine_hessians=...)``) must be able to afford; with less work left (a small budget)
it is skipped, or made with L-BFGS when it is the refinement's first call."""
ITERATION_STEP = 5
"""A budget-capped IPOPT iteration limit is rounded down to a multiple of this (from 10 up): the
polish builds one NLP per limit (:func:`~auvopt.planning.polish.polish` caches it), so runs
whose work left differs a little reuse one build instead of making their own."""
MIN_POLISH_ITERATIONS = 6
"""IPOPT iterations a first-pass polish call should get at least; a small budget polishes fewer
starts (the best by exact evaluation) rather than starving all of them."""

RESCUE_PLANNERS = ("rrtconnect", "bitstar", "rrt")
"""OMPL planners of the rescue rounds, in turn (:class:`Hybrid`: a run with no feasible path yet
plans again, each round with the next planner, a new seed and four times the iterations)."""
RESCUE_ITERATIONS = 4
"""Factor on the roadmap's planner iterations in a rescue round."""
ROADMAP_SHARE = 0.5
"""Most of the global stage's budget the first roadmap may use, with an ``n_evals`` budget
(``RoadmapSettings.max_checks``; binds on small budgets only)."""
RESCUE_ROADMAP_SHARE = 0.2
"""Most of a rescue round's work its roadmap may use (``RoadmapSettings.max_checks``)."""
RESCUE_MIN_SWARM_GENERATIONS = 5
"""A rescue round restarts the swarm only when its share buys this many generations."""

ITERATION_COST = 3
"""Worst case assumed, per IPOPT iteration, of objective/constraint evaluations; each iteration
also costs one gradient and one Hessian (:mod:`auvopt.planning.effort`); the IPOPT iteration
limit of a polish under a budget is the work left over ``rounds`` times that."""


def _default_inner(pop_size):
    from auvopt.algorithms.improved_spso import ImprovedSPSO

    return ImprovedSPSO(pop_size=pop_size)


class Hybrid(Algorithm):
    """ImprovedSPSO (or any single-objective pymoo algorithm) followed by the NLP polish.

    Parameters
    ----------
    algorithm
        The global stage, a pymoo ``Algorithm`` not yet set up (default
        ``ImprovedSPSO(pop_size=40)``).
    pop_size
        Swarm size of the default ``ImprovedSPSO`` (default 40; an error together with
        ``algorithm``).
    n_polish
        How many of the best distinct solutions of the final population are polished (default 1).
    line_starts
        How many deterministic starts near the straight line are polished too (default 2; see
        :func:`line_starts`).
    polish_rounds
        ``rounds`` of the refinement's :func:`~auvopt.planning.polish.polish` call (default 2;
        a first-pass call makes :data:`FIRST_PASS_ROUNDS`).
    **kwargs
        Only pymoo ``Algorithm`` keywords (``termination``, ``seed``, ``verbose``, ...).

    polish_share
        Share of an ``n_evals`` budget kept for the polish stage (default 0.75: the returned
        path grows from a roadmap route or a line start in most runs, from the swarm's best in
        15 of 64 on the shipped scenes; measured at 40,000 evaluations, 8 seeds, against 0.5:
        mean fitness within 0.01 % on every scene, the swarm stage half as long).
    roadmap
        The roadmap stage: ``True`` (default settings), a
        :class:`~auvopt.planning.roadmap.RoadmapSettings`, or ``False`` (off: the swarm starts
        uniformly and the polish gets no route starts, as before the roadmap existed).
    route_starts
        How many of the converted routes (best first, Deb's rules) are polished (default 2).
    polish_hessian
        IPOPT's Hessian in every first-pass polish call
        (:data:`~auvopt.planning.polish.HESSIANS`): ``"limited-memory"`` (default; L-BFGS, no
        Hessian work to pay, so a budget polishes every start) or ``"exact"`` (CasADi's Hessian).
    refine_hessians
        IPOPT's Hessian of each call of the refinement, in turn, each call started on the
        previous one's result (default ``("limited-memory", "exact")``).  L-BFGS stops at its
        iteration limit short of the optimum in a forest of spheres, where the exact Hessian
        converges in as many iterations; started on the L-BFGS result, the exact call never
        returns a worse path (the polish keeps only an exact improvement).  An ``"exact"`` call
        is skipped when the work left cannot buy :data:`EXACT_REFINE_MIN_ITER` exact iterations a
        round (made with L-BFGS if it is the first).  Measured in ``docs/guide/comparisons.md``.

    Budget, in equivalent evaluations (exact ones plus the NLP's, :mod:`auvopt.planning.effort`):
    with an ``("n_evals", E)`` termination the global stage gets ``E - polish_budget(E)``
    evaluations, ``polish_budget(E) = max(ceil(polish_share * E), exact_cap)`` with
    ``exact_cap = (n_polish + route_starts + line_starts) * polish_eval_cap(FIRST_PASS_ROUNDS) +
    len(refine_hessians) * polish_eval_cap(polish_rounds) + 2 routes + 1`` (``routes``: the
    roadmap routes, two conversions each, ranked by one exact evaluation each; the roadmap's
    own segment checks are counted too, see below), and the polish stage at most the rest: each
    polish call (the swarm's bests, the routes, the line starts, then the refinement's) gets an
    IPOPT iteration limit that fits an equal share of the work left (:data:`ITERATION_COST` per
    iteration); a call whose work would still overrun is discarded
    (its result unused, as if the run had stopped before it) and retried with half the
    iteration limit, down to none, when the stage ends; so the run never exceeds E.  With any
    other termination the global stage gets that termination and the
    polish's work comes on top.  ``evaluator.n_eval`` counts all the work.  ``res.X``/``res.F``
    are the returned path; ``res.algorithm.data`` holds ``raw_X``, ``raw_F`` (the global
    stage's best), ``candidates`` (the starts polished),
    ``polish`` (the :class:`~auvopt.planning.polish.PolishResult` of each call kept: the first
    pass's, one per start in ``candidates``, then the refinement's),
    ``global_evals`` (the global stage's evaluations), ``ranking_evals`` (the exact evaluations
    that ranked the polish's starts), ``polish_work`` (the polish calls'
    equivalent evaluations; the final re-evaluation is one more; these are the first round's, the
    roadmap's work and the routes' conversion are in ``global_evals``),
    ``global_time_s`` and
    ``polish_time_s``, ``roadmap_time_s``; ``res.algorithm.routes`` holds the roadmap's routes.

    The roadmap's work is counted in the same currency: its exact segment checks (OMPL's state
    and motion checks, the shortening's, the conversions') at ``n + 1`` a evaluation
    (:func:`~auvopt.planning.roadmap.segment_check_evals`), added to ``evaluator.n_eval``
    before the swarm starts (``roadmap_evals`` in ``res.algorithm.data``), and capped at
    :data:`ROADMAP_SHARE` of the global stage's budget.

    **Rescue rounds.**  With an ``n_evals`` budget, a run whose polished result is still
    infeasible does not stop: while the budget lasts, each round plans new roadmap routes (the
    next of :data:`RESCUE_PLANNERS`, a new seed, :data:`RESCUE_ITERATIONS` times the
    iterations, pitch-limited as always), restarts the swarm on them (a fresh copy of the inner
    algorithm, new seed, its share of the round) and polishes its bests, the new routes and line
    starts at other offsets; a round gets the work the first one used (the last round, all that
    is left).  The first feasible result ends the run, so a run that is feasible after the first
    round is exactly as before.  ``res.algorithm.stages`` lists every stage (round, stage
    ``roadmap``/``swarm``/``polish``, equivalent evaluations, wall time, the best result after
    it) and ``res.algorithm.data["found_by"]`` the stage and the kind of start (``swarm``,
    ``route``, ``helix``, ``switchback``, ``line``) of the returned path.
    """

    def __init__(
        self,
        algorithm: Algorithm | None = None,
        pop_size: int | None = None,
        n_polish: int = 1,
        line_starts: int = 2,
        polish_rounds: int = 2,
        polish_share: float = 0.75,
        roadmap: RoadmapSettings | bool = True,
        route_starts: int = 2,
        polish_hessian: str = "limited-memory",
        refine_hessians: tuple[str, ...] | list[str] = ("limited-memory", "exact"),
        **kwargs,
    ):
        check_pymoo_kwargs(type(self).__name__, kwargs)
        if algorithm is not None and not isinstance(algorithm, Algorithm):
            raise ValueError(f"algorithm = {algorithm!r}: must be a pymoo Algorithm")
        if pop_size is not None and algorithm is not None:
            raise ValueError("pop_size: give it to the algorithm passed, not to Hybrid")
        if not isinstance(n_polish, int) or n_polish < 1:
            raise ValueError(f"n_polish = {n_polish!r}: must be an integer >= 1")
        if not isinstance(line_starts, int) or line_starts < 0:
            raise ValueError(f"line_starts = {line_starts!r}: must be an integer >= 0")
        if not isinstance(polish_rounds, int) or polish_rounds < 1:
            raise ValueError(f"polish_rounds = {polish_rounds!r}: must be an integer >= 1")
        if isinstance(polish_share, bool) or not (
            isinstance(polish_share, (int, float)) and 0 < polish_share < 1
        ):
            raise ValueError(f"polish_share = {polish_share!r}: must be a number in (0, 1)")
        if not isinstance(route_starts, int) or route_starts < 0:
            raise ValueError(f"route_starts = {route_starts!r}: must be an integer >= 0")
        if polish_hessian not in HESSIANS:
            raise ValueError(
                f"polish_hessian = {polish_hessian!r}: must be one of {', '.join(HESSIANS)}"
            )
        if (
            not isinstance(refine_hessians, (tuple, list))
            or not refine_hessians
            or any(h not in HESSIANS for h in refine_hessians)
        ):
            raise ValueError(
                f"refine_hessians = {refine_hessians!r}: must be a non-empty sequence of "
                f"{', '.join(HESSIANS)}"
            )
        if roadmap is True:
            roadmap = RoadmapSettings()
        if roadmap is not False and not isinstance(roadmap, RoadmapSettings):
            raise ValueError(f"roadmap = {roadmap!r}: True, False or a RoadmapSettings")
        if kwargs.get("evaluator") is None:
            kwargs["evaluator"] = BatchEvaluator()
        super().__init__(**kwargs)
        self.algorithm = (
            algorithm
            if algorithm is not None
            else _default_inner(40 if pop_size is None else pop_size)
        )
        self.n_polish = n_polish
        self.line_starts = line_starts
        self.polish_rounds = polish_rounds
        self.polish_share = float(polish_share)
        self.roadmap = roadmap or None
        self.route_starts = route_starts if self.roadmap else 0
        self.polish_hessian = polish_hessian
        self.refine_hessians = tuple(refine_hessians)
        self.routes: list[np.ndarray] = []
        self.n_max_evals = None
        self.inner = None
        self._finished = False

    @property
    def parameters(self) -> dict:
        """The planner's parameters as a plain dict (for provenance records)."""
        inner = getattr(self.algorithm, "parameters", None)
        return {
            "algorithm": type(self.algorithm).__name__,
            "algorithm_parameters": inner if isinstance(inner, dict) else None,
            "n_polish": self.n_polish,
            "line_starts": self.line_starts,
            "polish_rounds": self.polish_rounds,
            "polish_share": self.polish_share,
            "roadmap": None if self.roadmap is None else dataclasses.asdict(self.roadmap),
            "route_starts": self.route_starts,
            "polish_hessian": self.polish_hessian,
            "refine_hessians": list(self.refine_hessians),
        }

    def polish_budget(self, n_evals: int | None = None) -> int:
        """Work kept for the polish stage of an ``n_evals`` budget (equivalent evaluations);
        without ``n_evals``, the most exact evaluations it can use (final re-evaluation
        included)."""
        n_first = self.n_polish + self.route_starts + self.line_starts
        n_routes = 0 if self.roadmap is None else 2 * self.roadmap.routes  # two conversions
        exact = (
            n_first * polish_eval_cap(FIRST_PASS_ROUNDS)
            + len(self.refine_hessians) * polish_eval_cap(self.polish_rounds)
            + n_routes
            + 1
        )
        return exact if n_evals is None else max(math.ceil(self.polish_share * n_evals), exact)

    def _setup(self, problem, **kwargs):
        if not isinstance(problem, AUVPathProblem):
            raise ValueError(f"problem = {problem!r}: Hybrid needs an AUVPathProblem")
        if problem.n_obj != 1:
            raise ValueError(
                f"Hybrid is single-objective; the problem has {problem.n_obj} objectives"
            )
        term = self.termination
        if isinstance(term, MaximumFunctionCallTermination) and np.isfinite(term.n_max_evals):
            self.n_max_evals = int(term.n_max_evals)
            n_inner = self.n_max_evals - self.polish_budget(self.n_max_evals)
            if n_inner < 1:
                raise ValueError(
                    f"n_evals = {term.n_max_evals}: the polish alone may need "
                    f"{self.polish_budget()}"
                )
            inner_term = WithinBudget(n_inner)
        else:
            self.n_max_evals = None
            inner_term = copy.deepcopy(term)
        self.inner = copy.deepcopy(self.algorithm)
        self.stages = []
        self._round = 0
        self._best = None  # (x, F, V, found_by) of the best polished result so far
        self._inner_base = 0  # evaluations made before the current inner stage's evaluator
        self._limit = self.n_max_evals
        self._round_start = -1
        self.start_time = time.time()
        t0 = time.perf_counter()
        self.routes = []
        self._converted = np.empty((0, problem.n_var))
        if self.roadmap is not None:
            seed = 0 if self.seed is None else int(self.seed)
            settings = dataclasses.replace(self.roadmap, seed=seed)
            if self.n_max_evals is not None and settings.max_checks is None:
                cap = int(ROADMAP_SHARE * n_inner) * (problem.n_waypoints + 1)
                settings = dataclasses.replace(settings, max_checks=max(1, cap))
            self.routes = self._plan_routes(settings)
            self._converted = self._charge_conversions(self.routes)
            if self.routes and getattr(self.inner, "sampling", False) is None:
                self.inner.sampling = RoadmapSampling(
                    routes=self.routes, converted=self._converted[: len(self.routes)]
                )
            self._stage("roadmap", 0, t0)
        self.data["roadmap_time_s"] = time.perf_counter() - t0
        self.data["roadmap_evals"] = int(self.evaluator.n_eval)
        self._stage_start = (int(self.evaluator.n_eval), time.perf_counter())
        self.inner.setup(
            problem,
            termination=inner_term,
            seed=self.seed,
            verbose=bool(getattr(self.display, "verbose", False)),
            save_history=self.save_history,
            evaluator=self.evaluator,
        )
        self._finished = False
        self.n_iter = 0

    def _plan_routes(self, settings: RoadmapSettings) -> list:
        """The roadmap's routes, its segment checks counted in ``evaluator.n_eval``."""
        result = plan_routes(self.problem, settings)
        self.evaluator.n_eval += result.evals(self.problem)
        return result.routes

    def _charge_conversions(self, routes) -> np.ndarray:
        """Convert ``routes`` into the encoding, the conversions' segment checks counted: the
        rows ``[:len(routes)]`` by :func:`~auvopt.planning.roadmap.convert_route` (the swarm's
        starts), the rest by :func:`~auvopt.planning.roadmap.fit_route` (more polish starts)."""
        X, checks = [], 0
        for convert in (convert_route, fit_route):
            for r in routes:
                x, c = convert(self.problem, r)
                X.append(x)
                checks += c
        self.evaluator.n_eval += segment_check_evals(self.problem, checks)
        return np.array(X).reshape(len(X), self.problem.n_var)

    def _stage(self, name: str, evals_before: int, t0: float) -> None:
        """Record a finished stage: its work (equivalent evaluations) and wall time."""
        best = self._best
        self.stages.append(
            {
                "round": self._round,
                "stage": name,
                "evals": int(self.evaluator.n_eval) - int(evals_before),
                "time_s": time.perf_counter() - t0,
                "feasible": None if best is None else bool(best[2] <= FEASIBILITY_TOL),
                "F": None if best is None else float(best[1]),
            }
        )

    def has_next(self) -> bool:
        return not self._finished

    def next(self) -> None:
        if self.inner.has_next():
            self.inner.next()
            if self.inner.evaluator is not self.evaluator:  # a rescue round's own count
                self.evaluator.n_eval = self._inner_base + self.inner.evaluator.n_eval
            self.n_iter = max(self.n_iter, self._iter_base + self.inner.n_iter)
            if self._round == 0:
                self.pop, self.opt = self.inner.pop, self.inner.opt
                self.history = self.inner.history  # the global stage's generations
        else:
            if not isinstance(self.inner, _Done):
                self._stage("swarm", *self._stage_start)
            self._polish_stage()
            if not self._rescue():
                self._finished = True
        if self.callback is not None:  # the inner stage's generations, then the polish
            self.callback(self)

    _iter_base = 0

    def _rescue(self) -> bool:
        """Start a rescue round if the result is infeasible and the budget allows one."""
        best = self._best
        if self.n_max_evals is None or best is None or best[2] <= FEASIBILITY_TOL:
            return False
        left = self.n_max_evals - int(self.evaluator.n_eval)
        if left < 2 * self.polish_budget() or int(self.evaluator.n_eval) == self._round_start:
            return False  # no budget for a round, or the last one could spend nothing
        used = self.n_max_evals - left if self._round == 0 else self._round_work
        self._round_work = used
        self._round_start = int(self.evaluator.n_eval)
        self._round += 1
        k = self._round
        share = left if left < 1.5 * used else used
        self._limit = int(self.evaluator.n_eval) + share
        t0, e0 = time.perf_counter(), int(self.evaluator.n_eval)
        new_routes = []
        if self.roadmap is not None:
            base = self.roadmap
            planner = RESCUE_PLANNERS[(k - 1) % len(RESCUE_PLANNERS)]
            settings = dataclasses.replace(
                base,
                planner=planner if planner in PLANNERS else base.planner,
                iterations=base.iterations * RESCUE_ITERATIONS,
                seed=(0 if self.seed is None else int(self.seed)) + 104_729 * k,
                max_checks=max(
                    1, int(RESCUE_ROADMAP_SHARE * share) * (self.problem.n_waypoints + 1)
                ),
            )
            new_routes = self._plan_routes(settings)
            self.routes = self.routes + new_routes
        self._converted = self._charge_conversions(new_routes)
        if self.roadmap is not None:
            self._stage("roadmap", e0, t0)
        polish_work = next(st["evals"] for st in self.stages if st["stage"] == "polish")
        reserve = max(self.polish_budget(), math.ceil(1.5 * polish_work))
        swarm = share - int(self.evaluator.n_eval) + e0 - reserve
        pop = getattr(self.algorithm, "pop_size", None) or 40
        self._stage_start = (int(self.evaluator.n_eval), time.perf_counter())
        self._inner_base = int(self.evaluator.n_eval)
        self._iter_base = self.n_iter
        self.inner = copy.deepcopy(self.algorithm)
        if swarm < RESCUE_MIN_SWARM_GENERATIONS * pop:  # polish only
            self.inner = _Done(self.inner)
            return True
        if new_routes and getattr(self.inner, "sampling", False) is None:
            self.inner.sampling = RoadmapSampling(
                routes=new_routes, converted=self._converted[: len(new_routes)]
            )
        self.inner.setup(
            self.problem,
            termination=WithinBudget(swarm),
            seed=(0 if self.seed is None else int(self.seed)) + k,
            verbose=bool(getattr(self.display, "verbose", False)),
            save_history=False,
            evaluator=BatchEvaluator(),
        )
        return True

    def _candidates(self) -> np.ndarray:
        """The best ``n_polish`` distinct solutions of the global stage, best first (Deb)."""
        if isinstance(self.inner, _Done):
            return np.empty((0, self.problem.n_var))
        pop = (
            self.inner.pop
            if self.inner.opt is None
            else Population.merge(self.inner.opt, self.inner.pop)
        )
        X = np.asarray(pop.get("X"), dtype=float)
        F = np.asarray(pop.get("F"), dtype=float)[:, 0]
        CV = np.asarray(pop.get("CV"), dtype=float)[:, 0]
        order = np.argsort(deb_rank(np.nan_to_num(F, nan=np.inf), np.nan_to_num(CV, nan=np.inf)))
        scale = self.problem.xu - self.problem.xl
        chosen: list[np.ndarray] = []
        for i in order:
            if all(np.max(np.abs(X[i] - c) / scale) > 1e-6 for c in chosen):
                chosen.append(X[i])
                if len(chosen) == self.n_polish:
                    break
        return np.array(chosen)

    def _route_starts(self) -> np.ndarray:
        """The best ``route_starts`` converted roadmap routes (Deb's rules, exact §4); in a
        rescue round, of its new routes."""
        X = self._converted
        if len(X) == 0 or self.route_starts == 0:
            return np.empty((0, self.problem.n_var))
        t = self.problem.terms(X)
        self.evaluator.n_eval += len(X)
        self._ranking_evals += len(X)
        F = self.problem.fitness(X)
        order = np.argsort(deb_rank(F, np.where(t["feasible"], 0.0, t["V"])), kind="stable")
        chosen: list[np.ndarray] = []
        for i in order:  # two conversions of a route may coincide: polish one
            if all(np.max(np.abs(X[i] - c)) > 1e-9 for c in chosen):
                chosen.append(X[i])
                if len(chosen) == self.route_starts:
                    break
        return np.array(chosen)

    def _polish_stage(self) -> None:
        t_global = time.time() - self.start_time
        t0 = time.perf_counter()
        problem = self.problem
        e0 = int(self.evaluator.n_eval)
        global_evals = e0
        self._ranking_evals = 0
        cands = self._candidates()
        routes = self._route_starts()
        k = self._round
        lines = line_starts(problem, self.line_starts * (k + 1))[self.line_starts * k :]
        spirals = helix_starts(problem, k)  # none unless the line is too steep for the limit
        sources = self.routes + [problem.decode(x) for x in cands[:1]]
        detours, work = switchback_starts(problem, sources, k)  # none unless a leg is too steep
        self.evaluator.n_eval += work
        self._ranking_evals += work
        pool = np.concatenate([cands, routes, spirals, detours, lines])
        kinds = ["swarm"] * len(cands) + ["route"] * len(routes) + ["helix"] * len(spirals)
        kinds += ["switchback"] * len(detours)
        kinds += ["line"] * len(lines)
        pool, kinds = _distinct(pool, kinds)
        starts, kinds = self._affordable(pool, kinds)
        results, origin = [], []
        for i, x in enumerate(starts):
            r = self._budgeted_polish(
                x, FIRST_PASS_TOL, FIRST_PASS_ROUNDS, FIRST_PASS_MAX_ITER, len(starts) - i + 1
            )
            if r is None:
                break
            results.append(r)
            origin.append(kinds[i])
        if results:
            F = np.array([r.report.F for r in results])
            V = np.array([r.report.V for r in results])
            i_best = int(np.argmin(deb_rank(F, np.where(V <= FEASIBILITY_TOL, 0.0, V))))
            best = results[i_best]
            end, refined = best, False  # the chain's last result, and whether it has one
            for j, hessian in enumerate(self.refine_hessians):
                hessian = self._refinement_hessian(hessian, first=not refined)
                if hessian is None:
                    continue
                r = self._budgeted_polish(
                    end.x,
                    REFINE_TOL,
                    self.polish_rounds,
                    REFINE_MAX_ITER,
                    len(self.refine_hessians) - j,
                    hessian,
                )
                if r is None:
                    break
                results.append(r)
                end, refined = r, True
            final_x, kind = end.x, origin[i_best]
        elif self._best is not None or not len(cands):  # a rescue round that polished nothing
            self.pop = self.opt = self._best[4]
            self._stage("polish", e0, t0)
            return
        else:
            final_x, kind = cands[0], "swarm"
        off = Population.new(X=final_x[None])
        self.evaluator.eval(problem, off, algorithm=self)
        # V of the same evaluation (the penalty form's F does not expose it): not new work
        f, cv = float(off.get("F")[0, 0]), float(problem.terms(final_x[None])["V"][0])
        found = {"round": k, "stage": "polish" if results else "swarm", "start": kind}
        if self._best is None or _deb_better(f, cv, self._best[1], self._best[2]):
            self._best = (final_x, f, cv, found, off)
        self.pop = self.opt = self._best[4]
        self._stage("polish", e0, t0)
        if k == 0:
            self.data.update(
                candidates=starts,
                raw_X=cands[0],
                raw_F=float(self.inner.opt.get("F")[0, 0]),
                polish=results,
                global_evals=global_evals,
                ranking_evals=self._ranking_evals,
                polish_work=int(sum(r.work for r in results)),
                global_time_s=t_global,
                polish_time_s=time.perf_counter() - t0,
            )
        self.data.update(found_by=self._best[3], stages=self.stages, rounds=k + 1)
        if getattr(self.display, "verbose", False):
            print(
                f"polish: {len(results)} of {len(starts) + 1} NLP calls within the budget, "
                f"{self.data['polish_work']} equivalent evaluations, "
                f"F {self.data['raw_F']:.6g} -> {float(off.get('F')[0, 0]):.6g}, "
                f"{self.data['polish_time_s']:.2f} s"
            )
        self.n_iter += 1

    def _affordable(self, starts: np.ndarray, kinds: list) -> tuple[np.ndarray, list]:
        """The starts the budget can polish properly, best first.

        With an ``n_evals`` budget, every polish call should get at least
        :data:`MIN_POLISH_ITERATIONS` IPOPT iterations per round: when the work left cannot give
        that to every start (and the refinement), the starts are ranked by one exact evaluation
        each (Deb's rules; counted) and only the best that fit are kept (at least one).  ``kinds``
        names each start's origin; returned with the starts kept."""
        if self._limit is None or len(starts) <= 1:
            return starts, kinds
        per_call = MIN_POLISH_ITERATIONS * FIRST_PASS_ROUNDS * self._iteration_work()
        left = self._limit - self.evaluator.n_eval - len(starts)
        k = max(1, min(len(starts), left // per_call - 1))  # - 1: the refinement
        if k == len(starts):
            return starts, kinds
        t = self.problem.terms(starts)
        self.evaluator.n_eval += len(starts)
        self._ranking_evals += len(starts)
        F = self.problem.fitness(starts)
        order = np.argsort(deb_rank(F, np.where(t["feasible"], 0.0, t["V"])), kind="stable")
        return starts[order[:k]], [kinds[i] for i in order[:k]]

    def _refinement_hessian(self, hessian: str, first: bool) -> str | None:
        """IPOPT's Hessian for a refinement call: ``hessian``, unless it is ``"exact"`` and
        the work left buys fewer than :data:`EXACT_REFINE_MIN_ITER` exact iterations a round (a
        small budget): then L-BFGS for the ``first`` call of the refinement, else None (the call
        is skipped)."""
        if hessian != "exact" or self._limit is None:
            return hessian
        left = self._limit - self.evaluator.n_eval - polish_eval_cap(self.polish_rounds) - 1
        per_round = left // (self.polish_rounds * self._iteration_work("exact"))
        if per_round >= EXACT_REFINE_MIN_ITER:
            return "exact"
        return "limited-memory" if first else None

    def _budgeted_polish(self, x, tol, rounds, max_iter, calls_left, hessian=None):
        """Polish ``x`` in ``rounds`` NLP solves of at most ``max_iter`` IPOPT iterations each,
        IPOPT's Hessian ``hessian`` (default :attr:`polish_hessian`), within an equal share of
        the work left among ``calls_left`` calls (counted in ``evaluator.n_eval``); None if it
        does not fit."""
        hessian = hessian or self.polish_hessian
        exact = polish_eval_cap(rounds) + 1  # + the final re-evaluation
        if self._limit is not None:
            left = (self._limit - self.evaluator.n_eval) // calls_left - exact
            affordable = left // (rounds * self._iteration_work(hessian))
            if affordable < max_iter:
                max_iter = _coarse(affordable)
            if max_iter < 1:
                return None
        while True:
            r = polish(
                self.problem,
                x,
                rounds=rounds,
                tol=tol,
                max_iter=int(max_iter),
                hessian=hessian,
            )
            if self._limit is None or r.work <= left + exact - 1:
                break
            max_iter //= 2  # overran (line searches, restoration): discard, retry shorter
            if max_iter < 1:
                return None
        self.evaluator.n_eval += r.work
        return r

    def _iteration_work(self, hessian: str | None = None) -> int:
        """Worst-case equivalent evaluations of one IPOPT iteration with ``hessian`` (default
        :attr:`polish_hessian`; :mod:`~auvopt.planning.effort`): :data:`ITERATION_COST`
        points, a gradient, and a Hessian unless it is approximated."""
        n_var = self.problem.n_var
        hess = n_var * (n_var + 1) // 2 if (hessian or self.polish_hessian) == "exact" else 0
        return ITERATION_COST + (n_var + 1) + hess

    def _set_optimum(self):
        pass


def _deb_better(f1: float, v1: float, f2: float, v2: float) -> bool:
    """Whether (F, V) ``1`` beats ``2`` by Deb's rules (feasible first, then F, else V)."""
    ok1, ok2 = v1 <= FEASIBILITY_TOL, v2 <= FEASIBILITY_TOL
    if ok1 != ok2:
        return ok1
    return f1 < f2 if ok1 else v1 < v2


def _coarse(max_iter: int) -> int:
    """``max_iter`` rounded down to a multiple of :data:`ITERATION_STEP` from 10 iterations up."""
    return max_iter - max_iter % ITERATION_STEP if max_iter >= 10 else max_iter


def _distinct(starts: np.ndarray, kinds: list) -> tuple[np.ndarray, list]:
    """``starts`` without repeats, in their order (the swarm's best is often a converted route
    it never moved): the polish is deterministic, so a repeated start would only repeat its
    work."""
    if len(starts) == 0:
        return starts, kinds
    keep = np.sort(np.unique(starts, axis=0, return_index=True)[1])
    return starts[keep], [kinds[i] for i in keep]


class _Done:
    """A global stage with nothing left to do (a rescue round that only polishes)."""

    def __init__(self, algorithm):
        self.algorithm = algorithm
        self.n_iter = 0
        self.evaluator = None

    def has_next(self) -> bool:
        return False


def line_starts(problem: AUVPathProblem, count: int) -> np.ndarray:
    """``count`` deterministic starts near the straight line start -> goal, ``(count, 3n)`` in
    the problem's encoding.

    The waypoints are evenly spaced on the line and shifted sideways (horizontally, perpendicular
    to the line) by ``+1 %, -1 %, +2 %, -2 %, …`` of ``L_SE``, and 0.1 % of ``L_SE`` deeper, so
    that the polish can pass the first obstacle on the line on either side and does not start
    through a sphere's centre exactly (where the distance constraint has no useful gradient).
    """
    n = problem.n_waypoints
    t = np.linspace(0.0, 1.0, n + 2)[1:-1, None]
    line = problem.start + t * (problem.goal - problem.start)
    d = problem.goal - problem.start
    side = np.array([-d[1], d[0], 0.0])
    norm = np.linalg.norm(side)
    side = side / norm if norm > 0 else np.array([0.0, 1.0, 0.0])
    shifts = [(1 + k // 2) * 0.01 * problem.L_SE * (1 if k % 2 == 0 else -1) for k in range(count)]
    down = 1e-3 * problem.L_SE * np.array([0.0, 0.0, 1.0])
    X = np.array([problem.encode(line + s * side + down) for s in shifts])
    return np.clip(X.reshape(count, problem.n_var), problem.xl, problem.xu)
