"""The browser tests' headless Chromium (:mod:`auvopt.benchmarks.browser`), and the viewer's
load-time measurement on given pages: ``python tests/chromium.py VIEW.html ...`` (each page in
a new browser: a cold load, then two warm ones)."""

from __future__ import annotations

import sys

from auvopt.benchmarks.browser import chromium_page, open_view
from auvopt.benchmarks.viewer import load_times

__all__ = ["chromium_page", "open_view"]

if __name__ == "__main__":
    for name in sys.argv[1:]:
        r = load_times(name, rounds=1)
        print(
            f"{name}: {r['mb']:.2f} MB, load event cold {r['cold_s'][0]:.2f} s, warm "
            + ", ".join(f"{t:.2f}" for t in r["warm_s"])
            + f" s, errors {r['errors']}"
        )
