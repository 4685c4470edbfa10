"""Sensor noise on the navigation solution (auvopt.sim.noise): what guidance and controller see
is the true state plus the seeded noise of each step; zero noise is the noiseless flight bit for
bit; the batched Monte Carlo flights equal one-by-one simulate() calls with the same noise."""

from __future__ import annotations

import json
import math
from dataclasses import replace

import numpy as np
import pytest
from conftest import sample_flight

from auvopt.benchmarks.best_known import best_known
from auvopt.cli import main
from auvopt.control.lyapunov import controller_function
from auvopt.experiments.robustness import (
    RobustnessOptions,
    draw_samples,
    robustness,
)
from auvopt.planning.scenario import load_scenario
from auvopt.sim import TrackingSettings, simulate
from auvopt.sim.integrator import N_Z, closed_loop
from auvopt.sim.noise import SensorNoise, SensorNoiseError
from auvopt.sim.simulate import initial_state

SC = load_scenario("space1")
W = np.array(best_known("space1")["waypoints"])
NOISE = SensorNoise(position=0.3, attitude_deg=0.5, velocity=0.02, rate_deg=0.2)


def test_sigmas_in_state_order_and_units():
    s = NOISE.sigmas()
    np.testing.assert_allclose(
        s, [0.3] * 3 + [math.radians(0.5)] * 2 + [0.02] * 3 + [math.radians(0.2)] * 2
    )
    assert not SensorNoise().enabled and NOISE.enabled
    assert SensorNoise.parse("position=0.3,attitude=0.5,velocity=0.02,rate=0.2") == NOISE
    assert SensorNoise.parse("velocity=0.1") == SensorNoise(velocity=0.1)
    rng = np.random.default_rng(5)
    d = SensorNoise(position=2.0).draw(rng, 20000)
    assert d.shape == (20000, 10) and np.all(d[:, 3:] == 0)
    assert np.std(d[:, 0]) == pytest.approx(2.0, rel=0.03)


@pytest.mark.parametrize(
    ("kwargs", "words"),
    [
        ({"position": -1.0}, "position = -1.0: must be >= 0"),
        ({"rate_deg": math.nan}, "rate_deg = nan: must be a finite number"),
        ({"velocity": "0.1"}, "velocity = '0.1'"),
    ],
)
def test_bad_noise_rejected(kwargs, words):
    with pytest.raises(SensorNoiseError, match=words):
        SensorNoise(**kwargs)


def test_zero_noise_input_is_the_noiseless_loop_bit_for_bit():
    """The noisy loop fed zeros computes exactly the noiseless loop (x + 0 = x)."""
    st = TrackingSettings()
    plain = closed_loop(st.vehicle, W.shape[0], st.chunk, st.backend)
    noisy = closed_loop(st.vehicle, W.shape[0], st.chunk, st.backend, sensor_noise=True)
    p = plain.parameter_vector(st, W)
    z = np.zeros(N_Z)
    z[:10] = initial_state(W)
    a, b = plain.runner(p), noisy.runner(p)
    for _ in range(3):
        Za, Oa = a.run(z)
        Zb, Ob = b.run(z, np.zeros((st.chunk, 10)))
        assert np.array_equal(Za, Zb) and np.array_equal(Oa, Ob)
        z = Za[:, -1].copy()
    off = simulate(W, SC, sensor_noise=SensorNoise())
    assert off.sensor_noise is None
    assert np.array_equal(off.states, simulate(W, SC).states)


def test_controller_sees_the_true_state_plus_the_seeded_noise():
    """Every control of a noisy flight is the controller evaluated at the state plus the noise
    drawn from the seed for that step (regenerated here chunk by chunk)."""
    st = TrackingSettings()
    r = simulate(W, SC, st, sensor_noise=NOISE, noise_seed=11)
    assert r.sensor_noise == {**NOISE.to_dict(), "seed": 11}
    rng = np.random.default_rng(11)
    n = r.n_samples
    draws = np.concatenate([NOISE.draw(rng, st.chunk) for _ in range(n // st.chunk + 1)])[:n]
    kappa = controller_function(st.vehicle)
    c = st.controller_vector()
    for i in range(0, n - 1, 97):
        k = r.segment[i]
        tau = kappa(r.states[i] + draws[i], W[k], W[k + 1], c)[1].full().ravel()
        np.testing.assert_allclose(r.taus_raw[i], tau, rtol=1e-10, atol=1e-9)
        plain = kappa(r.states[i], W[k], W[k + 1], c)[1].full().ravel()
        assert not np.allclose(r.taus_raw[i], plain, rtol=1e-6)


def test_noise_is_reproducible_and_of_the_expected_size():
    """Same seed, same flight; another seed, another one.  Position noise σ reaches the heading
    command as about σ / Δ_h and is filtered by the heading and path loops (bandwidths k_ψ and
    U / Δ_h, far below the 20 Hz noise), so the flown path moves by a small fraction of σ (2 % to
    30 % in RMS against the noiseless flight), linearly in σ, and the arrival time by about a
    second at most."""
    base = simulate(W, SC)

    def deviation(sigma, seed=3):
        r = simulate(W, SC, sensor_noise=SensorNoise(position=sigma), noise_seed=seed)
        n = min(r.n_samples, base.n_samples)
        return r, np.sqrt(np.mean(np.sum((r.states[:n, 0:3] - base.states[:n, 0:3]) ** 2, 1)))

    a, dev = deviation(0.5)
    again, _ = deviation(0.5)
    other, _ = deviation(0.5, seed=4)
    assert np.array_equal(a.states, again.states)
    assert not np.array_equal(a.states, other.states)
    assert 0.02 * 0.5 < dev < 0.3 * 0.5, dev
    _, small = deviation(0.1)
    assert small / dev == pytest.approx(0.1 / 0.5, rel=0.35)
    assert abs(a.time_to_goal - base.time_to_goal) < 1.0
    assert a.verified


OPTS = RobustnessOptions(samples=4, seed=5, batch_size=3, sensor_noise=NOISE)


def test_batched_noisy_flights_equal_one_by_one_simulate():
    res = robustness(W, SC, OPTS, scheduler="sync")
    assert res.summary["sensor_noise"] == NOISE.to_dict()
    assert res.summary["options"]["sensor_noise"] == NOISE.to_dict()
    again = robustness(W, SC, replace(OPTS, batch_size=4), scheduler="sync", n_workers=1)
    assert again.rows == res.rows
    quiet = robustness(W, SC, replace(OPTS, sensor_noise=SensorNoise()), scheduler="sync")
    assert quiet.summary["sensor_noise"] is None
    assert [r["cross_track_rms"] for r in quiet.rows] != [r["cross_track_rms"] for r in res.rows]
    s = draw_samples(OPTS)
    for i, row in enumerate(res.rows):
        x0, plant = sample_flight(s, i, W)
        r = simulate(
            W,
            SC,
            x0=x0,
            plant=plant,
            current=s.current[i],
            sensor_noise=NOISE,
            noise_seed=s.noise_seeds[i],
        )
        assert row["verified"] == r.verified
        assert row["min_clearance"] == pytest.approx(r.min_clearance, abs=1e-9)
        assert row["cross_track_rms"] == pytest.approx(r.cross_track_rms, abs=1e-9)
        assert row["time_to_goal"] == pytest.approx(r.time_to_goal, abs=1e-9)


def test_cli_records_the_noise(tmp_path):
    plan = tmp_path / "plan.json"
    plan.write_text(json.dumps({"scenario_toml": SC.to_toml(), "waypoints": W.tolist()}))
    code = main(
        ["robust", str(plan), "--samples", "2", "--scheduler", "sync", "--out", str(tmp_path),
         "--sensor-noise", "position=0.3,attitude=0.5,velocity=0.02,rate=0.2"]
    )  # fmt: skip
    assert code == 0
    data = json.loads((tmp_path / "robust.json").read_text())
    assert data["sensor_noise"] == NOISE.to_dict()
