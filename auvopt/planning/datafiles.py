"""The data files of a scenario, carried by the plans made on it.

A scenario may read data files: a bathymetry (``seabed.file``) and a current field
(``current.file``).  Where a relative name is looked for (:func:`search_dirs`): a shipped scene's
in the package's ``problems/`` folder only (never the working directory); a scenario file's next
to that file; a scenario given as text (``Scenario.from_toml``) with no folder in the working
directory, then ``problems/``.  The loaded :class:`~auvopt.planning.scenario.Scenario` records
the files it read (``data_files``: key and absolute path).

A plan JSON (``auvopt plan``) carries them under ``data_files`` (:func:`embed_data_files`), so
``auvopt track`` and ``auvopt robust`` rebuild the same scenario in any folder on any machine:

- a file of at most :data:`EMBED_MAX_BYTES` is embedded: ``{"name", "sha256", "bytes",
  "base64"}``;
- a larger one is pinned: ``{"name", "sha256", "bytes", "path"}``, ``path`` relative to the
  plan's folder (move the plan and the file together).

Reading a plan (:func:`scenario_from_document`) checks every file's SHA-256: a file that
changed since the plan was made is an :class:`~auvopt.errors.InputError`, not a different
scenario.  Embedded files are written once to a content-addressed folder in the temporary
directory (``auvopt-data/<sha256>/<name>``) for the NetCDF readers.
"""

from __future__ import annotations

import base64
import binascii
import hashlib
import json
import os
import re
import tempfile
from pathlib import Path

from auvopt.errors import InputError

__all__ = [
    "DATA_KEYS",
    "EMBED_MAX_BYTES",
    "DataFileError",
    "embed_data_files",
    "materialize_data_files",
    "plan_document",
    "scenario_from_document",
]

DATA_KEYS = ("seabed.file", "current.file")
"""The scenario keys that name a data file."""

EMBED_MAX_BYTES = 5_000_000
"""Data files up to this size (bytes) are embedded in a plan JSON; larger ones are pinned by
their SHA-256 and a path relative to the plan."""

_SHA256 = re.compile(r"[0-9a-f]{64}")


class DataFileError(InputError):
    """A plan's ``data_files`` entry that is malformed, missing or not the file it pins."""


def file_sha256(path: str | Path) -> str:
    """The SHA-256 of a file's bytes (hex)."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def embed_data_files(
    scenario, plan_dir: str | Path | None = None, max_bytes: int = EMBED_MAX_BYTES
) -> dict:
    """The ``data_files`` entry of a plan made on ``scenario`` (module docstring); a large
    file's ``path`` is relative to ``plan_dir`` (absolute when None)."""
    out = {}
    for key, path in scenario.data_files:
        p = Path(path)
        size = p.stat().st_size
        entry = {"name": p.name, "bytes": size}
        if size <= max_bytes:
            data = p.read_bytes()
            entry["sha256"] = hashlib.sha256(data).hexdigest()
            entry["base64"] = base64.b64encode(data).decode("ascii")
        else:
            entry["sha256"] = file_sha256(p)
            entry["path"] = (
                str(p) if plan_dir is None else os.path.relpath(p, Path(plan_dir).resolve())
            )
        out[key] = entry
    return out


def _cache_dir() -> Path:
    return Path(tempfile.gettempdir()) / "auvopt-data"


def _write_once(data: bytes, sha: str, name: str) -> Path:
    """``data`` as the file ``auvopt-data/<sha>/<name>`` (written atomically, reused)."""
    target = _cache_dir() / sha / name
    if target.is_file() and file_sha256(target) == sha:
        return target
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return target


def materialize_data_files(entries, source: str, plan_dir: str | Path) -> dict[str, Path]:
    """The local file of every ``data_files`` entry (``{key: path}``), each checked against its
    SHA-256; :class:`DataFileError` naming ``source``, the key and the value otherwise."""
    if entries is None:
        return {}
    if not isinstance(entries, dict):
        raise DataFileError(f"{source}: data_files = {str(entries)[:60]}: must be an object")
    files = {}
    for key, e in entries.items():
        where = f"{source}: data_files.{key}"
        if key not in DATA_KEYS:
            raise DataFileError(f"{where}: unknown key (known: {', '.join(DATA_KEYS)})")
        if not isinstance(e, dict):
            raise DataFileError(f"{where} = {str(e)[:60]}: must be an object")
        name, sha = e.get("name"), e.get("sha256")
        if not isinstance(name, str) or not name or Path(name).name != name:
            raise DataFileError(f"{where}.name = {name!r}: must be a plain file name")
        if not isinstance(sha, str) or not _SHA256.fullmatch(sha):
            raise DataFileError(f"{where}.sha256 = {sha!r}: must be 64 lowercase hex digits")
        if ("base64" in e) == ("path" in e):
            raise DataFileError(f"{where}: needs exactly one of 'base64' and 'path'")
        if "base64" in e:
            try:
                data = base64.b64decode(e["base64"], validate=True)
            except (TypeError, ValueError, binascii.Error):
                raise DataFileError(f"{where}.base64: not base64 text") from None
            got = hashlib.sha256(data).hexdigest()
            if got != sha:
                raise DataFileError(
                    f"{where}.base64: SHA-256 {got} differs from sha256 = {sha} (damaged plan)"
                )
            files[key] = _write_once(data, sha, name)
            continue
        rel = e["path"]
        if not isinstance(rel, str) or not rel:
            raise DataFileError(f"{where}.path = {rel!r}: must be a non-empty string")
        path = Path(rel) if Path(rel).is_absolute() else Path(plan_dir) / rel
        if not path.is_file():
            raise DataFileError(
                f"{where}.path = {rel!r}: no such file ({path}); keep the data file at this "
                "path relative to the plan"
            )
        got = file_sha256(path)
        if got != sha:
            raise DataFileError(
                f"{where}.path = {rel!r}: the file's SHA-256 {got} differs from sha256 = {sha}: "
                "it changed since the plan was made"
            )
        files[key] = path
    return files


def scenario_from_document(data: dict, path: str | Path):
    """The scenario of a JSON document auvopt wrote (a plan, a comparison's ``runs.json``):
    its ``scenario_toml`` with the ``data_files`` it carries (module docstring)."""
    from auvopt.planning.scenario import Scenario

    path = Path(path)
    text = data.get("scenario_toml")
    if not isinstance(text, str):
        shown = json.dumps(text)[:60]  # as the JSON file spells it
        raise InputError(f"{path}: scenario_toml = {shown}: must be a string of TOML text")
    files = materialize_data_files(data.get("data_files"), str(path), path.resolve().parent)
    return Scenario.from_toml(text, source=f"{path}:scenario_toml", files=files)


def plan_document(data: dict, path: str | Path, error=InputError):
    """``(scenario, waypoints)`` of a plan JSON document ``data`` read from ``path``: its
    ``scenario_toml`` with the data files it carries and its ``(n, 3)`` waypoints (m), checked:
    ``error`` (an :class:`~auvopt.errors.InputError` subclass) names the file and the key."""
    import numpy as np

    for key in ("scenario_toml", "waypoints"):
        if key not in data:
            raise error(f"{path}: key {key!r} missing (not a plan written by 'auvopt plan')")
    try:
        W = np.asarray(data["waypoints"], dtype=float)
    except (TypeError, ValueError):
        raise error(f"{path}: waypoints = {str(data['waypoints'])[:60]}: not numbers") from None
    if W.ndim != 2 or W.shape[1] != 3 or W.shape[0] < 2 or not np.isfinite(W).all():
        raise error(f"{path}: waypoints: expected a list of >= 2 finite [x, y, z] points")
    try:
        return scenario_from_document(data, path), W
    except error:
        raise
    except InputError as e:
        raise error(str(e)) from None
