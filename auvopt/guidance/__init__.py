"""Guidance: 3D lookahead (§7, the paper's Algorithm 1), ILOS (:mod:`auvopt.guidance.ilos`) and
trajectory tracking in time (:mod:`auvopt.guidance.trajectory`)."""

from auvopt.guidance.lookahead import (
    desired_rates,
    lookahead_angles,
    path_frame_errors,
    segment_angles,
    should_switch,
    wrap,
)
from auvopt.guidance.trajectory import reference_point, trajectory_setpoints

__all__ = [
    "desired_rates",
    "lookahead_angles",
    "path_frame_errors",
    "reference_point",
    "segment_angles",
    "should_switch",
    "trajectory_setpoints",
    "wrap",
]
