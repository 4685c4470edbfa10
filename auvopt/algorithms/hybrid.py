"""Two-stage planner: a global swarm search, then the CasADi/IPOPT polish of its best (issue 8).

``minimize(problem, Hybrid(), ("n_evals", 10000), seed=1)`` runs the inner algorithm
(:class:`~auvopt.algorithms.ImprovedSPSO` by default) on the evaluation budget minus what the
polish stage may need for its exact checks, then :func:`~auvopt.planning.polish.polish` on the
best ``n_polish`` distinct solutions of the final population (for a swarm: the personal bests),
ranked by Deb's rules (SPEC §5), and on ``line_starts`` deterministic starts near the straight
line (:func:`line_starts`) — a cheap first pass (IPOPT tolerance :data:`FIRST_PASS_TOL`) — then
refines the best of these by the exact SPEC §4 evaluation (tolerance :data:`REFINE_TOL`) and
returns it.  The polish is deterministic, so a run is reproducible from its seed.
"""

from __future__ import annotations

import copy
import time

import numpy as np
from pymoo.core.algorithm import Algorithm
from pymoo.core.population import Population
from pymoo.termination.max_eval import MaximumFunctionCallTermination

from auvopt.algorithms.base import BatchEvaluator
from auvopt.algorithms.common import check_pymoo_kwargs, deb_rank
from auvopt.planning.geometry import FEASIBILITY_TOL
from auvopt.planning.polish import polish, polish_eval_cap
from auvopt.planning.problem import AUVPathProblem

__all__ = ["FIRST_PASS_TOL", "REFINE_TOL", "Hybrid", "line_starts"]

FIRST_PASS_TOL = 1e-6
"""IPOPT tolerance of the cheap first polish of every start."""
REFINE_TOL = 1e-8
"""IPOPT tolerance of the refinement of the best first-pass result."""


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
        ``rounds`` of each :func:`~auvopt.planning.polish.polish` call (default 3).
    **kwargs
        Only pymoo ``Algorithm`` keywords (``termination``, ``seed``, ``verbose``, ...).

    Budget: with an ``("n_evals", E)`` termination the global stage gets ``E - polish_budget()``
    evaluations, ``polish_budget() = (n_polish + line_starts + 1) * polish_eval_cap(polish_rounds)
    + 1``, and the polish stage at most the rest, so the run never exceeds E exact evaluations.
    With any other termination the global stage gets that termination and the polish's
    evaluations come on top.  ``res.X``/``res.F`` are the returned path; ``res.algorithm.data``
    holds ``raw_X``, ``raw_F`` (the global stage's best), ``candidates`` (the starts polished),
    ``polish`` (the :class:`~auvopt.planning.polish.PolishResult` of each start, then of the
    refinement), ``global_time_s`` and ``polish_time_s``.
    """

    def __init__(
        self,
        algorithm: Algorithm | None = None,
        pop_size: int | None = None,
        n_polish: int = 1,
        line_starts: int = 2,
        polish_rounds: int = 3,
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
        }

    def polish_budget(self) -> int:
        """Most exact evaluations the polish stage can use (the final re-evaluation included)."""
        n_calls = self.n_polish + self.line_starts + 1
        return n_calls * polish_eval_cap(self.polish_rounds) + 1

    def _setup(self, problem, **kwargs):
        if not isinstance(problem, AUVPathProblem):
            raise ValueError(f"problem = {problem!r}: Hybrid needs an AUVPathProblem")
        if problem.n_obj != 1:
            raise ValueError(
                f"Hybrid is single-objective; the problem has {problem.n_obj} objectives"
            )
        term = self.termination
        if isinstance(term, MaximumFunctionCallTermination) and np.isfinite(term.n_max_evals):
            n_inner = int(term.n_max_evals) - self.polish_budget()
            if n_inner < 1:
                raise ValueError(
                    f"n_evals = {term.n_max_evals}: the polish alone may need "
                    f"{self.polish_budget()}"
                )
            inner_term = MaximumFunctionCallTermination(n_inner)
        else:
            inner_term = copy.deepcopy(term)
        self.inner = copy.deepcopy(self.algorithm)
        self.inner.setup(
            problem,
            termination=inner_term,
            seed=self.seed,
            verbose=bool(getattr(self.display, "verbose", False)),
            save_history=self.save_history,
            evaluator=self.evaluator,
        )
        self._finished = False
        self.start_time = time.time()
        self.n_iter = 0

    def has_next(self) -> bool:
        return not self._finished

    def next(self) -> None:
        if self.inner.has_next():
            self.inner.next()
            self.n_iter = self.inner.n_iter
            self.pop, self.opt = self.inner.pop, self.inner.opt
            self.history = self.inner.history  # the global stage's generations
        else:
            self._polish_stage()
            self._finished = True
        if self.callback is not None:  # the inner stage's generations, then the polish
            self.callback(self)

    def _candidates(self) -> np.ndarray:
        """The best ``n_polish`` distinct solutions of the global stage, best first (Deb)."""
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

    def _polish_stage(self) -> None:
        t_global = time.time() - self.start_time
        t0 = time.perf_counter()
        problem = self.problem
        cands = self._candidates()
        starts = np.concatenate([cands, line_starts(problem, self.line_starts)])
        results = [
            polish(problem, x, rounds=self.polish_rounds, tol=FIRST_PASS_TOL) for x in starts
        ]
        F = np.array([r.report.F for r in results])
        V = np.array([r.report.V for r in results])
        best = results[int(np.argmin(deb_rank(F, np.where(V <= FEASIBILITY_TOL, 0.0, V))))]
        refined = polish(problem, best.x, rounds=self.polish_rounds, tol=REFINE_TOL)
        results.append(refined)
        self.evaluator.n_eval += sum(r.n_evals for r in results)
        off = Population.new(X=refined.x[None])
        self.evaluator.eval(problem, off, algorithm=self)
        self.pop, self.opt = off, off
        self.data.update(
            candidates=starts,
            raw_X=cands[0],
            raw_F=float(results[0].input_report.F),
            polish=results,
            global_time_s=t_global,
            polish_time_s=time.perf_counter() - t0,
        )
        self.n_iter += 1

    def _set_optimum(self):
        pass


def line_starts(problem: AUVPathProblem, count: int) -> np.ndarray:
    """``count`` deterministic starts near the straight line start -> goal, ``(count, 3n)``.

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
    X = np.array(
        [(line + s * side + 1e-3 * problem.L_SE * np.array([0, 0, 1])).ravel() for s in shifts]
    )
    return np.clip(X.reshape(count, problem.n_var), problem.xl, problem.xu)
