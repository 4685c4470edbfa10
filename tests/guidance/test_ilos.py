"""ILOS guidance against the analytic steady state of both laws in a constant current."""

from __future__ import annotations

import json
import math

import casadi as ca
import numpy as np
import pytest

from auvopt.cli import main
from auvopt.guidance.ilos import ilos_angles, ilos_integral_rates, lookahead_offset
from auvopt.sim import SettingsError, TrackingSettings, simulate
from auvopt.sim.integrator import closed_loop

LINE = np.array([[0.0, 0.0, 50.0], [2000.0, 0.0, 50.0]])  # due north, level


def _steady(r):
    """Path-frame errors over the second half of the line (the transient is long gone)."""
    n = r.n_samples
    return r.path_errors[n // 2 :]


@pytest.mark.parametrize(("v_c", "v_d"), [(0.3, 0.0), (-0.2, 0.05), (0.1, -0.1)])
def test_lookahead_standing_offset_matches_the_derivation(v_c, v_d):
    s = TrackingSettings()
    r = simulate(LINE, settings=s, current=[0.0, v_c, v_d])
    e = _steady(r)
    # pitched by θ = asin(V_d / U) the horizontal speed through the water is U cos θ
    y_expect = lookahead_offset(v_c, math.sqrt(s.u_d**2 - v_d**2), s.delta_h, s.k_r)
    z_expect = lookahead_offset(v_d, s.u_d, s.delta_v, s.k_q)
    np.testing.assert_allclose(e[:, 1], y_expect, atol=1e-6)
    np.testing.assert_allclose(e[:, 2], z_expect, atol=1e-6)
    # the pure kinematic part alone is not the answer (the controller's feed-forward matters)
    if v_c:
        assert abs(y_expect - s.delta_h * v_c / math.sqrt(s.u_d**2 - v_c**2)) > 0.05


def test_lookahead_offset_value_for_the_issue_case():
    """Δ = 15 m, V_c = 0.3 m/s, U = 1.5 m/s, k_r = 2: hand-iterated root 3.2116 m."""
    e = lookahead_offset(0.3, 1.5, 15.0, 2.0)
    rhs = 15.0 * math.tan(math.asin(0.2) + 0.3 / (2.0 * 15.0 * (1 + (e / 15.0) ** 2)))
    assert e == pytest.approx(rhs, abs=1e-12)
    assert e == pytest.approx(3.2116, abs=1e-4)


@pytest.mark.parametrize("current", [[0.0, 0.3, 0.0], [0.0, -0.3, 0.08]])
def test_ilos_removes_the_standing_offset(current):
    r = simulate(LINE, current=current, guidance="ilos")
    assert r.reached_goal
    e = _steady(r)
    assert np.abs(e[:, 1]).max() < 0.1 and np.abs(e[:, 2]).max() < 0.1
    assert r.settings["guidance"] == "ilos"


def test_ilos_from_far_off_the_path_converges_without_windup():
    x0 = np.array([0.0, 40.0, 50.0, 0.0, 0.0, 1.5, 0.0, 0.0, 0.0, 0.0])
    r = simulate(LINE[:, :] * [0.75, 1, 1], current=[0.0, 0.3, 0.0], guidance="ilos", x0=x0)
    y = r.path_errors[:, 1]
    assert y.min() > -0.2 * 40.0  # overshoot bounded: the integral did not wind up
    assert abs(y[-1]) < 0.1


def test_ilos_without_current_stays_on_a_straight_line():
    r = simulate(LINE, guidance="ilos")
    assert np.abs(r.path_errors[:, 1:]).max() < 1e-9


def test_ilos_pure_functions_numpy_and_casadi_agree():
    args = (0.3, -0.1, 2.0, -1.5, 4.0, 3.0, 15.0, 12.0, 0.5, 0.4)
    num = ilos_angles(*args)
    y, z = ca.SX.sym("y"), ca.SX.sym("z")
    sym = ca.Function("f", [y, z], list(ilos_angles(*args[:2], y, z, *args[4:])))(*args[2:4])
    np.testing.assert_allclose([float(v) for v in sym], num, atol=1e-15)
    # Børhaug's rate: Δ y_e / ((y_e + σ y_int)² + Δ²)
    ydot, zdot = ilos_integral_rates(2.0, -1.5, 4.0, 3.0, 15.0, 12.0, 0.5, 0.4)
    assert ydot == pytest.approx(15.0 * 2.0 / ((2.0 + 2.0) ** 2 + 225.0))
    assert zdot == pytest.approx(12.0 * -1.5 / ((-1.5 + 1.2) ** 2 + 144.0))


def test_ilos_rk4_matches_cvodes():
    s = TrackingSettings(guidance="ilos")
    x0 = np.array([0.0, 6.0, 53.0, 0.0, 0.3, 1.2, 0.0, 0.0, 0.0, 0.0])
    r = simulate(LINE, settings=s, x0=x0, current=[0.1, 0.3, 0.0])
    loop = closed_loop(s.vehicle, 2, s.chunk, s.backend, guidance="ilos", current=None)
    p = loop.parameter_vector(s, LINE, current_offset=[0.1, 0.3, 0.0])
    x = ca.SX.sym("x", 12)
    opts = {"abstol": 1e-11, "reltol": 1e-11}
    grid = np.arange(1, 11) * 20.0
    F = ca.integrator("cl", "cvodes", {"x": x, "ode": loop.rhs(x, 0.0, p)}, 0.0, grid, opts)
    ref = np.array(F(x0=np.concatenate([x0, [0.0, 0.0]]))["xf"])[:10]
    got = r.states[np.round(grid / s.dt).astype(int)].T
    np.testing.assert_allclose(got, ref, atol=1e-5)


@pytest.mark.parametrize(
    ("over", "words"),
    [({"guidance": "pid"}, "guidance"), ({"ilos_sigma_h": 0.0}, "ilos_sigma_h")],
)
def test_bad_guidance_settings(over, words):
    with pytest.raises(SettingsError, match=words):
        TrackingSettings(**over)


def test_track_cli_guidance(tmp_path, capsys):
    from auvopt.benchmarks.best_known import best_known
    from auvopt.planning.scenario import load_scenario

    plan = tmp_path / "plan.json"
    sc = load_scenario("space1_current")
    plan.write_text(
        json.dumps(
            {
                "scenario": sc.name,
                "scenario_toml": sc.to_toml(),
                "waypoints": best_known("space1")["waypoints"],
            }
        )
    )
    code = main(["track", str(plan), "--guidance", "ilos", "--json", str(tmp_path / "t.json")])
    assert code == 0
    data = json.loads((tmp_path / "t.json").read_text())
    assert data["settings"]["guidance"] == "ilos" and data["current"].startswith("layers")
    assert main(["track", str(plan), "--guidance", "pid"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "guidance" in err[0]
