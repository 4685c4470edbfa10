"""The planners' names, without the planners: what the command line offers as choices.

Importing this module costs nothing; :mod:`auvopt.experiments.registry` maps each name to its
pymoo ``Algorithm`` (and imports pymoo, OMPL and CasADi to do so); a test checks that its names
are :data:`ALGORITHM_NAMES`, in this order.
"""

from __future__ import annotations

__all__ = [
    "ABLATIONS",
    "ALGORITHM_NAMES",
    "COMPARE_ALGORITHMS",
    "DEFAULT_ALGORITHM",
    "OMPL_ALGORITHMS",
    "PAPER_ALGORITHMS",
]

ALGORITHM_NAMES = (
    "hybrid",
    "improved-spso",
    "spso2011",
    "pso",
    "pymoo-pso",
    "ga",
    "de",
    "cmaes",
    "improved-spso-paper",
    "line-polish",
    "ompl-rrtconnect",
    "ompl-bitstar",
    "ompl-informed-rrtstar",
    "mopso",
)
"""Every name of :data:`auvopt.experiments.registry.ALGORITHMS`, in its order."""

ABLATIONS = {
    "line+polish (no swarm)": "line-polish",
    "swarm only": "improved-spso",
    "swarm+polish": "hybrid",
    "roadmap only": "ompl-rrtconnect",
}
"""Ablation rows of Hybrid: label -> registry name (``roadmap only``: one OMPL RRT-Connect route,
shortened and converted, no swarm, no polish)."""

DEFAULT_ALGORITHM = "hybrid"
"""The best planner the project has: OMPL roadmap routes, ImprovedSPSO started on them, then a
CasADi/IPOPT polish (:class:`auvopt.algorithms.Hybrid`)."""

PAPER_ALGORITHMS = ("pso", "spso2011", "improved-spso", "pymoo-pso", "ga", "de", "cmaes")
"""The paper's three swarms and pymoo's baselines."""

OMPL_ALGORITHMS = ("ompl-rrtconnect", "ompl-bitstar", "ompl-informed-rrtstar")
"""OMPL's planners as peers (:mod:`auvopt.algorithms.ompl_planner`)."""

COMPARE_ALGORITHMS = (
    "hybrid",
    *PAPER_ALGORITHMS,
    "improved-spso-paper",
    *OMPL_ALGORITHMS,
    *(n for n in ABLATIONS.values() if n not in ("hybrid", *PAPER_ALGORITHMS, *OMPL_ALGORITHMS)),
)
"""What ``auvopt compare`` runs by default: the paper's set, ImprovedSPSO with the paper's own
(§5) settings beside the re-tuned one, OMPL's planners, auvopt's default planner and the
ablation rows."""
