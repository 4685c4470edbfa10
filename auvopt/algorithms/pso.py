"""Classic inertia-weight, global-best PSO (§5).

``v <- w v + c1 r1 (p - x) + c2 r2 (g - x)``, ``|v_d| <= 0.2 (ub_d - lb_d)``, ``x <- x + v``;
``w`` falls linearly from 0.9 to 0.4 over the run, ``c1 = c2 = 2``; a coordinate leaving the bounds
is set to the bound and its velocity component zeroed; uniform random initialisation, zero initial
velocity (Shi and Eberhart 1998).  The swarm moves in ``[0, 1]^D``, which is the same algorithm in
the problem's units (every term scales with ``ub - lb``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from auvopt.algorithms.base import SwarmAlgorithm, check_int, check_real
from auvopt.algorithms.common import confine, linear_inertia, pso_velocity
from auvopt.algorithms.constraints import ConstraintHandling, constraint_handling

__all__ = ["PSO", "PSOParams"]


@dataclass(frozen=True)
class PSOParams:
    """Validated parameters of :class:`PSO` (§5 defaults)."""

    pop_size: int = 40
    w_start: float = 0.9
    w_end: float = 0.4
    c1: float = 2.0
    c2: float = 2.0
    max_velocity_rate: float = 0.2
    constraints: ConstraintHandling = ConstraintHandling()

    def __post_init__(self):
        object.__setattr__(self, "constraints", constraint_handling(self.constraints))
        object.__setattr__(self, "pop_size", check_int("pop_size", self.pop_size, 1))
        for name in ("w_start", "w_end"):
            object.__setattr__(self, name, check_real(name, getattr(self, name)))
        for name in ("c1", "c2"):
            object.__setattr__(self, name, check_real(name, getattr(self, name), low=0.0))
        object.__setattr__(
            self,
            "max_velocity_rate",
            check_real("max_velocity_rate", self.max_velocity_rate, low=0.0, low_open=True),
        )


class PSO(SwarmAlgorithm):
    """Classic PSO with a linearly decreasing inertia weight and a global-best topology (§5).

    Parameters
    ----------
    pop_size : swarm size M (default 40).
    w_start, w_end : inertia weight at tau = 0 and tau = 1 (defaults 0.9 and 0.4); set both equal
        for a constant weight.
    c1, c2 : cognitive and social acceleration coefficients (default 2.0 each).
    max_velocity_rate : velocity clamp as a fraction of each variable's range (default 0.2).
    sampling : the initial positions, as pymoo's algorithms take them — a pymoo ``Sampling``
        (e.g. :class:`auvopt.planning.sampling.RoadmapSampling`), a ``Population`` or an array
        ``(pop_size, n_var)``; default None: uniform in the bounds (§5).
    constraints : ``"deb"`` (default, Deb's rules of §5), ``"epsilon"`` or a
        :class:`~auvopt.algorithms.constraints.ConstraintHandling`; see
        :mod:`auvopt.algorithms.constraints`.
    **kwargs : only pymoo ``Algorithm`` keywords (``termination``, ``output``, ``callback``,
        ``save_history``, ``verbose``, ``seed``, ...); anything else is a ``TypeError``.
    """

    def __init__(
        self,
        pop_size=40,
        w_start=0.9,
        w_end=0.4,
        c1=2.0,
        c2=2.0,
        max_velocity_rate=0.2,
        sampling=None,
        constraints="deb",
        **kwargs,
    ):
        self.params = PSOParams(pop_size, w_start, w_end, c1, c2, max_velocity_rate, constraints)
        super().__init__(sampling=sampling, **kwargs)

    def _initial_velocity(self, X):
        return np.zeros_like(X)

    def _coefficients(self, tau):
        p = self.params
        return linear_inertia(tau, p.w_start, p.w_end), p.c1, p.c2

    def _move(self, w, c1, c2):
        X, V = pso_velocity(
            self._X,
            self._V,
            self._P,
            self._P[self._best],
            w,
            c1,
            c2,
            self.params.max_velocity_rate,
            self.random_state,
        )
        return confine(X, V, 0.0)
