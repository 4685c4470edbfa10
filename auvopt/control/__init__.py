"""Lyapunov velocity controller with saturation (§8)."""

from auvopt.control.lyapunov import (
    CONTROLLER_PARAMETERS,
    controller_function,
    lyapunov_function,
    lyapunov_tau,
    saturate,
)

__all__ = [
    "CONTROLLER_PARAMETERS",
    "controller_function",
    "lyapunov_function",
    "lyapunov_tau",
    "saturate",
]
