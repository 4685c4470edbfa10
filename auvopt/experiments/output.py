"""Atomic output: every file of a command appears complete, or not at all.

Files are written into a hidden staging folder beside their destination and moved into place
(``os.replace``, atomic on one file system) only when the whole command succeeded; on an error or
Ctrl-C the staging folder is removed and no destination file is touched.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import tempfile
from pathlib import Path

import numpy as np

__all__ = ["AtomicOutput", "json_safe"]


def json_safe(value):
    """``value`` with numpy scalars/arrays as Python values and NaN/inf as None (JSON null)."""
    if isinstance(value, dict):
        return {str(k): json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(v) for v in value]
    if isinstance(value, np.ndarray):
        return json_safe(value.tolist())
    if isinstance(value, np.generic):
        return json_safe(value.item())
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, (bool, int, str)) or value is None:
        return value
    return repr(value)


class AtomicOutput:
    """``with AtomicOutput() as out: out.path("dir/fig.png")`` -> a staging path to write to."""

    def __init__(self):
        self._staged: list[tuple[Path, Path]] = []
        self._dirs: dict[Path, Path] = {}

    def path(self, destination: str | Path) -> Path:
        """Where to write the file that will become ``destination``."""
        dest = Path(destination).resolve()
        parent = dest.parent
        if parent not in self._dirs:
            parent.mkdir(parents=True, exist_ok=True)
            self._dirs[parent] = Path(tempfile.mkdtemp(prefix=".auvopt-", dir=parent))
        staged = self._dirs[parent] / dest.name
        self._staged.append((staged, dest))
        return staged

    def write_text(self, destination: str | Path, text: str) -> Path:
        self.path(destination).write_text(text, encoding="utf-8")
        return Path(destination)

    def write_json(self, destination: str | Path, data) -> Path:
        return self.write_text(
            destination, json.dumps(json_safe(data), indent=2, allow_nan=False) + "\n"
        )

    def save_figure(self, destination: str | Path, fig, dpi: int = 130) -> Path:
        """Render a matplotlib ``Figure`` to PNG (Agg, no GUI backend involved)."""
        fig.savefig(self.path(destination), dpi=dpi)
        return Path(destination)

    def __enter__(self) -> AtomicOutput:
        return self

    def __exit__(self, exc_type, exc, tb) -> bool:
        try:
            if exc_type is None:
                for staged, dest in self._staged:
                    if not staged.exists():
                        raise FileNotFoundError(f"{dest}: was announced but never written")
                for staged, dest in self._staged:
                    os.replace(staged, dest)
        finally:
            for d in self._dirs.values():
                shutil.rmtree(d, ignore_errors=True)
        return False

    @property
    def destinations(self) -> list[Path]:
        return [d for _, d in self._staged]
