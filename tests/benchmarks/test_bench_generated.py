"""The generated-scene benchmark section: its bookkeeping, not its timings."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from auvopt.benchmarks import generated
from auvopt.benchmarks.headlines import headlines_markdown
from auvopt.experiments.registry import DEFAULT_ALGORITHM, OMPL_ALGORITHMS
from auvopt.planning.generate import generate_scene


def _wilson(k: int, n: int, z: float = 1.959963984540054) -> tuple[float, float]:
    """Wilson score interval, written out (Wilson 1927)."""
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return centre - half, centre + half


def test_scene_specs_blocks_of_six_a_third_climbs_and_tight_walls():
    specs = generated.scene_specs(60)
    assert [s for _, s, _ in specs] == list(range(9001, 9061))
    kinds = [o.kind for o, _, _ in specs[:6]]
    assert kinds == ["walls", "forest", "maze", "mix", "climb", "walls"]
    tight = [o for o, _, _ in specs if o.kind == "climb" or o.max_pitch_deg is not None]
    assert len(tight) == 20  # a third
    for o in tight:
        if o.kind == "walls":
            assert 20 <= o.max_pitch_deg <= 30 and 5 <= o.waypoints <= 7
    for o, seed, _ in specs:
        if o.kind == "climb":
            sc = generate_scene(o, seed).scenario
            assert 20 <= math.degrees(sc.max_pitch) <= 30 and sc.n_waypoints in (5, 6)
    assert {o.difficulty for o, _, _ in specs} == set(generated.DIFFICULTIES)
    assert generated.scene_specs(60) == specs  # fixed seeds: the same suite every time


@pytest.fixture(scope="module")
def small():
    return generated.run(n_scenes=6, seeds=[1], n_evals=1000, swarms=["pso"])


def test_every_planner_runs_every_scene_and_the_rows_count_them(small):
    assert small["algorithms"] == [DEFAULT_ALGORITHM, *OMPL_ALGORITHMS, "pso"]
    assert list(small["classes"]) == ["walls", "forest", "maze", "mix", "climb"]
    for row in small["rows"]:
        runs = small["runs"][row["algorithm"]]
        assert row["runs"] == len(runs) == 6
        assert row["feasible"] == sum(r["feasible"] for r in runs)
        low, high = _wilson(row["feasible"], row["runs"])
        assert row["rate_low"] == pytest.approx(low, abs=1e-9)
        assert row["rate_high"] == pytest.approx(high, abs=1e-9)
        assert row["mean_fitness"] == pytest.approx(np.mean([r["fitness"] for r in runs]))
        assert row["median_time_s"] == pytest.approx(np.median([r["time_s"] for r in runs]))
        per_class = [
            next(x for x in rows if x["algorithm"] == row["algorithm"])
            for rows in small["classes"].values()
        ]
        assert sum(x["runs"] for x in per_class) == row["runs"]
        assert sum(x["feasible"] for x in per_class) == row["feasible"]
    assert small["classes"]["walls"][0]["runs"] == 2  # walls and tight walls


def test_ompl_peers_get_the_default_planners_median_time(small):
    for scene in small["scenes"]:
        mine = [r for r in small["runs"][DEFAULT_ALGORITHM] if r["scene"] == scene["name"]]
        assert scene["peer_wall_time_s"] == pytest.approx(np.median([r["time_s"] for r in mine]))


def test_gap_is_to_the_best_path_found_on_the_scene(small):
    every = [r for rs in small["runs"].values() for r in rs]
    for scene in small["scenes"]:
        here = [r for r in every if r["scene"] == scene["name"]]
        feasible = [r["fitness"] for r in here if r["feasible"]]
        assert scene["best_fitness"] == min([*feasible, scene["certificate_fitness"]])
        for r in here:
            if r["feasible"]:
                expected = 100 * (r["fitness"] / scene["best_fitness"] - 1)
                assert r["gap_pct"] == pytest.approx(expected) and r["gap_pct"] >= 0
            else:
                assert r["gap_pct"] is None
    for (options, seed, _), scene in zip(generated.scene_specs(6), small["scenes"], strict=True):
        first = generate_scene(options, seed, scene["attempts"] - 1).scenario
        assert scene["name"] == first.name and scene["certified_by"]


def test_table_summary_and_headline(small):
    table = generated.format_table(small)
    for cls in ("walls", "forest", "maze", "mix", "climb", "all"):
        assert table.count(f"\n| {cls} | {DEFAULT_ALGORITHM} |") == 1
    assert "Wilson 95%" in table
    assert "6 generated scenes (2 walls, 1 forest" in generated.format_summary(small)
    line = headlines_markdown_generated(small)
    h = small["rows"][0]
    assert f"all {h['feasible']}/{h['runs']}" in line and "best OMPL peer" in line


def headlines_markdown_generated(g: dict) -> str:
    """The README headline of the generated suite, from a results dictionary like the bench's."""
    r = {
        "evaluate": {
            "headline": {"kernel_paths_s": 1, "case": "x", "speedup": 1, "numpy_paths_s": 1}
        },
        "simulation": {"real_time_factor": 1, "simulated_time_s": 1, "speedup_vs_solve_ivp": 1},
        "quality": {"n_evals": 1, "seeds": [1], "scenarios": {}},
        "generated": json.loads(json.dumps(g)),
    }
    return next(x for x in headlines_markdown(r).splitlines() if "Generated scenes" in x)


def test_runs_alone_and_writes_its_report(tmp_path):
    generated.main(["--out", str(tmp_path), "--scenes", "1", "--seeds", "1", "--quick"])
    data = json.loads((tmp_path / "results.json").read_text(encoding="utf-8"))
    g = data["generated"]
    assert g["n_scenes"] == 1
    # quick is a smoke run: the default planner at the quick budget, OMPL capped at the quick time
    assert g["plan_budget"] == generated.QUICK_PLAN_BUDGET
    mine = [r["time_s"] for r in g["runs"][DEFAULT_ALGORITHM]]
    cap = generated.QUICK_PEER_TIME_S
    assert g["peer_time_cap_s"] == cap
    assert g["scenes"][0]["peer_wall_time_s"] == pytest.approx(min(np.median(mine), cap))
    assert f"(at most {cap:g} s: quick)" in generated.format_summary(g)
    assert "| walls | hybrid |" in (tmp_path / "report.md").read_text(encoding="utf-8")
