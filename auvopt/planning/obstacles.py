"""The obstacles and hazards a planning problem avoids, as one read-only object.

:class:`Obstacles` is what :attr:`auvopt.planning.problem.AUVPathProblem.obstacles` exposes to the
planners, the polish, the roadmap and the viewer: the scenario's spheres and boxes *inflated by
its safety margin* (the §4 obstacles a feasible path must not enter) and its surface / seabed
hazards.  It is derived from the scenario once; its arrays are read-only numpy arrays (writing
raises ``ValueError``), so no consumer can change what another one sees.  The formulas that use
them live in :mod:`auvopt.planning.distance`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from auvopt.planning import hazards as hazards_mod
from auvopt.planning.hazards import Hazards

__all__ = ["Obstacles"]


def _frozen(a, shape_tail: tuple[int, ...]) -> np.ndarray:
    """A read-only, C-contiguous float64 copy of ``a`` shaped ``(-1, *shape_tail)``."""
    out = np.array(a, dtype=np.float64, order="C", copy=True).reshape(-1, *shape_tail)
    out.setflags(write=False)
    return out


def _frozen_obstacles(c, r, lo, hi, hz, safety_margin) -> Obstacles:
    """:class:`Obstacles` of these arrays, each a read-only copy."""
    if hz is not None:
        hz = Hazards(
            _frozen(hz.gx, ()),
            _frozen(hz.gy, ()),
            _frozen(hz.gd, ()).reshape(np.shape(hz.gd)),
            float(hz.min_depth),
            float(hz.min_altitude),
        )
    spheres = _frozen(c, (3,)), _frozen(r, ())
    boxes = _frozen(lo, (3,)), _frozen(hi, (3,))
    return Obstacles(*spheres, *boxes, hz, float(safety_margin))


@dataclass(frozen=True, eq=False)
class Obstacles:
    """The inflated spheres and boxes and the hazards of one scenario (read-only arrays, m, NED).

    Obstacle index ``o < n_spheres`` is sphere ``o``, else box ``o - n_spheres`` (the order of
    the kernels and of :func:`auvopt.planning.distance.obstacle_signed_distance`).
    """

    sphere_centres: np.ndarray
    """``(k, 3)`` sphere centres (m)."""
    sphere_radii: np.ndarray
    """``(k,)`` sphere radii, inflated by the safety margin (m)."""
    box_lo: np.ndarray
    """``(m, 3)`` lower box corners, inflated (m)."""
    box_hi: np.ndarray
    """``(m, 3)`` upper box corners, inflated (m)."""
    hazards: Hazards | None
    """The surface and seabed hazards (:class:`auvopt.planning.hazards.Hazards`, read-only
    grids), or ``None`` for a scene without them."""
    safety_margin: float
    """The margin (m) the obstacles are inflated by."""

    @classmethod
    def from_scenario(cls, scenario) -> Obstacles:
        """The obstacles of a :class:`~auvopt.planning.scenario.Scenario`, inflated by its
        ``safety_margin``, and its hazards."""
        c, r = scenario.sphere_arrays(inflated=True)
        lo, hi = scenario.box_arrays(inflated=True)
        hz = hazards_mod.scenario_hazards(scenario)
        return _frozen_obstacles(c, r, lo, hi, hz, scenario.safety_margin)

    def __copy__(self) -> Obstacles:
        return self  # immutable: a copy may share it, as a tuple's does

    def __deepcopy__(self, memo) -> Obstacles:
        return self

    def __reduce__(self):
        # unpickled arrays would be writable: freeze them again
        return (_frozen_obstacles, (*self.spheres, *self.boxes, self.hazards, self.safety_margin))

    @property
    def spheres(self) -> tuple[np.ndarray, np.ndarray]:
        """``(centres, radii)``, the argument pair of the kernels."""
        return self.sphere_centres, self.sphere_radii

    @property
    def boxes(self) -> tuple[np.ndarray, np.ndarray]:
        """``(lo, hi)``, the argument pair of the kernels."""
        return self.box_lo, self.box_hi

    @property
    def n_spheres(self) -> int:
        return len(self.sphere_radii)

    @property
    def n_boxes(self) -> int:
        return len(self.box_lo)

    def __len__(self) -> int:
        """The number of obstacles (spheres and boxes; hazards are not counted)."""
        return self.n_spheres + self.n_boxes

    def __repr__(self) -> str:
        hz = "none" if self.hazards is None else "surface/seabed"
        return f"Obstacles({self.n_spheres} spheres, {self.n_boxes} boxes, hazards: {hz})"
