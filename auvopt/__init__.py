"""auvopt: safe, short, smooth 3D AUV path planning as a pymoo plugin, verified by CasADi tracking.

See SPEC §11 for the stable public names re-exported here.
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("auvopt")
except PackageNotFoundError:  # running from a source tree that was not installed
    __version__ = "0.0.0+unknown"

from auvopt.algorithms import PSO, SPSO2011, ImprovedSPSO
from auvopt.planning.problem import AUVPathProblem, PathReport
from auvopt.planning.scenario import Box, Scenario, ScenarioError, Sphere, load_scenario

__all__ = [
    "AUVPathProblem",
    "ImprovedSPSO",
    "PSO",
    "SPSO2011",
    "Box",
    "PathReport",
    "Scenario",
    "ScenarioError",
    "Sphere",
    "__version__",
    "load_scenario",
]
