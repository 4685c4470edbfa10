"""The path to export: a plan's waypoints in both frames, its speed, corridor and provenance.

:class:`MissionPath` is built from a plan (``auvopt plan`` JSON, its dict, or a
:class:`~auvopt.experiments.runner.PlanResult`) or a tracking report (``auvopt track`` JSON, which
names its plan): the exported points are always the *planned* waypoints, the mission a vehicle
is told to fly; a tracking report only says whether that mission was verified.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from auvopt.errors import InputError, read_json_object
from auvopt.planning.datafiles import plan_document
from auvopt.planning.frame import GeoFrame
from auvopt.planning.scenario import Scenario
from auvopt.vehicle.library import cruise_speed

__all__ = ["ExportError", "MissionPath", "load_mission_path"]


class ExportError(InputError):
    """Bad export input (a file, a format, an origin): the message names it and the value
    (exit 2)."""


@dataclass(frozen=True)
class MissionPath:
    """Planned waypoints ``(N, 3)`` (m, NED) with what every format needs.

    ``frame``: the geographic frame (scene's ``[frame]`` or ``--origin``), None for a scene in
    local metres; ``verified``: True/False from a tracking report, None if never tracked.
    """

    scenario: Scenario
    waypoints: np.ndarray
    speed: float
    frame: GeoFrame | None
    verified: bool | None
    name: str

    @property
    def geodetic(self) -> np.ndarray:
        """``(N, 3)`` latitude, longitude (degrees), depth (m); needs a frame."""
        if self.frame is None:
            raise ExportError(
                f"{self.name}: a geographic format needs the scene's [frame] origin or "
                "--origin LAT,LON (the scene is in local metres)"
            )
        return self.frame.to_geodetic(self.waypoints)

    @property
    def leg_lengths(self) -> np.ndarray:
        """Length (m) of the leg arriving at each waypoint (0 at the start), ``(N,)``."""
        return np.concatenate([[0.0], np.linalg.norm(np.diff(self.waypoints, axis=0), axis=1)])

    def corridor(self) -> dict:
        """The planning constraints the path keeps (m and degrees)."""
        s = self.scenario
        return {
            "safety_margin_m": s.safety_margin,
            "min_depth_m": s.min_depth,
            "min_altitude_m": s.min_altitude,
            "max_turn_deg": math.degrees(s.max_turn),
            "max_pitch_deg": math.degrees(s.max_pitch),
        }


def _origin_frame(scenario: Scenario, origin, name: str) -> GeoFrame | None:
    if origin is None:
        return scenario.frame
    try:
        frame = origin if isinstance(origin, GeoFrame) else GeoFrame(*origin)
    except (TypeError, ValueError) as exc:
        raise ExportError(f"--origin = {origin!r}: {exc}") from None
    if scenario.frame is not None and scenario.frame != frame:
        raise ExportError(
            f"--origin = {list(frame.origin)}: {name} already has [frame] origin "
            f"{list(scenario.frame.origin)}"
        )
    return frame


def _read_json(path: Path) -> dict:
    return read_json_object(path, "written by 'auvopt plan' or 'track'", ExportError)


def _from_plan_dict(data: dict, name: str, origin, verified) -> MissionPath:
    scenario, W = plan_document(data, name, ExportError)  # with the plan's data files
    speed = cruise_speed(scenario.vehicle)
    frame = _origin_frame(scenario, origin, name)
    return MissionPath(scenario, W, speed, frame, verified, scenario.name)


def load_mission_path(plan, origin=None) -> MissionPath:
    """A :class:`MissionPath` from a plan or track JSON path, a plan dict or a ``PlanResult``.

    ``origin``: ``(lat0, lon0)`` for a scene in local metres (must match a scene's own frame).
    A track JSON's plan is its ``plan`` entry, relative to the track file's folder or the
    working directory.
    """
    if hasattr(plan, "to_dict") and hasattr(plan, "scenario"):
        return _from_plan_dict(plan.to_dict(), plan.scenario.name, origin, None)
    if isinstance(plan, dict):
        return _from_plan_dict(plan, "<plan>", origin, None)
    path = Path(plan)
    data = _read_json(path)
    if "scenario_toml" in data:
        return _from_plan_dict(data, str(path), origin, None)
    if "verified" in data and "plan" in data:
        ref = Path(str(data["plan"]))
        candidates = [ref] if ref.is_absolute() else [ref, path.parent / ref.name]
        found = next((c for c in candidates if c.is_file()), None)
        if found is None:
            raise ExportError(
                f"{path}: plan = {data['plan']!r}: the tracked plan file is not found"
            )
        return _from_plan_dict(_read_json(found), str(found), origin, bool(data["verified"]))
    raise ExportError(f"{path}: neither a plan (scenario_toml) nor a tracking report (verified)")
