"""Closed-loop verification of planned paths (§9): settings, simulation and report."""

from auvopt.sim.report import TrackingReport
from auvopt.sim.settings import SettingsError, TrackingSettings
from auvopt.sim.simulate import WaypointsError, simulate

__all__ = ["SettingsError", "TrackingReport", "TrackingSettings", "WaypointsError", "simulate"]
