"""Decision-vector encodings of a path: the paper's absolute waypoints, and a corridor.

Both map a population ``X`` ``(N, 3n)`` to the n free waypoints ``(N, n, 3)`` (start and goal are
added by the problem) and back, vectorised:

- :class:`AbsoluteEncoding` — §3: ``X = [x1, y1, z1, …, xn, yn, zn]``, bounded by the space.
  The paper's encoding, kept for reproducing it.
- :class:`CorridorEncoding` — waypoint i sits at station i of a reference route (the straight line
  start -> goal, or a roadmap route), at arc-length fraction ``i / (n + 1)``; its three variables
  are offsets in the station's local horizontal frame ``(a_i, c_i)`` and its depth ``z_i``:

  ``P_i,xy = R_xy(s_i) + a_i t_i + c_i n_i``,  ``P_i,z = z_i``,

  with ``t_i`` the unit horizontal direction of the reference at the station, ``n_i = (−t_y, t_x)``
  (to the right of the route, NED), ``a_i ∈ [−Δs/2, Δs/2]`` (``Δs`` = station spacing, m),
  ``c_i ∈ [−w, w]`` (``w`` the corridor half-width, m) and ``z_i`` within the space.  Horizontal
  positions are clipped to the space.  A random swarm then spreads its waypoints sideways along
  the route instead of tangling them across the whole box.  The map is linear per station, so
  ``encode`` inverts ``decode`` exactly wherever no clipping occurred.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["ENCODINGS", "AbsoluteEncoding", "CorridorEncoding"]

ENCODINGS = ("absolute", "corridor")

DEFAULT_HALF_WIDTH = 0.3
"""Corridor half-width ``w`` as a fraction of the start–goal distance, when not given."""


class AbsoluteEncoding:
    """§3: the waypoints' coordinates themselves, bounded by the space."""

    name = "absolute"

    def __init__(self, scenario, n: int):
        self.n = n
        self.xl = np.tile(scenario.lower_array, n)
        self.xu = np.tile(scenario.upper_array, n)

    def decode(self, X: np.ndarray) -> np.ndarray:
        """``(N, 3n)`` -> free waypoints ``(N, n, 3)``."""
        return X.reshape(X.shape[0], self.n, 3)

    def encode(self, P: np.ndarray) -> np.ndarray:
        """Free waypoints ``(n, 3)`` -> ``(3n,)``."""
        return P.reshape(-1).copy()

    def describe(self) -> dict:
        return {"encoding": self.name}


class CorridorEncoding:
    """Offsets from stations along a reference route (module docstring).

    Parameters
    ----------
    scenario
        The scenario (space, start, goal).
    n
        Number of free waypoints.
    reference
        The reference route, ``(k, 3)`` from start to goal (default: the straight line).
    half_width
        Corridor half-width ``w`` (m, > 0; default :data:`DEFAULT_HALF_WIDTH` x start–goal
        distance).
    """

    name = "corridor"

    def __init__(self, scenario, n: int, reference=None, half_width: float | None = None):
        start, goal = scenario.start_array, scenario.goal_array
        R = np.array([start, goal]) if reference is None else np.asarray(reference, float)
        if R.ndim != 2 or R.shape[1] != 3 or len(R) < 2 or not np.all(np.isfinite(R)):
            raise ValueError(f"reference has shape {R.shape}: expected a finite (k >= 2, 3) route")
        if not (np.allclose(R[0], start) and np.allclose(R[-1], goal)):
            raise ValueError("reference: the route must run from the start to the goal")
        L_SE = float(np.linalg.norm(goal - start))
        w = DEFAULT_HALF_WIDTH * L_SE if half_width is None else half_width
        if isinstance(w, bool) or not isinstance(w, (int, float)) or not math.isfinite(w) or w <= 0:
            raise ValueError(f"half_width = {half_width!r}: must be a finite number > 0 (m)")
        self.n, self.reference, self.half_width = n, R, float(w)
        self.lower, self.upper = scenario.lower_array, scenario.upper_array
        seg = np.linalg.norm(np.diff(R, axis=0), axis=1)
        s = np.concatenate([[0.0], np.cumsum(seg)])
        stations = s[-1] * np.arange(1, n + 1) / (n + 1)
        self.origin = np.column_stack([np.interp(stations, s, R[:, d]) for d in range(3)])
        k = np.clip(np.searchsorted(s, stations, side="right") - 1, 0, len(seg) - 1)
        d = R[k + 1] - R[k]
        t = d[:, :2]
        h = np.linalg.norm(t, axis=1)
        line = (goal - start)[:2]
        fallback = line / np.linalg.norm(line) if np.linalg.norm(line) > 0 else np.array([1.0, 0])
        t = np.where(h[:, None] > 1e-9, t / np.maximum(h, 1e-300)[:, None], fallback)
        self.t = t
        self.nrm = np.column_stack([-t[:, 1], t[:, 0]])
        half_step = 0.5 * s[-1] / (n + 1)
        lo = np.column_stack([np.full(n, -half_step), np.full(n, -w), np.full(n, self.lower[2])])
        hi = np.column_stack([np.full(n, half_step), np.full(n, w), np.full(n, self.upper[2])])
        self.xl, self.xu = lo.reshape(-1), hi.reshape(-1)

    def decode(self, X: np.ndarray) -> np.ndarray:
        """``(N, 3n)`` offsets -> free waypoints ``(N, n, 3)`` (horizontal part clipped)."""
        U = X.reshape(X.shape[0], self.n, 3)
        P = np.empty_like(U)
        xy = self.origin[:, :2] + U[..., :1] * self.t + U[..., 1:2] * self.nrm
        P[..., :2] = np.clip(xy, self.lower[:2], self.upper[:2])
        P[..., 2] = U[..., 2]
        return P

    def encode(self, P: np.ndarray) -> np.ndarray:
        """Free waypoints ``(n, 3)`` -> offsets ``(3n,)``, clipped to the corridor (the nearest
        representable point)."""
        rel = P[:, :2] - self.origin[:, :2]
        U = np.column_stack([np.sum(rel * self.t, axis=1), np.sum(rel * self.nrm, axis=1), P[:, 2]])
        return np.clip(U.reshape(-1), self.xl, self.xu)

    def describe(self) -> dict:
        return {
            "encoding": self.name,
            "half_width": self.half_width,
            "reference": self.reference.tolist(),
        }
