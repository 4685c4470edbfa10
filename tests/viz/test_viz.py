"""The interactive 3D view (auvopt.viz, `auvopt view`) without a browser: its traces, hover
texts, clearance marks and input checks against independent computations."""

import json
import os

import numpy as np
import plotly
import plotly.graph_objects as go
import pytest
from helpers import auvopt

from auvopt.planning.scenario import Box, Scenario, Sphere, load_scenario
from auvopt.sim import simulate
from auvopt.viz import ViewInputError, figure, read_view_inputs, to_html, waypoint_labels
from auvopt.viz.plotlyjs import GL3D_BUNDLE, bundle_version
from auvopt.viz.scene3d import (
    COMPILE_HINT,
    MAX_TICK_LABELS,
    N_FRAMES,
    nearest_obstacle_points,
    sphere_mesh,
)

RUNS_JSON = os.path.join(
    os.path.dirname(__file__), "..", "..", "docs", "results", "space1", "runs.json"
)


@pytest.fixture(scope="module")
def space1_flight():
    sc = load_scenario("space1")
    with open(RUNS_JSON, encoding="utf-8") as f:
        W = np.array(json.load(f)["runs"]["hybrid"][0]["waypoints"])  # a feasible path
    return sc, W, simulate(W, sc)


def test_waypoint_labels_hand_worked():
    # north 10 m (heading 0), then east and up 10 m: heading 90 deg, pitch atan2(10, 10)
    W = np.array([[0.0, 0.0, 5.0], [10.0, 0.0, 5.0], [10.0, 10.0, -5.0]])
    start, mid, goal = waypoint_labels(W)
    assert "x = 0.00 m, y = 0.00 m, z = 5.00 m" in start and "pitch θ out +0.0°" in start
    assert "x = 10.00 m, y = 0.00 m, z = 5.00 m" in mid
    assert "turn Δψ = +90.0°" in mid and "pitch θ in +0.0°, out +45.0°" in mid
    assert "goal" in goal and "pitch θ in +45.0°" in goal


def test_nearest_obstacle_points_against_dense_surface_samples():
    sc = Scenario(
        name="t", lower=(0, 0, 0), upper=(100, 100, 100), start=(1, 1, 1), goal=(99, 99, 99),
        n_waypoints=1, spheres=(Sphere((30.0, 30.0, 30.0), 10.0),),
        boxes=(Box((60.0, 50.0, 20.0), (80.0, 70.0, 40.0)),),
    )  # fmt: skip
    rng = np.random.default_rng(3)
    P = rng.uniform(0, 100, size=(200, 3))
    P[:5] = [[30, 30, 33], [70, 60, 30], [62, 60, 30], [45, 30, 30], [70, 60, 45]]  # some inside
    d, q = nearest_obstacle_points(P, sc)
    # dense samples of both surfaces
    u, v = np.meshgrid(np.linspace(0, 2 * np.pi, 400), np.linspace(0, np.pi, 200))
    S = np.c_[np.ravel(np.cos(u) * np.sin(v)), np.ravel(np.sin(u) * np.sin(v)), np.ravel(np.cos(v))]
    surf = [30.0 + 10.0 * S]
    g = np.linspace(0, 1, 60)
    a, b = np.meshgrid(g, g)
    a, b = a.ravel(), b.ravel()
    lo, hi = np.array([60.0, 50.0, 20.0]), np.array([80.0, 70.0, 40.0])
    for axis in range(3):
        o = [i for i in range(3) if i != axis]
        for side in (lo[axis], hi[axis]):
            F = np.empty((a.size, 3))
            F[:, axis] = side
            F[:, o[0]] = lo[o[0]] + a * (hi[o[0]] - lo[o[0]])
            F[:, o[1]] = lo[o[1]] + b * (hi[o[1]] - lo[o[1]])
            surf.append(F)
    surf = np.vstack(surf)
    dense = np.min(np.linalg.norm(P[:, None, :] - surf[None], axis=-1), axis=1)
    np.testing.assert_allclose(np.abs(d), dense, atol=0.4)
    np.testing.assert_allclose(np.linalg.norm(P - q, axis=1), np.abs(d), atol=1e-9)
    assert (d[:3] < 0).all() and d[3] > 0
    inside_sphere = np.linalg.norm(P - 30.0, axis=1) < 10.0
    inside_box = np.all((P > lo) & (P < hi), axis=1)
    np.testing.assert_array_equal(d < 0, inside_sphere | inside_box)


def test_figure_traces_depth_down_and_time_slider(space1_flight):
    sc, W, report = space1_flight
    fig = figure(sc, {"my plan": W}, track=report)
    names = [t.name for t in fig.data]
    assert names == [
        "space", "spheres", "boxes", "safety margin (5 m)", "start", "goal", "my plan",
        "smallest clearance: my plan", "flown trajectory", "smallest clearance: flown", "vehicle",
    ]  # fmt: skip
    by = {t.name: t for t in fig.data}
    assert by["safety margin (5 m)"].visible == "legendonly"
    z = fig.layout.scene.zaxis.range
    assert z[0] == sc.upper[2] and z[1] == sc.lower[2]  # depth drawn downward
    yt = fig.layout.scene.yaxis.tickvals  # evenly spaced, none on the corner at y = upper
    assert sc.lower[1] <= yt[0] and yt[-1] < sc.upper[1] and len(yt) >= 3
    assert len(set(np.round(np.diff(yt), 9))) == 1
    for ax in ("xaxis", "yaxis", "zaxis"):  # few labels: each is triangulated text in WebGL
        assert 2 <= len(fig.layout.scene[ax].tickvals) <= MAX_TICK_LABELS
    np.testing.assert_allclose(by["my plan"].x, W[:, 0])
    x, y, z = W[1]
    assert f"x = {x:.2f} m, y = {y:.2f} m, z = {z:.2f} m" in by["my plan"].text[1]
    # 8 obstacles: 5 spheres of 20 * 10 ring vertices and 2 poles, 3 boxes of 8
    assert len(by["spheres"].x) == 5 * 202 and len(by["boxes"].x) == 3 * 8
    # the slider moves the vehicle to the flown positions at the frames' times
    assert len(fig.frames) == N_FRAMES == len(fig.layout.sliders[0].steps)
    vehicle_index = names.index("vehicle")
    for fr in fig.frames[:: N_FRAMES // 6]:
        assert list(fr.traces) == [vehicle_index]
        k = int(np.argmin(np.abs(report.t - float(fr.name))))
        np.testing.assert_allclose(
            [fr.data[0].x[0], fr.data[0].y[0], fr.data[0].z[0]], report.states[k, :3], atol=1e-9
        )
    # colour = cross-track error; the smallest-clearance mark = the report's min clearance
    flown = by["flown trajectory"]
    assert flown.line.cmax == pytest.approx(report.cross_track.max())
    assert np.isin(flown.line.color, np.round(report.cross_track, 4)).all()
    mark = by["smallest clearance: flown"]
    p, q = np.array([mark.x, mark.y, mark.z]).T
    assert report.min_clearance > 0
    assert np.linalg.norm(p - q) == pytest.approx(report.min_clearance, abs=1e-9)
    assert f"{report.min_clearance:.2f} m" in mark.hovertext[0]


def test_sphere_mesh_is_closed_outward_and_on_the_spheres():
    c = np.array([[1.0, 2.0, 3.0], [-40.0, 5.0, 60.0]])
    r = np.array([2.0, 15.0])
    V, T = sphere_mesh(c, r, n_u=20, n_v=12)
    assert V.shape == (2 * (20 * 10 + 2), 3) and T.shape == (2 * 400, 3)
    owner = np.repeat([0, 1], 202)
    np.testing.assert_allclose(np.linalg.norm(V - c[owner], axis=1), r[owner], rtol=1e-12)
    edges = np.sort(np.concatenate([T[:, [0, 1]], T[:, [1, 2]], T[:, [2, 0]]]), axis=1)
    _, count = np.unique(edges, axis=0, return_counts=True)
    assert (count == 2).all()  # closed: each edge between two triangles, no sliver at a pole
    for k in range(2):
        P = V[T[k * 400 : (k + 1) * 400]] - c[k]
        normal = np.cross(P[:, 1] - P[:, 0], P[:, 2] - P[:, 0])
        assert (np.einsum("ij,ij->i", normal, P.mean(axis=1)) > 0).all()  # outward
        volume = np.einsum("ij,ij->i", P[:, 0], np.cross(P[:, 1], P[:, 2])).sum() / 6
        assert 0.95 < volume / (4 / 3 * np.pi * r[k] ** 3) < 1.0  # inscribed polyhedron


def test_plan_clearance_mark_against_dense_sampling(space1_flight):
    sc, W, _ = space1_flight
    fig = figure(sc, [W])
    mark = next(t for t in fig.data if t.name == "smallest clearance: path 1")
    p, q = np.array([mark.x, mark.y, mark.z]).T
    t = np.linspace(0, 1, 20_001)[:, None]
    dense = np.vstack([a + t * (b - a) for a, b in zip(W[:-1], W[1:], strict=True)])
    c, r = sc.sphere_arrays(inflated=False)
    ds = (np.linalg.norm(dense[:, None] - c[None], axis=-1) - r).min()
    lo, hi = sc.box_arrays(inflated=False)
    gap = np.maximum(lo[None] - dense[:, None], dense[:, None] - hi[None])
    db = (np.linalg.norm(np.maximum(gap, 0), axis=-1) + np.minimum(gap.max(-1), 0)).min()
    assert np.linalg.norm(p - q) == pytest.approx(min(ds, db), abs=0.05)


def test_compare_runs_json_draws_each_algorithms_best(tmp_path):
    v = read_view_inputs([RUNS_JSON])
    with open(RUNS_JSON, encoding="utf-8") as f:
        summary = {row["algorithm"]: row for row in json.load(f)["summary"]}
    assert v.scenario.name == "space1" and len(v.plans) == len(summary)
    for label in v.plans:
        algorithm = label.split(" seed ")[0]
        fitness = float(label.split("F = ")[1].rstrip(")"))
        assert fitness == pytest.approx(summary[algorithm]["best_fitness"], abs=5e-5)


def test_robust_record_draws_sampled_flights(tmp_path, space1_flight):
    sc, W, report = space1_flight
    plan = tmp_path / "plan.json"
    plan.write_text(json.dumps({"scenario_toml": sc.to_toml(), "waypoints": W.tolist()}))
    robust = tmp_path / "robust.json"
    flights = [report.states[::50, :3].tolist(), {"states": report.states[::70].tolist()}]
    robust.write_text(
        json.dumps(
            {"samples": 2, "seed": 4, "p_verified": 0.5, "p_verified_ci": [0.1, 0.9],
             "p_collision": 0.25, "clearance_quantiles": {"0.05": 1.0}, "trajectories": flights}
        )
    )  # fmt: skip
    v = read_view_inputs([plan, robust])
    fig = figure(v.scenario, v.plans, robust=v.robust)
    sampled = next(t for t in fig.data if t.name == "sampled flights (2)")
    n1, n2 = len(report.states[::50]), len(report.states[::70])
    assert len(sampled.x) == n1 + n2 + 2  # each flight ends in a gap
    assert "P(verified) = 0.500 [0.10, 0.90]" in fig.layout.title.text
    assert "P(collision) = 0.250" in fig.layout.title.text


def test_bad_inputs_name_the_file_and_key(tmp_path):
    sc = load_scenario("space1")
    cases = {
        "missing.json": None,
        "text.json": "not json",
        "list.json": "[1, 2]",
        "other.json": json.dumps({"hello": 1}),
        "badwp.json": json.dumps({"scenario_toml": sc.to_toml(), "waypoints": [[1, 2]]}),
    }
    for name, text in cases.items():
        if text is not None:
            (tmp_path / name).write_text(text)
        with pytest.raises(ViewInputError, match=name):
            read_view_inputs([tmp_path / name])
    good = tmp_path / "good.json"
    good.write_text(json.dumps({"scenario_toml": sc.to_toml(), "waypoints": [sc.start, sc.goal]}))
    other = tmp_path / "space2.json"
    sc2 = load_scenario("space2")
    other.write_text(
        json.dumps({"scenario_toml": sc2.to_toml(), "waypoints": [sc2.start, sc2.goal]})
    )
    with pytest.raises(ViewInputError, match="space2.json: scenario_toml = 'space2': differs"):
        read_view_inputs([good, other])
    track = tmp_path / "track.json"
    bad_track = {"t": [0, 1], "states": [[0] * 10] * 2, "cross_track": [0], "vertical": [0, 0]}
    track.write_text(json.dumps({**bad_track, "waypoints": [sc.start, sc.goal]}))
    with pytest.raises(ViewInputError, match="track.json: cross_track: expected 2 values"):
        read_view_inputs([good, track])
    track.write_text(
        json.dumps({**bad_track, "cross_track": [0, 0], "waypoints": [sc.start, sc.goal]})
    )
    with pytest.raises(ViewInputError, match="track.json: no scenario"):
        read_view_inputs([track])


def test_cli_view_writes_one_offline_page_or_nothing(tmp_path, space1_flight):
    sc, W, _ = space1_flight
    plan = tmp_path / "plan.json"
    plan.write_text(
        json.dumps({"scenario_toml": sc.to_toml(), "waypoints": W.tolist(), "algorithm": "x",
                    "seed": 3, "fitness": 1.25})
    )  # fmt: skip
    r = auvopt("view", plan, RUNS_JSON, "--out", tmp_path / "v.html")
    assert r.returncode == 0, r.stderr
    html = (tmp_path / "v.html").read_text(encoding="utf-8")
    assert GL3D_BUNDLE.read_text(encoding="utf-8") in html  # plotly.js embedded: opens offline
    assert '"name":"x seed 3 (F = 1.2500)"' in html and "hybrid seed" in html
    r = auvopt("view", plan, tmp_path / "nothere.json", "--out", tmp_path / "w.html")
    assert (
        r.returncode == 2 and r.stderr.count("\n") == 1 and "nothere.json: no such file" in r.stderr
    )
    r = auvopt("view", plan, "--out", tmp_path / "w.png")
    assert r.returncode == 2 and "expected an .html file" in r.stderr
    assert not (tmp_path / "w.html").exists() and not (tmp_path / "w.png").exists()
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".auvopt-")]


def test_to_html_is_self_contained(space1_flight):
    sc, W, _ = space1_flight
    fig = figure(sc, [W])
    html = to_html(fig)
    assert html.lower().startswith(("<html>", "<!doctype html>")) and 'id="auvopt-view"' in html
    assert "<script src" not in html  # nothing fetched: opens offline
    assert f"<title>{sc.name}: " in html
    gl3d = GL3D_BUNDLE.read_text(encoding="utf-8")
    # the installed plotly.py writes figures for the vendored bundle's plotly.js version
    assert bundle_version(gl3d) == plotly.offline.get_plotlyjs_version()
    assert gl3d in html and plotly.offline.get_plotlyjs() not in html
    # the bundle's script opens with V8's compile hint: a comment on the script's first line
    assert f"<script>{COMPILE_HINT}\n{gl3d}</script>" in html
    assert COMPILE_HINT.startswith("//# ") and "\n" not in COMPILE_HINT
    assert len(html) < len(gl3d) + 1_000_000


def test_to_html_falls_back_to_the_full_bundle(space1_flight, monkeypatch):
    sc, W, _ = space1_flight
    gl3d = GL3D_BUNDLE.read_text(encoding="utf-8")
    full = plotly.offline.get_plotlyjs()
    assert bundle_version(full) == plotly.offline.get_plotlyjs_version()
    with_bar = figure(sc, [W]).add_trace(go.Bar(x=[1, 2], y=[3, 4]))  # not a gl3d trace
    html = to_html(with_bar)
    assert full in html and gl3d not in html
    monkeypatch.setattr(plotly.offline, "get_plotlyjs_version", lambda: "0.0.1")
    html = to_html(figure(sc, [W]))  # another plotly.js version than the vendored one
    assert full in html and gl3d not in html
