"""Swarm optimisers of §5 as pymoo algorithms: classic PSO, SPSO2011, ImprovedSPSO and the
multi-objective MOPSO (SMPSO)."""

from auvopt.algorithms.base import BatchEvaluator
from auvopt.algorithms.constraints import ConstraintHandling
from auvopt.algorithms.hybrid import Hybrid
from auvopt.algorithms.improved_spso import ImprovedSPSO, ImprovedSPSOParams
from auvopt.algorithms.mopso import MOPSO, MOPSOParams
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
    "MOPSO",
    "MOPSOParams",
    "PSOParams",
    "SPSO2011Params",
]
