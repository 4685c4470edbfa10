"""The final local search of the swarms: SLSQP from the best point found (a memetic end-game).

A swarm converges slowly at the end of a run: SPSO2011's informants are a few random particles,
its hypersphere samples do not shrink faster than the swarm does, and a constrained optimum that
sits on several constraint boundaries and bounds at once is approached by chance.  A local
gradient-based method does that last step in a few iterations.  :func:`slsqp_polish` runs
Kraft's sequential least-squares quadratic programming (SLSQP, :func:`scipy.optimize.minimize`)
from one point, in the normalised space ``[0, 1]^D`` with the bounds as bounds and pymoo's
inequality (``G <= 0``) and equality (``H = 0``) constraints as constraints, every derivative by
forward differences (:func:`~auvopt.algorithms.constraints.difference_points`; backward on the
upper bound, so no point leaves the box).  Every evaluation goes through a callback, so the
algorithm counts it against the budget and offers it to its result archive; the callback ends
the search by raising :class:`LocalSearchStopError`.  It draws no random numbers.

The inequality constraints are tightened by :data:`POLISH_MARGIN` (``G + margin <= 0``): SLSQP
ends on the boundary of its active constraints to within rounding, and pymoo counts a point
feasible only at ``CV <= 0`` exactly.

References: D. Kraft, "A software package for sequential quadratic programming", DFVLR-FB 88-28
(1988).  Local search inside PSO (memetic PSO): Y. G. Petalas, K. E. Parsopoulos, M. N.
Vrahatis, "Memetic particle swarm optimization", Annals of Operations Research 156 (2007)
99–127; with SQP as the local method: T. A. A. Victoire, A. E. Jeyakumar, "Hybrid PSO–SQP for
economic dispatch with valve-point effect", Electric Power Systems Research 71 (2004) 51–59.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import minimize as scipy_minimize

from auvopt.algorithms.constraints import difference_points, jacobian

__all__ = [
    "POLISH_MARGIN",
    "POLISH_MAX_ITER",
    "POLISH_FTOL",
    "LocalSearchStopError",
    "slsqp_polish",
]

POLISH_MARGIN = 1e-10
"""Tightening of every inequality constraint in the local search (``G + margin <= 0``)."""
POLISH_MAX_ITER = 200
"""SLSQP iteration limit of one local search (a budget usually ends it first)."""
POLISH_FTOL = 1e-14
"""SLSQP's precision goal on the objective, relative to ``max(1, |f(x0)|)``."""


class LocalSearchStopError(Exception):
    """Raised by the evaluation callback to end the local search (e.g. the budget is spent)."""


def slsqp_polish(
    evaluate,
    x0,
    xl,
    xu,
    margin=POLISH_MARGIN,
    max_iter=POLISH_MAX_ITER,
    ftol=POLISH_FTOL,
    rel_step=1e-6,
):
    """SLSQP from ``x0`` (problem space) within ``[xl, xu]``; returns True when SLSQP ended by
    itself, False when the callback (or a non-finite value) stopped it.

    ``evaluate(X)`` takes positions ``X`` (n, D) of the problem space and returns
    ``(F (n,), G (n, n_ieq), H (n, n_eq))``; it may raise :class:`LocalSearchStopError`, which ends
    the search (the points it evaluated before are the caller's to keep).  A non-finite value
    ends the search too.  Each SLSQP point costs one evaluation, each gradient ``D`` more (one
    batch of forward differences with ``h = rel_step`` in the normalised space).  The caller
    learns the result through ``evaluate``: the best point is whichever it saw.
    """
    xl, xu = np.asarray(xl, dtype=float), np.asarray(xu, dtype=float)
    span = xu - xl
    D = len(xl)
    cache = {}

    def remember(store, key, values):
        if len(store) >= 8:
            store.pop(next(iter(store)))
        store[key] = values
        return values

    def at(u):
        key = u.tobytes()
        if key not in cache:
            F, G, H = evaluate((xl + np.clip(u, 0.0, 1.0) * span)[None])
            values = (float(F[0]), np.asarray(G[0], float), np.asarray(H[0], float))
            if not (np.isfinite(values[0]) and all(np.all(np.isfinite(v)) for v in values[1:])):
                raise LocalSearchStopError("non-finite value")
            remember(cache, key, values)
        return cache[key]

    derivatives = {}

    def grad(u):
        key = u.tobytes()
        if key not in derivatives:
            f, g, h = at(u)
            points, step = difference_points(
                np.clip(u, 0.0, 1.0), np.zeros(D), np.ones(D), rel_step
            )
            F, G, H = evaluate(xl + points * span)
            F, G, H = np.asarray(F, float), np.asarray(G, float), np.asarray(H, float)
            if not (np.all(np.isfinite(F)) and np.all(np.isfinite(G)) and np.all(np.isfinite(H))):
                raise LocalSearchStopError("non-finite value")
            remember(
                derivatives,
                key,
                ((F - f) / step, jacobian(G, g, step), jacobian(H, h, step)),
            )
        return derivatives[key]

    u0 = np.clip((np.asarray(x0, dtype=float) - xl) / span, 0.0, 1.0)
    try:
        scale = max(1.0, abs(at(u0)[0]))

        def fun(u):
            return at(u)[0] / scale

        constraints = []
        if at(u0)[1].size:
            constraints.append(
                {
                    "type": "ineq",
                    "fun": lambda u: -(at(u)[1] + margin),
                    "jac": lambda u: -grad(u)[1],
                }
            )
        if at(u0)[2].size:
            constraints.append(
                {"type": "eq", "fun": lambda u: at(u)[2], "jac": lambda u: grad(u)[2]}
            )
        scipy_minimize(
            fun,
            u0,
            jac=lambda u: grad(u)[0] / scale,
            bounds=[(0.0, 1.0)] * D,
            constraints=constraints,
            method="SLSQP",
            options={"maxiter": max_iter, "ftol": ftol},
        )
    except LocalSearchStopError:
        return False
    return True
