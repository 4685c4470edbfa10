"""The generated-scene benchmark section: its bookkeeping, not its timings."""

from __future__ import annotations

import math

import pytest

from auvopt.benchmarks import generated
from auvopt.planning.generate import KINDS, generate_scene


def _wilson(k: int, n: int, z: float = 1.959963984540054) -> tuple[float, float]:
    """Wilson score interval, written out (Wilson 1927)."""
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return centre - half, centre + half


def test_scene_specs_cycle_kinds_and_use_their_own_seeds():
    specs = generated.scene_specs(30)
    assert [o.kind for o, _ in specs[:8]] == [*KINDS, *KINDS]
    assert [s for _, s in specs] == list(range(9001, 9031))
    assert {o.difficulty for o, _ in specs} == set(generated.DIFFICULTIES)


@pytest.fixture(scope="module")
def small():
    return generated.run(algorithms=["hybrid", "pso"], n_scenes=4, seeds=[1, 2], n_evals=2000)


def test_rows_count_runs_and_wilson_interval(small):
    assert [r["algorithm"] for r in small["rows"]] == ["hybrid", "pso"]
    for row in small["rows"]:
        runs = small["runs"][row["algorithm"]]
        assert row["runs"] == len(runs) == 4 * 2
        assert row["feasible"] == sum(r["feasible"] for r in runs)
        low, high = _wilson(row["feasible"], row["runs"])
        assert row["rate_low"] == pytest.approx(low, abs=1e-9)
        assert row["rate_high"] == pytest.approx(high, abs=1e-9)
        assert sum(a for a, _ in row["feasible_by_kind"].values()) == row["feasible"]
        assert sum(b for _, b in row["feasible_by_kind"].values()) == row["runs"]


def test_gap_is_to_the_best_feasible_run_of_any_algorithm_on_the_scene(small):
    every = [r for rs in small["runs"].values() for r in rs]
    for scene in small["scenes"]:
        here = [r for r in every if r["scene"] == scene["name"]]
        feasible = [r["fitness"] for r in here if r["feasible"]]
        assert scene["best_fitness"] == (min(feasible) if feasible else None)
        for r in here:
            if r["feasible"]:
                expected = 100 * (r["fitness"] / scene["best_fitness"] - 1)
                assert r["gap_pct"] == pytest.approx(expected) and r["gap_pct"] >= 0
            else:
                assert r["gap_pct"] is None
    # the scenes are the generator's, certified
    for (options, seed), scene in zip(generated.scene_specs(4), small["scenes"], strict=True):
        first = generate_scene(options, seed, scene["attempts"] - 1).scenario
        assert scene["name"] == first.name and scene["certified_by"]


def test_table_has_a_line_per_algorithm(small):
    table = generated.format_table(small)
    assert table.count("\n| hybrid |") == 1 and table.count("\n| pso |") == 1
    assert "Wilson 95%" in table
    assert "4 generated scenes" in generated.format_summary(small)
