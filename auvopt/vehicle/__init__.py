"""The underactuated 5-DOF AUV: parameters and CasADi model (§6)."""

from auvopt.vehicle.model import CONTROL_NAMES, STATE_NAMES, AUVModel
from auvopt.vehicle.params import AUVParams, ParameterError

__all__ = ["CONTROL_NAMES", "STATE_NAMES", "AUVModel", "AUVParams", "ParameterError"]
