"""Runner, tables and atomic output (SPEC §10–11)."""

import json
import math
from types import SimpleNamespace

import numpy as np
import pytest

from auvopt.experiments.output import AtomicOutput, json_safe
from auvopt.experiments.plan_figures import _step_interp
from auvopt.experiments.registry import UnknownAlgorithmError, algorithm_keywords, make_algorithm
from auvopt.experiments.runner import Budget, compare, plan
from auvopt.experiments.tables import markdown_table, summary_rows, to_csv


def run(F, L, feasible, t=1.0):
    return SimpleNamespace(fitness=F, length=L, feasible=feasible, time_s=t)


def test_summary_rows_hand_worked():
    runs = {
        "improved-spso": [run(1.0, 500, True), run(1.1, 520, True), run(1.2, 540, True)],
        "de": [run(2.0, 600, True), run(3.0, 700, True), run(150.0, 900, False)],
    }
    rows = {r["algorithm"]: r for r in summary_rows(runs)}
    de = rows["de"]
    assert de["feasible_rate"] == pytest.approx(2 / 3)
    assert de["shortest_length_m"] == 600 and de["mean_length_m"] == 650  # feasible runs only
    assert de["mean_fitness"] == pytest.approx(155 / 3) and de["median_fitness"] == 3.0
    # completely separated samples of 3 and 3: exact two-sided p = 2 / C(6, 3) = 0.1
    assert de["p_vs_improved_spso"] == pytest.approx(0.1)
    assert de["significant"] is False
    assert math.isnan(rows["improved-spso"]["p_vs_improved_spso"])
    md = markdown_table(list(rows.values()), "t")
    assert "| de | 2/3 | 600 | 650 |" in md
    csv = to_csv(list(rows.values())).splitlines()
    assert csv[0].split(",")[:3] == ["algorithm", "runs", "feasible_rate"] and len(csv) == 3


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
    got = _step_interp(np.array([10, 20, 30, 40]), np.array([20, 40]), np.array([5.0, 3.0]))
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
