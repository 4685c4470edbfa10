"""Settings of the closed-loop verification (§7–9), one validated frozen dataclass."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, fields, replace

from auvopt.control.lyapunov import CONTROLLER_PARAMETERS
from auvopt.errors import InputError
from auvopt.guidance.ilos import GUIDANCE_LAWS
from auvopt.vehicle.library import CORNER_DISTANCE
from auvopt.vehicle.params import TAU_Q_MAX, TAU_R_MAX, TAU_U_MAX, AUVParams

__all__ = ["BACKENDS", "SettingsError", "TrackingSettings"]

BACKENDS = ("auto", "compiled", "vm")
"""Integrator back ends: ``"compiled"`` = CasADi-generated C built with the system C compiler
(cached on disk), ``"vm"`` = CasADi's SX virtual machine, ``"auto"`` = compiled when a compiler
works, else the VM."""


class SettingsError(InputError):
    """Invalid tracking settings or override keyword (the message names the field and value)."""


_POSITIVE = (
    *CONTROLLER_PARAMETERS,
    "R_acc",
    "dt",
    "t_max_factor",
    "ilos_sigma_h",
    "ilos_sigma_v",
    "trajectory_gain",
    "trajectory_feedback_max",
    "trajectory_speed_factor",
    "trajectory_pitch_max",
)
"""The fields that must be finite and > 0: every controller parameter and the gains."""


@dataclass(frozen=True)
class TrackingSettings:
    """Gains, guidance, integration and actuator settings of :func:`auvopt.simulate`.

    Every number must be finite and > 0; ``chunk`` an integer ≥ 1; ``backend`` one of
    :data:`BACKENDS`; ``vehicle`` an :class:`~auvopt.vehicle.AUVParams`.
    """

    k_u: float = 0.5
    """Surge-speed error gain (1/s), §8."""
    k_q: float = 2.0
    """Pitch-rate error gain (1/s), §8."""
    k_r: float = 2.0
    """Yaw-rate error gain (1/s), §8."""
    k_psi: float = 0.6
    """Heading guidance gain k_ψ (1/s), §7."""
    k_theta: float = 0.6
    """Pitch guidance gain k_θ (1/s), §7."""
    delta_h: float = 15.0
    """Horizontal lookahead distance Δ_h (m), §7."""
    delta_v: float = 15.0
    """Vertical lookahead distance Δ_v (m), §7."""
    R_acc: float = CORNER_DISTANCE
    """Acceptance radius R_acc for switching and for the goal (m), §7 (8 m:
    :data:`auvopt.vehicle.library.CORNER_DISTANCE`, where the planner's turn limit of a vehicle
    comes from)."""
    dt: float = 0.05
    """Fixed RK4 step (s), §9."""
    u_d: float = 1.5
    """Desired surge speed (m/s), §6."""
    t_max_factor: float = 3.0
    """The run stops at t_max = t_max_factor · L / u_d (s) if the goal is not reached, §9."""
    tau_u_max: float = TAU_U_MAX
    """Surge force limit (N), §6."""
    tau_q_max: float = TAU_Q_MAX
    """Pitch moment limit (N·m), §6."""
    tau_r_max: float = TAU_R_MAX
    """Yaw moment limit (N·m), §6."""
    vehicle: AUVParams = field(default_factory=AUVParams)
    """Vehicle parameters of the simulated model, §6."""
    chunk: int = 1000
    """RK4 steps integrated per call of the generated integrator (a horizon)."""
    backend: str = "auto"
    """Integrator back end, one of :data:`BACKENDS`."""
    margin_keep: float = 0.8
    """Fraction in [0, 1] of every safety margin (obstacles' safety_margin, min_depth,
    min_altitude) a verified flight must keep.  0.8: the default guidance and
    controller track the shipped plans within about 0.5 m (1 m at a sharp turn), a fifth of the
    5 m margins of the shipped scenes; a flight that eats more is not the flight that was planned.
    0 restores §9's rule (touching nothing is enough)."""
    guidance: str = "lookahead"
    """Guidance law: ``"lookahead"`` (§7, the paper's), ``"ilos"`` (integral LOS,
    :mod:`auvopt.guidance.ilos`) or ``"trajectory"`` (a planned trajectory flown in time,
    :mod:`auvopt.guidance.trajectory`; :func:`auvopt.simulate` then needs its ``reference``)."""
    ilos_sigma_h: float = 1.0
    """ILOS horizontal integral gain σ_h (m/s), used with ``guidance="ilos"``."""
    ilos_sigma_v: float = 1.0
    """ILOS vertical integral gain σ_v (m/s), used with ``guidance="ilos"``."""
    trajectory_gain: float = 0.2
    """Position gain ``K`` (1/s) of ``guidance="trajectory"`` (:mod:`auvopt.guidance.trajectory`):
    the rate at which an error from the planned position at the planned time decays; a fifth
    of the heading gain ``k_ψ`` (the loop that realises the water velocity's direction must be
    faster than the one that asks for it)."""
    trajectory_feedback_max: float = 0.5
    """Bound ``w_fb`` (m/s) on the feedback's water velocity (``guidance="trajectory"``): a third
    of the cruise speed, so the feed-forward keeps most of the say."""
    trajectory_speed_factor: float = 1.2
    """With ``guidance="trajectory"`` the speed set point is capped at this multiple of the
    plan's fastest speed through the water (a vehicle that has fallen behind may catch up)."""
    trajectory_pitch_max: float = 30.0
    """Pitch set point bound (deg) of ``guidance="trajectory"``."""

    def __post_init__(self):
        for name in _POSITIVE:
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise SettingsError(f"TrackingSettings.{name} = {value!r}: must be a real number")
            if not (math.isfinite(value) and value > 0):
                raise SettingsError(f"TrackingSettings.{name} = {value!r}: must be finite and > 0")
            object.__setattr__(self, name, float(value))
        if not isinstance(self.vehicle, AUVParams):
            raise SettingsError(
                f"TrackingSettings.vehicle = {self.vehicle!r}: must be an AUVParams"
            )
        if isinstance(self.chunk, bool) or not isinstance(self.chunk, int) or self.chunk < 1:
            raise SettingsError(f"TrackingSettings.chunk = {self.chunk!r}: must be an integer >= 1")
        keep = self.margin_keep
        if isinstance(keep, bool) or not isinstance(keep, (int, float)) or not 0 <= keep <= 1:
            raise SettingsError(
                f"TrackingSettings.margin_keep = {keep!r}: must be a number in [0, 1]"
            )
        object.__setattr__(self, "margin_keep", float(keep))
        if self.backend not in BACKENDS:
            raise SettingsError(
                f"TrackingSettings.backend = {self.backend!r}: must be one of {', '.join(BACKENDS)}"
            )
        if self.guidance not in GUIDANCE_LAWS:
            raise SettingsError(
                f"TrackingSettings.guidance = {self.guidance!r}: "
                f"must be one of {', '.join(GUIDANCE_LAWS)}"
            )

    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        """Names of the fields (the valid override keywords of :func:`auvopt.simulate`)."""
        return tuple(f.name for f in fields(cls))

    def with_overrides(self, **overrides) -> TrackingSettings:
        """A copy with the named fields replaced; an unknown name raises :class:`SettingsError`."""
        known = self.field_names()
        unknown = sorted(set(overrides) - set(known))
        if unknown:
            raise SettingsError(
                f"unknown tracking setting(s) {', '.join(unknown)} (known: {', '.join(known)})"
            )
        return replace(self, **overrides) if overrides else self

    def controller_vector(self) -> list[float]:
        """The controller parameter vector in the order of ``CONTROLLER_PARAMETERS``."""
        return [getattr(self, name) for name in CONTROLLER_PARAMETERS]

    @property
    def tau_max(self) -> tuple[float, float, float]:
        """Actuator limits ``(τ_u, τ_q, τ_r)`` (N, N·m, N·m)."""
        return (self.tau_u_max, self.tau_q_max, self.tau_r_max)

    def to_dict(self) -> dict:
        """JSON-safe dict of every field (``vehicle`` as a nested dict)."""
        return asdict(self)
