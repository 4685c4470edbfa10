"""One currency for every planner's work: equivalent exact evaluations.

A swarm pays one exact §4 evaluation per path it looks at.  The CasADi/IPOPT polish
(:mod:`auvopt.planning.polish`) also evaluates its smooth NLP's objective and constraints and
their derivatives; those calls are converted at the rate a derivative-free method would pay for
the same information from the same black box, by forward differences over the ``n_var = 3 n``
decision variables:

- an objective + constraint evaluation at one point (IPOPT's ``nlp_f`` and ``nlp_g`` calls come
  in pairs at the same trial points; the exact evaluation also returns both at once): **1**;
- a gradient of the objective with the Jacobian of the constraints at one point (``nlp_grad_f``
  and ``nlp_jac_g``, again in pairs): **n_var + 1** (the point and one step per variable);
- a Hessian of the Lagrangian (``nlp_hess_l``), always at a point whose gradient is known:
  **n_var (n_var + 1) / 2** more (the second-order coefficients of a quadratic model).

So :func:`nlp_equivalent_evals` = ``max(f, g) + (n_var + 1) max(grad_f, jac_g) +
n_var (n_var + 1) / 2 hess_l``.  The rate is deliberately the black-box one: automatic
differentiation makes IPOPT's derivatives cheaper in *time* than this, which is why every table
also reports wall time, the other currency.

:class:`WithinBudget` is pymoo's evaluation-count termination that also stops *before* a
generation that would overrun the budget (pymoo's own only stops after it, so CMA-ES with 40
samples a generation spends 2,020 of 2,000).
"""

from __future__ import annotations

from collections.abc import Mapping

from pymoo.termination.max_eval import MaximumFunctionCallTermination

__all__ = ["NLP_COUNTERS", "WithinBudget", "nlp_equivalent_evals"]

NLP_COUNTERS = ("n_call_nlp_f", "n_call_nlp_g", "n_call_nlp_grad_f", "n_call_nlp_jac_g",
                "n_call_nlp_hess_l")  # fmt: skip
"""The IPOPT call counters of ``casadi.nlpsol(...).stats()`` that :func:`nlp_equivalent_evals`
reads."""


def nlp_equivalent_evals(calls: Mapping[str, int], n_var: int) -> int:
    """Equivalent exact evaluations of NLP call counts ``calls`` (keys :data:`NLP_COUNTERS`)."""
    if isinstance(n_var, bool) or not isinstance(n_var, int) or n_var < 1:
        raise ValueError(f"n_var = {n_var!r}: must be an integer >= 1")
    c = {k: int(calls.get(k, 0)) for k in NLP_COUNTERS}
    for key, v in c.items():
        if v < 0:
            raise ValueError(f"{key} = {v}: a call count must be >= 0")
    points = max(c["n_call_nlp_f"], c["n_call_nlp_g"])
    gradients = max(c["n_call_nlp_grad_f"], c["n_call_nlp_jac_g"])
    return points + (n_var + 1) * gradients + n_var * (n_var + 1) // 2 * c["n_call_nlp_hess_l"]


class WithinBudget(MaximumFunctionCallTermination):
    """Stop when ``n_max_evals`` is reached, or when the next generation would overrun it.

    The next generation is assumed as large as the last one (constant for every pymoo
    algorithm auvopt ships); a subclass of pymoo's termination, so algorithms that read
    ``n_max_evals`` (the swarms' schedules, Hybrid's split) see the budget as before.
    """

    def __init__(self, n_max_evals: int) -> None:
        super().__init__(n_max_evals)
        self._last = None
        self._step = 0

    def _update(self, algorithm):
        n = algorithm.evaluator.n_eval
        if self._last is not None and n > self._last:
            self._step = n - self._last
        self._last = n
        if n >= self.n_max_evals or (self._step and n + self._step > self.n_max_evals):
            return 1.0
        return n / self.n_max_evals
