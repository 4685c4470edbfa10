"""Headless Chromium (Debian's ``chromium``) driven by playwright: the viewer's browser tests
and its load-time benchmark (:mod:`auvopt.benchmarks.viewer`) open pages with it.

playwright comes with the ``test`` extra and never downloads a browser here: it drives
``/usr/bin/chromium`` (``.ci/run`` installs it through the system's package manager).
"""

from __future__ import annotations

import contextlib
import shutil
import tempfile
from pathlib import Path

__all__ = ["CHROMIUM", "chromium_page", "open_view"]

CHROMIUM = "/usr/bin/chromium"
FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]
GRAPH_READY = (
    "() => { const d = document.getElementById('auvopt-view'); return !!(d && d._fullLayout); }"
)


@contextlib.contextmanager
def chromium_page(width: int = 1300, height: int = 850):
    """A fresh page in a new headless Chromium with an empty profile (nothing cached: the first
    page it opens is a cold load); ``page.errors`` collects console errors and uncaught
    exceptions."""
    from playwright.sync_api import sync_playwright

    profile = tempfile.mkdtemp(prefix="auvopt-chromium-")
    try:
        with sync_playwright() as pw:
            ctx = pw.chromium.launch_persistent_context(
                profile,
                executable_path=CHROMIUM,
                args=FLAGS,
                headless=True,
                viewport={"width": width, "height": height},
            )
            try:
                page = ctx.new_page()
                page.errors = []
                page.on(
                    "console", lambda m: page.errors.append(m.text) if m.type == "error" else None
                )
                page.on("pageerror", lambda e: page.errors.append(str(e)))
                yield page
            finally:
                ctx.close()
    finally:
        shutil.rmtree(profile, ignore_errors=True)


def open_view(page, path: Path) -> float:
    """Open ``path``; return the load event's time (s since navigation start, the Navigation
    Timing ``loadEventStart``) once the plotly graph is drawn."""
    page.goto(Path(path).resolve().as_uri(), wait_until="load")
    page.wait_for_function(GRAPH_READY, timeout=60_000)
    start = page.evaluate("performance.getEntriesByType('navigation')[0].loadEventStart")
    return start / 1000.0
