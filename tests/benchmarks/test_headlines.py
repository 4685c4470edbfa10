"""Headlines from one run: the README block is written from the same results as the
report, between its markers, and nothing else in the file changes."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from auvopt.benchmarks.headlines import END, START, headlines_markdown, write_headlines
from auvopt.benchmarks.suite import report_markdown

ROOT = Path(__file__).resolve().parents[2]
COMMITTED_RESULTS = ROOT / "docs" / "benchmarks" / "results.json"


def _results():
    row = dict(runs=8, mean_fitness=1.05, median_fitness=1.05, best_fitness=1.04,
               mean_length_m=700.0, mean_time_s=0.3, time_vs_pymoo_pso=0.5, gap_mean_pct=1.0,
               f_at_half_budget=2.0, evals_to_feasible=500.0, polished_mean_fitness=None,
               polished_feasible=None)  # fmt: skip
    rows = [
        {**row, "algorithm": "hybrid", "feasible": 8, "mean_fitness": 1.0433, "gap_mean_pct": 0.98},
        {**row, "algorithm": "improved-spso", "feasible": 7, "mean_fitness": 14.35},
        {**row, "algorithm": "de", "feasible": 8, "mean_fitness": 1.105},
    ]
    point = dict(runs=12, rate_low=0.1, rate_high=0.9, median_fitness=1.2)
    return {
        "machine": dict(
            date="2026-12-15",
            machine="m",
            processor="p",
            python="3",
            numpy="2",
            pymoo="0.6",
            casadi="3",
            auvopt="0",
        ),  # fmt: skip
        "quick": False,
        "elapsed_s": 10.0,
        "evaluate": {
            "headline": dict(
                case="space1, batch 40",
                kernel_paths_s=1_234_567.0,
                numpy_paths_s=98_765.0,
                speedup=12.5,
            ),  # fmt: skip
            "batch": [],
            "obstacles": [],
            "waypoints": [],
        },
        "simulation": dict(
            real_time_factor=34_000.0, simulated_time_s=442.0, speedup_vs_solve_ivp=2.0
        ),  # fmt: skip
        "quality": {
            "n_evals": 10_000,
            "seeds": list(range(1, 9)),
            "pop_size": 40,
            "scenarios": {"space1": {"best_known": 1.033, "rows": rows}},
        },  # fmt: skip
        "budget": {
            "scenario": "space2",
            "pop_size": 40,
            "seeds": list(range(1, 13)),
            "curves": {
                "pso": [
                    {**point, "n_evals": 2500, "feasible": 7},
                    {**point, "n_evals": 10000, "feasible": 9},
                ],
                "improved-spso": [
                    {**point, "n_evals": 2500, "feasible": 1},
                    {**point, "n_evals": 10000, "feasible": 11},
                ],
            },  # fmt: skip
        },
    }


def test_headlines_hand_worked():
    text = headlines_markdown(_results())
    assert "**1,234,567 paths/s** on space1, batch 40, **12.5×**" in text
    assert "(98,765 paths/s)" in text and "**34,000×**" in text and "**2.0×**" in text
    # most feasible first, then lowest mean: hybrid and de both 8/8, hybrid's mean is lower
    assert "space1: most feasible, then lowest mean: **hybrid** 8/8, 1.043 (+0.98%)" in text
    # a gap is only quoted when every run was feasible
    assert "improved-spso 7/8, 14.35." in text
    # the budget summary names the leader at each budget, plain PSO included
    assert "2,500: pso (7/12); 10,000: improved-spso (11/12)" in text


def test_write_headlines_replaces_only_the_block(tmp_path):
    r = _results()
    readme = tmp_path / "README.md"
    before, after = "# auvopt\n\nintro\n\n", "\n\n## More\n\ntext\n"
    readme.write_text(f"{before}{START}\nold 8.4x numbers\n{END}{after}")
    block = write_headlines(readme, r)
    text = readme.read_text()
    assert text == f"{before}{START}\n{block}\n{END}{after}"
    assert "old 8.4x" not in text
    again = write_headlines(readme, r)  # idempotent
    assert readme.read_text() == text and again == block


@pytest.mark.parametrize(
    "body", ["no markers", f"{END}\n{START}", f"{START}\n{START}\n{END}", f"{START} only"]
)
def test_write_headlines_needs_one_pair_of_markers(tmp_path, body):
    readme = tmp_path / "README.md"
    readme.write_text(body)
    with pytest.raises(ValueError, match="README.md"):
        write_headlines(readme, _results())
    assert readme.read_text() == body  # untouched
    assert [p.name for p in tmp_path.iterdir()] == ["README.md"]  # no temporary left


def test_cli_headlines_from_saved_results(tmp_path):
    saved = json.loads(COMMITTED_RESULTS.read_text(encoding="utf-8"))
    results = tmp_path / "results.json"
    results.write_text(json.dumps(saved))
    readme = tmp_path / "README.md"
    readme.write_text(f"x\n{START}\n{END}\ny\n")
    cmd = [sys.executable, "-m", "auvopt", "bench", "--headlines", str(readme)]
    r = subprocess.run([*cmd, "--from-results", str(results)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert headlines_markdown(saved) in readme.read_text()
    assert (tmp_path / "report.md").read_text(encoding="utf-8") == report_markdown(saved)
    bad = subprocess.run([*cmd, "--from-results", str(readme)], capture_output=True, text=True)
    assert bad.returncode == 2 and "README.md" in bad.stderr and "Traceback" not in bad.stderr


def test_committed_report_and_readme_are_the_code_s_rendering_of_results_json():
    """The committed report.md and the README's headline block are exactly what the code
    writes from the committed results.json (no hand-written or spliced line)."""
    saved = json.loads(COMMITTED_RESULTS.read_text(encoding="utf-8"))
    report = (ROOT / "docs" / "benchmarks" / "report.md").read_text(encoding="utf-8")
    assert report == report_markdown(saved)
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    block = readme[readme.index(START) + len(START) : readme.index(END)]
    assert block == "\n" + headlines_markdown(saved) + "\n"


def test_cli_rewrites_the_report_byte_for_byte(tmp_path):
    """``bench --from-results`` with no other option writes report.md beside the results;
    a null (a NaN when saved) is written as a dash, not a crash."""
    saved = json.loads(COMMITTED_RESULTS.read_text(encoding="utf-8"))
    assert any(r["evals_to_feasible"] is None for s in saved["quality"]["scenarios"].values()
               for r in s["rows"])  # fmt: skip
    results = tmp_path / "results.json"
    results.write_bytes(COMMITTED_RESULTS.read_bytes())
    cmd = [sys.executable, "-m", "auvopt", "bench", "--from-results", str(results)]
    r = subprocess.run(cmd, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    committed = (ROOT / "docs" / "benchmarks" / "report.md").read_bytes()
    assert (tmp_path / "report.md").read_bytes() == committed


@pytest.mark.parametrize(
    ("data", "said"),
    [([1, 2], "a JSON list"), ("drop-headline", "'headline' missing"), ({}, "no evaluate")],
)
def test_cli_from_results_not_a_results_file(tmp_path, data, said):
    if data == "drop-headline":
        data = json.loads(COMMITTED_RESULTS.read_text(encoding="utf-8"))
        del data["evaluate"]["headline"]
    bad = tmp_path / "results.json"
    bad.write_text(json.dumps(data))
    cmd = [sys.executable, "-m", "auvopt", "bench", "--from-results", str(bad)]
    r = subprocess.run(cmd, capture_output=True, text=True)
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(lines) == 1, r.stderr
    assert str(bad) in lines[0] and said in lines[0]
    assert not (tmp_path / "report.md").exists()


def test_sections_remeasure_only_what_is_named(tmp_path, monkeypatch, capsys):
    """``auvopt bench --sections K --update results.json`` re-measures K alone: every other
    section stays as saved, the report says what was re-measured, and --from-results rewrites
    that report byte for byte."""
    import json
    import shutil

    from auvopt import cli
    from auvopt.benchmarks import suite

    saved = json.loads(COMMITTED_RESULTS.read_text(encoding="utf-8"))
    calls = []

    def fake_budget(quick):
        calls.append(quick)
        return {**saved["budget"], "marker": "re-measured"}

    keys = [k for k, _, _ in suite.SECTIONS]
    fake = tuple((k, what, fake_budget if k == "budget" else None) for k, what, _ in suite.SECTIONS)
    monkeypatch.setattr(suite, "SECTIONS", fake)
    shutil.copy(COMMITTED_RESULTS, tmp_path / "results.json")
    for png in COMMITTED_RESULTS.parent.glob("*.png"):
        shutil.copy(png, tmp_path / png.name)
    args = ["bench", "--sections", "budget", "--update", str(tmp_path / "results.json")]
    assert cli.main(args) == cli.EXIT_OK
    assert calls == [False]
    new = json.loads((tmp_path / "results.json").read_text(encoding="utf-8"))
    assert new["budget"]["marker"] == "re-measured"
    for k in keys:
        if k not in ("budget",) and k in saved:
            assert new[k] == saved[k], k
    assert new["remeasured"][-1]["sections"] == ["budget"]
    report = (tmp_path / "report.md").read_text(encoding="utf-8")
    assert "Re-measured " in report and "--sections budget" in report
    again = tmp_path / "again"
    assert cli.main(["bench", "--from-results", str(tmp_path / "results.json"), "--out",
                     str(again)]) == cli.EXIT_OK  # fmt: skip
    assert (again / "report.md").read_text(encoding="utf-8") == report
    for bad in (
        ["--sections", "budget"],
        ["--sections", "nope", "--update", str(COMMITTED_RESULTS)],
    ):
        assert cli.main(["bench", *bad]) == cli.EXIT_BAD_INPUT
    capsys.readouterr()
