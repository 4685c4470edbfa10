"""`auvopt view` pages opened in a real browser: Debian's headless Chromium driven by playwright
(``.ci/run`` installs both).  No console errors, the traces read from the page's graph div,
a real hover on a waypoint, the time slider, depth drawn downward and a screenshot that is not
blank, for a plan of every shipped scene, a tracked plan and a comparison.  Without the browser
the module skips (a failure under ``AUVOPT_REQUIRE_BROWSER=1``; tests/chromium.py)."""

import io
import json
from pathlib import Path

import numpy as np
import pytest
from chromium import chromium_page, open_view, require_browser
from matplotlib.image import imread

from auvopt.cli import main
from auvopt.experiments.runner import Budget, plan
from auvopt.planning.scenario import shipped_scenarios
from auvopt.viz import figure, read_view_inputs

require_browser(module=True)

RUNS_JSON = Path(__file__).resolve().parents[2] / "docs" / "results" / "space1" / "runs.json"
MAX_BYTES = 8_000_000

# screen position of a data point: plotly's own gl3d projection (model, view, projection)
PROJECT = """([x, y, z]) => {
  const gd = document.getElementById('auvopt-view');
  const scene = gd._fullLayout.scene._scene;
  const cam = scene.glplot.cameraParams, ds = scene.dataScale, fsl = scene.fullSceneLayout;
  const mul = (m, v) => { const o = [0, 0, 0, 0];
    for (let i = 0; i < 4; ++i) for (let j = 0; j < 4; ++j) o[j] += m[4 * i + j] * v[i];
    return o; };
  const v = [fsl.xaxis.r2l(x) * ds[0], fsl.yaxis.r2l(y) * ds[1], fsl.zaxis.r2l(z) * ds[2], 1];
  const p = mul(cam.projection, mul(cam.view, mul(cam.model, v)));
  const s = gd._fullLayout._size, dom = fsl.domain, r = gd.getBoundingClientRect();
  const w = s.w * (dom.x[1] - dom.x[0]), h = s.h * (dom.y[1] - dom.y[0]);
  return [r.left + s.l + dom.x[0] * s.w + (1 + p[0] / p[3]) * w / 2,
          r.top + s.t + (1 - dom.y[1]) * s.h + (1 - p[1] / p[3]) * h / 2];
}"""
TRACE_NAMES = "() => document.getElementById('auvopt-view').data.map(t => t.name)"


def auvopt(*args):
    """The command line in this process (its figures need no display)."""
    assert main([str(a) for a in args]) in (0, 3)


@pytest.fixture(scope="module")
def views(tmp_path_factory):
    """``{name: (html, [input JSON files])}``: a plan of every shipped scene (auvopt.PSO,
    small budget), the forest plan tracked by ``auvopt track``, space1 with a comparison."""
    root = tmp_path_factory.mktemp("views")
    out = {}
    for name in shipped_scenarios():
        p = root / f"{name}.json"
        p.write_text(json.dumps(plan(name, "pso", budget=Budget(n_evals=400)).to_dict()))
        out[name] = [p]
    auvopt("track", root / "forest.json", "--out", root / "track", "--json", root / "track.json")
    out["forest"].append(root / "track.json")
    out["space1 + compare"] = [root / "space1.json", RUNS_JSON]
    pages = {}
    for name, files in out.items():
        html = root / f"{name.replace(' ', '_')}.html"
        auvopt("view", *files, "--out", html)
        pages[name] = (html, files)
    return pages


@pytest.fixture(scope="module")
def page():
    with chromium_page() as p:
        yield p


def expected_names(files):
    v = read_view_inputs(files)
    return [t.name for t in figure(v.scenario, v.plans, track=v.track, robust=v.robust).data]


@pytest.mark.parametrize("name", [*shipped_scenarios(), "space1 + compare"])
def test_page_loads_without_errors_with_its_traces(page, views, name):
    html, files = views[name]
    page.errors.clear()
    open_view(page, html)
    names = page.evaluate(TRACE_NAMES)
    assert names == expected_names(files)
    scenario = read_view_inputs(files).scenario
    assert names[0] == "space" and "start" in names and "goal" in names
    assert ("spheres" in names) == bool(scenario.spheres) and ("boxes" in names) == bool(
        scenario.boxes
    )
    n_paths = len(read_view_inputs(files).plans)  # the plan, and one per compared algorithm
    assert sum(n.startswith("smallest clearance: ") for n in names) == n_paths + (name == "forest")
    page.wait_for_timeout(300)
    assert page.errors == []


def test_depth_is_drawn_downward_and_screenshot_not_blank(page, views):
    for name in shipped_scenarios():
        html, files = views[name]
        open_view(page, html)
        sc = read_view_inputs(files).scenario
        mid = (sc.lower_array + sc.upper_array) / 2
        _, y_top = page.evaluate(PROJECT, [mid[0], mid[1], sc.lower[2]])
        _, y_bottom = page.evaluate(PROJECT, [mid[0], mid[1], sc.upper[2]])
        assert y_bottom > y_top + 50, name  # deeper is lower on the screen
        img = imread(io.BytesIO(page.screenshot()), format="png")[..., :3]
        colours = np.unique((img * 255).astype(np.uint8).reshape(-1, 3), axis=0)
        not_white = np.mean(img.min(axis=-1) < 0.9)
        assert len(colours) > 500 and not_white > 0.02, name  # thin walls cover little
        if sc.spheres:  # shaded grey spheres
            grey = np.all(np.abs(img - img.mean(axis=-1, keepdims=True)) < 0.03, axis=-1)
            assert np.mean(grey & (img.mean(axis=-1) < 0.6)) > 0.002, name
        else:  # shaded brown boxes (red well above blue)
            brown = (img[..., 0] - img[..., 2] > 0.15) & (img.mean(axis=-1) < 0.7)
            assert np.mean(brown) > 0.002, name


def test_hovering_a_waypoint_shows_its_coordinates(page, views):
    html, files = views["space1"]
    open_view(page, html)
    for item in ("spheres", "boxes"):  # hide the obstacles by a click on their legend entry
        box = page.locator(".legendtext", has_text=item).first.bounding_box()
        page.mouse.click(box["x"] + box["width"] / 2, box["y"] + box["height"] / 2)
        page.wait_for_function(
            "() => document.getElementById('auvopt-view').data"
            f".find(t => t.name === '{item}').visible === 'legendonly'"
        )
        page.wait_for_timeout(400)  # longer than plotly's double-click delay
    W = json.loads(files[0].read_text())["waypoints"]
    for k in (1, 2):
        x, y = page.evaluate(PROJECT, W[k])
        page.mouse.move(x - 15, y - 15)
        page.mouse.move(x, y, steps=4)
        label = page.locator(".hovertext")
        label.first.wait_for(timeout=5_000)
        text = label.first.text_content()
        assert f"index {k}" in text
        assert f"x = {W[k][0]:.2f} m, y = {W[k][1]:.2f} m, z = {W[k][2]:.2f} m" in text
        assert "turn Δψ" in text and "pitch θ in" in text
    page.mouse.move(1, 1)


def test_forest_with_flight_is_small_and_its_slider_moves_the_vehicle(page, views):
    html, files = views["forest"]
    assert html.stat().st_size <= MAX_BYTES
    open_view(page, html)
    names = page.evaluate(TRACE_NAMES)
    k = names.index("vehicle")
    track = json.loads(files[1].read_text())
    start = page.evaluate(f"document.getElementById('auvopt-view').data[{k}].x[0]")
    assert start == pytest.approx(track["states"][0][0])
    # the WebGL canvas has the screen's pixels, not plotly's default of twice as many each way
    css_w, px_w, ratio = page.evaluate(
        "(() => { const c = document.querySelector('#auvopt-view canvas');"
        " return [c.clientWidth, c.width, window.devicePixelRatio]; })()"
    )
    assert px_w == pytest.approx(css_w * min(max(ratio, 1), 2), abs=1)
    box = page.locator(".slider-rail-rect").bounding_box()
    page.mouse.click(box["x"] + box["width"] - 2, box["y"] + box["height"] / 2)
    page.wait_for_function(
        f"() => document.getElementById('auvopt-view').data[{k}].x[0] !== {start}"
    )
    end = page.evaluate(f"['x', 'y', 'z'].map(a => document.getElementById('auvopt-view')"
                        f".data[{k}][a][0])")  # fmt: skip
    np.testing.assert_allclose(end, track["states"][-1][:3], atol=1e-6)
    assert page.errors == []
