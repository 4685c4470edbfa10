"""Without a browser the browser tests skip with a one-line reason; with
``AUVOPT_REQUIRE_BROWSER=1`` (what ``.ci/run`` exports) a missing browser is a failure.  The
absence is simulated by pointing ``AUVOPT_CHROMIUM`` at a file that does not exist."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from auvopt.benchmarks import viewer
from auvopt.benchmarks.browser import browser_missing, chromium_executable

TESTS = Path(__file__).resolve().parents[1]
MISSING = "/nonexistent/auvopt-test/chromium"


def _collect(require: str):
    env = {**os.environ, "AUVOPT_CHROMIUM": MISSING, "AUVOPT_REQUIRE_BROWSER": require}
    return subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-rs", "-p", "no:cacheprovider",
         str(TESTS / "viz" / "test_viz_browser.py"), str(TESTS / "benchmarks" / "test_bench.py"),
         "-k", "viz_browser or viewer_section", "--deselect",
         "tests/benchmarks/test_bench.py::test_bench_quick_report_structure"],
        capture_output=True, text=True, timeout=600, cwd=TESTS.parent, env=env,
    )  # fmt: skip


def test_the_browser_is_debians_unless_named(monkeypatch):
    monkeypatch.delenv("AUVOPT_CHROMIUM", raising=False)
    assert chromium_executable() == "/usr/bin/chromium"
    monkeypatch.setenv("AUVOPT_CHROMIUM", MISSING)
    assert chromium_executable() == MISSING


def test_missing_browser_skips_the_browser_tests(monkeypatch):
    monkeypatch.setenv("AUVOPT_CHROMIUM", MISSING)
    reason = browser_missing()
    assert reason is not None and MISSING in reason and "\n" not in reason
    assert viewer.run(quick=True) == {"skipped": reason}
    r = _collect("0")
    assert r.returncode == 0, r.stdout + r.stderr
    skips = [line for line in r.stdout.splitlines() if line.startswith("SKIPPED")]
    assert skips and all(MISSING in line for line in skips), r.stdout
    assert " passed" not in r.stdout and "failed" not in r.stdout


def test_required_browser_missing_is_a_failure():
    r = _collect("1")
    assert r.returncode not in (0, 5), r.stdout + r.stderr
    assert f"no Chromium executable at {MISSING}" in r.stdout
    assert "AUVOPT_REQUIRE_BROWSER=1 requires the browser" in r.stdout
    assert "export AUVOPT_REQUIRE_BROWSER=1" in (TESTS.parent / ".ci" / "run").read_text()
