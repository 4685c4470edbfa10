"""Constraint handling of the swarm optimisers (§5).

Two comparisons, chosen with the algorithms' ``constraints=`` keyword:

``"deb"``
    Deb's feasibility rules (Deb 2000): feasible (``CV <= tol``) beats infeasible, two infeasible
    compare by the total violation ``CV``, two feasible by ``F``.  The comparison of §5 and
    the only one before the ε mode existed; ``constraints="deb"`` reproduces those runs bit for bit.

``"epsilon"``
    The ε-constrained method (Takahama and Sakai 2006, 2010): two points whose violations are both
    at most ``ε`` — or equal — compare by ``F``, otherwise by ``CV``
    (:func:`epsilon_better`).  ``ε`` starts at the violation of the ``theta``-quantile of the
    initial swarm and falls to 0 along the run's progress ``tau`` (§5),
    ``ε(tau) = ε0 (1 - tau / tau_c)^cp`` before ``tau_c`` and 0 after (:func:`epsilon_level`), so
    the swarm first follows the objective through slightly infeasible regions and ends under
    Deb's rules.  The personal bests, informants, global best and mutation trigger all use this
    comparison; the result (``res.X``, ``res.F``) is the best point ever evaluated under Deb's
    rules (:class:`DebArchive`), so a run never returns an infeasible point after it evaluated a
    feasible one.

References: K. Deb, "An efficient constraint handling method for genetic algorithms", CMAME 186
(2000) 311–338.  T. Takahama, S. Sakai, "Constrained optimization by the ε constrained
differential evolution with gradient-based mutation and feasible elites", IEEE CEC 2006, 1–8;
"Constrained optimization by the ε constrained differential evolution with an archive and
gradient-based mutation", IEEE CEC 2010, 1–9.  T. Takahama, S. Sakai, N. Iwane, "Constrained
optimization by the ε constrained hybrid algorithm of particle swarm optimization and genetic
algorithm", AI 2005, LNAI 3809, 389–400 (the ε comparison in a PSO).  S. He, E. Prempain,
Q. H. Wu, "An improved particle swarm optimizer for mechanical design optimization problems",
Engineering Optimization 36 (2004) 585–605 (the fly-back mechanism).  The gradient-based
mutation (:func:`gradient_mutation_step`) is that of Takahama and Sakai (CEC 2006): a Newton step
``Δx = -∇C(x)⁺ C(x)`` on the violated constraints, the Jacobian by forward differences.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from auvopt.algorithms.common import FEASIBILITY_TOL, deb_better, deb_rank

__all__ = [
    "CONSTRAINT_MODES",
    "Comparison",
    "ConstraintHandling",
    "DebArchive",
    "constraint_handling",
    "epsilon_better",
    "epsilon_level",
    "epsilon_rank",
    "difference_points",
    "fly_back",
    "gradient_mutation_step",
    "initial_epsilon",
    "jacobian",
]

CONSTRAINT_MODES = ("deb", "epsilon")


@dataclass(frozen=True)
class ConstraintHandling:
    """How a swarm compares two points (validated; see the module docstring).

    ``mode``: ``"deb"`` or ``"epsilon"``.  The ε schedule (ignored by ``"deb"``): ``theta`` — the
    quantile of the initial swarm's violations that sets ``ε0`` (Takahama and Sakai: 0.2);
    ``tau_c`` — the fraction of the run after which ``ε = 0`` (in ``(0, 1]``); ``cp`` — the
    exponent of the fall (> 0).  ``fly_back`` (any mode; default off): a particle whose new
    position is infeasible while its previous one was feasible returns to the previous one, its
    velocity multiplied by ``fly_back_velocity`` (in ``[-1, 1]``, default -0.5) — the fly-back
    mechanism of He, Prempain and Wu (2004), a feasibility-preserving confinement.
    """

    mode: str = "deb"
    theta: float = 0.2
    tau_c: float = 0.2
    cp: float = 3.0
    fly_back: bool = False
    fly_back_velocity: float = -0.5

    def __post_init__(self):
        if self.mode not in CONSTRAINT_MODES:
            raise ValueError(
                f"constraints must be one of {', '.join(map(repr, CONSTRAINT_MODES))}, "
                f"got {self.mode!r}"
            )
        for name, low, high in (("theta", 0.0, 1.0), ("tau_c", 0.0, 1.0)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ValueError(f"{name} must be a real number, got {value!r}")
            if not low <= value <= high or (name == "tau_c" and value == 0.0):
                raise ValueError(
                    f"{name} must be in {'(' if name == 'tau_c' else '['}0, 1], got {value!r}"
                )
            object.__setattr__(self, name, float(value))
        if isinstance(self.cp, bool) or not isinstance(self.cp, (int, float)) or not self.cp > 0:
            raise ValueError(f"cp must be a real number > 0, got {self.cp!r}")
        object.__setattr__(self, "cp", float(self.cp))
        if not isinstance(self.fly_back, (bool, np.bool_)):
            raise ValueError(f"fly_back must be True or False, got {self.fly_back!r}")
        object.__setattr__(self, "fly_back", bool(self.fly_back))
        v = self.fly_back_velocity
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not -1.0 <= v <= 1.0:
            raise ValueError(f"fly_back_velocity must be a real number in [-1, 1], got {v!r}")
        object.__setattr__(self, "fly_back_velocity", float(v))


def constraint_handling(value) -> ConstraintHandling:
    """A :class:`ConstraintHandling` from a mode name, a dict of its fields or an instance."""
    if isinstance(value, ConstraintHandling):
        return value
    if isinstance(value, str):
        return ConstraintHandling(value)
    if isinstance(value, dict):  # as recorded in a run's provenance
        unknown = sorted(set(value) - {f.name for f in fields(ConstraintHandling)})
        if unknown:
            raise ValueError(f"constraints: unknown key(s) {', '.join(unknown)}")
        return ConstraintHandling(**value)
    raise ValueError(
        f"constraints must be one of {', '.join(map(repr, CONSTRAINT_MODES))}, a dict or a "
        f"ConstraintHandling, got {value!r}"
    )


def initial_epsilon(CV, theta, tol=FEASIBILITY_TOL):
    """``ε0``: the violation at the ``theta`` quantile of the initial swarm (Takahama and Sakai).

    The violations are sorted ascending and the one at index ``floor(theta * M)`` is taken (the
    ``theta M``-th best, 0-based); infinite violations count as the largest finite one, and the
    result is never below ``tol``.
    """
    CV = np.asarray(CV, dtype=float)
    finite = CV[np.isfinite(CV)]
    if finite.size == 0:
        return tol
    CV = np.where(np.isfinite(CV), CV, finite.max())
    k = min(int(np.floor(theta * len(CV))), len(CV) - 1)
    return float(max(np.sort(CV)[k], tol))


def epsilon_level(tau, eps0, tau_c, cp):
    """``ε(tau) = ε0 (1 - tau / tau_c)^cp`` for ``tau < tau_c``, else 0 (Takahama and Sakai)."""
    if tau >= tau_c:
        return 0.0
    return float(eps0 * (1.0 - tau / tau_c) ** cp)


def epsilon_better(F_a, CV_a, F_b, CV_b, eps, tol=FEASIBILITY_TOL):
    """Element-wise "a is strictly better than b" under the ε comparison.

    With the level ``e = max(eps, tol)``: if both violations are ``<= e`` or they are equal, the
    smaller ``F`` wins; otherwise the smaller ``CV``.  At ``eps = 0`` this is Deb's rules except
    that two infeasible points of equal violation compare by ``F``.
    """
    F_a, CV_a, F_b, CV_b = (np.asarray(a, dtype=float) for a in (F_a, CV_a, F_b, CV_b))
    level = max(eps, tol)
    by_f = ((CV_a <= level) & (CV_b <= level)) | (CV_a == CV_b)
    return np.where(by_f, F_a < F_b, CV_a < CV_b)


def epsilon_rank(F, CV, eps, tol=FEASIBILITY_TOL):
    """Rank of every particle in the order of :func:`epsilon_better` (0 = best; ties by index)."""
    F, CV = np.asarray(F, dtype=float), np.asarray(CV, dtype=float)
    outside = CV > max(eps, tol)
    key = np.where(outside, CV, F)
    order = np.lexsort((np.arange(len(F)), np.where(outside, F, 0.0), key, outside))
    rank = np.empty(len(F), dtype=np.int64)
    rank[order] = np.arange(len(F))
    return rank


def fly_back(X, V, X_prev, mask, velocity_factor):
    """Fly-back confinement (He, Prempain and Wu 2004): the particles in ``mask`` return to
    their previous positions ``X_prev``, their velocities multiplied by ``velocity_factor``."""
    return (
        np.where(mask[:, None], X_prev, X),
        np.where(mask[:, None], velocity_factor * V, V),
    )


def difference_points(x, xl, xu, rel=1e-6):
    """The ``D`` points ``x + h_d e_d`` of a forward-difference Jacobian at ``x`` (problem space).

    ``h_d = rel (xu_d - xl_d)``, negated where ``x_d + h_d`` would leave the upper bound (a
    backward difference there).  Returns ``(points (D, D), h (D,))``.
    """
    x = np.asarray(x, dtype=float)
    h = rel * (np.asarray(xu, dtype=float) - np.asarray(xl, dtype=float))
    h = np.where(x + h <= xu, h, -h)
    return x + np.diag(h), h


def jacobian(G_points, G, h):
    """Forward-difference Jacobian ``J[i, d] = (G_i(x + h_d e_d) - G_i(x)) / h_d``: ``G_points``
    (D, n_constr) are the constraint values at :func:`difference_points`, ``G`` (n_constr,) at
    ``x``.  Returns ``(n_constr, D)``."""
    return (np.asarray(G_points, dtype=float) - np.asarray(G, dtype=float)).T / np.asarray(h)


def gradient_mutation_step(x, G, J, xl, xu):
    """One gradient-based mutation (Takahama and Sakai 2006): ``x - J_v⁺ G_v`` within the bounds.

    ``G`` are the inequality constraint values at ``x`` (``G <= 0`` is feasible), ``J`` their
    Jacobian (:func:`jacobian`); ``G_v``, ``J_v`` the violated ones (``G > 0``).  The step is the
    least-norm solution of the linearised ``G_v(x + Δx) = 0`` (Moore–Penrose pseudo-inverse), so
    the point moves onto the boundary of the violated constraints, along it where they are
    fewer than the variables.  A point with no violated constraint is returned unchanged.
    """
    x, G, J = (np.asarray(a, dtype=float) for a in (x, G, J))
    active = G > 0.0
    if not active.any():
        return x.copy()
    dx = -np.linalg.pinv(J[active]) @ G[active]
    return np.clip(x + dx, xl, xu)


class Comparison:
    """The comparison a swarm uses now: Deb's rules or the ε comparison at the current ``ε``."""

    def __init__(self, handling: ConstraintHandling):
        self.handling = handling
        self.eps0 = 0.0
        self.epsilon = 0.0
        self.tol = FEASIBILITY_TOL if handling.mode == "deb" else 0.0

    def start(self, CV):
        """Set ``ε0`` from the initial swarm's violations (ε mode only)."""
        if self.handling.mode == "epsilon":
            self.eps0 = self.epsilon = initial_epsilon(CV, self.handling.theta, self.tol)

    def update(self, tau):
        """Set ``ε`` for progress ``tau`` (ε mode only)."""
        h = self.handling
        if h.mode == "epsilon":
            self.epsilon = epsilon_level(tau, self.eps0, h.tau_c, h.cp)

    def better(self, F_a, CV_a, F_b, CV_b):
        if self.handling.mode == "deb":
            return deb_better(F_a, CV_a, F_b, CV_b)
        return epsilon_better(F_a, CV_a, F_b, CV_b, self.epsilon, self.tol)

    def rank(self, F, CV):
        if self.handling.mode == "deb":
            return deb_rank(F, CV)
        return epsilon_rank(F, CV, self.epsilon, self.tol)

    def best(self, F, CV):
        return int(np.argmin(self.rank(F, CV)))


class DebArchive:
    """The best point evaluated so far under Deb's rules (what ε mode returns)."""

    def __init__(self, tol=0.0):
        self.tol = tol
        self.individual = None
        self.F = self.CV = None

    def offer(self, infills, F, CV):
        """Keep the Deb-best of ``infills`` if it beats the archived point."""
        i = int(np.argmin(deb_rank(F, CV, self.tol)))
        if self.individual is None or deb_better(F[i], CV[i], self.F, self.CV, self.tol):
            self.individual, self.F, self.CV = infills[i], F[i], CV[i]
