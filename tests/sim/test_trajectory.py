"""The compact trajectory format of `auvopt track`."""

import json

import numpy as np
import pytest

from auvopt import load_scenario, simulate
from auvopt.benchmarks.best_known import best_known
from auvopt.experiments.output import AtomicOutput
from auvopt.experiments.trajectory import decimation_indices, track_json, write_full_npz


def test_decimation_indices_hand_worked():
    t = np.arange(11) * 0.05  # 0 .. 0.5 s
    assert decimation_indices(t, 0.2).tolist() == [0, 4, 8, 10]  # the last sample is kept
    assert decimation_indices(t, 0.01).tolist() == list(range(11))  # never finer than dt
    assert decimation_indices(t[:1], 1.0).tolist() == [0]
    with pytest.raises(ValueError, match="every_s"):
        decimation_indices(t, 0.0)


@pytest.fixture(scope="module")
def report():
    return simulate(np.array(best_known("space1")["waypoints"]), load_scenario("space1"))


def test_track_json_decimates_series_and_keeps_scalars(report):
    full = report.to_dict()
    small = track_json(report, every_s=2.0)
    idx = decimation_indices(report.t, 2.0)
    assert small["decimation"]["samples"] == len(idx) < report.n_samples / 30
    assert small["decimation"]["of"] == report.n_samples
    np.testing.assert_array_equal(np.array(small["t"]), report.t[idx])
    np.testing.assert_array_equal(np.array(small["states"]), report.states[idx])
    assert small["waypoints"] == full["waypoints"]
    for key, value in report.summary().items():  # computed at full resolution
        assert small[key] == value, key
    assert len(json.dumps(small)) < len(json.dumps(full)) / 10


def test_full_resolution_sidecar_round_trips(report, tmp_path):
    with AtomicOutput() as out:
        write_full_npz(out, tmp_path / "track.npz", report)
    data = np.load(tmp_path / "track.npz")
    np.testing.assert_array_equal(data["states"], report.states)
    np.testing.assert_array_equal(data["t"], report.t)
    np.testing.assert_array_equal(data["waypoints"], report.waypoints)
    with pytest.raises(ValueError, match="npz"):
        with AtomicOutput() as out:
            write_full_npz(out, tmp_path / "track.bin", report)
