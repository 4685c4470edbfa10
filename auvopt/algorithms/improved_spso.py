"""ImprovedSPSO: the paper's SPSO2011 variant (SPEC §5).

SPSO2011 (same move, same code path: :class:`auvopt.algorithms.spso2011.SPSOCore`) with

- a nonlinear adaptive inertia weight (linear rise ``w0 -> w_max`` until ``t_min``, quadratic
  fall to ``w_min``), :func:`~auvopt.algorithms.common.nonlinear_inertia`;
- dynamic learning factors, ``c1`` falling and ``c2`` rising with exponents ``lambda1``,
  ``lambda2``;
- the centre of gravity ``G = x + (c1 (p - x) + c2 (l - x)) / 3``;
- a threshold mutation: a per-particle counter ``k_i``; once ``k_i > k_max`` the particle's
  position is kicked by ``sigma * U(-1, 1)^D`` (normalised space), clipped to the bounds, velocity
  and personal best unchanged, and ``k_i`` resets.  ``mutation_trigger="global"`` counts
  iterations in which ``x_i`` is worse than the iteration's global best (the paper, read
  literally); ``"stagnation"`` counts iterations since ``p_i`` last improved.

With ``w=W_SPSO, c1=C_SPSO, c2=C_SPSO, mutation=False`` it is :class:`SPSO2011`, bit for bit.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from auvopt.algorithms.base import check_choice, check_int, check_real
from auvopt.algorithms.common import (
    cognitive_factor,
    deb_better,
    nonlinear_inertia,
    social_factor,
    threshold_mutation,
    update_counters,
)
from auvopt.algorithms.spso2011 import HYPERSPHERE_CHOICES, SPSOCore

__all__ = ["C2_MIN", "MUTATION_TRIGGERS", "SPEC_DEFAULTS", "ImprovedSPSO", "ImprovedSPSOParams"]

MUTATION_TRIGGERS = ("global", "stagnation")

SPEC_DEFAULTS = {"c2_min": 0.8}
"""The SPEC §5 values of the parameters whose defaults were re-tuned (see :data:`C2_MIN`)."""

C2_MIN = 0.1
"""Default start value of the social factor c2 (SPEC §5 says 0.8; re-tuned for issue 3).

Parameter study (ImprovedSPSO, penalty form, 10,000 evaluations, swarm 40, every other parameter at
its SPEC value; seeds 1001-1064 on space2 and 1001-1032 on space1, none of them a benchmark seed),
feasible runs and mean fitness:

==========  ==============  ===============
c2_min      space2 (64)     space1 (32)
==========  ==============  ===============
0.8 (SPEC)  35/64, 65.07    31/32, 4.27
0.3         43/64, 44.07    31/32, 4.30
0.2         50/64, 28.85    32/32, 1.14
0.1         54/64, 19.20    31/32, 4.26
0.0         50/64, 26.94    31/32, 4.32
==========  ==============  ===============

(SPSO2011 on the same seeds: 26/64, 82.76 and 32/32, 1.14.)  Confirmed on fresh seeds (space2
1065-1128, space1 1033-1064): c2_min = 0.8 gives 28/64, 80.36 and 32/32, 1.14; c2_min = 0.1
gives 50/64, 30.61 and 32/32, 1.14.

A social pull that starts near zero lets the particles search around their own bests first,
instead of the whole swarm collapsing early into the basin of one tangled infeasible path; space2
is where that happens.  The price is a later first feasible path (see the benchmark).

Not adopted: second-order changes on top of c2_min = 0.1 (t_min 0.1, w_min 0.3, lambda2 3,
k_max 5, sigma 0.1) scored 55-58 of 64 on the first seeds, but the two combinations re-run on the
fresh seeds ({t_min 0.1, w_min 0.3}, and that with k_max 5) scored 48 and 49 of 64, no better.  An
earlier screening of about 140 settings (swarm size 10-80, K 1-5, the w / c1 / c2 schedules,
lambda 0.5-6, k_max 0-40, sigma 0.02-1, both triggers; 8-32 seeds each) found nothing else that
beat the SPEC defaults on fresh seeds: other swarm sizes, K, sigma and k_max were within the noise
or worse.  A random search of 64 settings drawn over all fourteen parameters at once (swarm size
15-60, K 1-6, every schedule parameter, k_max 2-40, sigma 0.02-0.5, both triggers; space2 seeds
3000-3023) left these defaults first, 21/24 feasible, the best other setting 20/24.

The limit is the budget, not the parameters: on space2 seeds 2000-2063 these defaults find a
feasible path in 20/64 runs at 5,000 evaluations, 52/64 at 10,000 and 64/64 at 20,000 (the
schedule stretches with T), and the first feasible path of a successful 10,000-evaluation run
comes late, at 7,900 evaluations (median), when the falling inertia and rising c2 let the swarm
converge.  Single changes re-checked on those 64 seeds: mutation off 39, k_max 30 53, sigma 0.05
52, lambda1 = lambda2 = 1 42, {t_min 0.05, w_max 0.8} 54, hypersphere "uniform" 2; the
constrained form of the problem 48.
"""


@dataclass(frozen=True)
class ImprovedSPSOParams:
    """Validated parameters of :class:`ImprovedSPSO` (SPEC §5 defaults, except :data:`C2_MIN`).

    ``w``, ``c1``, ``c2``: ``None`` (the default) follows the schedule; a number fixes that
    coefficient for the whole run and overrides its schedule parameters.
    """

    pop_size: int = 40
    K: int = 3
    w0: float = 0.6
    w_max: float = 0.9
    w_min: float = 0.4
    t_min: float = 0.2
    c1_max: float = 1.6
    c1_min: float = 0.8
    c2_min: float = C2_MIN
    c2_max: float = 1.6
    lambda1: float = 2.0
    lambda2: float = 2.0
    mutation: bool = True
    k_max: int = 10
    sigma: float = 0.2
    mutation_trigger: str = "global"
    hypersphere: str = "clerc"
    w: float | None = None
    c1: float | None = None
    c2: float | None = None

    def __post_init__(self):
        def put(name, value):
            object.__setattr__(self, name, value)

        put("pop_size", check_int("pop_size", self.pop_size, 1))
        put("K", check_int("K", self.K, 0))
        for name in ("w0", "w_max", "w_min"):
            put(name, check_real(name, getattr(self, name)))
        if self.w_min > self.w_max:
            raise ValueError(f"w_min ({self.w_min}) must not exceed w_max ({self.w_max})")
        if self.w0 > self.w_max:
            raise ValueError(f"w0 ({self.w0}) must not exceed w_max ({self.w_max})")
        put("t_min", check_real("t_min", self.t_min, 0.0, 1.0, low_open=True, high_open=True))
        for name in ("c1_max", "c1_min", "c2_min", "c2_max"):
            put(name, check_real(name, getattr(self, name), low=0.0))
        if self.c1_min > self.c1_max:
            raise ValueError(f"c1_min ({self.c1_min}) must not exceed c1_max ({self.c1_max})")
        if self.c2_min > self.c2_max:
            raise ValueError(f"c2_min ({self.c2_min}) must not exceed c2_max ({self.c2_max})")
        for name in ("lambda1", "lambda2"):
            put(name, check_real(name, getattr(self, name), low=0.0, low_open=True))
        if not isinstance(self.mutation, (bool, np.bool_)):
            raise ValueError(f"mutation must be True or False, got {self.mutation!r}")
        put("mutation", bool(self.mutation))
        put("k_max", check_int("k_max", self.k_max, 0))
        put("sigma", check_real("sigma", self.sigma, low=0.0, low_open=True))
        check_choice("mutation_trigger", self.mutation_trigger, MUTATION_TRIGGERS)
        check_choice("hypersphere", self.hypersphere, HYPERSPHERE_CHOICES)
        if self.w is not None:
            put("w", check_real("w", self.w))
        for name in ("c1", "c2"):
            if getattr(self, name) is not None:
                put(name, check_real(name, getattr(self, name), low=0.0))


class ImprovedSPSO(SPSOCore):
    """The paper's improved SPSO2011 as a pymoo algorithm (SPEC §5).

    Parameters
    ----------
    pop_size : swarm size M (default 40).
    K : number of random informants per particle (default 3).
    w0, w_max, w_min, t_min : inertia schedule — rises linearly from ``w0`` to ``w_max`` over the
        first ``t_min`` of the run (a fraction of T), then falls quadratically to ``w_min`` at
        the end (defaults 0.6, 0.9, 0.4, 0.2).
    c1_max, c1_min, lambda1 : cognitive factor ``c1_max - (c1_max - c1_min) tau^lambda1``
        (defaults 1.6, 0.8, 2).
    c2_min, c2_max, lambda2 : social factor ``c2_min + (c2_max - c2_min) tau^lambda2``
        (defaults 0.1, 1.6, 2; SPEC §5 has c2_min = 0.8, see :data:`C2_MIN` for the study behind
        the change and :meth:`spec_defaults` for the SPEC's values).
    mutation : switch the threshold mutation on (default) or off; off draws no random numbers.
    k_max : counter threshold; a particle mutates when its counter exceeds it (default 10).
    sigma : mutation amplitude as a fraction of each variable's range (default 0.2).
    mutation_trigger : ``"global"`` (default, the paper) or ``"stagnation"``.
    hypersphere : ``"clerc"`` (default) or ``"uniform"``, as in :class:`SPSO2011`.
    w, c1, c2 : ``None`` follows the schedule; a number fixes the coefficient for the whole run
        (``ImprovedSPSO(w=W_SPSO, c1=C_SPSO, c2=C_SPSO, mutation=False)`` is SPSO2011).
    **kwargs : only pymoo ``Algorithm`` keywords (``termination``, ``output``, ``callback``,
        ``save_history``, ``verbose``, ``seed``, ...); anything else is a ``TypeError``.
    """

    has_mutation = True

    def __init__(
        self,
        pop_size=40,
        K=3,
        w0=0.6,
        w_max=0.9,
        w_min=0.4,
        t_min=0.2,
        c1_max=1.6,
        c1_min=0.8,
        c2_min=C2_MIN,
        c2_max=1.6,
        lambda1=2.0,
        lambda2=2.0,
        mutation=True,
        k_max=10,
        sigma=0.2,
        mutation_trigger="global",
        hypersphere="clerc",
        w=None,
        c1=None,
        c2=None,
        **kwargs,
    ):
        self.params = ImprovedSPSOParams(
            pop_size,
            K,
            w0,
            w_max,
            w_min,
            t_min,
            c1_max,
            c1_min,
            c2_min,
            c2_max,
            lambda1,
            lambda2,
            mutation,
            k_max,
            sigma,
            mutation_trigger,
            hypersphere,
            w,
            c1,
            c2,
        )
        super().__init__(**kwargs)

    @classmethod
    def spec_defaults(cls, **kwargs):
        """An ImprovedSPSO with the SPEC §5 defaults (before the issue-3 re-tuning)."""
        return cls(**(SPEC_DEFAULTS | kwargs))

    def _coefficients(self, tau):
        p = self.params
        w = p.w if p.w is not None else nonlinear_inertia(tau, p.w0, p.w_max, p.w_min, p.t_min)
        c1 = p.c1 if p.c1 is not None else cognitive_factor(tau, p.c1_max, p.c1_min, p.lambda1)
        c2 = p.c2 if p.c2 is not None else social_factor(tau, p.c2_min, p.c2_max, p.lambda2)
        return w, c1, c2

    def _after_initialization(self):
        super()._after_initialization()
        self.counters = np.zeros(self.pop_size, dtype=np.int64)
        self.n_mutations = 0

    def _after_evaluation(self, F, CV, improved, best_improved):
        super()._after_evaluation(F, CV, improved, best_improved)
        p = self.params
        if not p.mutation:
            self.n_mutations = 0
            return
        if p.mutation_trigger == "global":
            worse = deb_better(self._PF[self._best], self._PCV[self._best], F, CV)
        else:
            worse = ~improved
        self.counters = update_counters(self.counters, worse)
        self._X, self.counters, mutated = threshold_mutation(
            self._X, self.counters, p.k_max, p.sigma, self.random_state
        )
        self.n_mutations = int(mutated.sum())
