"""Generated scenes: walls with gaps, forests, 3D mazes, their mix, and climbs.

:func:`generate_scene` turns a validated :class:`SceneOptions` and an integer seed into a
:class:`GeneratedScene`: a :class:`~auvopt.planning.scenario.Scenario` (valid under the rules of
§2, its TOML text from :meth:`Scenario.to_toml`) and, for the kinds with gates, a *witness*:
a hand-constructed route through the gates, ``(n + 2, 3)`` waypoints, start and goal included.
Everything is drawn from ``numpy.random.default_rng([seed, attempt])``; no global random state,
so a scene is reproducible from ``(options, seed, attempt)``.

Kinds (space ``[0, L] x [0, W] x [0, D]``, NED, z = depth, metres; §1):

- ``"walls"``: walls across the whole space (full width and depth, normal to x), each with one
  full-depth gap; the gaps lie off the straight line from start to goal, on alternating sides,
  so the route must weave (one wall: leave the line; two: an S).
- ``"forest"``: random spheres and boxes (pillars and seabed mounds) between start and goal.
- ``"maze"``: walls with a rectangular door each, doors alternating left/right *and*
  shallow/deep: a channel that turns in 3D.
- ``"mix"``: walls with gaps plus a sparse forest of spheres that keeps clear of the witness.
- ``"climb"``: one wall across the whole width and depth whose only gap (a door) lies at the
  shallow or the deep extreme and off the straight line; the start lies at the other depth
  extreme, so most of the approach must climb (or dive) near the pitch limit.  The pitch limit is
  drawn in [20°, 30°] and n in {5, 6} unless given.

This module draws geometry only; proving that a scene is solvable is the experiments layer's
job (:mod:`auvopt.experiments.certify`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from auvopt.errors import InputError
from auvopt.planning.distance import box_signed_distance
from auvopt.planning.scenario import Box, Scenario, Sphere

__all__ = [
    "KINDS",
    "GeneratedScene",
    "SceneOptionError",
    "SceneOptions",
    "generate_scene",
    "split_longest_legs",
]

KINDS = ("walls", "forest", "maze", "mix", "climb")
"""The scene kinds :func:`generate_scene` knows."""

MIN_WALL_SPACING = 160.0
"""Smallest spacing (m) of consecutive walls along x: ``walls <= L // 160 - 1`` (at least 1)."""

MAX_GATE_TURN_DEG = 55.0
"""Largest heading of the witness route between two opposite gaps (°); fewer walls otherwise."""

_GATED = ("walls", "maze", "mix")
"""Kinds with ``walls`` walls; a climb has exactly one."""

CLIMB_PITCH_DEG = (20.0, 30.0)
"""Range (°) of a climb's pitch limit when ``max_pitch_deg`` is not given."""

CLIMB_WAYPOINTS = (5, 6)
"""A climb's n when ``waypoints`` is not given: one of these, drawn from the seed."""

CLIMB_EFFORT = (0.6, 0.75)
"""Range of ``tan(mean approach pitch) / tan(max pitch)`` of a climb: the wall stands where the
witness's straight climb from the start to the gap needs this fraction of the pitch limit."""
_AREA_UNIT = 500.0 * 500.0
"""Obstacle counts are given per 500 m x 500 m of floor (the shipped spaces)."""


class SceneOptionError(InputError):
    """A scene option with a bad value; the message names the option and the value."""

    def __init__(self, key: str, value: object, problem: str):
        self.key, self.value = key, value
        super().__init__(f"scene option {key} = {value!r}: {problem}")


def _is_int(v) -> bool:
    return isinstance(v, (int, np.integer)) and not isinstance(v, bool)


def _is_real(v) -> bool:
    return isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool)


@dataclass(frozen=True)
class SceneOptions:
    """What to generate; validated on construction (:class:`SceneOptionError`).

    Attributes
    ----------
    kind
        One of :data:`KINDS`.
    size
        ``(L, W, D)`` (m): the space is ``[0, L] x [0, W] x [0, D]``; ``L >= 300``, ``W >= 200``,
        ``D >= 40``. Default ``(500, 500, 100)`` (the space of ``space1``).
    difficulty
        In ``[0, 1]`` (default 0.5): more walls, narrower gaps and doors, denser forests.
    walls
        Number of walls (kinds walls, maze, mix); default ``1 + round(2 d)``, capped at
        ``max(1, L // 160 - 1)``; a larger value is an error.
    obstacles
        Number of forest obstacles (kinds forest, mix); default ``round((12 + 36 d) A)``
        (forest) or ``round((4 + 12 d) A)`` (mix), ``A`` the floor area in units of
        500 m x 500 m.
    waypoints
        n, free waypoints of the scenario (§2); default ``4 + walls`` (walls, maze),
        ``5 + walls`` (mix), 6 (forest), drawn from :data:`CLIMB_WAYPOINTS` (climb).
    safety_margin, max_turn_deg
        Written into the scenario's ``[mission]`` (defaults 5 m, 60°).
    max_pitch_deg
        The scenario's pitch limit (°); default 30°, or drawn in :data:`CLIMB_PITCH_DEG`
        (climb).
    """

    kind: str = "walls"
    size: tuple[float, float, float] = (500.0, 500.0, 100.0)
    difficulty: float = 0.5
    walls: int | None = None
    obstacles: int | None = None
    waypoints: int | None = None
    safety_margin: float = 5.0
    max_turn_deg: float = 60.0
    max_pitch_deg: float | None = None

    def __post_init__(self):
        if self.kind not in KINDS:
            raise SceneOptionError("kind", self.kind, f"unknown (known: {', '.join(KINDS)})")
        size = self.size
        if (
            not isinstance(size, (tuple, list))
            or len(size) != 3
            or not all(_is_real(v) and math.isfinite(v) for v in size)
        ):
            raise SceneOptionError("size", size, "must be three finite numbers (L, W, D) in m")
        object.__setattr__(self, "size", tuple(float(v) for v in size))
        for v, low, axis in zip(self.size, (300.0, 200.0, 40.0), "LWD", strict=True):
            if v < low:
                raise SceneOptionError("size", list(size), f"{axis} must be >= {low:g} m")
        d = self.difficulty
        if not (_is_real(d) and 0.0 <= d <= 1.0):
            raise SceneOptionError("difficulty", d, "must be a number in [0, 1]")
        object.__setattr__(self, "difficulty", float(d))
        for key, low, kinds in (("walls", 1, _GATED), ("obstacles", 0, ("forest", "mix"))):
            v = getattr(self, key)
            if v is None:
                continue
            if not _is_int(v) or v < low:
                raise SceneOptionError(key, v, f"must be an integer >= {low}")
            if self.kind not in kinds:
                raise SceneOptionError(key, v, f"only for kinds {', '.join(kinds)}")
        if self.walls is not None and self.walls > self.max_walls:
            raise SceneOptionError(
                "walls",
                self.walls,
                f"at most {self.max_walls} fit in L = {self.size[0]:g} m "
                f"(spacing >= {MIN_WALL_SPACING:g} m)",
            )
        if self.waypoints is not None and (not _is_int(self.waypoints) or self.waypoints < 1):
            raise SceneOptionError("waypoints", self.waypoints, "must be an integer >= 1")
        m = self.safety_margin
        if not (_is_real(m) and math.isfinite(m) and m >= 0):
            raise SceneOptionError("safety_margin", m, "must be a finite number >= 0")
        if self.kind in (*_GATED, "climb") and self.gap_width - 2 * m < 10.0:
            raise SceneOptionError(
                "safety_margin",
                m,
                f"leaves less than 10 m of the {self.gap_width:.1f} m wide gaps free",
            )
        if self.walls is not None and not self._walls_fit(self.walls):
            raise SceneOptionError(
                "walls",
                self.walls,
                f"too many for L = {self.size[0]:g} m: the route between opposite gaps "
                f"{self.gap_width:.1f} m wide would turn by more than {MAX_GATE_TURN_DEG:g}°",
            )
        if self.kind in ("maze", "climb") and self.door_height - 2 * m < 4.0:
            raise SceneOptionError(
                "safety_margin",
                m,
                f"leaves less than 4 m of the {self.door_height:.1f} m high doors free",
            )
        if not (_is_real(self.max_turn_deg) and 0 < self.max_turn_deg <= 180):
            raise SceneOptionError("max_turn_deg", self.max_turn_deg, "must be in (0, 180]")
        p = self.max_pitch_deg
        if p is not None and not (_is_real(p) and 0 < p < 90):
            raise SceneOptionError("max_pitch_deg", p, "must be in (0, 90)")
        if self.kind == "climb" and (problem := self._climb_misfit()):
            raise SceneOptionError("size", list(self.size), problem)

    # --- derived sizes ---------------------------------------------------------------------
    @property
    def max_walls(self) -> int:
        return max(1, int(self.size[0] // MIN_WALL_SPACING) - 1)

    @property
    def n_walls(self) -> int:
        """Walls of this scene (0 for a forest, 1 for a climb)."""
        if self.kind == "climb":
            return 1
        if self.kind not in _GATED:
            return 0
        if self.walls is not None:
            return self.walls
        n = min(1 + round(2 * self.difficulty), self.max_walls)
        while n > 1 and not self._walls_fit(n):
            n -= 1
        return n

    def _walls_fit(self, n: int) -> bool:
        """Whether n walls leave room to weave between opposite gaps: the smallest lateral step
        ``2 off_min`` (see :func:`_walls`) over the shortest run between two walls
        ``L / (n + 1) - 0.04 L - t - 2 margin - 6 m`` is at most ``tan(55°)``."""
        if n == 1:
            return True
        L, W, _ = self.size
        off_min = self.gap_width / 2 + self.safety_margin + 0.03 * W
        run = L / (n + 1) - 0.04 * L - self.wall_thickness - 2 * self.safety_margin - 6.0
        return run > 0 and 2 * off_min <= math.tan(math.radians(MAX_GATE_TURN_DEG)) * run

    def climb_effort_floor(self, climb: float, max_pitch: float) -> float:
        """Smallest effort ``tan(mean pitch) / tan(max_pitch)`` of a climb of ``climb`` m at the
        pitch limit ``max_pitch`` (rad) that leaves room after the wall for the leg to the goal:
        ``max(0.1 L, (off_min + 0.02 W) / 0.8)`` (see :func:`_climb`)."""
        L, W, _ = self.size
        m, t = self.safety_margin, self.wall_thickness
        off_min = self.gap_width / 2 + m + 0.03 * W
        room = max(0.1 * L, (off_min + 0.02 * W) / 0.8)
        run_cap = 0.92 * L - 2 * m - 6.0 - t - room
        return math.inf if run_cap <= 0 else climb / (math.tan(max_pitch) * run_cap)

    def _climb_misfit(self) -> str | None:
        """Why a climb does not fit the space (None if it does), over the pitch limits drawn."""
        L, W, D = self.size
        lo, hi = (self.max_pitch_deg,) * 2 if self.max_pitch_deg else CLIMB_PITCH_DEG
        h = self.door_height
        if self.climb_effort_floor(0.91 * D - h / 2, math.radians(lo)) > CLIMB_EFFORT[1]:
            return (
                f"L = {L:g} m is too short for a climb of up to {0.91 * D - h / 2:.0f} m at a "
                f"pitch limit of {lo:g}°"
            )
        run_min = (0.82 * D - h / 2) / (CLIMB_EFFORT[1] * math.tan(math.radians(hi)))
        if self.gap_width / 2 + self.safety_margin + 0.05 * W > 0.7 * run_min:
            return f"W = {W:g} m is too wide for a climb's door off the line"
        return None

    @property
    def n_obstacles(self) -> int:
        """Forest obstacles of this scene (0 for walls and maze)."""
        if self.obstacles is not None:
            return self.obstacles
        area = self.size[0] * self.size[1] / _AREA_UNIT
        if self.kind == "forest":
            return round((12 + 36 * self.difficulty) * area)
        if self.kind == "mix":
            return round((4 + 12 * self.difficulty) * area)
        return 0

    @property
    def n_waypoints(self) -> int | None:
        """n, or None for a climb without ``waypoints`` (drawn from the seed)."""
        if self.waypoints is not None:
            return self.waypoints
        if self.kind == "climb":
            return None
        return {"walls": 4, "maze": 4, "mix": 5, "forest": 6}[self.kind] + self.n_walls

    @property
    def gap_width(self) -> float:
        """Width (m, along y) of a wall's gap or door, before the margin: ``W (0.26 - 0.12 d)``."""
        return self.size[1] * (0.26 - 0.12 * self.difficulty)

    @property
    def door_height(self) -> float:
        """Height (m, along z) of a door before the margin: ``D (0.55 - 0.2 d)`` (maze),
        ``D (0.3 - 0.1 d)`` (climb)."""
        if self.kind == "climb":
            return self.size[2] * (0.3 - 0.1 * self.difficulty)
        return self.size[2] * (0.55 - 0.2 * self.difficulty)

    @property
    def wall_thickness(self) -> float:
        """Thickness (m, along x) of a wall: ``L (0.02 + 0.02 d)``."""
        return self.size[0] * (0.02 + 0.02 * self.difficulty)


@dataclass(frozen=True)
class GeneratedScene:
    """A generated scenario, how it was made, and its witness route (or None)."""

    options: SceneOptions
    seed: int
    attempt: int
    scenario: Scenario
    witness: np.ndarray | None = field(default=None, compare=False, repr=False)
    """``(n + 2, 3)`` waypoints through every gate (start and goal included), for the kinds with
    gates; None for a forest (or when ``waypoints`` is below 2 per wall)."""

    def to_toml(self) -> str:
        """The scenario's TOML text (``Scenario.from_toml`` of it gives the scenario back)."""
        return self.scenario.to_toml()


@dataclass(frozen=True)
class _Gate:
    """Where the witness crosses a wall: x extent of the wall, gap centre (y, z)."""

    x0: float
    x1: float
    y: float
    z: float


def generate_scene(options: SceneOptions, seed: int, attempt: int = 0) -> GeneratedScene:
    """Draw the scene ``(options, seed, attempt)``; the same triple always gives the same scene.

    ``attempt`` selects a sub-seed (the certifier's retries); the generator is
    ``numpy.random.default_rng([seed, attempt])``.
    """
    if not isinstance(options, SceneOptions):
        raise TypeError(f"options = {options!r}: expected a SceneOptions")
    for key, v in (("seed", seed), ("attempt", attempt)):
        if not _is_int(v) or v < 0:
            raise SceneOptionError(key, v, "must be an integer >= 0")
    rng = np.random.default_rng([int(seed), int(attempt)])
    L, W, D = options.size
    start = np.array([0.04 * L, W / 2 + rng.uniform(-0.02, 0.02) * W, rng.uniform(0.35, 0.65) * D])
    goal = np.array([0.96 * L, W / 2 + rng.uniform(-0.02, 0.02) * W, rng.uniform(0.35, 0.65) * D])
    n_waypoints, pitch_deg = options.n_waypoints, options.max_pitch_deg
    if options.kind == "climb":
        if pitch_deg is None:
            pitch_deg = float(np.round(rng.uniform(*CLIMB_PITCH_DEG), 1))
        if n_waypoints is None:
            n_waypoints = int(rng.choice(CLIMB_WAYPOINTS))
    pitch_deg = 30.0 if pitch_deg is None else float(pitch_deg)
    boxes: list[Box] = []
    spheres: list[Sphere] = []
    gates: list[_Gate] = []
    if options.kind in _GATED:
        boxes, gates = _walls(rng, options, start, goal, doors=options.kind == "maze")
    elif options.kind == "climb":
        boxes, gates = _climb(rng, options, start, goal, math.radians(pitch_deg))
    witness = _witness(start, goal, gates, options.safety_margin, n_waypoints) if gates else None
    if options.kind in ("forest", "mix"):
        s, b = _forest(rng, options, start, goal, witness, boxes=options.kind == "forest")
        spheres, boxes = s, boxes + b
    name = f"{options.kind}-{seed}" + (f"-{attempt}" if attempt else "")
    description = (
        f"Generated {options.kind} scene (seed {seed}, attempt {attempt}, difficulty "
        f"{options.difficulty:g}): {options.n_walls} walls, {len(spheres)} spheres, "
        f"{len(boxes)} boxes."
    )
    scenario = Scenario(
        name=name,
        description=description,
        lower=(0.0, 0.0, 0.0),
        upper=(L, W, D),
        start=tuple(float(v) for v in np.round(start, 3)),
        goal=tuple(float(v) for v in np.round(goal, 3)),
        n_waypoints=n_waypoints,
        safety_margin=float(options.safety_margin),
        max_turn=_toml_radians(options.max_turn_deg),
        max_pitch=_toml_radians(pitch_deg),
        spheres=tuple(spheres),
        boxes=tuple(boxes),
        source=f"<generated {name}>",
    )
    if witness is not None:
        witness[0], witness[-1] = scenario.start, scenario.goal
    return GeneratedScene(options, int(seed), int(attempt), scenario, witness)


def _toml_radians(deg: float) -> float:
    """``radians(deg)``, nudged to the value that survives the scenario's TOML round trip (the
    file holds ``degrees(rad)``, read back as ``radians`` of it)."""
    rad = math.radians(deg)
    for _ in range(4):
        back = math.radians(math.degrees(rad))
        if back == rad:
            break
        rad = back
    return rad


def _r(v) -> float:
    """Coordinates are rounded to mm so the TOML text stays short and exact."""
    return float(np.round(v, 3))


def _walls(rng, o: SceneOptions, start, goal, doors: bool):
    """Walls normal to x across the whole space, one gap (or door) each, alternating sides.

    The gap's centre lies ``off`` from the centre line ``y = W / 2``, with
    ``off >= g / 2 + margin + 0.03 W`` so that the straight start-goal line (within 0.02 W of the
    centre line) hits the wall, ``off <= min(W / 2 - g / 2 - margin,
    spacing - 0.06 L - t / 2 - margin - 3) - 0.02 W`` (the legs from the start and to the goal
    stay within 45° of the x axis) and, with several walls,
    ``off <= (spacing - 0.04 L - t - 2 margin - 10) / 2`` (the walls' x jitter is +-0.02 L) so
    that the route between two opposite gaps turns by less than about 55°.
    """
    L, W, D = o.size
    n, m, t, g = o.n_walls, o.safety_margin, o.wall_thickness, o.gap_width
    spacing = L / (n + 1)
    off_min = g / 2 + m + 0.03 * W
    off_max = min(W / 2 - g / 2 - m, spacing - 0.06 * L - t / 2 - m - 3.0) - 0.02 * W
    if n > 1:
        off_max = min(off_max, (spacing - 0.04 * L - t - 2 * m - 10.0) / 2)
    side = rng.choice([-1.0, 1.0])
    h = o.door_height
    boxes, gates = [], []
    for i in range(n):
        xc = spacing * (i + 1) + rng.uniform(-0.02, 0.02) * L
        x0, x1 = _r(xc - t / 2), _r(xc + t / 2)
        yc = W / 2 + side * rng.uniform(off_min, max(off_min, off_max))
        y0, y1 = _r(yc - g / 2), _r(yc + g / 2)
        boxes.append(Box((x0, 0.0, 0.0), (x1, y0, D)))
        boxes.append(Box((x0, y1, 0.0), (x1, W, D)))
        if doors:
            zc = D / 2 - side * rng.uniform(0.1, 0.2) * D
            zc = min(max(zc, h / 2), D - h / 2)
            z0, z1 = _r(zc - h / 2), _r(zc + h / 2)
            if z0 > 0:
                boxes.append(Box((x0, y0, 0.0), (x1, y1, z0)))
            if z1 < D:
                boxes.append(Box((x0, y0, z1), (x1, y1, D)))
        else:
            zc = float(np.interp(xc, [start[0], goal[0]], [start[2], goal[2]]))
        gates.append(_Gate(x0, x1, (y0 + y1) / 2, zc))
        side = -side
    return boxes, gates


def _climb(rng, o: SceneOptions, start, goal, max_pitch: float):
    """One wall normal to x across the whole space with a door at a depth extreme, off the line.

    Shallow or deep is drawn; the start (modified in place) is put at the other extreme
    (``[0.88, 0.94] D`` or ``[0.06, 0.12] D``).  The door, ``door_height`` high, lies
    ``[0.03, 0.06] D`` from the surface (or the seabed) and laterally as a walls gap does (the
    straight line hits the wall).  The wall stands where the straight climb from the start to the
    door's centre (``witness`` entry point) has ``tan(pitch) = e tan(max_pitch)``, ``e`` drawn in
    :data:`CLIMB_EFFORT` (above :meth:`SceneOptions.climb_effort_floor`), and the door's lateral
    offset is at most ``0.7`` of that climb's horizontal run and ``0.8`` of the room left after
    the wall (the witness turns by at most about 45°); the goal's depth (modified in place) is
    brought towards the door's until the leg from the door to the goal needs at most
    ``0.75 tan(max_pitch)``.  (:class:`SceneOptions` rejects a space too short or too wide for
    this.)
    """
    L, W, D = o.size
    m, t, g, h = o.safety_margin, o.wall_thickness, o.gap_width, o.door_height
    shallow = bool(rng.uniform() < 0.5)
    edge = rng.uniform(0.03, 0.06) * D
    z0 = edge if shallow else D - edge - h
    z1 = z0 + h
    zc = (z0 + z1) / 2
    start[2] = (rng.uniform(0.88, 0.94) if shallow else rng.uniform(0.06, 0.12)) * D
    climb = abs(start[2] - zc)
    floor = min(max(CLIMB_EFFORT[0], o.climb_effort_floor(climb, max_pitch)), CLIMB_EFFORT[1])
    run = climb / (rng.uniform(floor, CLIMB_EFFORT[1]) * math.tan(max_pitch))
    room = goal[0] - (start[0] + run + 2 * m + 6.0 + t)
    off_min = g / 2 + m + 0.03 * W
    off_max = max(off_min, min(W / 2 - g / 2 - m, 0.7 * run, 0.8 * room) - 0.02 * W)
    yc = W / 2 + rng.choice([-1.0, 1.0]) * rng.uniform(off_min, off_max)
    dy = abs(yc - start[1])
    x_entry = start[0] + math.sqrt(max(run * run - dy * dy, (0.1 * L) ** 2))
    x0 = x_entry + m + 3.0
    x1 = x0 + t
    room = goal[0] - (x1 + m + 3.0)
    reach = 0.75 * math.tan(max_pitch) * math.hypot(room, goal[1] - yc)
    goal[2] = zc + float(np.clip(goal[2] - zc, -reach, reach))
    x0, x1 = _r(x0), _r(x1)
    y0, y1 = _r(yc - g / 2), _r(yc + g / 2)
    z0, z1 = _r(z0), _r(z1)
    boxes = [Box((x0, 0.0, 0.0), (x1, y0, D)), Box((x0, y1, 0.0), (x1, W, D))]
    if z0 > 0:
        boxes.append(Box((x0, y0, 0.0), (x1, y1, z0)))
    if z1 < D:
        boxes.append(Box((x0, y0, z1), (x1, y1, D)))
    return boxes, [_Gate(x0, x1, (y0 + y1) / 2, (z0 + z1) / 2)]


def _witness(start, goal, gates: list[_Gate], m: float, n: int) -> np.ndarray | None:
    """Start, the entry and exit point of every gate (3 m beyond the inflated wall faces), goal;
    the longest legs split at their midpoints until there are exactly n + 2 points."""
    pts = [np.asarray(start, float)]
    for gt in gates:
        pts.append(np.array([gt.x0 - m - 3.0, gt.y, gt.z]))
        pts.append(np.array([gt.x1 + m + 3.0, gt.y, gt.z]))
    pts.append(np.asarray(goal, float))
    return split_longest_legs(np.array(pts), n)


def split_longest_legs(route, n: int) -> np.ndarray | None:
    """The polyline ``route`` ``(k, 3)`` with its longest legs split at their midpoints until it
    has ``n + 2`` points (the same polyline); None if it has more than ``n`` corners."""
    P = np.asarray(route, float)
    if len(P) > n + 2:
        return None
    while len(P) < n + 2:
        k = int(np.argmax(np.linalg.norm(np.diff(P, axis=0), axis=1)))
        P = np.insert(P, k + 1, (P[k] + P[k + 1]) / 2, axis=0)
    return P


def _segment_distances(points: np.ndarray, P: np.ndarray) -> np.ndarray:
    """Distance from each of ``points`` ``(k, 3)`` to the polyline ``P`` ``(N, 3)``, ``(k,)``."""
    a, b = P[:-1], P[1:]
    ab = b - a
    rel = points[:, None, :] - a[None]
    u = np.clip(np.einsum("kij,ij->ki", rel, ab) / np.einsum("ij,ij->i", ab, ab), 0.0, 1.0)
    closest = a[None] + u[..., None] * ab[None]
    return np.linalg.norm(points[:, None, :] - closest, axis=2).min(axis=1)


def _forest(rng, o: SceneOptions, start, goal, witness, boxes: bool):
    """``o.n_obstacles`` obstacles: spheres (all of them for a mix), a quarter boxes (pillars
    through the whole depth or mounds on the seabed) for a forest.

    Candidates are drawn in batches and kept when their inflated surface is at least
    ``margin + 0.03 L`` from start and goal (and ``3 m`` from the witness, if any)."""
    L, W, D = o.size
    m = o.safety_margin
    want = o.n_obstacles
    n_box = want // 4 if boxes else 0
    n_sph = want - n_box
    keep = m + 0.03 * L
    ends = np.array([start, goal])
    spheres: list[Sphere] = []
    for _ in range(50):
        if len(spheres) >= n_sph:
            break
        k = 4 * (n_sph - len(spheres)) + 4
        c = rng.uniform([0.1 * L, 0.03 * W, 0.05 * D], [0.9 * L, 0.97 * W, 0.95 * D], (k, 3))
        r = rng.uniform(0.03, 0.05 + 0.03 * o.difficulty, k) * min(L, W)
        r = np.minimum(r, 0.45 * D)
        ok = np.linalg.norm(c[:, None] - ends[None], axis=2).min(axis=1) - r - m >= keep
        if witness is not None:
            ok &= _segment_distances(c, witness) - r - m >= 3.0
        for ci, ri in zip(c[ok], r[ok], strict=True):
            if len(spheres) < n_sph:
                spheres.append(Sphere(tuple(_r(v) for v in ci), _r(ri)))
    out_boxes: list[Box] = []
    for _ in range(50):
        if len(out_boxes) >= n_box:
            break
        k = 4 * (n_box - len(out_boxes)) + 4
        foot = rng.uniform(0.06, 0.12, (k, 2)) * min(L, W)
        xy = rng.uniform([0.1 * L, 0.03 * W], np.array([0.9 * L, 0.97 * W]) - foot)
        mound = rng.uniform(size=k) < 0.5
        top = np.where(mound, rng.uniform(0.3, 0.7, k) * D, 0.0)
        lo = np.column_stack([xy, top])
        hi = np.column_stack([xy + foot, np.full(k, D)])
        ok = box_signed_distance(ends, lo - m, hi + m).min(axis=0) >= keep
        for lj, hj in zip(lo[ok], hi[ok], strict=True):
            if len(out_boxes) < n_box:
                out_boxes.append(Box(tuple(_r(v) for v in lj), tuple(_r(v) for v in hj)))
    return spheres, out_boxes
