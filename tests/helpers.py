"""What several test files share: the command line in a subprocess, a scenario's TOML text
built from its parts, the geographic test scene, the PNG check, the docs hooks and a polyline's
largest turn and pitch.

Importable as ``helpers`` from any test folder (``tests/`` is on ``sys.path`` through
``tests/conftest.py``, as for ``chromium``).
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import rtoml

ROOT = Path(__file__).resolve().parents[1]
"""The repository's root folder."""


def auvopt(*args, cwd=None, timeout=600) -> subprocess.CompletedProcess:
    """``python -m auvopt ARGS`` in a subprocess (figures on the Agg backend), its output
    captured as text."""
    env = {**os.environ, "MPLBACKEND": "Agg"}
    return subprocess.run(
        [sys.executable, "-m", "auvopt", *map(str, args)],
        capture_output=True, text=True, cwd=cwd, timeout=timeout, env=env,
    )  # fmt: skip


def assert_png(path: Path) -> None:
    """``path`` is a non-trivial PNG file."""
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", path
    assert len(data) > 10_000, f"{path} is suspiciously small"


def docs_hooks():
    """The mkdocs hooks module ``docs_hooks.py`` of the repository root."""
    sys.path.insert(0, str(ROOT))
    try:
        import docs_hooks
    finally:
        sys.path.remove(str(ROOT))
    return docs_hooks


def legs(P: np.ndarray):
    """Horizontal leg lengths, pitch angles (rad, unsigned) and signed turns (rad) of the
    polyline ``P``, computed here from its legs' directions (independent of auvopt)."""
    d = np.diff(P, axis=0)
    h = np.hypot(d[:, 0], d[:, 1])
    psi = np.arctan2(d[:, 1], d[:, 0])
    turn = (np.diff(psi) + np.pi) % (2 * np.pi) - np.pi
    return h, np.arctan2(np.abs(d[:, 2]), h), turn


def polyline_angles(P: np.ndarray) -> tuple[float, float]:
    """Largest heading change and largest |pitch| (degrees) of the polyline ``P`` (:func:`legs`)."""
    _, pitch, turn = legs(P)
    return math.degrees(np.abs(turn).max()), math.degrees(pitch.max())


def toml_text(doc: dict) -> str:
    """TOML text of ``doc`` in the dict's order, a ``key = value`` line a key: its plain keys,
    then each table (``[name]``) and each list of tables (``[[name]]``, one header an item)."""

    def lines(table: dict) -> str:
        return "".join(rtoml.dumps({key: value}) for key, value in table.items())

    text = lines({k: v for k, v in doc.items() if not _is_table(v)})
    for key, value in doc.items():
        if isinstance(value, dict):
            text += f"[{key}]\n" + lines(value)
        elif _is_table(value):
            text += "".join(f"[[{key}]]\n" + lines(item) for item in value)
    return text


def _is_table(value) -> bool:
    return isinstance(value, dict) or (
        isinstance(value, list) and bool(value) and all(isinstance(v, dict) for v in value)
    )


def _floats(v) -> list[float]:
    return [float(c) for c in v]


def sphere(center, radius) -> dict:
    """An ``[[obstacles]]`` sphere (centre and radius in m)."""
    return {"type": "sphere", "center": _floats(center), "radius": float(radius)}


def box(lower, upper) -> dict:
    """An ``[[obstacles]]`` box (corners in m)."""
    return {"type": "box", "lower": _floats(lower), "upper": _floats(upper)}


def scene_toml(
    upper, start, goal, waypoints, *, name="t", lower=(0, 0, 0), obstacles=(), **mission
):
    """The TOML text of a scenario in the local frame: ``[space]`` from ``lower`` to ``upper``,
    ``[mission]`` from ``start`` to ``goal`` through ``waypoints`` with the other mission keys
    given (``safety_margin=2.0``, ...), then the ``obstacles`` (:func:`sphere`, :func:`box`).
    Coordinates (m) are written as floats."""
    space = {"lower": _floats(lower), "upper": _floats(upper)}
    route = {"start": _floats(start), "goal": _floats(goal), "waypoints": waypoints}
    doc = {"name": name, "space": space, "mission": {**route, **mission}}
    return toml_text({**doc, "obstacles": list(obstacles)} if obstacles else doc)


GEO_ORIGIN = (43.0, 5.0)
"""The geographic test scene's origin (lat, lon in degrees)."""


def geo_scene(**mission) -> dict:
    """A scene of about 220 m x 240 m x 60 m around :data:`GEO_ORIGIN` in ``*_geo`` keys, a
    sphere between start and goal, with the other mission keys given: a new document for
    :func:`toml_text` at each call."""
    return {
        "frame": {"origin": list(GEO_ORIGIN)},
        "space": {"lower_geo": [42.9990, 4.9985, 0.0], "upper_geo": [43.0010, 5.0015, 60.0]},
        "mission": {"start_geo": [42.9993, 4.9990, 20.0], "goal_geo": [43.0007, 5.0010, 30.0],
                    "waypoints": 3, "safety_margin": 5.0, **mission},
        "obstacles": [{"type": "sphere", "center_geo": [43.0, 5.0, 25.0], "radius": 25.0}],
    }  # fmt: skip
