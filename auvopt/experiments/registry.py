"""The planners the command line and the experiments know by name (SPEC §10–11).

``make_algorithm(name, pop_size=40, **params)`` builds a fresh pymoo ``Algorithm``; ``params`` are
the algorithm's own keywords, checked against its signature so a typo is an error, not a silently
ignored setting.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable

from pymoo.algorithms.soo.nonconvex.cmaes import CMAES
from pymoo.algorithms.soo.nonconvex.de import DE
from pymoo.algorithms.soo.nonconvex.ga import GA
from pymoo.algorithms.soo.nonconvex.pso import PSO as PymooPSO
from pymoo.core.algorithm import Algorithm

from auvopt.algorithms import PSO, SPSO2011, Hybrid, ImprovedSPSO

__all__ = [
    "ALGORITHMS",
    "COMPARE_ALGORITHMS",
    "DEFAULT_ALGORITHM",
    "PAPER_ALGORITHMS",
    "UnknownAlgorithmError",
    "make_algorithm",
]

ALGORITHMS: dict[str, Callable[..., Algorithm]] = {
    "hybrid": Hybrid,
    "improved-spso": ImprovedSPSO,
    "spso2011": SPSO2011,
    "pso": PSO,
    "pymoo-pso": PymooPSO,
    "ga": GA,
    "de": DE,
    "cmaes": CMAES,
}
"""Name -> pymoo Algorithm class; every one takes ``pop_size`` (CMA-ES as its population)."""

DEFAULT_ALGORITHM = "hybrid"
"""The best planner the project has (issue 8): ImprovedSPSO, then a CasADi/IPOPT polish."""

PAPER_ALGORITHMS = ("pso", "spso2011", "improved-spso", "pymoo-pso", "ga", "de", "cmaes")
"""The paper's three swarms and pymoo's baselines."""

COMPARE_ALGORITHMS = ("hybrid", *PAPER_ALGORITHMS)
"""What ``auvopt compare`` runs by default: the paper's set and auvopt's default planner."""

_PYMOO_KEYS = {"pop_size"}


class UnknownAlgorithmError(ValueError):
    """An algorithm name or keyword that auvopt does not know."""


def algorithm_keywords(name: str) -> set[str]:
    """The keywords ``make_algorithm(name, ...)`` accepts."""
    cls = _lookup(name)
    sig = inspect.signature(cls.__init__)
    return {
        p.name
        for p in sig.parameters.values()
        if p.name != "self" and p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)
    } | _PYMOO_KEYS


def _lookup(name: str):
    try:
        return ALGORITHMS[name]
    except KeyError:
        raise UnknownAlgorithmError(
            f"algorithm {name!r} is unknown (known: {', '.join(ALGORITHMS)})"
        ) from None


def make_algorithm(name: str, pop_size: int = 40, **params) -> Algorithm:
    """A fresh pymoo ``Algorithm`` called ``name`` with swarm/population size ``pop_size``."""
    cls = _lookup(name)
    if isinstance(pop_size, bool) or not isinstance(pop_size, int) or pop_size < 2:
        raise ValueError(f"pop_size = {pop_size!r}: must be an integer >= 2")
    known = algorithm_keywords(name)
    for key in params:
        if key not in known:
            raise UnknownAlgorithmError(
                f"{name}: unknown parameter {key!r} (known: {', '.join(sorted(known))})"
            )
    return cls(pop_size=pop_size, **params)
