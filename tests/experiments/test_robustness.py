"""Monte Carlo robustness: reproducible rows, equal to one-by-one simulate() flights,
the same on a LocalCluster, an external scheduler and synchronously, no sample lost with a killed
worker, Wilson intervals, the CLI's JSON and figures, bad options exit 2 with one line."""

from __future__ import annotations

import json
import math
from dataclasses import replace

import numpy as np
import pytest
import xarray as xr
from conftest import sample_flight

from auvopt.benchmarks.best_known import best_known
from auvopt.cli import main
from auvopt.experiments.robustness import (
    RobustnessError,
    RobustnessOptions,
    draw_samples,
    robustness,
    wilson_interval,
)
from auvopt.experiments.stats import quantile_interval
from auvopt.planning.scenario import load_scenario
from auvopt.sim import TrackingSettings, simulate
from auvopt.sim.metrics import flight_metrics
from auvopt.sim.simulate import obstacle_clearance, polyline_offsets

pytest.importorskip("distributed")

SC = load_scenario("space1")
W = np.array(best_known("space1")["waypoints"])
OPTS = RobustnessOptions(samples=6, seed=7, batch_size=4, mismatch=0.3, current_sigma=0.3)


@pytest.fixture(scope="module")
def sync_result():
    return robustness(W, SC, OPTS, scheduler="sync")


def test_rows_are_reproducible_from_the_seed(sync_result):
    # another batching, and one C++ thread per map instead of two
    again = robustness(W, SC, replace(OPTS, batch_size=6), scheduler="sync", n_workers=1)
    assert again.rows == sync_result.rows
    other = draw_samples(replace(OPTS, seed=8))
    assert not np.allclose(other.factors, draw_samples(OPTS).factors)
    # sample i depends on (seed, i) only
    big = draw_samples(replace(OPTS, samples=20))
    np.testing.assert_array_equal(big.factors[:6], draw_samples(OPTS).factors)
    assert np.all(np.abs(big.factors - 1) <= 0.3)


def test_rows_equal_one_by_one_simulate(sync_result):
    """Every batched flight equals a simulate() call with the same plant, start and current."""
    s = draw_samples(OPTS)
    for i, row in enumerate(sync_result.rows):
        x0, plant = sample_flight(s, i, W)
        r = simulate(W, SC, x0=x0, plant=plant, current=s.current[i])
        assert row["verified"] == r.verified and row["reached_goal"] == r.reached_goal
        assert row["min_clearance"] == pytest.approx(r.min_clearance, abs=1e-9)
        assert row["cross_track_rms"] == pytest.approx(r.cross_track_rms, abs=1e-9)
        assert row["cross_track_max"] == pytest.approx(r.cross_track_max, abs=1e-9)
        assert (row["time_to_goal"] is None) == (r.time_to_goal is None)
        if r.time_to_goal is not None:
            assert row["time_to_goal"] == pytest.approx(r.time_to_goal, abs=1e-9)


def test_summary_fields(sync_result):
    s = sync_result.summary
    k = sum(r["verified"] for r in sync_result.rows)
    assert s["samples"] == 6 and s["seed"] == 7
    assert s["p_verified"] == k / 6
    assert s["p_verified_ci"] == list(wilson_interval(k, 6))
    c = sorted(r["min_clearance"] for r in sync_result.rows)
    assert s["clearance_quantiles"]["0.5"] == pytest.approx(np.quantile(c, 0.5))
    for key, ci in s["clearance_quantiles_ci"].items():  # the exact order-statistic intervals
        assert ci == list(quantile_interval(c, float(key)))
    # 6 flights, B ~ Bin(6, q) values below the quantile: the extremes bound the median (each
    # misses with 2^-6 = 1.6 % <= 2.5 %); the 5 % quantile is below X_(1) with probability
    # 0.95^6 = 74 % (no lower bound) and above X_(3) with P(B >= 3) = 0.2 % (X_(2): 3.3 %)
    assert s["clearance_quantiles_ci"]["0.5"] == [c[0], c[5]]
    assert s["clearance_quantiles_ci"]["0.05"] == [None, c[2]]
    assert s["p_collision"] == sum(r["collision"] for r in sync_result.rows) / 6
    assert len(sync_result.paths) == 6


@pytest.mark.parametrize(("k", "n"), [(0, 10), (5, 10), (97, 100), (1000, 1000)])
def test_wilson_interval_solves_the_score_equation(k, n):
    """Bounds are the roots p of (k/n − p)² = z² p (1 − p) / n (Wilson 1927)."""
    z = 1.959963984540054
    ph = k / n
    a, b, c = 1 + z * z / n, -(2 * ph + z * z / n), ph * ph
    disc = math.sqrt(b * b - 4 * a * c)
    lo, hi = wilson_interval(k, n)
    assert lo == pytest.approx(max(0.0, (-b - disc) / (2 * a)), abs=1e-12)
    assert hi == pytest.approx(min(1.0, (-b + disc) / (2 * a)), abs=1e-12)


def test_numba_metrics_match_the_numpy_reference():
    rng = np.random.default_rng(2)
    P = rng.uniform([-20, -20, -5], [520, 520, 105], (3000, 3))
    m = flight_metrics(P, W, SC)
    cross, vert = polyline_offsets(P, W)
    assert m["cross_track_rms"] == pytest.approx(np.sqrt(np.mean(cross**2)), rel=1e-12)
    assert m["cross_track_max"] == pytest.approx(cross.max(), rel=1e-12)
    assert m["vertical_max"] == pytest.approx(vert.max(), rel=1e-12)
    assert m["min_clearance"] == pytest.approx(obstacle_clearance(P, SC), abs=1e-12)
    assert m["inside_space"] is False
    assert flight_metrics(P[(P >= 0).all(1) & (P <= [500, 500, 100]).all(1)], W, SC)["inside_space"]


def test_local_cluster_gives_the_sync_rows(sync_result):
    res = robustness(W, SC, replace(OPTS, batch_size=2), n_workers=2)
    assert res.rows == sync_result.rows


# --- an external scheduler on 127.0.0.1 (the external_cluster fixture of conftest.py) -----


def test_external_scheduler_gives_the_sync_rows(external_cluster, sync_result):
    assert external_cluster.address.startswith("tcp://127.0.0.1:")
    res = robustness(W, SC, replace(OPTS, batch_size=2), scheduler=external_cluster.address)
    assert res.rows == sync_result.rows


def test_killed_worker_loses_no_sample(external_cluster):
    """Kill a busy worker process as soon as the first batch arrives; every sample still comes
    back, each row equal to its synchronous run."""
    opts = replace(OPTS, samples=12, batch_size=1)
    kill_a_worker, killed = external_cluster.worker_killer()

    res = robustness(W, SC, opts, scheduler=external_cluster.address, on_batch=kill_a_worker)
    external_cluster.wait_for_workers(2)  # the nanny restarts it
    assert killed
    assert [r["sample"] for r in res.rows] == list(range(12))
    assert res.rows == robustness(W, SC, opts, scheduler="sync").rows


# --- options and the command line -----------------------------------------------------------
@pytest.mark.parametrize(
    ("over", "words"),
    [
        ({"samples": 0}, "samples"),
        ({"mismatch": 1.0}, "mismatch"),
        ({"mismatch": -0.1}, "mismatch"),
        ({"current_sigma": float("nan")}, "current_sigma"),
        ({"guidance": "pid"}, "guidance"),
    ],
)
def test_bad_options(over, words):
    with pytest.raises(RobustnessError, match=words):
        RobustnessOptions(**over)


@pytest.fixture()
def plan(tmp_path):
    p = tmp_path / "plan.json"
    p.write_text(
        json.dumps({"scenario": "space1", "scenario_toml": SC.to_toml(), "waypoints": W.tolist()})
    )
    return p


def test_cli_robust_writes_json_and_figures(plan, tmp_path, capsys):
    out = tmp_path / "out"
    code = main(
        ["robust", str(plan), "--samples", "5", "--seed", "3", "--scheduler", "sync"]
        + ["--out", str(out), "--guidance", "ilos", "--current", "0.0,0.1,0.0"]
    )
    assert code == 0
    data = json.loads((out / "robust.json").read_text())
    for key in ("samples", "seed", "p_verified", "p_verified_ci", "p_collision"):
        assert key in data
    assert data["samples"] == 5 and data["seed"] == 3 and len(data["rows"]) == 5
    assert set(data["clearance_quantiles"]) >= {"0.05", "0.5", "0.95"}
    # 5 flights: each extreme misses the median with 2^-5 = 3.1 % > 2.5 %: null, not a guess
    assert data["clearance_quantiles_ci"]["0.5"] == [None, None]
    assert data["clearance_quantiles_ci"]["0.05"][0] is None  # 0.95^5 = 77 % below X_(1)
    assert "clearance 5 % quantile, 95 % interval [—, " in capsys.readouterr().out
    assert data["settings"]["guidance"] == "ilos" and data["current"].startswith("uniform")
    assert (out / "robust_fan.png").stat().st_size > 10_000
    assert (out / "robust_clearance.png").stat().st_size > 10_000


def test_cli_bad_options_exit_2_with_one_line(plan, tmp_path, capsys):
    nc = tmp_path / "c.nc"
    ds = xr.Dataset(
        {"vo": (("x", "y"), np.zeros((2, 2))), "uo": (("x", "y"), np.zeros((2, 2)))},
        coords={"x": [-1.0, 501.0], "y": [-1.0, 501.0]},
    )
    for v in ds.data_vars:
        ds[v].attrs["units"] = "m/s"
    ds.to_netcdf(nc)
    cases = [
        (["--samples", "-5"], "samples"),
        (["--mismatch", "1.0"], "mismatch"),
        (["--heading-error", "-1"], "heading_error_deg"),
        (["--current", str(tmp_path / "missing.nc")], "no such file"),
        (["--current", str(nc), "--current-vars", "north=speed"], "current.variables.north"),
        (["--current-vars", "north=vo"], "--current"),
        (["--sensor-noise", "position=-0.5"], "position = -0.5: must be >= 0"),
        (["--sensor-noise", "heading=1"], "KEY=VALUE with KEY one of position"),
        (["--sensor-noise", "rate=fast"], "not a number"),
    ]
    out = tmp_path / "never"
    for extra, words in cases:
        code = main(["robust", str(plan), "--scheduler", "sync", "--out", str(out), *extra])
        err = capsys.readouterr().err.strip().splitlines()
        assert code == 2, extra
        assert len(err) == 1 and words in err[0], (extra, err)
    assert not out.exists()
    # the good file works
    assert (
        main(
            [
                "robust",
                str(plan),
                "--samples",
                "2",
                "--scheduler",
                "sync",
                "--out",
                str(out),
                "--current",
                str(nc),
            ]
        )
        == 0
    )


def test_simulate_plant_keyword_equals_a_vehicle_override():
    """simulate(plant=p) with p = the controller's own model is the nominal flight."""
    s = TrackingSettings()
    a = simulate(W, SC)
    b = simulate(W, SC, plant=s.vehicle)
    np.testing.assert_allclose(a.states, b.states, atol=1e-9)
