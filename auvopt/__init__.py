"""auvopt: safe, short, smooth 3D AUV path planning as a pymoo plugin, verified by CasADi tracking.

See SPEC §11 for the stable public names re-exported here.
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("auvopt")
except PackageNotFoundError:  # running from a source tree that was not installed
    __version__ = "0.0.0+unknown"

from auvopt.algorithms import PSO, SPSO2011, Hybrid, ImprovedSPSO
from auvopt.planning.polish import PolishResult, polish
from auvopt.planning.problem import AUVPathProblem, PathReport
from auvopt.planning.scenario import Box, Scenario, ScenarioError, Sphere, load_scenario
from auvopt.sim import TrackingReport, TrackingSettings, simulate
from auvopt.vehicle import AUVModel, AUVParams

__all__ = [
    "AUVModel",
    "AUVParams",
    "AUVPathProblem",
    "Box",
    "Hybrid",
    "ImprovedSPSO",
    "load_scenario",
    "PathReport",
    "polish",
    "PolishResult",
    "PSO",
    "Scenario",
    "ScenarioError",
    "simulate",
    "Sphere",
    "SPSO2011",
    "TrackingReport",
    "TrackingSettings",
    "__version__",
]
