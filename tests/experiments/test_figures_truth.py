"""Figures that show the truth: every planner of a comparison its own style, the seabed in the
side views, verified and failed Monte Carlo flights in panels of their own, and a 3D camera that
sees the path — each checked against an independent computation."""

import numpy as np
import pytest
from matplotlib.collections import PolyCollection

from auvopt.experiments.plan_figures import paths_figure
from auvopt.experiments.robust_figures import fan_figure
from auvopt.experiments.scene import MIN_Z_ASPECT, draw_seabed_side, vertical_exaggeration
from auvopt.experiments.styles import COLORS, path_style
from auvopt.planning.scenario import Box, Scenario, Sphere, load_scenario
from auvopt.viz import figure
from auvopt.viz.scene3d import CAMERA_EYES, CAMERA_TOLERANCE, camera_eye, hidden_fraction


def test_every_planner_of_a_large_comparison_gets_its_own_colour_and_dash():
    styles = [path_style(k) for k in range(40)]
    assert len({(s.color, s.ls) for s in styles}) == 40
    assert len({(s.color, s.dash) for s in styles}) == 40
    assert [s.color for s in styles[:10]] == list(COLORS) and len(set(COLORS)) == 10
    sc = load_scenario("space1")
    paths = {f"p{k}": np.array([sc.start, [250, 100 + 20 * k, 50], sc.goal]) for k in range(13)}
    ax3 = paths_figure(sc, paths).axes[0]
    drawn = [(ln.get_color(), ln.get_linestyle()) for ln in ax3.get_lines()]
    drawn = [d for d, ln in zip(drawn, ax3.get_lines(), strict=True) if ln.get_label() in paths]
    assert len(drawn) == 13 and len(set(drawn)) == 13


def test_side_view_seabed_is_the_shallowest_bed_across_the_hidden_axis():
    import matplotlib.pyplot as plt

    sc = load_scenario("survey")
    fig, ax = plt.subplots()
    draw_seabed_side(ax, sc, "xz")
    (poly,) = [c for c in ax.collections if isinstance(c, PolyCollection)]
    top = poly.get_paths()[0].vertices
    top = top[top[:, 1] < sc.upper_array[2] - 1e-9]  # the crest (not the floor edge)
    rng = np.random.default_rng(0)
    x = rng.uniform(sc.lower[0], sc.upper[0], 400)
    y = rng.uniform(sc.lower[1], sc.upper[1], (400, 300))
    dense = np.minimum(sc.seabed.depth_at(x[:, None] + 0 * y, y), sc.upper[2]).min(axis=1)
    crest = np.interp(x, top[:, 0], top[:, 1])
    assert np.all(crest <= dense + 0.5)  # never deeper than a bed that is there
    assert np.mean(dense - crest) < 1.0  # and close to the shallowest bed sampled
    plt.close(fig)
    side = paths_figure(sc, {"line": np.array([sc.start, sc.goal])}).axes[2]
    labels = side.get_legend_handles_labels()[1]
    assert "seabed (shallowest across y)" in labels and "seabed under line" in labels


def _hidden_by_marching(sc, P, d, step=0.5):
    """Independent: march from each point toward the eye, testing points against obstacles."""
    d = np.asarray(d, float) / np.linalg.norm(d)
    s = np.arange(step, 2.0 * np.linalg.norm(sc.upper_array - sc.lower_array), step)
    Q = P[:, None, :] + s[None, :, None] * d
    c, r = sc.sphere_arrays(inflated=False)
    lo, hi = sc.box_arrays(inflated=False)
    ins = np.zeros(Q.shape[:2], bool)
    for ck, rk in zip(c, r, strict=True):
        ins |= np.linalg.norm(Q - ck, axis=-1) < rk
    for lk, hk in zip(lo, hi, strict=True):
        ins |= np.all((Q > lk) & (Q < hk), axis=-1)
    return ins.any(axis=1).mean()


def test_camera_sees_a_path_under_a_ceiling_from_the_side():
    sc = Scenario(
        name="ceiling", lower=(0, 0, 0), upper=(200, 200, 100), start=(10, 100, 60),
        goal=(190, 100, 60), n_waypoints=3,
        boxes=(Box((0, 0, 0), (200, 200, 40)),), spheres=(Sphere((100, 40, 60), 15),),
    )  # fmt: skip
    W = np.array([sc.start, [70, 100, 60], [130, 100, 60], sc.goal], float)
    P = np.linspace(W[0], W[-1], 50)
    for e in CAMERA_EYES:
        d = (e[0], e[1], -e[2])
        assert abs(hidden_fraction(sc, P, d) - _hidden_by_marching(sc, P, d)) <= 0.04
    eye = camera_eye(sc, [W])
    hidden = [hidden_fraction(sc, P, (e[0], e[1], -e[2])) for e in CAMERA_EYES]
    k = CAMERA_EYES.index(eye)
    assert hidden[k] <= min(hidden) + CAMERA_TOLERANCE  # near the best view
    assert all(h > min(hidden) + CAMERA_TOLERANCE for h in hidden[:k])  # the first such
    assert hidden[k] < 0.15  # the ceiling hides it from above
    assert hidden_fraction(sc, P, (0.0, 0.0, -1.0)) == 1.0
    layout_eye = figure(sc, {"p": W}).layout.scene.camera.eye
    assert (layout_eye.x, layout_eye.y, layout_eye.z) == eye


class _Robust:
    """The fields of a robustness result that the fan figure reads."""

    def __init__(self, sc, W, verified):
        rng = np.random.default_rng(1)
        self.scenario, self.waypoints = sc, W
        self.rows = [{"verified": v} for v in verified]
        self.paths = [W + rng.normal(0, 2, W.shape) for _ in verified]
        self.summary = {
            "samples": len(verified), "seed": 1, "p_verified": np.mean(verified),
            "p_verified_ci": (0.1, 0.9), "p_collision": 0.0,
            "options": {"mismatch": 0.2, "current_sigma": 0.2, "heading_error_deg": 0.0,
                        "guidance": "lookahead"},
        }  # fmt: skip


def test_fan_puts_verified_and_failed_flights_in_panels_of_their_own():
    sc = load_scenario("space1")
    W = np.linspace(sc.start, sc.goal, 6)
    verified = [True, False, True, True, False, True, True]
    fig = fan_figure(_Robust(sc, W, verified))
    assert len(fig.axes) == 4
    for ax, want, colour in zip(fig.axes, (5, 5, 2, 2), ("tab:green",) * 2 + ("tab:red",) * 2,
                                strict=True):  # fmt: skip
        flights = [ln for ln in ax.get_lines() if ln.get_color() == colour]
        assert len(flights) == want  # each panel holds only its own group


@pytest.mark.parametrize(
    ("extent", "stretch"),
    [
        ((500, 500, 100), 1),
        ((2000, 2000, 200), 1),
        ((2000, 2000, 60), 5),
        ((5000, 5000, 30), 20),
        ((1000, 100, 50), 2),
    ],
)
def test_a_flat_space_is_drawn_with_a_named_vertical_exaggeration_and_labels_clear(extent, stretch):
    """The depth drawn at least MIN_Z_ASPECT of the widest side (by hand: 0.1 x 2 km / 60 m =
    3.3, so 5), the factor in both depth labels; the 3D view's depth label clear of the top
    view's y label (they touched on a 2 km x 2 km x 60 m space)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    ext = tuple(float(e) for e in extent)
    assert vertical_exaggeration(np.array(ext)) == stretch
    assert stretch * ext[2] >= MIN_Z_ASPECT * max(ext[:2]) or stretch == 1
    sc = Scenario("flat", (0.0, 0.0, 0.0), ext, (0.05 * ext[0], 0.05 * ext[1], 0.5 * ext[2]),
                  (0.95 * ext[0], 0.95 * ext[1], 0.5 * ext[2]), 2)  # fmt: skip
    fig = paths_figure(sc, {"line": np.linspace(sc.start, sc.goal, 4)})
    FigureCanvasAgg(fig)
    fig.canvas.draw()
    ax3, top, side = fig.axes[:3]
    shown = "z depth (m)" if stretch == 1 else f"z depth (m, vertical ×{stretch})"
    assert ax3.get_zlabel() == side.get_ylabel() == shown
    assert side.get_aspect() == stretch and top.get_aspect() == 1
    renderer = fig.canvas.get_renderer()
    zlabel = ax3.zaxis.label.get_window_extent(renderer)
    ylabel = top.yaxis.label.get_window_extent(renderer)
    assert ylabel.x0 - zlabel.x1 > 20  # pixels between the two labels
