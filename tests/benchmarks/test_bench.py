"""`auvopt bench --quick`: the report's structure (not its timings, which vary by machine)."""

import json
import os
import subprocess
import sys

import pytest
from chromium import require_browser

from auvopt.benchmarks.best_known import BEST_KNOWN_FILE
from auvopt.benchmarks.browser import browser_missing
from auvopt.benchmarks.growth import fit_exponent
from auvopt.benchmarks.headlines import headlines_markdown


def test_fit_exponent_hand_worked():
    assert abs(fit_exponent([1, 2, 4, 8], [3, 12, 48, 192]) - 2.0) < 1e-12


@pytest.fixture(scope="module")
def quick_bench(tmp_path_factory):
    """``auvopt bench --quick`` once: its output folder."""
    tmp_path = tmp_path_factory.mktemp("bench")
    before = BEST_KNOWN_FILE.read_bytes()
    r = subprocess.run(
        [sys.executable, "-m", "auvopt", "bench", "--quick", "--out", str(tmp_path)],
        capture_output=True, text=True, timeout=600, env={**os.environ, "MPLBACKEND": "Agg"},
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert BEST_KNOWN_FILE.read_bytes() == before  # quick runs never rewrite the data
    return tmp_path


def test_bench_quick_viewer_section(request):
    """The viewer's pages opened in Chromium: their sizes, not their timings (needs the browser:
    tests/chromium.py; checked before the bench runs)."""
    require_browser()
    out = request.getfixturevalue("quick_bench")
    v = json.loads((out / "results.json").read_text())["viewer"]
    assert [row["page"] for row in v["rows"]][0] == "forest + flight"
    forest, full, gl3d = v["rows"]
    assert gl3d["mb"] < forest["mb"] <= 8.0 and full["mb"] > 4.0
    assert all(row["errors"] == [] and len(row["cold_s"]) == 1 for row in v["rows"])


def test_bench_quick_report_structure(quick_bench):
    tmp_path = quick_bench
    report = (tmp_path / "report.md").read_text()
    for heading in ("## Headline ratios", "## 1. Quality at equal budget", "## 2. Speed",
                    "## 3. Cost growth", "## 4. Feasibility against the budget", "### space1",
                    "## 6. The swarms on pymoo's constrained suite"):  # fmt: skip
        assert heading in report, heading
    assert "quick mode" in report and "×" in report
    assert "## 5. Generated scenes" in report
    assert "## 7. The default planner at its default budget" in report
    assert "## 8. The viewer's page" in report
    for png in ("quality.png", "growth.png", "growth_large.png", "budget.png"):
        data = (tmp_path / png).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000
    res = json.loads((tmp_path / "results.json").read_text())
    # the headlines (README block) are the report's own text, from the same run
    assert headlines_markdown(res) in report
    assert set(res) >= {"machine", "evaluate", "simulation", "quality", "growth", "budget"}
    assert set(res["constrained"]["problems"]) == {"g1", "g6", "g9"}
    for cell in res["constrained"]["problems"].values():
        for row in cell["rows"]:
            assert row["runs"] == 2 and 0 <= row["feasible"] <= 2
    q = res["quality"]["scenarios"]
    names = {row["algorithm"] for row in q["space1"]["rows"]}
    assert {"hybrid", "improved-spso", "spso2011", "pso", "pymoo-pso", "ga", "de", "cmaes"} <= names
    for row in q["space1"]["rows"]:
        assert row["runs"] == 2 and 0 <= row["feasible"] <= 2
        assert row["best_fitness"] <= row["median_fitness"]
        assert row["best_fitness"] <= row["mean_fitness"]
        assert row["max_evals"] <= res["quality"]["n_evals"]  # every planner within its budget
    assert {"line-polish", "improved-spso-paper"} <= names  # ablation and paper rows
    assert res["evaluate"]["headline"]["speedup"] > 0
    for key in ("obstacles", "waypoints", "swarm"):
        s = res["growth"][key]
        assert len(s["x"]) == len(s["eval_us_per_path"]) == len(s["run_s"]) >= 3
    large = res["growth"]["large"]
    assert [r["obstacles"] for r in large["rows"]] == [100, 1000]
    assert all(r["max_difference"] == 0 for r in large["rows"])  # grid == brute force
    missing = browser_missing()  # the viewer's rows: test_bench_quick_viewer_section
    assert ("skipped" in res["viewer"]) == (missing is not None)
    assert "### Large scenes: broad phase against brute force" in report
    assert res["simulation"]["real_time_factor"] > 0
    gen = res["generated"]
    assert gen["n_scenes"] == 4 and len(gen["rows"]) == len(gen["algorithms"]) >= 2
    assert all(row["runs"] == 4 and 0 <= row["feasible"] <= 4 for row in gen["rows"])
    curves = res["budget"]["curves"]
    assert set(curves) == {"improved-spso", "spso2011", "pso", "pymoo-pso", "de"}
    for points in curves.values():
        assert [p["n_evals"] for p in points] == [1000, 2000]
        for p in points:
            assert p["runs"] == 2
            assert p["rate_low"] <= p["feasible"] / p["runs"] <= p["rate_high"]
            # infeasible paths score over 100, feasible ones about 1: the median tells the majority
            if p["feasible"] == 2:
                assert p["median_fitness"] < 100
            if p["feasible"] == 0:
                assert p["median_fitness"] > 100
