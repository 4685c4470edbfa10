"""Runner, tables and atomic output (§10–11)."""

import json
import math
from types import SimpleNamespace

import numpy as np
import pytest

from auvopt.experiments.output import AtomicOutput, json_safe
from auvopt.experiments.plan_figures import step_interp
from auvopt.experiments.registry import UnknownAlgorithmError, algorithm_keywords, make_algorithm
from auvopt.experiments.runner import Budget, compare, plan
from auvopt.experiments.tables import markdown_table, summary_rows, to_csv


def run(F, L, feasible, t=1.0, evals=(100, 200), best=None):
    best = [F, F] if best is None else best
    return SimpleNamespace(
        fitness=F,
        length=L,
        feasible=feasible,
        time_s=t,
        history=np.array(best),
        history_evals=np.array(evals),
        history_time_s=np.array([0.5 * t, t]),
    )


def test_summary_rows_hand_worked():
    runs = {
        "improved-spso": [run(1.0, 500, True), run(1.1, 520, True), run(1.2, 540, True)],
        "de": [
            run(2.0, 600, True, best=[1.04, 1.0]),
            run(3.0, 700, True),
            run(150.0, 900, False, evals=(100, 300)),
        ],
        "pso": [run(1.05, 510, True), run(1.15, 530, True), run(1.25, 550, True)],
    }
    rows = {r["algorithm"]: r for r in summary_rows(runs, best_known=1.0)}
    de = rows["de"]
    assert de["feasible_runs"] == 2 and de["feasible_rate"] == pytest.approx(2 / 3)
    assert de["shortest_length_m"] == 600 and de["mean_length_m"] == 650  # feasible runs only
    assert de["mean_fitness"] == pytest.approx(155 / 3) and de["median_fitness"] == 3.0
    assert de["median_fitness_feasible"] == 2.5
    assert de["mean_evals"] == pytest.approx(700 / 3) and de["max_evals"] == 300
    # targets 1.05 and 1.01: the first de run reaches 1.05 at 100 evals, 1.01 at 200
    assert de["reached_5pct"] == 1 and de["median_evals_to_5pct"] == 100
    assert de["reached_1pct"] == 1 and de["median_evals_to_1pct"] == 200
    assert de["median_time_to_1pct_s"] == 1.0
    ref = rows["improved-spso"]
    assert ref["reached_1pct"] == 1 and ref["median_evals_to_1pct"] == 100
    # Fisher 2/3 vs 3/3: P(table) = C(5,2) C(1,1) / C(6,3) = 10/20; two-sided p = 1
    assert de["p_feasibility"] == pytest.approx(1.0)
    # feasible runs 2, 3 vs 1, 1.1, 1.2, all worse: exact p = 2 / C(5, 2) = 0.2, A12 = 0
    assert de["p_feasible_fitness"] == pytest.approx(0.2) and de["a12_feasible"] == 0.0
    # all runs, infeasible last: 3 vs 3 separated: p = 0.1; Holm over 2 comparisons
    assert de["p_all_ranked"] == pytest.approx(0.1) and de["a12_all"] == 0.0
    pso = rows["pso"]
    # pso interleaves: 1.05 > 1.0; 1.15 > 1.0, 1.1; 1.25 > all: A12 = P(pso < ref) = 3/9
    assert pso["a12_feasible"] == pytest.approx(3 / 9)
    p_de, p_pso = de["p_all_ranked"], pso["p_all_ranked"]
    lo, hi = sorted([p_de, p_pso])
    assert min(rows[n]["p_all_ranked_holm"] for n in ("de", "pso")) == pytest.approx(2 * lo)
    assert max(rows[n]["p_all_ranked_holm"] for n in ("de", "pso")) == pytest.approx(
        max(2 * lo, hi)
    )
    assert de["significant"] is False
    assert math.isnan(ref["p_all_ranked"]) and ref["significant"] is None
    md = markdown_table(list(rows.values()), "t")
    assert "| de | 2/3 (0.21–0.94) | 600 | 650 | 2.5 (n=2) |" in md
    assert "Holm-adjusted over the 2 other rows" in md
    csv = to_csv(list(rows.values())).splitlines()
    assert csv[0].split(",")[:3] == ["algorithm", "runs", "feasible_runs"] and len(csv) == 4


def test_atomic_output_all_or_nothing(tmp_path):
    with AtomicOutput() as out:
        out.write_text(tmp_path / "a" / "x.txt", "hello")
        out.write_json(tmp_path / "a" / "y.json", {"v": float("nan"), "w": np.float64(2.5)})
    assert (tmp_path / "a" / "x.txt").read_text() == "hello"
    assert json.loads((tmp_path / "a" / "y.json").read_text()) == {"v": None, "w": 2.5}
    assert sorted(p.name for p in (tmp_path / "a").iterdir()) == ["x.txt", "y.json"]
    with pytest.raises(KeyboardInterrupt):
        with AtomicOutput() as out:
            out.write_text(tmp_path / "b" / "x.txt", "partial")
            raise KeyboardInterrupt
    assert list((tmp_path / "b").iterdir()) == []
    (tmp_path / "c").mkdir()
    (tmp_path / "c" / "keep.txt").write_text("old")
    with pytest.raises(RuntimeError):
        with AtomicOutput() as out:
            out.write_text(tmp_path / "c" / "keep.txt", "new")
            raise RuntimeError
    assert (tmp_path / "c" / "keep.txt").read_text() == "old"


def test_json_safe():
    assert json_safe({"a": [np.inf, 1, np.int64(3)], "b": np.array([1.0, np.nan])}) == {
        "a": [None, 1, 3],
        "b": [1.0, None],
    }


def test_step_interp():
    got = step_interp(np.array([10, 20, 30, 40]), np.array([20, 40]), np.array([5.0, 3.0]))
    assert np.isnan(got[0]) and got[1:].tolist() == [5.0, 5.0, 3.0]


def test_budget_and_registry_validation():
    with pytest.raises(ValueError, match="exactly one"):
        Budget(n_evals=None, n_gen=None)
    with pytest.raises(ValueError, match="n_evals"):
        Budget(n_evals=0)
    with pytest.raises(UnknownAlgorithmError, match="k_maxx"):
        make_algorithm("improved-spso", k_maxx=3)
    with pytest.raises(UnknownAlgorithmError, match="known"):
        make_algorithm("annealing")
    with pytest.raises(ValueError, match="pop_size"):
        make_algorithm("de", pop_size=0)
    assert {"k_max", "sigma", "t_min", "lambda1", "pop_size"} <= algorithm_keywords("improved-spso")


@pytest.mark.parametrize("name", ["improved-spso", "spso2011", "pso", "pymoo-pso", "ga", "de",
                                  "cmaes"])  # fmt: skip
def test_plan_reproducible_and_history(name):
    a = plan("space1", name, budget=Budget(n_evals=800), pop_size=20, seed=3)
    b = plan("space1", name, budget=Budget(n_evals=800), pop_size=20, seed=3)
    assert np.array_equal(a.x, b.x) and a.fitness == b.fitness
    assert np.all(np.diff(a.history) <= 0) and math.isclose(a.history[-1], a.fitness)
    assert a.history_evals[-1] >= 800 and np.all(np.diff(a.history_evals) > 0)
    assert a.waypoints.shape == (7, 3) and a.report.length == pytest.approx(a.length)
    d = a.to_dict()
    assert json.loads(json.dumps(d))["fitness"] == a.fitness


def test_compare_seeds_and_best():
    res = compare("space1", ["improved-spso", "de"], runs=2, budget=Budget(n_evals=400),
                  pop_size=20, seed=5)  # fmt: skip
    assert res.seeds == [5, 6]
    assert [r.seed for r in res.runs["de"]] == [5, 6]
    assert set(res.polished) == {"improved-spso", "de"}
    for r, p in zip(res.runs["de"], res.polished["de"], strict=True):
        assert p.report.F <= r.fitness and (p.report.feasible or not r.feasible)
    every = [r for rs in res.runs.values() for r in rs]
    best = res.best()
    assert all((not best.feasible, best.fitness) <= (not r.feasible, r.fitness) for r in every)
    # any row can be re-run alone
    again = plan("space1", "de", budget=Budget(n_evals=400), pop_size=20, seed=6)
    assert again.fitness == res.runs["de"][1].fitness
