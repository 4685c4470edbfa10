"""Broad phase: the grid gives the brute force's answers, bit for bit.

Independent references: the numba brute-force kernel (every obstacle), the numpy reference of
:mod:`auvopt.planning.geometry`, and dense sampling along the segments.
"""

import importlib.metadata

import numba
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from auvopt import AUVPathProblem, load_scenario
from auvopt.benchmarks.scenes import random_sphere_scene
from auvopt.planning import broadphase, distance, geometry, kernel, threads
from auvopt.planning.broadphase import BROADPHASE_FROM, build_grid
from auvopt.planning.scenario import shipped_scenarios


def _obstacles(seed, n_sph, n_box, extent=100.0, size=15.0):
    rng = np.random.default_rng(seed)
    sc = rng.uniform(0, extent, (n_sph, 3))
    sr = rng.uniform(0.5, size, n_sph)
    lo = rng.uniform(0, extent, (n_box, 3))
    hi = lo + rng.uniform(0.5, size, (n_box, 3))
    return sc, sr, lo, hi


def _paths(seed, n, n_pts, extent=100.0):
    rng = np.random.default_rng(seed)
    W = rng.uniform(-10, extent + 10, (n, n_pts, 3))
    # degenerate and axis-parallel segments, grid-aligned coordinates
    W[0, 1] = W[0, 0]
    W[1, 1, 1:] = W[1, 0, 1:]
    W[2, :, 2] = 50.0
    W[3] = np.round(W[3] / 10.0) * 10.0
    return W


@settings(max_examples=25, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    n_sph=st.integers(0, 120),
    n_box=st.integers(0, 120),
    cell=st.one_of(st.none(), st.floats(0.5, 200.0)),
    centre=st.one_of(st.none(), st.tuples(st.floats(0.5, 200.0), st.floats(0.5, 200.0))),
)
def test_inside_length_is_bit_identical_to_brute_force(seed, n_sph, n_box, cell, centre):
    sc, sr, lo, hi = _obstacles(seed, n_sph, n_box)
    grid = build_grid(sc, sr, lo, hi, cell_size=cell, centre_size=centre)
    W = _paths(seed + 1, 12, 5)
    brute = kernel.evaluate_paths(W, sc, sr, lo, hi, 1.0, 1.0)[:, 2]
    assert np.array_equal(grid.path_inside_length(W), brute)
    ref = geometry.path_terms(W, sc, sr, lo, hi, 1.0, 1.0).collision_length
    np.testing.assert_allclose(grid.path_inside_length(W), ref, rtol=0, atol=1e-10)


def test_segments_along_cell_faces_and_through_corners():
    # a grid of unit cubes touching each other: segments along faces and through corners
    g = np.arange(0.0, 10.0, 2.0)
    lo = np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3)
    hi = lo + 1.0
    sc, sr = np.zeros((0, 3)), np.zeros(0)
    grid = build_grid(sc, sr, lo, hi, cell_size=1.0)
    A = np.array([[0.5, 0.5, -1.0], [0.0, 0.0, 0.0], [0.5, -1, 0.5], [1.0, 1.0, 1.0], [0, 0, 0]])
    B = np.array([[0.5, 0.5, 11.0], [9.0, 9.0, 9.0], [0.5, 11, 0.5], [1.0, 1.0, 9.0], [1, 1, 1]])
    got = grid.segment_inside_length(A, B)
    ref = distance.box_inside_length(A, B, lo, hi).sum(-1)
    np.testing.assert_allclose(got, ref, atol=1e-12)
    assert got[0] == pytest.approx(5.0) and got[2] == pytest.approx(5.0)
    assert got[4] == pytest.approx(np.sqrt(3.0))


def test_batch_query_matches_dense_sampling():
    sc, sr, lo, hi = _obstacles(3, 100, 100)
    grid = build_grid(sc, sr, lo, hi)
    rng = np.random.default_rng(4)
    A = rng.uniform(0, 100, (30, 3))
    B = rng.uniform(0, 100, (30, 3))
    t = (np.arange(4000) + 0.5) / 4000
    P = A[:, None] + t[:, None] * (B - A)[:, None]
    in_s = (np.linalg.norm(P[:, :, None] - sc, axis=-1) < sr).sum(-1)
    in_b = np.all((P[:, :, None] > lo) & (P[:, :, None] < hi), axis=-1).sum(-1)
    sampled = (in_s + in_b).mean(axis=1) * np.linalg.norm(B - A, axis=1)
    np.testing.assert_allclose(grid.segment_inside_length(A, B), sampled, atol=0.5)
    with pytest.raises(ValueError, match="expected two"):
        grid.segment_inside_length(A, B[:3])


@pytest.mark.parametrize("name", shipped_scenarios())
def test_shipped_scenes_identical_with_and_without_grid(name):
    sc = load_scenario(name)
    default = AUVPathProblem(sc, broadphase="none")  # today's code path
    grid = AUVPathProblem(sc, broadphase="grid")
    assert AUVPathProblem(sc).broadphase == (
        "grid" if sc.n_obstacles >= BROADPHASE_FROM else "none"
    )
    rng = np.random.default_rng(0)
    X = rng.uniform(default.xl, default.xu, (3000, default.n_var))  # parallel kernel too
    a, b = default.terms(X), grid.terms(X)
    for key in a:
        assert np.array_equal(a[key], b[key]), key
    np.testing.assert_array_equal(default.clearances(X[:64]), grid.clearances(X[:64]))


@pytest.mark.parametrize("parallel", [True, False])
def test_path_terms_are_the_kernels_for_every_batch_size(monkeypatch, parallel):
    """The grid's one-pass terms (serial, and split over the cores from PARALLEL_FROM paths on)
    equal the brute-force kernel's in all five columns, bit for bit; a path with a non-finite
    coordinate gets NaN in each."""
    if not parallel:
        monkeypatch.setattr(broadphase, "PARALLEL_FROM", 10**9)
        monkeypatch.setattr(broadphase, "PARALLEL_FROM_BARRIER", 10**9)
    sc, sr, lo, hi = _obstacles(4, 300, 30)
    grid = build_grid(sc, sr, lo, hi)
    for n in (4, 7, 8, 40, 2100):
        W = _paths(n, n, 6)
        ref = kernel.evaluate_paths(W, sc, sr, lo, hi, 0.6, 0.4)
        assert np.array_equal(grid.path_terms(W, 0.6, 0.4), ref), n
        assert np.array_equal(grid.path_inside_length(W), ref[:, 2]), n
    W[3, 2, 1] = np.nan
    got = grid.path_terms(W, 0.6, 0.4)
    assert np.isnan(got[3]).all() and np.array_equal(got[4:], ref[4:])


def test_numba_runs_on_tbb_when_the_wheel_is_installed():
    """pip's tbb wheel (a dependency on x86-64) is loaded from the environment's lib folder,
    where the dynamic loader does not look by itself, so numba's parallel regions steal work;
    without it the small batches stay serial."""
    try:
        importlib.metadata.version("tbb")
    except importlib.metadata.PackageNotFoundError:  # no wheel for this platform: barrier layers
        assert threads.work_stealing() is False
        return
    assert threads.work_stealing() is True
    assert numba.threading_layer() == "tbb"


def test_large_scene_problem_uses_grid_and_matches_brute_force():
    sc = random_sphere_scene(3000, seed=2, n_waypoints=4)
    auto, none = AUVPathProblem(sc), AUVPathProblem(sc, broadphase="none")
    assert auto.broadphase == "grid" and none.grid is None
    rng = np.random.default_rng(1)
    X = rng.uniform(auto.xl, auto.xu, (200, auto.n_var))
    for key, v in auto.terms(X).items():
        assert np.array_equal(v, none.terms(X)[key]), key
    with pytest.raises(ValueError, match="broadphase = 'bvh'"):
        AUVPathProblem(sc, broadphase="bvh")


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n_sph=st.integers(0, 80), n_box=st.integers(0, 80))
def test_path_clearance_matches_reference(seed, n_sph, n_box):
    sc, sr, lo, hi = _obstacles(seed, n_sph, n_box, size=4.0)
    grid = build_grid(sc, sr, lo, hi)
    rng = np.random.default_rng(seed)
    P = rng.uniform(-300, 400, (10, 3))  # far outside too: the search radius has to grow
    W = np.stack([P, P + rng.normal(0, 5, (10, 3)), P + rng.normal(0, 9, (10, 3))], axis=1)
    ref = geometry.path_clearance(W, sc, sr, lo, hi)
    np.testing.assert_allclose(grid.path_clearance(W), ref, rtol=0, atol=1e-9)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n_sph=st.integers(0, 80), n_box=st.integers(0, 80))
def test_min_signed_distance_matches_dense_formula(seed, n_sph, n_box):
    sc, sr, lo, hi = _obstacles(seed, n_sph, n_box)
    grid = build_grid(sc, sr, lo, hi)
    P = np.random.default_rng(seed).uniform(-200, 300, (40, 3))
    d = [np.linalg.norm(P[:, None] - sc, axis=-1) - sr] if n_sph else []
    if n_box:
        q = np.maximum(lo - P[:, None], P[:, None] - hi)
        d.append(np.linalg.norm(np.maximum(q, 0), axis=-1) + np.minimum(q.max(-1), 0))
    ref = min(float(x.min()) for x in d) if d else np.inf
    assert grid.min_signed_distance(P) == pytest.approx(ref, abs=1e-9)


@pytest.mark.parametrize("scene", ["forest", "random"])
def test_polish_selects_the_same_nearest_spheres_with_the_grid(scene):
    from auvopt.planning import polish

    sc = load_scenario("forest") if scene == "forest" else random_sphere_scene(4000, seed=7)
    grid, none = AUVPathProblem(sc, broadphase="grid"), AUVPathProblem(sc, broadphase="none")
    rng = np.random.default_rng(3)
    for _ in range(10):
        W = grid.decode(rng.uniform(grid.xl, grid.xu))
        a = polish._sphere_slots(grid, W, 8, 0.5)
        assert np.array_equal(a, polish._sphere_slots(none, W, 8, 0.5))
    # the selection follows the path: another path, other spheres
    W2 = grid.decode(rng.uniform(grid.xl, grid.xu))
    assert not np.array_equal(polish._sphere_slots(grid, W2, 8, 0.5), a)


@pytest.mark.parametrize("mode", ["grid", "none"])
def test_problem_segment_batch_query(mode):
    sc = random_sphere_scene(2000, seed=4)
    p = AUVPathProblem(sc, broadphase=mode)
    rng = np.random.default_rng(8)
    A = rng.uniform(p.scenario.lower_array, p.scenario.upper_array, (500, 3))
    B = A + rng.normal(0, 60, (500, 3))
    c, r = p.obstacles.spheres
    ref = distance.sphere_inside_length(A, B, c, r).sum(-1)
    got = p.segment_inside_length(A, B)
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-10)
    assert (got > 0).any() and (got == 0).any()  # both kinds of segment occur
    with pytest.raises(ValueError, match="expected two"):
        p.segment_inside_length(A, B[:, :2])


def test_non_finite_paths_give_nan_not_a_hang():
    sc, sr, lo, hi = _obstacles(11, 50, 50)
    grid = build_grid(sc, sr, lo, hi)
    W = _paths(12, 6, 4)
    W[1, 2, 0] = np.nan
    W[4, 0, 2] = np.inf
    brute = kernel.evaluate_paths(W, sc, sr, lo, hi, 1.0, 1.0)[:, 2]
    got = grid.path_inside_length(W)
    assert np.isnan(got[[1, 4]]).all() and not np.isfinite(brute[[1, 4]]).any()
    ok = [0, 2, 3, 5]
    assert np.array_equal(got[ok], brute[ok])
    assert np.isnan(grid.path_clearance(W)[[1, 4]]).all()
    assert np.isnan(grid.min_signed_distance(W[1]))


def test_both_tiers_are_used_and_bit_identical():
    # many small spheres and boxes (centre tier) and a few huge ones (wide tier: beyond
    # REACH_CAP x the 99th-percentile half-extent)
    sc, sr, lo, hi = _obstacles(21, 400, 300, extent=300.0, size=3.0)
    sr[:3] = [60.0, 45.0, 80.0]
    hi[:2] = lo[:2] + [[150.0, 20.0, 90.0], [10.0, 120.0, 10.0]]
    grid = build_grid(sc, sr, lo, hi)
    assert len(grid.wide_id) > 0 and grid.sphere_item.shape[1] > 300 and len(grid.box_id) > 200
    assert grid.reach < 10.0  # the huge ones do not widen the centre walk
    wide = set(grid.wide_id.tolist()) | set(grid.big.tolist())  # big: over MAX_SPAN cells
    assert {0, 1, 2, 400, 401} <= wide and wide.isdisjoint(grid.sphere_id.tolist())
    W = _paths(22, 40, 7, extent=300.0)
    brute = kernel.evaluate_paths(W, sc, sr, lo, hi, 1.0, 1.0)[:, 2]
    got = grid.path_inside_length(W)
    assert np.array_equal(got, brute) and (got > 0).sum() > 20


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n_sph=st.integers(0, 80), n_box=st.integers(0, 80))
def test_signed_distances_match_the_brute_force_loop(seed, n_sph, n_box):
    from auvopt.sim.margins import point_distances

    sc, sr, lo, hi = _obstacles(seed, n_sph, n_box, size=6.0)
    grid = build_grid(sc, sr, lo, hi)
    rng = np.random.default_rng(seed)
    # a wandering trajectory (small steps, inside and outside obstacles) and far jumps
    P = np.cumsum(rng.normal(0, 2.0, (400, 3)), axis=0) + 50.0
    P[::50] = rng.uniform(-300, 400, (8, 3))
    ref = np.full(len(P), np.inf)
    if n_sph + n_box:
        point_distances(P, sc, sr, lo, hi, ref)
    got = grid.signed_distances(P)
    assert np.array_equal(got, ref)
    if n_sph + n_box:
        assert got.min() == grid.min_signed_distance(P)
    P[7] = np.nan
    got = grid.signed_distances(P)
    assert np.isnan(got[7]) == bool(n_sph + n_box) and np.array_equal(
        np.delete(got, 7), np.delete(ref, 7)
    )


def test_segments_of_many_centre_runs_are_bit_identical():
    # 2 m centre columns over a 300 m x 300 m x 10 m slab: a segment across it passes far more
    # columns than the walk gathers at a time (broadphase._RUNS), so its runs are tested in
    # several batches
    rng = np.random.default_rng(31)
    sc = rng.uniform(0, [300.0, 300.0, 10.0], (8000, 3))
    sr = rng.uniform(0.5, 2.0, 8000)
    lo = rng.uniform(0, [300.0, 300.0, 10.0], (100, 3))
    hi = lo + rng.uniform(0.5, 2.0, (100, 3))
    grid = build_grid(sc, sr, lo, hi, centre_size=(2.0, 2.0))
    W = rng.uniform(0, [300.0, 300.0, 10.0], (30, 4, 3))
    # a segment passes at least |dx| / h + |dy| / h - 1 columns of edge h
    columns = (np.abs(np.diff(W[:, :, :2], axis=1)) / grid.centre_cell[:2]).sum(axis=-1) - 1
    assert (columns > broadphase._RUNS).sum() > 10
    brute = kernel.evaluate_paths(W, sc, sr, lo, hi, 1.0, 1.0)[:, 2]
    got = grid.path_inside_length(W)
    assert np.array_equal(got, brute) and (got > 0).sum() > 20
