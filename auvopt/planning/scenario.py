"""Scenario files: the space, the mission and the obstacles (§2).

A scenario is one TOML file.  :func:`load_scenario` accepts a path or the bare name of a
shipped scenario (``"space1"``), validates every key and returns a frozen :class:`Scenario`.
Every problem with a file raises :class:`ScenarioError` naming the file, the key and the value;
nothing is half-loaded.

Every key of the format, with its type, unit, default and rule, is in
:mod:`auvopt.planning.schema`; the checks here take their known keys and defaults from it.

Frames and units (§1): NED, ``z`` down (depth), metres; angles are radians in the code and
degrees in the file only where a key ends in ``_deg``.
"""

from __future__ import annotations

import contextlib
import functools
import gc
import itertools
import math
import re
import tomllib
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np

from auvopt.errors import InputError
from auvopt.planning.current import CurrentError, CurrentField, parse_current
from auvopt.planning.frame import GeoFrame
from auvopt.planning.geoscene import resolve_geographic
from auvopt.planning.schema import default_of, keys_of, obstacle_types, reject_unknown
from auvopt.planning.seabed import Seabed, check_seabed, parse_seabed_table
from auvopt.planning.vehicle_table import parse_vehicle_table
from auvopt.vehicle.library import VehicleSpec, planner_limits_deg

__all__ = [
    "Box",
    "Scenario",
    "ScenarioError",
    "Sphere",
    "load_scenario",
    "shipped_dir",
    "shipped_scenarios",
]

_OBSTACLE_KEYS = {kind: keys_of("obstacles[]", kind) for kind in obstacle_types()}
_OBSTACLE_NED_KEYS = {kind: keys_of("obstacles[]", kind, geo=False) for kind in obstacle_types()}
"""An obstacle's keys by type (from :mod:`auvopt.planning.schema`, which every table's unknown
keys are checked against), and the ones left after its ``*_geo`` keys are converted (the bulk
check of :func:`_fast_obstacles`)."""


FILE_KEY = "<file>"
"""The key of a :class:`ScenarioError` about the file as a whole (unreadable, not TOML)."""


def _toml_problem(text: str, exc: Exception) -> str:
    """The parser's message with the offending line quoted where it names one."""
    found = re.search(r"line (\d+)", str(exc))
    lines = text.splitlines()
    if found is None or not 1 <= int(found.group(1)) <= len(lines):
        return f"not valid TOML ({exc})"
    line = lines[int(found.group(1)) - 1].strip()
    shown = line if len(line) <= 80 else line[:77] + "..."
    return f"not valid TOML ({exc}): {shown}"


class ScenarioError(InputError):
    """A scenario file (or a scenario built in code) is invalid.

    The message names the source (file), the key and the offending value.
    """

    def __init__(self, source: str, key: str, value: object, problem: str):
        self.source, self.key, self.value, self.problem = source, key, value, problem
        if key == FILE_KEY:  # the file as a whole: no key or value to name
            super().__init__(f"{source}: {problem}")
        else:
            super().__init__(f"{source}: {key} = {value!r}: {problem}")


@dataclass(frozen=True)
class Sphere:
    """A spherical obstacle: centre (m, NED) and radius (m)."""

    center: tuple[float, float, float]
    radius: float

    def inflated(self, margin: float) -> Sphere:
        """The sphere grown by ``margin`` (m): radius + margin (§2)."""
        return Sphere(self.center, self.radius + margin)


@dataclass(frozen=True)
class Box:
    """An axis-aligned cuboid obstacle: lower and upper corners (m, NED)."""

    lower: tuple[float, float, float]
    upper: tuple[float, float, float]

    def inflated(self, margin: float) -> Box:
        """The box with every face moved outward by ``margin`` (m), sharp corners (§2)."""
        return Box(
            tuple(v - margin for v in self.lower),
            tuple(v + margin for v in self.upper),
        )


@dataclass(frozen=True)
class Scenario:
    """A validated planning scenario (§2).

    Attributes are plain floats/tuples so the object is hashable and picklable; the ``*_array``
    properties give the obstacle data as numpy arrays for vectorised kernels.
    """

    name: str
    lower: tuple[float, float, float]
    upper: tuple[float, float, float]
    start: tuple[float, float, float]
    goal: tuple[float, float, float]
    n_waypoints: int
    safety_margin: float = default_of("mission.safety_margin")
    max_turn: float = math.radians(default_of("mission.max_turn_deg"))
    """psi_max, largest heading change between consecutive segments (rad)."""
    max_pitch: float = math.radians(default_of("mission.max_pitch_deg"))
    """theta_max, largest |segment pitch angle| (rad)."""
    spheres: tuple[Sphere, ...] = ()
    boxes: tuple[Box, ...] = ()
    description: str = default_of("description")
    source: str = field(default="<scenario>", compare=False)
    toml_text: str = field(default="", compare=False, repr=False)
    """The TOML text this scenario was loaded from (or an equivalent one), see :meth:`to_toml`."""
    min_depth: float = default_of("mission.min_depth")
    """d_min (m): paths stay at least this far below the surface."""
    min_altitude: float = default_of("mission.min_altitude")
    """h_min (m): paths stay at least this far above the seabed."""
    seabed: Seabed | None = None
    """The bathymetry of ``[seabed]``; None: the seabed is the space's floor."""
    current: CurrentField | None = None
    """The ocean current of the ``[current]`` table (:mod:`auvopt.planning.current`), or None."""
    frame: GeoFrame | None = None
    """The geographic frame of ``[frame] origin`` (:mod:`auvopt.planning.frame`), or None."""
    vehicle: VehicleSpec | None = None
    """The vehicle of ``[vehicle]`` (:mod:`auvopt.planning.vehicle_table`); None: the paper's."""
    data_files: tuple[tuple[str, str], ...] = field(default=(), compare=False, repr=False)
    """The data files read, ``(key, absolute path)`` (``seabed.file``, ``current.file``): what a
    plan embeds (:mod:`auvopt.planning.datafiles`)."""

    def __post_init__(self):
        _validate(self)
        if self.current is not None:
            self.current.check_covers(self.lower, self.upper, self.source)
        if not self.toml_text:
            object.__setattr__(self, "toml_text", _to_toml(self))

    # --- array views -------------------------------------------------------------------------
    @property
    def lower_array(self) -> np.ndarray:
        return np.array(self.lower, dtype=float)

    @property
    def upper_array(self) -> np.ndarray:
        return np.array(self.upper, dtype=float)

    @property
    def start_array(self) -> np.ndarray:
        return np.array(self.start, dtype=float)

    @property
    def goal_array(self) -> np.ndarray:
        return np.array(self.goal, dtype=float)

    @functools.cached_property
    def _obstacle_arrays(self) -> tuple[np.ndarray, ...]:
        """Sphere centres and radii, box lower and upper corners (m, not inflated), built once
        from the obstacle tuples (about 0.1 s at 100,000 obstacles) and kept read-only."""
        arrays = (
            np.array([s.center for s in self.spheres], dtype=float).reshape(-1, 3),
            np.array([s.radius for s in self.spheres], dtype=float).reshape(-1),
            np.array([b.lower for b in self.boxes], dtype=float).reshape(-1, 3),
            np.array([b.upper for b in self.boxes], dtype=float).reshape(-1, 3),
        )
        for a in arrays:
            a.setflags(write=False)
        return arrays

    def __getstate__(self) -> dict:
        """Pickled without the cached obstacle arrays (rebuilt on first use)."""
        state = dict(self.__dict__)
        state.pop("_obstacle_arrays", None)
        return state

    def sphere_arrays(self, inflated: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """Centres ``(k, 3)`` and radii ``(k,)`` of the spheres (m), inflated by the margin or not
        (new arrays, the caller's to change)."""
        c, r = self._obstacle_arrays[:2]
        return c.copy(), r + (self.safety_margin if inflated else 0.0)

    def box_arrays(self, inflated: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """Lower ``(m, 3)`` and upper ``(m, 3)`` corners of the boxes (m), inflated or not (new
        arrays)."""
        m = self.safety_margin if inflated else 0.0
        lo, hi = self._obstacle_arrays[2:]
        return lo - m, hi + m

    @property
    def n_obstacles(self) -> int:
        return len(self.spheres) + len(self.boxes)

    def to_toml(self) -> str:
        """The scenario as TOML text; ``load_scenario`` of it gives back an equal scenario."""
        return self.toml_text

    @classmethod
    def from_toml(
        cls,
        text: str,
        source: str = "<string>",
        *,
        folder: str | Path | None = None,
        files: dict[str, str | Path] | None = None,
    ) -> Scenario:
        """Parse and validate scenario TOML text (``source`` names it in error messages).

        A data file's relative name is looked up in ``folder`` (default: the folder of
        ``source`` when that is a file, else the working directory, then the shipped
        ``problems/``); ``files`` (``{"seabed.file": path, ...}``) gives the file of a key
        outright, whatever name the text has (a plan's embedded copy)."""
        if not isinstance(text, str):
            raise ScenarioError(source, FILE_KEY, type(text).__name__, "must be TOML text")
        with _gc_paused(len(text) >= FAST_TOML_FROM):
            try:
                data = _parse_toml(text)
            except ValueError as exc:  # tomllib.TOMLDecodeError, rtoml.TomlParsingError
                raise ScenarioError(source, FILE_KEY, "", _toml_problem(text, exc)) from None
            data, given = _resolve_data_files(data, source, folder, files or {})
            try:
                return _from_dict(data, source, text, tuple((k, p) for k, p, _ in given))
            except (ScenarioError, CurrentError) as exc:  # name the file as the text does
                for key, path, name in given:
                    if exc.key == key and exc.value == path:
                        raise type(exc)(exc.source, key, name, exc.problem) from None
                raise


# --- loading ---------------------------------------------------------------------------------
FAST_TOML_FROM = 1 << 20
"""Texts of at least this many characters (about 10,000 obstacles) are parsed by ``rtoml``
(compiled, about 7x faster than the standard library's ``tomllib``), smaller ones by ``tomllib``."""


@contextlib.contextmanager
def _gc_paused(pause: bool):
    """Python's cyclic garbage collector off while a large file becomes tables, lists and
    obstacles: none of them forms a reference cycle, but each of the collector's full passes
    walks every object made so far, and building 100,000 obstacles set off enough of them to
    cost about 1 s of the 2.5 s load (measured).  Back to its previous state afterwards."""
    was = gc.isenabled()
    if pause:
        gc.disable()
    try:
        yield
    finally:
        if pause and was:
            gc.enable()


def _parse_toml(text: str) -> dict:
    if len(text) >= FAST_TOML_FROM:
        import rtoml

        return rtoml.loads(text)
    return tomllib.loads(text)


def shipped_dir():
    """Where the shipped ``problems/*.toml`` are: package data ``auvopt.problems`` in an
    installed wheel, the top-level ``problems/`` folder in a source tree or editable install."""
    try:
        return resources.files("auvopt.problems")
    except ModuleNotFoundError:
        return Path(__file__).resolve().parents[2] / "problems"


def shipped_scenarios() -> list[str]:
    """Names of the scenarios shipped as package data (``problems/*.toml``)."""
    return sorted(p.name[:-5] for p in shipped_dir().iterdir() if p.name.endswith(".toml"))


def load_scenario(name_or_path: str | Path) -> Scenario:
    """Load a scenario by file path or by the bare name of a shipped one (§2, §11).

    Raises :class:`ScenarioError` (a ``ValueError``) naming the file, key and value when the
    file is missing or invalid.
    """
    if isinstance(name_or_path, Scenario):
        return name_or_path
    text_name = str(name_or_path)
    path = Path(text_name)
    if not path.suffix and not path.is_file() and "/" not in text_name:
        res = shipped_dir() / f"{text_name}.toml"
        if not res.is_file():
            raise ScenarioError(
                text_name,
                "<name>",
                text_name,
                f"no such file and no shipped scenario of that name "
                f"(shipped: {', '.join(shipped_scenarios())})",
            )
        return Scenario.from_toml(  # its data files from the package, never the working dir
            res.read_text(encoding="utf-8"), source=f"{text_name}.toml", folder=shipped_dir()
        )
    if not path.is_file():
        raise ScenarioError(str(path), FILE_KEY, str(path), "no such file")
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(str(path), FILE_KEY, str(path), f"cannot be read ({exc})") from None
    return Scenario.from_toml(text, source=str(path), folder=path.resolve().parent)


def _resolve_data_files(data: dict, source: str, folder, files: dict) -> tuple[dict, tuple]:
    """``data`` with every data file's name (``seabed.file``, ``current.file``) made the
    absolute path of the file it means (see :meth:`Scenario.from_toml`), and the
    ``(key, path, name as given)`` triples; a name found nowhere is left as it is (its table's
    parser then says "no such file")."""
    if folder is not None:
        dirs = (Path(folder),)
    elif not source.startswith("<") and Path(source).is_file():
        dirs = (Path(source).resolve().parent,)
    else:
        dirs = (Path.cwd(), shipped_dir())
    found = []
    for key in ("seabed.file", "current.file"):
        table = data.get(key.split(".")[0])
        if not isinstance(table, dict) or not isinstance(table.get("file"), str):
            continue
        name = table["file"]
        if key in files:
            path = Path(files[key])
        elif Path(name).is_absolute():
            path = Path(name)
        else:
            path = next((Path(d) / name for d in dirs if (Path(d) / name).is_file()), None)
        if path is None or not path.is_file():
            continue
        path = path.resolve()
        data = {**data, key.split(".")[0]: {**table, "file": str(path)}}
        found.append((key, str(path), name))
    return data, tuple(found)


def _from_dict(data: dict, source: str, text: str, data_files: tuple = ()) -> Scenario:
    def error(key, value, problem):
        return ScenarioError(source, key, value, problem)

    reject_unknown(data, "", error)
    data, frame = resolve_geographic(data, error)
    vehicle = parse_vehicle_table(data.get("vehicle"), error)
    turn_deg, pitch_deg = planner_limits_deg(vehicle)
    space = _table(data, "space", source, required=True)
    reject_unknown(space, "space", error)
    mission = _table(data, "mission", source, required=True)
    reject_unknown(mission, "mission", error)

    name = data.get("name", Path(source).stem)
    if not isinstance(name, str) or not name:
        raise ScenarioError(source, "name", name, "must be a non-empty string")
    description = data.get("description", default_of("description"))
    if not isinstance(description, str):
        raise ScenarioError(source, "description", description, "must be a string")

    obstacles = data.get("obstacles", [])
    if not isinstance(obstacles, list):
        raise ScenarioError(source, "obstacles", obstacles, "must be an array of tables")
    fast = _fast_obstacles(obstacles)
    spheres, boxes = fast if fast is not None else ([], [])
    for i, ob in enumerate(obstacles if fast is None else ()):
        key = f"obstacles[{i}]"
        if not isinstance(ob, dict):
            raise ScenarioError(source, key, ob, "must be a table")
        kind = ob.get("type")
        if kind not in _OBSTACLE_KEYS:
            raise ScenarioError(
                source,
                f"{key}.type",
                kind,
                f"unknown obstacle type (known: {', '.join(sorted(_OBSTACLE_KEYS))})",
            )
        reject_unknown(ob, "obstacles[]", error, f"{key}.", kind)
        if kind == "sphere":
            spheres.append(
                Sphere(
                    _vec3(ob, "center", source, key),
                    _number(ob, "radius", source, key, required=True),
                )
            )
        else:
            boxes.append(Box(_vec3(ob, "lower", source, key), _vec3(ob, "upper", source, key)))

    waypoints = mission.get("waypoints")
    if waypoints is None:
        raise ScenarioError(source, "mission.waypoints", None, "missing (required)")
    if isinstance(waypoints, bool) or not isinstance(waypoints, int):
        raise ScenarioError(source, "mission.waypoints", waypoints, "must be an integer")

    current = parse_current(data.get("current"), source)  # its file: _resolve_data_files
    if current is not None and current.kind == "grid":
        text = ""  # regenerated with the file's absolute path, so the text stands alone
    return Scenario(
        current=current,
        name=name,
        description=description,
        lower=_vec3(space, "lower", source, "space"),
        upper=_vec3(space, "upper", source, "space"),
        start=_vec3(mission, "start", source, "mission"),
        goal=_vec3(mission, "goal", source, "mission"),
        n_waypoints=waypoints,
        safety_margin=_number(mission, "safety_margin", source, "mission"),
        max_turn=math.radians(
            _number(mission, "max_turn_deg", source, "mission", default=turn_deg)
        ),
        max_pitch=math.radians(
            _number(mission, "max_pitch_deg", source, "mission", default=pitch_deg)
        ),
        spheres=tuple(spheres),
        boxes=tuple(boxes),
        source=source,
        toml_text=text,
        min_depth=_number(mission, "min_depth", source, "mission"),
        min_altitude=_number(mission, "min_altitude", source, "mission"),
        seabed=_seabed(data, source, frame),
        frame=frame,
        vehicle=vehicle,
        data_files=data_files,
    )


def _seabed(data: dict, source: str, frame: GeoFrame | None = None) -> Seabed | None:
    if "seabed" not in data:
        return None
    return parse_seabed_table(  # its file made absolute by _resolve_data_files
        data["seabed"],
        lambda key, value, problem: ScenarioError(source, key, value, problem),
        (),
        None if frame is None else frame.origin,
    )


def _fast_obstacles(obstacles: list) -> tuple[list, list] | None:
    """The obstacles when every one is well-formed, checked in bulk (numpy); else None, and the
    one-by-one loop of :func:`_from_dict` names the first bad key and value."""
    if not all(type(ob) is dict for ob in obstacles):
        return None
    sph = [ob for ob in obstacles if ob.get("type") == "sphere"]
    box = [ob for ob in obstacles if ob.get("type") == "box"]
    if len(sph) + len(box) != len(obstacles):
        return None
    if any(ob.keys() != _OBSTACLE_NED_KEYS["sphere"] for ob in sph) or any(
        ob.keys() != _OBSTACLE_NED_KEYS["box"] for ob in box
    ):
        return None
    centres = [ob["center"] for ob in sph]
    radii = [ob["radius"] for ob in sph]
    lows, highs = [ob["lower"] for ob in box], [ob["upper"] for ob in box]
    vectors = centres + lows + highs
    if not all(type(v) is list and len(v) == 3 for v in vectors):
        return None
    if not set(map(type, itertools.chain(radii, *vectors))) <= {int, float}:
        return None
    C, R = np.array(centres, dtype=float).reshape(-1, 3), np.array(radii, dtype=float)
    L, H = np.array(lows, dtype=float).reshape(-1, 3), np.array(highs, dtype=float).reshape(-1, 3)
    if not all(np.isfinite(a).all() for a in (C, R, L, H)):
        return None
    spheres = list(map(Sphere, map(tuple, C.tolist()), R.tolist()))
    boxes = list(map(Box, map(tuple, L.tolist()), map(tuple, H.tolist())))
    return spheres, boxes


def _table(data: dict, key: str, source: str, required: bool) -> dict:
    if key not in data:
        raise ScenarioError(source, key, None, "missing table (required)")
    value = data[key]
    if not isinstance(value, dict):
        raise ScenarioError(source, key, value, "must be a table")
    return value


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _number(table, key, source, prefix, required=False, default=None) -> float:
    full = f"{prefix}.{key}"
    if key not in table:
        if required:
            raise ScenarioError(source, full, None, "missing (required)")
        return float(default_of(full) if default is None else default)
    v = table[key]
    if not _is_number(v):
        raise ScenarioError(source, full, v, "must be a number")
    if not math.isfinite(v):
        raise ScenarioError(source, full, v, "must be finite")
    return float(v)


def _vec3(table, key, source, prefix) -> tuple[float, float, float]:
    full = f"{prefix}.{key}"
    if key not in table:
        raise ScenarioError(source, full, None, "missing (required)")
    v = table[key]
    if not isinstance(v, list) or len(v) != 3 or not all(_is_number(a) for a in v):
        raise ScenarioError(source, full, v, "must be an array of three numbers [x, y, z]")
    if not all(math.isfinite(a) for a in v):
        raise ScenarioError(source, full, v, "every number must be finite")
    return (float(v[0]), float(v[1]), float(v[2]))


# --- validation (also for scenarios built in code) -------------------------------------------
def _finite3(s: Scenario, key: str, v) -> None:
    if len(v) != 3 or not all(_is_number(a) and math.isfinite(a) for a in v):
        raise ScenarioError(s.source, key, v, "must be three finite numbers")


def _validate(s: Scenario) -> None:
    src = s.source
    for key in ("lower", "upper"):
        _finite3(s, f"space.{key}", getattr(s, key))
    for key in ("start", "goal"):
        _finite3(s, f"mission.{key}", getattr(s, key))
    for ax, (lo, hi) in enumerate(zip(s.lower, s.upper, strict=True)):
        if not lo < hi:
            raise ScenarioError(
                src, "space.upper", list(s.upper), f"must exceed space.lower on axis {'xyz'[ax]}"
            )
    if isinstance(s.n_waypoints, bool) or not isinstance(s.n_waypoints, int) or s.n_waypoints < 1:
        raise ScenarioError(src, "mission.waypoints", s.n_waypoints, "must be an integer >= 1")
    if not (math.isfinite(s.safety_margin) and s.safety_margin >= 0):
        raise ScenarioError(src, "mission.safety_margin", s.safety_margin, "must be >= 0")
    for key, v in (("max_turn_deg", s.max_turn), ("max_pitch_deg", s.max_pitch)):
        if not (math.isfinite(v) and 0 < v <= math.pi + 1e-12):
            raise ScenarioError(src, f"mission.{key}", math.degrees(v), "must be in (0, 180]")
    _validate_obstacles(s)
    check_seabed(s, lambda key, value, problem: ScenarioError(src, key, value, problem))
    for key, kind in (("frame", GeoFrame), ("vehicle", VehicleSpec)):
        if getattr(s, key) is not None and not isinstance(getattr(s, key), kind):
            raise ScenarioError(src, key, getattr(s, key), f"must be a {kind.__name__} or None")
    if s.start == s.goal:
        raise ScenarioError(src, "mission.goal", list(s.goal), "must differ from mission.start")
    for key, p in (("mission.start", s.start), ("mission.goal", s.goal)):
        if not all(lo <= v <= hi for v, lo, hi in zip(p, s.lower, s.upper, strict=True)):
            raise ScenarioError(src, key, list(p), "must lie inside the space")
        hit = _inside_obstacle(s, np.array(p))
        if hit is not None:
            raise ScenarioError(src, key, list(p), f"lies inside inflated obstacle {hit}")


def _validate_obstacles(s: Scenario) -> None:
    """Every obstacle at once (numpy); the first bad one is then named by the scalar checks."""
    src = s.source
    try:
        c, r, lo, hi = s._obstacle_arrays
        typed = all(_is_number(sp.radius) for sp in s.spheres)
        ok = typed and np.isfinite(c).all() and np.isfinite(r).all() and (r > 0).all()
        ok = ok and np.isfinite(lo).all() and np.isfinite(hi).all() and (lo < hi).all()
    except (TypeError, ValueError):  # ragged or non-numeric: find it below
        ok = False
    if ok:
        return
    for i, sp in enumerate(s.spheres):
        _finite3(s, f"sphere {i}: center", sp.center)
        if not (_is_number(sp.radius) and math.isfinite(sp.radius) and sp.radius > 0):
            raise ScenarioError(src, f"sphere {i} radius", sp.radius, "must be > 0")
    for i, b in enumerate(s.boxes):
        _finite3(s, f"box {i}: lower", b.lower)
        _finite3(s, f"box {i}: upper", b.upper)
        if not all(lo < hi for lo, hi in zip(b.lower, b.upper, strict=True)):
            raise ScenarioError(
                src, f"box {i} upper", list(b.upper), f"must exceed lower {list(b.lower)} per axis"
            )


def _inside_obstacle(s: Scenario, p: np.ndarray) -> str | None:
    c, r = s.sphere_arrays(inflated=True)
    hit = np.flatnonzero(np.linalg.norm(p - c, axis=1) < r)
    if hit.size:
        return f"sphere {hit[0]}"
    lo, hi = s.box_arrays(inflated=True)
    hit = np.flatnonzero(np.all(p > lo, axis=1) & np.all(p < hi, axis=1))
    if hit.size:
        return f"box {hit[0]}"
    return None


def _fmt(v) -> str:
    return "[" + ", ".join(repr(float(a)) for a in v) + "]"


def _to_toml(s: Scenario) -> str:
    lines = [
        f"name = {_toml_str(s.name)}",
        f"description = {_toml_str(s.description)}",
        "[space]",
        f"lower = {_fmt(s.lower)}",
        f"upper = {_fmt(s.upper)}",
        "[mission]",
        f"start = {_fmt(s.start)}",
        f"goal = {_fmt(s.goal)}",
        f"waypoints = {s.n_waypoints}",
        f"safety_margin = {float(s.safety_margin)!r}",
        f"max_turn_deg = {_degrees_repr(s.max_turn)}",
        f"max_pitch_deg = {_degrees_repr(s.max_pitch)}",
    ]
    lines += [f"{k} = {getattr(s, k)!r}" for k in ("min_depth", "min_altitude") if getattr(s, k)]
    for sp in s.spheres:
        lines += ["[[obstacles]]", 'type = "sphere"', f"center = {_fmt(sp.center)}"]
        lines.append(f"radius = {float(sp.radius)!r}")
    for b in s.boxes:
        lines += ["[[obstacles]]", 'type = "box"', f"lower = {_fmt(b.lower)}"]
        lines.append(f"upper = {_fmt(b.upper)}")
    if s.seabed is not None:
        lines += s.seabed.to_toml_lines()
    if s.current is not None:
        lines += ["[current]" if s.current.kind != "layers" else "", s.current.toml]
    lines += [] if s.frame is None else s.frame.toml_lines()
    lines += [] if s.vehicle is None else s.vehicle.toml_lines()
    return "\n".join(lines) + "\n"


def _degrees_repr(rad: float) -> str:
    """The shortest decimal number of degrees that reads back as exactly ``rad`` (radians):
    ``60.0``, not ``59.99999999999999`` (the radians of 60 degrees, converted back)."""
    deg = math.degrees(rad)
    for digits in range(1, 18):
        text = repr(float(f"{deg:.{digits}g}"))
        if math.radians(float(text)) == rad:
            return text
    return repr(deg)


def _toml_str(text: str) -> str:
    escaped = text.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n")
    return f'"{escaped}"'
