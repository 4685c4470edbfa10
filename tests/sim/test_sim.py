"""Closed-loop verification (§7–9, §11): tracking, Lyapunov decrease, reference integrator,
settings validation, failure reporting and the space1 mission."""

from __future__ import annotations

import json
import math

import casadi as ca
import numpy as np
import pytest

import auvopt
from auvopt import Scenario, TrackingReport, TrackingSettings, simulate
from auvopt.control import lyapunov_function
from auvopt.sim.integrator import closed_loop
from auvopt.sim.settings import SettingsError
from auvopt.sim.simulate import WaypointsError, obstacle_clearance, polyline_offsets

TURN = math.radians(60.0)
TURN_PATH = np.array(
    [[0.0, 0.0, 50.0], [150.0, 0.0, 50.0], [150 + 150 * math.cos(TURN), 150 * math.sin(TURN), 50.0]]
)
CLIMB_TURN_PATH = np.array(
    [[0.0, 0.0, 60.0], [120.0, 0.0, 60.0], [220.0, 60.0, 35.0], [300.0, 160.0, 45.0]]
)
# A collision-free space1 path (5 free waypoints, found with pymoo DE on the penalty fitness
# and rounded to 0.1 m); re-checked below against the inflated obstacles by dense sampling.
SPACE1_PATH = np.array(
    [
        [20.0, 20.0, 50.0],
        [148.3, 90.7, 33.9],
        [253.5, 164.2, 26.0],
        [315.0, 219.5, 24.5],
        [416.0, 335.0, 22.8],
        [473.9, 465.7, 47.4],
        [480.0, 480.0, 50.0],
    ]
)


def _signed_distance(P, scenario, inflated):
    """Independent signed distance of points P (n, 3) to every obstacle (n, k)."""
    m = scenario.safety_margin if inflated else 0.0
    cols = [np.linalg.norm(P - s.center, axis=1) - (s.radius + m) for s in scenario.spheres]
    for b in scenario.boxes:
        lo, hi = np.array(b.lower) - m, np.array(b.upper) + m
        centre, half = (lo + hi) / 2, (hi - lo) / 2
        d = np.abs(P - centre) - half
        cols.append(np.linalg.norm(np.maximum(d, 0), axis=1) + np.minimum(d.max(axis=1), 0))
    return np.column_stack(cols)


def test_straight_line_converges_from_an_offset():
    W = np.array([[0.0, 0.0, 50.0], [300.0, 0.0, 50.0]])
    x0 = [0.0, 10.0, 55.0, 0.0, math.radians(30.0), 1.0, 0.0, 0.0, 0.0, 0.0]
    r = simulate(W, x0=x0)
    assert r.reached_goal and r.verified and not r.diverged
    assert r.cross_track[0] == pytest.approx(10.0) and r.vertical[0] == pytest.approx(5.0)
    settled = r.t > 60.0
    assert r.cross_track[settled].max() < 0.5
    assert r.vertical[settled].max() < 0.5
    assert np.abs(r.states[settled, 5] - 1.5).max() < 0.01  # u -> u_d
    assert r.time_to_goal == pytest.approx(r.t[-1])
    assert np.linalg.norm(r.states[-1, :3] - W[-1]) <= 8.0 + 1e-9
    assert np.linalg.norm(r.states[-2, :3] - W[-1]) > 8.0  # stops at the first arrival


def test_sixty_degree_turn_tracked():
    r = simulate(TURN_PATH)
    assert r.reached_goal and r.verified
    assert set(np.unique(r.segment)) == {0, 1}
    # After the transient of the corner (40 m along the second segment) the error is small.
    after = (r.segment == 1) & (r.path_errors[:, 0] > 40.0)
    assert after.sum() > 500
    assert r.cross_track[after].max() < 0.5
    assert np.abs(r.path_errors[after, 1]).max() < 0.5
    # Guidance: heading converges to the second segment's azimuth.
    np.testing.assert_allclose(r.psi_d[-1], TURN, atol=0.02)
    np.testing.assert_allclose(r.psi[-1], TURN, atol=0.02)
    # The switch happened where the rule says: x_e >= L - R_acc on the first segment.
    first = np.flatnonzero(r.segment == 1)[0]
    d_prev = np.linalg.norm(r.states[first - 1, :3] - TURN_PATH[1])
    assert d_prev > 8.0 and r.states[first - 1, 0] < 142.0 <= r.states[first, 0] + 1e-9


def test_lyapunov_function_decreases_between_switches():
    """Unsaturated, V̇ = −k_u e_u² − k_q e_q² − k_r e_r² ≤ −2 min(k) V, so between switches
    V(t + dt) ≤ V(t)·exp(−2·k_min·dt), up to the RK4 error."""
    r = simulate(CLIMB_TURN_PATH)
    assert r.reached_goal
    assert not r.saturated.any()
    np.testing.assert_array_equal(r.taus, r.taus_raw)
    V = lyapunov_function(*r.velocity_errors.T)
    same = r.segment[1:] == r.segment[:-1]
    assert (~same).sum() == 2  # two switches
    k_min = min(r.settings["k_u"], r.settings["k_q"], r.settings["k_r"])
    bound = V[:-1] * math.exp(-2 * k_min * r.settings["dt"]) * (1 + 1e-7) + 1e-15
    assert np.all(V[1:][same] <= bound[same])
    # The switches do make V jump (the argument only holds between them).
    assert np.any(V[1:][~same] > V[:-1][~same] * 10)
    # V̇ = −Σ k e² (central differences: O((4 dt)²/6) ≈ 0.7 % relative error at the fastest
    # decay rate 2·k_q = 4 1/s) — only with the exact derivatives of q_d and r_d.
    e = r.velocity_errors
    k = np.array([r.settings["k_u"], r.settings["k_q"], r.settings["k_r"]])
    vdot = -(e**2) @ k
    ok = same[1:] & same[:-1]
    fd = (V[2:] - V[:-2]) / (2 * r.settings["dt"])
    np.testing.assert_allclose(fd[ok], vdot[1:-1][ok], atol=1e-6, rtol=2e-2)


def test_closed_loop_rk4_matches_cvodes():
    """The generated closed-loop RK4 against cvodes on the same closed loop (one segment)."""
    W = np.array([[0.0, 0.0, 50.0], [400.0, 0.0, 40.0]])
    x0 = np.array([0.0, 6.0, 53.0, 0.0, 0.3, 1.2, 0.0, 0.0, 0.0, 0.0])
    s = TrackingSettings()
    r = simulate(W, settings=s, x0=x0)
    assert not r.saturated.any()
    loop = closed_loop(s.vehicle, 2, s.chunk, s.backend)
    p = loop.parameter_vector(s, W)
    x = ca.SX.sym("x", 10)
    ode = loop.rhs(x, 0.0, p)
    grid = np.arange(1, 11) * 20.0
    opts = {"abstol": 1e-11, "reltol": 1e-11}
    ref = np.array(
        ca.integrator("cl", "cvodes", {"x": x, "ode": ode}, 0.0, grid, opts)(x0=x0)["xf"]
    )
    got = r.states[np.round(grid / s.dt).astype(int)].T
    np.testing.assert_allclose(got, ref, atol=1e-6)


def test_vm_and_compiled_backends_agree():
    a = simulate(TURN_PATH, backend="vm")
    b = simulate(TURN_PATH)
    assert a.backend == "vm"
    assert a.n_samples == b.n_samples
    np.testing.assert_allclose(a.states, b.states, atol=1e-9)


def test_chunk_size_does_not_change_the_result():
    a = simulate(TURN_PATH, chunk=137, backend="vm")
    b = simulate(TURN_PATH, backend="vm")
    np.testing.assert_allclose(a.states, b.states, atol=1e-12)
    assert a.time_to_goal == b.time_to_goal


@pytest.mark.parametrize(
    ("overrides", "match"),
    [
        ({"dt": 0.0}, "dt"),
        ({"dt": -0.05}, "dt"),
        ({"k_u": float("nan")}, "k_u"),
        ({"R_acc": 0}, "R_acc"),
        ({"tau_u_max": -1}, "tau_u_max"),
        ({"chunk": 0}, "chunk"),
        ({"backend": "gpu"}, "backend"),
        ({"dtt": 0.05}, "unknown tracking setting.*dtt"),
        ({"vehicle": {"m11": 1}}, "vehicle"),
    ],
)
def test_bad_settings_rejected(overrides, match):
    with pytest.raises(SettingsError, match=match):
        simulate(TURN_PATH, **overrides)
    assert issubclass(SettingsError, ValueError)


def test_non_positive_mass_rejected_through_settings():
    with pytest.raises(ValueError, match="m55"):
        TrackingSettings(vehicle=auvopt.AUVParams(m55=0.0))
    with pytest.raises(SettingsError, match="dt"):
        TrackingSettings(dt=0)
    with pytest.raises(SettingsError, match="settings"):
        simulate(TURN_PATH, settings={"dt": 0.1})


@pytest.mark.parametrize(
    ("waypoints", "match"),
    [
        ([[0.0, 0.0, 50.0]], "at least two"),
        ([[0.0, 0.0, 50.0], [0.0, 0.0, 50.0]], "at least two"),
        ([[0.0, 0.0, 50.0], [math.nan, 0.0, 50.0]], "not finite"),
        ([[0.0, 0.0, 50.0], [10.0, math.inf, 50.0]], "not finite"),
        ([[0.0, 0.0], [10.0, 0.0]], "shape"),
        ("abc", "waypoints"),
    ],
)
def test_bad_waypoints_rejected(waypoints, match):
    with pytest.raises(WaypointsError, match=match):
        simulate(waypoints)
    assert issubclass(WaypointsError, ValueError)


def test_bad_initial_state_rejected():
    with pytest.raises(WaypointsError, match="x0"):
        simulate(TURN_PATH, x0=[0.0] * 9)


def test_divergence_reported_not_verified():
    # dt = 1 s with k_q = k_r = 20 1/s puts the RK4 step far outside its stability region.
    r = simulate(TURN_PATH, dt=1.0, k_q=20.0, k_r=20.0)
    assert r.diverged and not r.reached_goal and not r.verified
    assert r.time_to_goal is None and "diverged" in r.status
    assert np.all(np.isfinite(r.states))
    d = r.to_dict()
    assert d["verified"] is False and d["diverged"] is True
    json.dumps(d, allow_nan=False)


def test_goal_not_reached_by_t_max():
    r = simulate(TURN_PATH, t_max_factor=0.5)
    assert not r.reached_goal and not r.verified and not r.diverged
    assert r.time_to_goal is None
    assert r.t_max == pytest.approx(0.5 * 300.0 / 1.5)
    assert r.t[-1] == pytest.approx(r.t_max)
    assert "not reached" in r.status


def test_collision_reported_not_verified():
    sc = auvopt.load_scenario("space1")
    W = np.array([sc.start, sc.goal])  # the straight line cuts through spheres
    r = simulate(W, sc)
    assert r.reached_goal and r.inside_space
    assert r.min_clearance < 0 and not r.verified
    d = _signed_distance(r.states[:, :3], sc, inflated=False)
    assert r.min_clearance == pytest.approx(d.min())


def test_surface_breach_reported_not_verified():
    sc = Scenario(
        name="shallow",
        lower=(0.0, 0.0, 0.0),
        upper=(300.0, 100.0, 50.0),
        start=(10.0, 50.0, 1.0),
        goal=(250.0, 50.0, 1.0),
        n_waypoints=1,
    )
    x0 = [10.0, 50.0, 1.0, 0.4, 0.0, 1.5, 0.0, 0.0, 0.0, 0.0]  # nose up near the surface
    r = simulate(np.array([sc.start, sc.goal]), sc, x0=x0)
    assert r.reached_goal and r.states[:, 2].min() < 0.0
    assert not r.inside_space and not r.verified
    assert r.min_clearance == math.inf


def test_report_fields_and_json():
    r = simulate(TURN_PATH)
    assert isinstance(r, TrackingReport)
    n = r.n_samples
    assert r.states.shape == (n, 10) and r.taus.shape == (n, 3) and r.t.shape == (n,)
    for name in ("psi_d", "theta_d", "psi", "theta", "segment", "cross_track", "vertical"):
        assert getattr(r, name).shape == (n,)
    np.testing.assert_allclose(np.diff(r.t), 0.05)
    assert r.min_clearance == math.inf
    with pytest.raises(ValueError):
        r.states[0, 0] = 1.0  # read-only
    d = json.loads(json.dumps(r.to_dict(), allow_nan=False))
    assert d["min_clearance"] is None and d["verified"] is True
    assert len(d["states"]) == n and len(d["states"][0]) == 10
    # Independent checks of the derived numbers.
    ct, vt = polyline_offsets(r.states[:, :3], TURN_PATH)
    assert r.cross_track_rms == pytest.approx(np.sqrt(np.mean(ct**2)))
    assert r.cross_track_max == pytest.approx(ct.max()) and r.vertical_max == pytest.approx(
        0, abs=1e-9
    )
    y = (r.taus / np.array([800.0, 400.0, 400.0])) ** 2
    effort = np.sum((y[1:] + y[:-1]).sum(axis=1) / 2 * 0.05)
    assert r.control_effort == pytest.approx(effort)
    assert r.summary()["reached_goal"] is True


def test_polyline_offsets_and_clearance_on_known_points():
    W = np.array([[0.0, 0.0, 0.0], [10.0, 0.0, 0.0], [10.0, 10.0, 0.0]])
    P = np.array([[5.0, 3.0, 4.0], [12.0, 5.0, -1.0], [-3.0, 4.0, 0.0]])
    ct, vt = polyline_offsets(P, W)
    np.testing.assert_allclose(ct, [3.0, 2.0, 5.0])
    np.testing.assert_allclose(vt, [4.0, 1.0, 0.0])
    sc = auvopt.load_scenario("space1")
    P = np.array([[120.0, 130.0, 50.0], [120.0, 130.0, 100.0], [450.0, 285.0, 40.0]])
    np.testing.assert_allclose(obstacle_clearance(P[:1], sc), -45.0)
    assert obstacle_clearance(P[1:2], sc) == pytest.approx(
        _signed_distance(P[1:2], sc, inflated=False).min()
    )
    assert obstacle_clearance(P[2:], sc) == pytest.approx(10.0)  # 10 m above box 2


def test_space1_path_is_verified():
    sc = auvopt.load_scenario("space1")
    # The path is collision-free against the inflated obstacles (dense sampling, < 1 cm).
    pts = np.vstack(
        [
            a + np.linspace(0, 1, 20000)[:, None] * (b - a)
            for a, b in zip(SPACE1_PATH[:-1], SPACE1_PATH[1:], strict=True)
        ]
    )
    assert _signed_distance(pts, sc, inflated=True).min() > 0
    r = simulate(SPACE1_PATH, sc)
    assert r.reached_goal and r.inside_space and r.verified
    assert r.cross_track_rms <= 1.5
    assert r.min_clearance > 0
    assert r.min_clearance == pytest.approx(_signed_distance(r.states[:, :3], sc, False).min())
    assert 400.0 < r.time_to_goal < 500.0
    assert np.linalg.norm(r.states[-1, :3] - SPACE1_PATH[-1]) <= 8.0 + 1e-9


def test_tracking_figures_written(tmp_path):
    from matplotlib.figure import Figure

    from auvopt.experiments.figures import save_tracking_figures, tracking_figures

    sc = auvopt.load_scenario("space1")
    r = simulate(SPACE1_PATH, sc)
    figs = tracking_figures(r, sc)
    assert set(figs) == {"trajectory_3d", "projections", "heading_pitch", "errors", "controls"}
    assert all(isinstance(f, Figure) for f in figs.values())
    ax3d = figs["trajectory_3d"].axes[0]
    assert ax3d.get_zlim()[0] > ax3d.get_zlim()[1]  # depth increases downward
    assert ax3d.get_xlabel().endswith("(m)")
    paths = save_tracking_figures(simulate(TURN_PATH), None, tmp_path)
    assert len(paths) == 5
    for p in paths:
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and p.stat().st_size > 10_000


def test_m4_keeps_every_column_s_extremes_and_draws_the_same_line():
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from auvopt.experiments.figures import m4_indices

    rng = np.random.default_rng(3)
    t = np.linspace(0.0, 1800.0, 40_000)
    y = np.cumsum(rng.normal(size=t.size)) + 30 * np.sin(t / 50) + 50 * (rng.random(t.size) < 1e-3)
    assert np.array_equal(m4_indices(t[:8000], y[:8000], columns=2000), np.arange(8000))
    k = m4_indices(t, y, columns=1000)
    assert len(k) <= 4000 and np.all(np.diff(k) > 0) and k[0] == 0 and k[-1] == t.size - 1
    col = np.minimum((t / 1.8).astype(int), 999)  # independent: 1.8 s a column
    kept = np.zeros(t.size, bool)
    kept[k] = True
    for c in range(0, 1000, 7):
        inside = np.flatnonzero(col == c)
        assert kept[inside[0]] and kept[inside[-1]]
        assert y[inside][kept[inside]].min() == y[inside].min()
        assert y[inside][kept[inside]].max() == y[inside].max()

    def pixels(idx):  # an axes 1000 px wide, as the figures': about 3 M4 columns a pixel
        fig = Figure(figsize=(10, 3), dpi=100)
        FigureCanvasAgg(fig)
        ax = fig.add_axes((0, 0, 1, 1))
        ax.plot(t[idx], y[idx], lw=1.4)
        ax.set_xlim(t[0], t[-1])
        ax.set_ylim(y.min() - 1, y.max() + 1)
        ax.set_axis_off()
        fig.canvas.draw()
        return np.asarray(fig.canvas.buffer_rgba())[..., :3].astype(int)

    full, fewer = pixels(np.arange(t.size)), pixels(m4_indices(t, y, columns=3000))
    ink = (full.min(axis=-1) < 250) | (fewer.min(axis=-1) < 250)
    diff = np.abs(full - fewer).max(axis=-1)
    assert ink.sum() > 10_000 and (diff > 0).any()  # a line is drawn, a difference would show
    assert (diff > 96).sum() < 0.02 * ink.sum()  # anti-aliasing at some joints, nothing more


def test_falls_back_to_the_vm_without_a_compiler(monkeypatch):
    from auvopt.sim import integrator

    monkeypatch.setattr(integrator, "compiler_available", lambda: None)
    r = simulate(TURN_PATH, chunk=333)
    assert r.backend == "vm" and r.verified
    with pytest.raises(RuntimeError, match="compiling"):
        simulate(TURN_PATH, chunk=334, backend="compiled")


def test_large_scene_caption_clears_the_axes_and_obstacles_rank_by_gap_relative_to_size():
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from auvopt.benchmarks.scenes import random_sphere_scene
    from auvopt.experiments import scene
    from auvopt.experiments.figures import projections_figure
    from auvopt.experiments.plan_figures import paths_figure

    sc = random_sphere_scene(1000)
    W = np.linspace(sc.start_array, sc.goal_array, 6)
    narrow = Figure(figsize=(6, 4), layout="constrained")
    narrow.add_subplot().set_xlabel("x north (m)")
    scene.add_lod_note(narrow, sc, width=40)  # four lines
    figs = (paths_figure(sc, {"line": W}), projections_figure(simulate(W, sc), sc), narrow)
    for fig in figs:
        FigureCanvasAgg(fig).draw()
        renderer = fig.canvas.get_renderer()
        (caption,) = [t for t in fig.texts if t.get_text().startswith("1,000 obstacles")]
        box = caption.get_window_extent(renderer)
        for ax in fig.axes:
            assert not box.overlaps(ax.get_tightbbox(renderer)), ax.get_title()
    order = scene.obstacle_ranking(sc, W)
    c, r = sc.sphere_arrays(inflated=False)
    seg = np.linalg.norm(np.cross(c - W[0], W[-1] - W[0]), axis=1) / np.linalg.norm(W[-1] - W[0])
    assert np.array_equal(order, np.argsort(np.maximum(seg - r, 0) / r, kind="stable"))


def test_short_depth_box_gets_few_depth_ticks_whose_labels_do_not_overlap():
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    from auvopt.benchmarks.scenes import random_sphere_scene
    from auvopt.experiments.plan_figures import paths_figure

    sc = random_sphere_scene(300)  # 2 km x 2 km x 200 m: the z box is a tenth of the x-y ones
    W = np.linspace(sc.start_array, sc.goal_array, 6)
    fig = paths_figure(sc, {"line": W})
    FigureCanvasAgg(fig).draw()
    renderer = fig.canvas.get_renderer()
    (ax3d,) = [ax for ax in fig.axes if ax.name == "3d"]
    labels = [t for t in ax3d.zaxis.get_ticklabels() if t.get_text() and t.get_visible()]
    assert 2 <= len(labels) <= 3
    boxes = [t.get_window_extent(renderer) for t in labels]
    assert not any(a.overlaps(b) for i, a in enumerate(boxes) for b in boxes[i + 1 :])
