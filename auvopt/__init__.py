"""auvopt: safe, short, smooth 3D AUV path planning as a pymoo plugin, verified by CasADi tracking.

Section pointers ``§N`` in the docstrings are the sections of the formulas and specification page
of the documentation (``docs/reference/formulas.md``).  See §11 for the stable public names
re-exported here.  They are imported on first use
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
    "generate_scene": "auvopt.planning.generate",
    "ConstraintHandling": "auvopt.algorithms",
    "CurrentField": "auvopt.planning.current",
    "Hybrid": "auvopt.algorithms",
    "ImprovedSPSO": "auvopt.algorithms",
    "ImprovedSPSOParams": "auvopt.algorithms",
    "MOPSO": "auvopt.algorithms",
    "find_routes": "auvopt.planning.roadmap",
    "plan_routes": "auvopt.planning.roadmap",
    "convert_route": "auvopt.planning.roadmap",
    "RoadmapResult": "auvopt.planning.roadmap",
    "route_to_x": "auvopt.planning.roadmap",
    "load_scenario": "auvopt.planning.scenario",
    "shipped_scenarios": "auvopt.planning.scenario",
    "OMPLPlanner": "auvopt.algorithms.ompl_planner",
    "Obstacles": "auvopt.planning.obstacles",
    "PathReport": "auvopt.planning.problem",
    "polish": "auvopt.planning.polish",
    "diagnose": "auvopt.planning.diagnose",
    "Diagnosis": "auvopt.planning.diagnose",
    "PolishResult": "auvopt.planning.polish",
    "PSO": "auvopt.algorithms",
    "RoadmapSampling": "auvopt.planning.sampling",
    "RoadmapSettings": "auvopt.planning.roadmap",
    "robustness": "auvopt.experiments.robustness",
    "RobustnessOptions": "auvopt.experiments.robustness",
    "Scenario": "auvopt.planning.scenario",
    "SCENARIO_KEYS": "auvopt.planning.schema",
    "Seabed": "auvopt.planning.seabed",
    "ScenarioError": "auvopt.planning.scenario",
    "InputError": "auvopt.errors",
    "PlausibilityWarning": "auvopt.errors",
    "SceneOptions": "auvopt.planning.generate",
    "simulate": "auvopt.sim",
    "Sphere": "auvopt.planning.scenario",
    "SPSO2011": "auvopt.algorithms",
    "TrackingReport": "auvopt.sim",
    "TrackingSettings": "auvopt.sim",
    # the scriptable experiments API
    "Budget": "auvopt.experiments.runner",
    "WithinBudget": "auvopt.planning.effort",
    "make_algorithm": "auvopt.experiments.registry",
    "ALGORITHM_DEFAULTS": "auvopt.experiments.registry",
    "ALPHA": "auvopt.experiments.stats",
    "DEFAULT_POP_SIZE": "auvopt.planning.defaults",
    "compare": "auvopt.experiments.runner",
    "CompareResult": "auvopt.experiments.runner",
    "plan": "auvopt.experiments.runner",
    "PlanResult": "auvopt.experiments.runner",
    "study": "auvopt.experiments.study",
    "Setting": "auvopt.experiments.study",
    "StudyResult": "auvopt.experiments.study",
    "summary_table": "auvopt.experiments.study",
    "summary_rows": "auvopt.experiments.tables",
    "markdown_table": "auvopt.experiments.tables",
    "write_comparison": "auvopt.experiments.compare_report",
    "paths_figure": "auvopt.experiments.plan_figures",
    "convergence_figure": "auvopt.experiments.plan_figures",
    "tracking_figures": "auvopt.experiments.figures",
    # time- and energy-optimal planning in moving currents
    "EnergyParams": "auvopt.vehicle.energy",
    "FlowPlan": "auvopt.planning.flow_plan",
    "flow_plan": "auvopt.planning.flow_plan",
    "lattice_path": "auvopt.planning.flow_lattice",
    "Trajectory": "auvopt.planning.zermelo",
    "zermelo_polish": "auvopt.planning.zermelo",
    # from plan to mission
    "export": "auvopt.mission",
    "GeoFrame": "auvopt.planning.frame",
    "VehicleSpec": "auvopt.vehicle.library",
    "vehicle_spec": "auvopt.vehicle.library",
}

__all__ = [
    "AUVModel",
    "AUVParams",
    "AUVPathProblem",
    "Box",
    "generate_scene",
    "ConstraintHandling",
    "CurrentField",
    "Hybrid",
    "ImprovedSPSO",
    "ImprovedSPSOParams",
    "MOPSO",
    "find_routes",
    "plan_routes",
    "convert_route",
    "RoadmapResult",
    "route_to_x",
    "load_scenario",
    "SCENARIO_KEYS",
    "shipped_scenarios",
    "OMPLPlanner",
    "Obstacles",
    "PathReport",
    "polish",
    "diagnose",
    "Diagnosis",
    "PolishResult",
    "PSO",
    "RoadmapSampling",
    "RoadmapSettings",
    "robustness",
    "RobustnessOptions",
    "Scenario",
    "Seabed",
    "ScenarioError",
    "InputError",
    "PlausibilityWarning",
    "SceneOptions",
    "simulate",
    "Sphere",
    "SPSO2011",
    "TrackingReport",
    "TrackingSettings",
    "Budget",
    "WithinBudget",
    "make_algorithm",
    "ALGORITHM_DEFAULTS",
    "ALPHA",
    "DEFAULT_POP_SIZE",
    "compare",
    "CompareResult",
    "plan",
    "PlanResult",
    "study",
    "Setting",
    "StudyResult",
    "summary_table",
    "summary_rows",
    "markdown_table",
    "write_comparison",
    "paths_figure",
    "convergence_figure",
    "tracking_figures",
    "EnergyParams",
    "FlowPlan",
    "flow_plan",
    "lattice_path",
    "Trajectory",
    "zermelo_polish",
    "export",
    "GeoFrame",
    "VehicleSpec",
    "vehicle_spec",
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
    from auvopt.algorithms import MOPSO, PSO, SPSO2011, Hybrid, ImprovedSPSO, ImprovedSPSOParams
    from auvopt.algorithms.ompl_planner import OMPLPlanner
    from auvopt.errors import InputError, PlausibilityWarning
    from auvopt.experiments.compare_report import write_comparison
    from auvopt.experiments.figures import tracking_figures
    from auvopt.experiments.plan_figures import convergence_figure, paths_figure
    from auvopt.experiments.registry import ALGORITHM_DEFAULTS, make_algorithm
    from auvopt.experiments.robustness import RobustnessOptions, robustness
    from auvopt.experiments.runner import Budget, CompareResult, PlanResult, compare, plan
    from auvopt.experiments.stats import ALPHA
    from auvopt.experiments.study import Setting, StudyResult, study, summary_table
    from auvopt.experiments.tables import markdown_table, summary_rows
    from auvopt.mission import export
    from auvopt.planning.current import CurrentField
    from auvopt.planning.defaults import DEFAULT_POP_SIZE
    from auvopt.planning.diagnose import Diagnosis, diagnose
    from auvopt.planning.effort import WithinBudget
    from auvopt.planning.flow_lattice import lattice_path
    from auvopt.planning.flow_plan import FlowPlan, flow_plan
    from auvopt.planning.frame import GeoFrame
    from auvopt.planning.generate import SceneOptions, generate_scene
    from auvopt.planning.obstacles import Obstacles
    from auvopt.planning.polish import PolishResult, polish
    from auvopt.planning.problem import AUVPathProblem, PathReport
    from auvopt.planning.roadmap import (
        RoadmapResult,
        RoadmapSettings,
        convert_route,
        find_routes,
        plan_routes,
        route_to_x,
    )
    from auvopt.planning.sampling import RoadmapSampling
    from auvopt.planning.scenario import (
        Box,
        Scenario,
        ScenarioError,
        Sphere,
        load_scenario,
        shipped_scenarios,
    )
    from auvopt.planning.seabed import Seabed
    from auvopt.planning.zermelo import Trajectory, zermelo_polish
    from auvopt.sim import TrackingReport, TrackingSettings, simulate
    from auvopt.vehicle import AUVModel, AUVParams
    from auvopt.vehicle.energy import EnergyParams
    from auvopt.vehicle.library import VehicleSpec, vehicle_spec
