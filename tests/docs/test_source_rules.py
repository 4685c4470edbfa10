"""Rules of the source tree that a reviewer would otherwise grep for: no measured timing in a
docstring outside ``auvopt/benchmarks`` (timings belong in the generated reports under
``docs/``), and no private name imported across modules (library or tests)."""

import ast
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

TIMING = re.compile(
    r"\d+(\.\d+)?\s?(ms|µs|us|s)\b[^.\n]{0,30}\b(wall|CPU|per call)\b"  # "0.7 s wall"
    r"|\b\d+(\.\d+)?\s?x (faster|slower)\b"  # "2.5x faster"
    r"|\btakes? (about )?\d+(\.\d+)?\s?(ms|µs|us|s|min)\b"  # "takes 3 s"
    r"|\bin \d+(\.\d+)?\s?(ms|µs|us)\b",  # "in 40 ms"
    re.IGNORECASE,
)


def _docstrings(path: Path):
    tree = ast.parse(path.read_text("utf-8"))
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
            doc = ast.get_docstring(node)
            if doc:
                yield getattr(node, "lineno", 1), doc


def _sources(*folders):
    for folder in folders:
        yield from sorted((ROOT / folder).rglob("*.py"))


def test_the_timing_pattern_catches_measured_timings():
    for text in ("the grid build takes 3.2 s", "0.7 s wall on two cores", "a 2.5x faster walk",
                 "solved in 40 ms"):  # fmt: skip
        assert TIMING.search(text), text
    for text in ("time step 0.05 s", "a timeout (s)", "faster than the vehicle", "1 s decimation"):
        assert not TIMING.search(text), text


def test_no_measured_timing_in_a_docstring_outside_the_benchmarks():
    found = [
        f"{path.relative_to(ROOT)}:{line}: {m.group(0)!r}"
        for path in _sources("auvopt")
        if "benchmarks" not in path.relative_to(ROOT).parts
        for line, doc in _docstrings(path)
        for m in TIMING.finditer(doc)
    ]
    assert not found, "\n".join(found)


def test_no_private_name_imported_across_modules():
    found = []
    for path in _sources("auvopt", "tests"):
        for node in ast.walk(ast.parse(path.read_text("utf-8"))):
            if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("auvopt"):
                found += [
                    f"{path.relative_to(ROOT)}:{node.lineno}: {node.module}.{a.name}"
                    for a in node.names
                    if a.name.startswith("_") and not a.name.startswith("__")
                ]
    assert not found, "\n".join(found)
