"""The constrained-suite benchmark section and the convergence study, on tiny budgets."""

import json

import numpy as np
import pytest
from pymoo.optimize import minimize
from pymoo.problems import get_problem

from auvopt.algorithms import SPSO2011
from auvopt.benchmarks import constrained, convergence


def test_constrained_section_statistics_match_the_runs():
    res = constrained.run(
        problems=["g6"], planners=["pymoo-pso", "spso2011 (general)"], seeds=[1, 2, 3], n_evals=800
    )
    cell = res["problems"]["g6"]
    assert cell["optimum"] == pytest.approx(-6961.81387558)
    rows = {r["algorithm"]: r for r in cell["rows"]}
    # the same three runs by hand
    fs = []
    for s in (1, 2, 3):
        r = minimize(get_problem("g6"), SPSO2011.preset("general"), ("n_evals", 800), seed=s)
        if r.F is not None and r.CV[0] <= 0.0:
            fs.append(r.F[0])
    row = rows["spso2011 (general)"]
    assert row["feasible"] == len(fs)
    if fs:
        assert row["median_f"] == pytest.approx(np.median(fs), rel=0, abs=0)
        # against the cell's optimum itself: the gap is now ~1e-9 %, below the rounding of
        # the optimum's digits above
        optimum = cell["optimum"]
        assert row["gap_pct"] == pytest.approx(100 * (np.median(fs) - optimum) / abs(optimum))
        ref = rows["pymoo-pso"]["median_f"]
        if ref is not None:
            assert row["no_worse_than_pso"] == (row["median_f"] <= ref)
    table = constrained.format_table(res)
    assert "| spso2011 (general) |" in table and "g6 (-6961.81)" in table
    summary = res["summary"]["spso2011 (general)"]
    assert ("g6" in summary["all_feasible"]) == (len(fs) == 3)


def test_best_so_far_at_a_budget_hand_worked():
    evals, hist = np.array([40, 80, 120]), np.array([300.0, 120.0, 1.5])
    assert convergence._at(evals, hist, 39) == np.inf
    assert convergence._at(evals, hist, 40) == 300.0
    assert convergence._at(evals, hist, 100) == 120.0
    assert convergence._at(evals, hist, 120) == 1.5


def test_convergence_study_is_consistent_with_its_curves():
    res = convergence.run(
        scenarios=["space1"],
        planners=["spso2011", "improved-spso (auv)"],
        seeds=[5000, 5001, 5002],
        n_evals=800,
    )
    sc = res["scenarios"]["space1"]
    for r in sc["runs"].values():
        ev = np.array(r["evals"])
        for first, at, curve in zip(r["first_feasible"], r["best_at"], r["curves"], strict=True):
            curve = np.array(curve)
            assert np.all(np.diff(curve) <= 0)  # best so far never rises
            assert at[-1] == curve[-1]
            feasible = curve < 100.0
            assert first == (ev[np.argmax(feasible)] if feasible.any() else 801)
    (t,) = [t for t in sc["tests"] if t["baseline"] == "spso2011"]
    assert 0.0 <= t["first_feasible_p"] <= 1.0 and 0.0 <= t["F100_p"] <= 1.0
    assert "### space1" in convergence.format_tables(res)


def test_constrained_command_line_subset_and_json(tmp_path, capsys):
    out = tmp_path / "constrained.json"
    argv = ["--problems", "g6", "--planners", "spso2011 (general)", "--seeds", "1,2"]
    assert constrained.main([*argv, "--n-evals", "400", "--json", str(out)]) == 0
    assert "| spso2011 (general) |" in capsys.readouterr().out
    res = json.loads(out.read_text(encoding="utf-8"))
    assert res["seeds"] == [1, 2] and res["n_evals"] == 400 and list(res["problems"]) == ["g6"]
    with pytest.raises(SystemExit):
        constrained.main(["--planners", "nope"])
