"""auvopt: safe, short, smooth 3D AUV path planning as a pymoo plugin, verified by CasADi tracking.

See SPEC §11 for the stable public names re-exported here.  They are imported on first use
(PEP 562), so that ``import auvopt.cli`` starts fast and a Ctrl-C during start-up is handled by
the command line like any other.
"""

from __future__ import annotations

import importlib
from importlib.metadata import PackageNotFoundError, version
from typing import TYPE_CHECKING

try:
    __version__ = version("auvopt")
except PackageNotFoundError:  # running from a source tree that was not installed
    __version__ = "0.0.0+unknown"

_EXPORTS = {
    "AUVModel": "auvopt.vehicle",
    "AUVParams": "auvopt.vehicle",
    "AUVPathProblem": "auvopt.planning.problem",
    "Box": "auvopt.planning.scenario",
    "CurrentField": "auvopt.planning.current",
    "Hybrid": "auvopt.algorithms",
    "ImprovedSPSO": "auvopt.algorithms",
    "load_scenario": "auvopt.planning.scenario",
    "PathReport": "auvopt.planning.problem",
    "polish": "auvopt.planning.polish",
    "PolishResult": "auvopt.planning.polish",
    "PSO": "auvopt.algorithms",
    "robustness": "auvopt.experiments.robustness",
    "RobustnessOptions": "auvopt.experiments.robustness",
    "Scenario": "auvopt.planning.scenario",
    "ScenarioError": "auvopt.planning.scenario",
    "simulate": "auvopt.sim",
    "Sphere": "auvopt.planning.scenario",
    "SPSO2011": "auvopt.algorithms",
    "TrackingReport": "auvopt.sim",
    "TrackingSettings": "auvopt.sim",
}

__all__ = [
    "AUVModel",
    "AUVParams",
    "AUVPathProblem",
    "Box",
    "CurrentField",
    "Hybrid",
    "ImprovedSPSO",
    "load_scenario",
    "PathReport",
    "polish",
    "PolishResult",
    "PSO",
    "robustness",
    "RobustnessOptions",
    "Scenario",
    "ScenarioError",
    "simulate",
    "Sphere",
    "SPSO2011",
    "TrackingReport",
    "TrackingSettings",
    "__version__",
]


def __getattr__(name: str):
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'auvopt' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(__all__)


if TYPE_CHECKING:
    from auvopt.algorithms import PSO, SPSO2011, Hybrid, ImprovedSPSO
    from auvopt.experiments.robustness import RobustnessOptions, robustness
    from auvopt.planning.current import CurrentField
    from auvopt.planning.polish import PolishResult, polish
    from auvopt.planning.problem import AUVPathProblem, PathReport
    from auvopt.planning.scenario import Box, Scenario, ScenarioError, Sphere, load_scenario
    from auvopt.sim import TrackingReport, TrackingSettings, simulate
    from auvopt.vehicle import AUVModel, AUVParams
