"""Headless Chromium (Debian's ``chromium``) driven by playwright, for the viewer's tests and
the load-time measurement (``python tests/chromium.py VIEW.html ...``)."""

from __future__ import annotations

import contextlib
import shutil
import sys
import tempfile
import time
from pathlib import Path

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
    "() => { const d = document.getElementById('auvopt-view'); return d && d._fullLayout; }"
)


@contextlib.contextmanager
def chromium_page(width: int = 1300, height: int = 850):
    """A fresh page in a new headless Chromium with an empty profile; ``page.errors`` collects
    console errors and uncaught exceptions."""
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
    page.wait_for_function(GRAPH_READY, timeout=30_000)
    start = page.evaluate("performance.getEntriesByType('navigation')[0].loadEventStart")
    return start / 1000.0


if __name__ == "__main__":  # the load-time measurement of the report
    with chromium_page() as page:
        for name in sys.argv[1:]:
            times = []
            for _ in range(3):
                t0 = time.perf_counter()
                times.append(open_view(page, Path(name)))
                wall = time.perf_counter() - t0
            size = Path(name).stat().st_size / 1e6
            print(
                f"{name}: {size:.2f} MB, load event at "
                + ", ".join(f"{t:.2f}" for t in times)
                + f" s (3 loads), last wall {wall:.2f} s, errors {page.errors}"
            )
