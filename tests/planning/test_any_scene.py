"""Issue 26: every valid scene plans without a crash, and a failed plan says why.

- the polish's seabed model is the exact check's bilinear seabed on grids too coarse for its
  B-spline (a flat seabed, the seabed guide's 3 x 2 grid), so those scenes no longer crash it;
- every planner of the registry plans such a scene;
- a hypothesis test draws valid scenarios over every key of the format and runs ``auvopt plan``
  on each: exit 0 with a feasible path or exit 3 with the diagnosis, never anything else;
- a sealed goal and a too-small ``--waypoints`` give exit 3 and the diagnosis line;
- the harbour scene (``tests/data/harbour.toml``) plans, tracks and is verified.
"""

import contextlib
import io
import json
import math
import re
import tempfile
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from helpers import box, scene_toml, sphere, toml_text
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from auvopt import AUVPathProblem, Scenario, ScenarioError, load_scenario
from auvopt.cli import main
from auvopt.experiments.registry import ALGORITHMS
from auvopt.experiments.runner import Budget, plan
from auvopt.planning.diagnose import diagnose, obstructions
from auvopt.planning.polish import nlp_constraints, seabed_interpolant
from auvopt.planning.seabed import bilinear_depth

DATA = Path(__file__).parents[1] / "data"


def _latlon_axes(gx, gy, lat0, lon0):
    """Latitudes on the origin's meridian and longitudes on its parallel (at the surface) whose
    north / east coordinates in pymap3d's WGS84 local NED plane are ``gx`` / ``gy`` (m): what a
    GEBCO-style grid about that origin holds. Newton steps on pymap3d's own forward map."""
    import pymap3d

    gx, gy = np.asarray(gx, dtype=float), np.asarray(gy, dtype=float)
    lat = lat0 + np.degrees(gx / 6.371e6)
    lon = lon0 + np.degrees(gy / (6.371e6 * math.cos(math.radians(lat0))))
    for _ in range(4):
        n = pymap3d.geodetic2ned(lat, 0 * lat + lon0, 0 * lat, lat0, lon0, 0.0)[0]
        e = pymap3d.geodetic2ned(0 * lon + lat0, lon, 0 * lon, lat0, lon0, 0.0)[1]
        lat = lat + np.degrees(gx - n) / 6.36e6
        lon = lon + np.degrees(gy - e) / (6.37e6 * math.cos(math.radians(lat0)))
    return lat, lon


BASE = scene_toml(name="small-grid", upper=(500, 500, 100), start=(20, 30, 40), goal=(480, 470, 50),
                  waypoints=4, safety_margin=3.0, min_depth=5.0, min_altitude=8.0,
                  obstacles=[sphere((250, 250, 45), 50),
                             box((120, 300, 0), (180, 420, 100))])  # fmt: skip
SEABEDS = {
    "flat": "[seabed]\ndepth = 90.0\n",
    "guide 3x2": (  # the seabed guide's own example
        "[seabed]\nx = [0.0, 250.0, 500.0]\ny = [0.0, 500.0]\n"
        "depth = [[100.0, 100.0], [40.0, 70.0], [120.0, 150.0]]\n"
    ),
    "tilted 2x2": "[seabed]\nx = [0.0, 500.0]\ny = [0.0, 500.0]\n"
    "depth = [[95.0, 70.0], [80.0, 60.0]]\n",
    "2x5": "[seabed]\nx = [0.0, 500.0]\ny = [0.0, 125.0, 250.0, 375.0, 500.0]\n"
    "depth = [[95.0, 70.0, 90.0, 80.0, 99.0], [80.0, 60.0, 85.0, 75.0, 66.0]]\n",
    "no seabed, margins only": "",
}


def _run(*argv):
    """``auvopt ARGV`` in this process: (exit status, stdout, stderr)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main([str(a) for a in argv])
    return rc, out.getvalue(), err.getvalue()


# --- the polish's seabed model --------------------------------------------------------------
@pytest.mark.parametrize("name", list(SEABEDS))
def test_polish_seabed_constraints_are_the_exact_seabed_on_small_grids(name):
    """The NLP's seabed rows are ``b(p) - z(p)`` at the segment samples, with ``b`` the
    scenario's own bilinear seabed (no spline approximation on these grids)."""
    sc = Scenario.from_toml(BASE + SEABEDS[name])
    p = AUVPathProblem(sc)
    rng = np.random.default_rng(3)
    x = rng.uniform(p.xl, p.xu)
    g, lbg, _ = nlp_constraints(p, x)
    W = p.decode(x)
    samples = 16
    pts = np.array(
        [
            W[s] + (k / samples) * (W[s + 1] - W[s])
            for s in range(len(W) - 1)
            for k in range(int(s == 0), samples)
        ]
    )
    if sc.seabed is None:  # the floor of the space
        bed = np.full(len(pts), sc.upper[2])
    else:
        bed = sc.seabed.depth_at(pts[:, 0], pts[:, 1])
    np.testing.assert_allclose(g[-len(pts) :], bed - pts[:, 2], rtol=0, atol=1e-9)
    np.testing.assert_allclose(lbg[-len(pts) :], sc.min_altitude + 0.5)


def test_interpolant_choice():
    gx, gy = np.array([0.0, 1.0, 2.0, 3.0]), np.array([0.0, 1.0, 2.0, 3.0, 4.0])
    assert seabed_interpolant(gx, gy, np.full((4, 5), 7.0)) == "constant"
    assert seabed_interpolant(gx, gy, np.arange(20.0).reshape(4, 5)) == "bspline"
    assert seabed_interpolant(gx[:3], gy, np.arange(15.0).reshape(3, 5)) == "linear"


@pytest.mark.parametrize("name", ["flat", "guide 3x2"])
def test_polish_keeps_a_feasible_path_feasible_on_small_grids(name):
    """The polish of the straight line over a coarse seabed returns an exactly feasible path
    (the scene's straight line cuts the sphere, so the NLP has to move it)."""
    sc = Scenario.from_toml(BASE + SEABEDS[name])
    r = plan(sc, "line-polish", budget=Budget(n_evals=3000), seed=1)
    assert r.feasible and r.report.V == 0.0


@pytest.mark.parametrize("seabed", ["flat", "guide 3x2"])
def test_every_registry_planner_plans_a_small_grid_scene(seabed):
    """No planner of the registry raises on a flat seabed or the guide's 3 x 2 grid with both
    margins; each returns a path from start to goal inside the space, its report the exact
    evaluation's."""
    sc = Scenario.from_toml(BASE + SEABEDS[seabed])
    for name in ALGORITHMS:
        r = plan(sc, name, budget=Budget(n_evals=600), pop_size=20, seed=1)
        W = r.waypoints
        np.testing.assert_array_equal(W[0], sc.start_array)
        np.testing.assert_array_equal(W[-1], sc.goal_array)
        assert np.all(W >= sc.lower_array - 1e-9) and np.all(W <= sc.upper_array + 1e-9), name
        p = AUVPathProblem(sc, n_waypoints=len(W) - 2)
        assert p.report(W[1:-1].ravel()).V == pytest.approx(r.report.V, abs=1e-12), name


# --- any valid scene --------------------------------------------------------------------------
def _vec(v):
    return "[" + ", ".join(repr(float(a)) for a in v) + "]"


@st.composite
def scenes(draw):
    """A valid scenario as (TOML text, {file name: xarray Dataset}) over every key of the
    format: space, start/goal, waypoints, margins, angle limits, min_depth, min_altitude, every
    seabed kind (none, flat, an inline grid of any size >= 2, NetCDF depth or elevation on x/y,
    NetCDF elevation on lat/lon), every
    current kind (none, uniform, layers, NetCDF on x/y, x/y/depth or time/x/y), spheres and
    boxes, and now and then a full wall with or without a gap."""
    f = st.floats
    lo = np.array([draw(f(-100, 100)), draw(f(-100, 100)), draw(st.sampled_from([0.0, 5.0]))])
    size = np.array([draw(f(150, 500)), draw(f(150, 500)), draw(f(40, 120))])
    hi = lo + size
    Z = hi[2]
    files = {}
    bed = draw(st.sampled_from(["none", "flat", "grid", "netcdf", "netcdf-latlon"]))
    seabed_text, depth_at = "", lambda px, py: hi[2]
    if bed == "flat":
        d = draw(f(0.6 * Z, 1.4 * Z))
        seabed_text, depth_at = f"[seabed]\ndepth = {d!r}\n", lambda px, py: d
    elif bed.startswith(("grid", "netcdf")):
        nx, ny = draw(st.integers(2, 6)), draw(st.integers(2, 6))
        gx = np.linspace(lo[0] - draw(f(0, 20)), hi[0] + draw(f(0, 20)), nx)
        gy = np.linspace(lo[1] - draw(f(0, 20)), hi[1] + draw(f(0, 20)), ny)
        gd = np.array(draw(st.lists(f(0.6 * Z, 1.4 * Z), min_size=nx * ny, max_size=nx * ny)))
        gd = gd.reshape(nx, ny)

        def depth_at(px, py, gx=gx, gy=gy, gd=gd):
            return float(bilinear_depth(gx, gy, gd, px, py))

        if bed == "grid":
            rows = ", ".join(_vec(r) for r in gd)
            seabed_text = f"[seabed]\nx = {_vec(gx)}\ny = {_vec(gy)}\ndepth = [{rows}]\n"
        elif bed == "netcdf":
            var = draw(st.sampled_from(["depth", "elevation"]))
            sign = 1.0 if var == "depth" else -1.0
            files["bed.nc"] = xr.Dataset({var: (("x", "y"), sign * gd)}, coords={"x": gx, "y": gy})
            seabed_text = '[seabed]\nfile = "bed.nc"\n'
        else:  # GEBCO style: elevation on lat/lon about an origin, nodes mapped back to gx, gy
            # (with rounding: a grid drawn to the space's edges may miss them by ~1e-11 m)
            lat0, lon0 = draw(f(-70, 70)), draw(f(-180, 180))
            lat, lon = _latlon_axes(gx, gy, lat0, lon0)
            files["bed.nc"] = xr.Dataset(
                {"elevation": (("lat", "lon"), -gd)}, coords={"lat": lat, "lon": lon}
            )
            seabed_text = f'[seabed]\nfile = "bed.nc"\norigin = [{lat0!r}, {lon0!r}]\n'
    min_depth = draw(st.sampled_from([0.0, draw(f(0, 8))]))
    min_alt = draw(st.sampled_from([0.0, draw(f(0, 8))]))
    margin = draw(f(0, 8))

    def point(fx):
        x = lo[0] + fx * size[0]
        y = lo[1] + draw(f(0.05, 0.95)) * size[1]
        top = max(min_depth, lo[2])
        bottom = min(hi[2], depth_at(x, y) - min_alt)
        assume(bottom - top > 1.0)
        return np.array([x, y, top + draw(f(0.1, 0.9)) * (bottom - top)])

    start, goal = point(draw(f(0.03, 0.3))), point(draw(f(0.7, 0.97)))
    if draw(st.booleans()):
        start, goal = goal, start
    obstacles = []
    for _ in range(draw(st.integers(0, 4))):
        c = lo + np.array([draw(f(0, 1)) for _ in range(3)]) * size
        r = draw(f(5, 0.25 * min(size[0], size[1])))
        if min(np.linalg.norm(start - c), np.linalg.norm(goal - c)) > r + margin + 1.0:
            obstacles.append(f'[[obstacles]]\ntype = "sphere"\ncenter = {_vec(c)}\nradius = {r!r}')
    for _ in range(draw(st.integers(0, 3))):
        a = lo + np.array([draw(f(0, 0.9)) for _ in range(3)]) * size
        b = a + np.array([draw(f(0.02, 0.5)) for _ in range(3)]) * size
        free = all(np.any((p <= a - margin - 1.0) | (p >= b + margin + 1.0)) for p in (start, goal))
        if free:
            obstacles.append(f'[[obstacles]]\ntype = "box"\nlower = {_vec(a)}\nupper = {_vec(b)}')
    if draw(st.integers(0, 3)) == 0:  # a full wall between start and goal, with or without a gap
        xm = 0.5 * (start[0] + goal[0])
        t = 0.02 * size[0]
        gap = draw(f(0, 0.4))
        g0 = lo[1] + draw(f(0, 1 - gap)) * size[1]
        spans = (
            [(lo[1] - 1, g0), (g0 + gap * size[1], hi[1] + 1)]
            if gap > 0
            else [(lo[1] - 1, hi[1] + 1)]
        )
        for y0, y1 in spans:
            if y1 - y0 > 1.0:
                a, b = [xm - t, y0, lo[2] - 1], [xm + t, y1, hi[2] + 1]
                obstacles.append(
                    f'[[obstacles]]\ntype = "box"\nlower = {_vec(a)}\nupper = {_vec(b)}'
                )
    kind = draw(st.sampled_from(["none", "uniform", "layers", "netcdf"]))
    speed = st.floats(-0.5, 0.5)
    current = ""
    if kind == "uniform":
        current = f"[current]\nuniform = {_vec([draw(speed), draw(speed), 0.0])}\n"
    elif kind == "layers":
        depths = [lo[2], *sorted(draw(st.lists(f(lo[2] + 1, hi[2] - 1), max_size=2))), hi[2]]
        depths = sorted(set(depths))
        current = "".join(
            f"[[current.layers]]\ndepth = {float(d)!r}\n"
            f"velocity = {_vec([draw(speed), draw(speed), 0.0])}\n"
            for d in depths
        )
    elif kind == "netcdf":
        cx = np.linspace(lo[0] - 10, hi[0] + 10, draw(st.integers(2, 4)))
        cy = np.linspace(lo[1] - 10, hi[1] + 10, draw(st.integers(2, 4)))
        dims, coords, shape = ("x", "y"), {"x": cx, "y": cy}, (len(cx), len(cy))
        extra = draw(st.sampled_from(["", "depth", "time"]))
        if extra == "depth":
            cz = np.linspace(lo[2], hi[2], 3)
            dims, coords, shape = ("x", "y", "depth"), {**coords, "depth": cz}, (*shape, 3)
        elif extra == "time":  # a tidal field: two snapshots an hour apart (s)
            times = np.array([0.0, 3600.0])
            dims, coords, shape = ("time", "x", "y"), {**coords, "time": times}, (2, *shape)
        rng = np.random.default_rng(draw(st.integers(0, 2**16)))
        ds = xr.Dataset(
            {v: (dims, rng.uniform(-0.4, 0.4, shape)) for v in ("vo", "uo")}, coords=coords
        )
        for v in ds.data_vars:
            ds[v].attrs["units"] = "m/s"
        files["cur.nc"] = ds
        current = '[current]\nfile = "cur.nc"\n'
    text = (
        f'name = "drawn"\n[space]\nlower = {_vec(lo)}\nupper = {_vec(hi)}\n[mission]\n'
        f"start = {_vec(start)}\ngoal = {_vec(goal)}\n"
        f"waypoints = {draw(st.integers(1, 8))}\nsafety_margin = {margin!r}\n"
        f"max_turn_deg = {draw(f(15, 180))!r}\nmax_pitch_deg = {draw(f(10, 90))!r}\n"
        f"min_depth = {min_depth!r}\nmin_altitude = {min_alt!r}\n"
        + seabed_text
        + current
        + "\n".join(obstacles)
        + "\n"
    )
    return text, files


@settings(
    max_examples=30,
    derandomize=True,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
)
@given(scenes())
def test_auvopt_plan_on_any_valid_scene_gives_a_path_or_exit_3(scene):
    text, files = scene
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        for name, ds in files.items():
            ds.to_netcdf(tmp / name)
        path = tmp / "drawn.toml"
        path.write_text(text)
        load_scenario(path)  # the strategy draws valid scenes only: a ScenarioError is its bug
        rc, out, err = _run("plan", path, "--evals", 1500, "--pop", 20, "--no-figures",
                            "--out", tmp / "out")  # fmt: skip
        assert rc in (0, 3), f"exit {rc}: {err}\n{text}"
        data = json.loads((tmp / "out" / "plan.json").read_text())
    assert data["feasible"] is (rc == 0)
    if rc == 3:
        d = data["diagnosis"]
        assert d["line"] in err
        assert math.fsum(o["violation"] for o in d["obstructions"]) == pytest.approx(
            d["V"], rel=1e-9, abs=1e-12
        )
    else:
        assert data["report"]["V"] <= 1e-9 and "diagnosis" not in data


# --- the diagnosis ----------------------------------------------------------------------------
_SHELL = [  # a closed box shell around the goal: walls 10 m thick
    ([180, 180, 10], [260, 190, 90]),
    ([180, 250, 10], [260, 260, 90]),
    ([180, 180, 10], [190, 260, 90]),
    ([250, 180, 10], [260, 260, 90]),
    ([180, 180, 10], [260, 260, 20]),
    ([180, 180, 80], [260, 260, 90]),
]
SEALED = scene_toml(name="sealed", upper=(300, 300, 100), start=(20, 20, 50), goal=(220, 220, 50),
                    waypoints=4, safety_margin=2.0,
                    obstacles=[box(a, b) for a, b in _SHELL])  # fmt: skip
# two full-height walls, the first open at the east end, the second at the west end
ZIGZAG = scene_toml(name="zigzag", upper=(400, 300, 60), start=(20, 150, 30), goal=(380, 150, 30),
                    waypoints=1, safety_margin=3.0,
                    obstacles=[box((120, 0, 0), (130, 250, 60)),
                               box((270, 50, 0), (280, 300, 60))])  # fmt: skip


def test_a_sealed_goal_exits_3_and_says_so(tmp_path):
    (tmp_path / "sealed.toml").write_text(SEALED)
    rc, _, err = _run("plan", tmp_path / "sealed.toml", "--evals", 3000, "--no-figures",
                      "--out", tmp_path)  # fmt: skip
    assert rc == 3
    assert "no feasible path" in err and "the goal may be sealed off" in err
    assert re.search(r"\d[\d.]* m inside box \d", err)  # the shell stands in the way
    d = json.loads((tmp_path / "plan.json").read_text())["diagnosis"]
    assert d["routes"] == 0 and d["feasible_waypoints"] is None and d["line"] in err


def test_too_few_waypoints_exit_3_with_a_count_that_works(tmp_path):
    (tmp_path / "zigzag.toml").write_text(ZIGZAG)
    rc, _, err = _run("plan", tmp_path / "zigzag.toml", "--evals", 3000, "--no-figures",
                      "--out", tmp_path)  # fmt: skip
    assert rc == 3
    found = re.search(r"try --waypoints (\d+)", err)
    assert found, err
    k = int(found.group(1))
    assert k > 1
    d = json.loads((tmp_path / "plan.json").read_text())["diagnosis"]
    assert d["routes"] >= 1 and d["feasible_waypoints"] == k
    # the path behind the suggestion, checked by dense sampling against the walls as written
    W = np.array(d["path"])
    assert W.shape == (k + 2, 3)
    P = np.concatenate(
        [a + np.linspace(0, 1, 2000)[:, None] * (b - a) for a, b in zip(W[:-1], W[1:], strict=True)]
    )
    for lo, hi in (([120, 0, 0], [130, 250, 60]), ([270, 50, 0], [280, 300, 60])):
        lo, hi = np.array(lo) - 3.0, np.array(hi) + 3.0
        assert not np.any(np.all((P > lo + 1e-6) & (P < hi - 1e-6), axis=1))
    h = np.diff(W, axis=0)
    heading = np.arctan2(h[:, 1], h[:, 0])
    turn = np.abs((np.diff(heading) + np.pi) % (2 * np.pi) - np.pi)
    assert np.degrees(turn).max() <= 60.0 + 1e-6
    # the suggestion holds: with k waypoints the plan is feasible
    rc, _, err = _run("plan", tmp_path / "zigzag.toml", "--waypoints", k, "--evals", 10000,
                      "--no-figures", "--out", tmp_path / "k")  # fmt: skip
    assert rc == 0, err


def test_obstructions_are_the_parts_of_v_by_hand():
    """A straight path through one sphere and too steep a leg: hand-worked parts."""
    text = scene_toml(name="h", upper=(200, 100, 100), start=(10, 50, 50), goal=(190, 50, 50),
                      waypoints=1, safety_margin=2.0, max_pitch_deg=30.0, min_depth=45.0,
                      obstacles=[sphere((140, 56, 25), 8)])  # fmt: skip
    sc = Scenario.from_toml(text)
    p = AUVPathProblem(sc)
    # waypoint 80 m on: legs of 80 m and 100 m; it climbs 50 m to z = 0 on the first leg
    x = np.array([90.0, 50.0, 0.0])
    parts = {o.kind: o for o in obstructions(p, x)}
    # leg 1 pitch atan(50 / 80) beyond 30 deg; leg 2 atan(50 / 100) = 26.6 deg: within
    assert parts["pitch"].amount == pytest.approx(math.degrees(math.atan2(50, 80)) - 30.0)
    assert "leg 1" in parts["pitch"].what
    # above 45 m depth: from z = 45 on leg 1 (the last 5 / 50 of it) to z = 45 on leg 2 (the
    # first 45 / 50 of it)
    leg1, leg2 = math.hypot(80, 50), math.hypot(100, 50)
    assert parts["depth"].amount == pytest.approx(leg1 * 45 / 50 + leg2 * 45 / 50)
    # the sphere (radius 8 + 2) 6 m beside leg 2's midpoint: a chord of 2 sqrt(10² - 6²) = 16 m
    assert parts["obstacle"].what == "sphere 0"
    assert parts["obstacle"].amount == pytest.approx(16.0)
    assert "turn" not in parts
    rep = p.report(x)
    assert math.fsum(o.violation for o in obstructions(p, x)) == pytest.approx(rep.V, rel=1e-12)
    assert not diagnose(sc, p.decode(x), roadmap=False).routes


# --- the harbour scene ------------------------------------------------------------------------
def test_the_harbour_scene_plans_tracks_and_is_verified(tmp_path):
    """Three spheres, two quays, a flat 70 m seabed, both margins and a tidal current (the
    scene that crashed the polish): planned by the default planner, then tracked as a newcomer
    runs it (no --guidance: ILOS, the default in a current, docs/guide/currents.md) and
    verified."""
    rc, out, err = _run("plan", DATA / "harbour.toml", "--no-figures", "--out", tmp_path)
    assert rc == 0, err
    plan_json = json.loads((tmp_path / "plan.json").read_text())
    assert plan_json["feasible"] and plan_json["report"]["V"] == 0.0
    rc, out, err = _run("track", tmp_path / "plan.json", "--no-figures")
    assert rc == 0, out + err
    track = json.loads((tmp_path / "track.json").read_text())
    assert track["verified"] is True and track["settings"]["guidance"] == "ilos"
    assert "goal reached" in out and "verified yes" in out


def test_obstructions_split_the_current_violation_by_leg():
    """Travel-time objective in a 2 m/s head current (faster than the vehicle's 1.5 m/s): every
    leg heading north fails; the legs' parts are the problem's V_C, summed."""
    text = scene_toml(name="c", upper=(300, 300, 100), start=(10, 150, 50), goal=(290, 150, 50),
                      waypoints=2) + "[current]\nuniform = [-2.0, 0.0, 0.0]\n"  # fmt: skip
    p = AUVPathProblem(Scenario.from_toml(text), objective="time")
    x = np.array([100.0, 150.0, 50.0, 200.0, 150.0, 50.0])
    parts = obstructions(p, x)
    assert sorted(o.what for o in parts if o.kind == "current") == ["leg 1", "leg 2", "leg 3"]
    t = p.terms(x[None])
    assert math.fsum(o.violation for o in parts) == pytest.approx(t["V"][0], rel=1e-12)
    assert t["V_C"][0] > 0


def test_a_lat_lon_seabed_drawn_to_the_space_edges_is_accepted(tmp_path):
    """lat/lon nodes computed from the space's own edges map back to metres with rounding of
    about 1e-11 m, short of the edge on some axes: still a grid that covers the space."""
    lat0, lon0 = -11.926520317795124, -152.8310951153988
    lo, hi = np.array([25.32323346610299, 5.517582180993557]), np.array([363.3956, 377.9397])
    gx, gy = np.linspace(lo[0], hi[0], 3), np.linspace(lo[1], hi[1], 4)
    lat, lon = _latlon_axes(gx, gy, lat0, lon0)
    xr.Dataset(
        {"elevation": (("lat", "lon"), -np.full((3, 4), 40.0))}, coords={"lat": lat, "lon": lon}
    ).to_netcdf(tmp_path / "bed.nc")
    text = toml_text({
        "space": {"lower": [*lo.tolist(), 0.0], "upper": [*hi.tolist(), 30.0]},
        "mission": {"start": [50.0, 50.0, 10.0], "goal": [300.0, 300.0, 10.0], "waypoints": 2},
        "seabed": {"file": "bed.nc", "origin": [lat0, lon0]},
    })  # fmt: skip
    (tmp_path / "s.toml").write_text(text)
    sc = load_scenario(tmp_path / "s.toml")
    assert np.max(np.abs(sc.seabed.x - gx)) < 1e-8
    # a grid that really falls short (by 1 cm) is still rejected
    xr.Dataset(
        {"elevation": (("lat", "lon"), -np.full((3, 4), 40.0))},
        coords={"lat": _latlon_axes(gx - [0, 0, 0.01], gy, lat0, lon0)[0], "lon": lon},
    ).to_netcdf(tmp_path / "bed.nc")
    with pytest.raises(ScenarioError, match="cover the space"):
        load_scenario(tmp_path / "s.toml")
