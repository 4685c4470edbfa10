"""Swarm optimisers of §5 as pymoo algorithms: classic PSO, SPSO2011 and ImprovedSPSO."""

from auvopt.algorithms.base import BatchEvaluator
from auvopt.algorithms.constraints import ConstraintHandling
from auvopt.algorithms.hybrid import Hybrid
from auvopt.algorithms.improved_spso import ImprovedSPSO, ImprovedSPSOParams
from auvopt.algorithms.pso import PSO, PSOParams
from auvopt.algorithms.spso2011 import C_SPSO, SPSO2011, W_SPSO, SPSO2011Params

__all__ = [
    "BatchEvaluator",
    "Hybrid",
    "C_SPSO",
    "ConstraintHandling",
    "PSO",
    "SPSO2011",
    "W_SPSO",
    "ImprovedSPSO",
    "ImprovedSPSOParams",
    "PSOParams",
    "SPSO2011Params",
]
