"""3D lookahead guidance (§7, the paper's Algorithm 1)."""

from auvopt.guidance.lookahead import (
    desired_rates,
    lookahead_angles,
    path_frame_errors,
    segment_angles,
    should_switch,
    wrap,
)

__all__ = [
    "desired_rates",
    "lookahead_angles",
    "path_frame_errors",
    "segment_angles",
    "should_switch",
    "wrap",
]
