"""The one distance / segment module against brute force: dense sampling, projections, hand cases.

The numpy and numba versions of each formula must agree to rounding, and both must match an
independent computation.
"""

import copy
import math
import pickle

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from auvopt import AUVPathProblem
from auvopt.planning import distance
from auvopt.planning.obstacles import Obstacles
from auvopt.planning.scenario import load_scenario

coord = st.floats(-20, 20, allow_nan=False, allow_infinity=False)
point = st.tuples(coord, coord, coord).map(np.array)
size = st.tuples(*[st.floats(0.5, 15)] * 3).map(np.array)
N_DENSE = 20_001


def _box_by_faces(p, lo, hi):
    """Signed distance of ``p`` to the box by cases: outside, the distance to the projection
    ``clip(p)``; inside, minus the distance to the nearest of the six face planes."""
    inside = np.all((p > lo) & (p < hi))
    if inside:
        return -min(np.min(p - lo), np.min(hi - p))
    return float(np.linalg.norm(p - np.clip(p, lo, hi)))


@settings(max_examples=200, deadline=None)
@given(p=point, lo=point, s=size)
def test_point_box_signed_distance_matches_the_case_formula(p, lo, s):
    hi = lo + s
    want = _box_by_faces(p, lo, hi)
    got = distance.box_signed_distance(p[None], lo[None], hi[None])[0, 0]
    assert math.isclose(got, want, rel_tol=1e-12, abs_tol=1e-12)
    scalar = distance.point_box_signed_distance(*p, *lo, *hi)
    assert math.isclose(scalar, got, rel_tol=1e-12, abs_tol=1e-12)


@settings(max_examples=200, deadline=None)
@given(p=point, q=point, lo=point, s=size)
def test_box_signed_distance_is_1_lipschitz_and_negative_exactly_inside(p, q, lo, s):
    hi = lo + s
    d = distance.box_signed_distance(np.array([p, q]), lo[None], hi[None])[:, 0]
    assert abs(d[0] - d[1]) <= np.linalg.norm(p - q) + 1e-9
    assert (d[0] < 0) == bool(np.all((p > lo) & (p < hi)))


@settings(max_examples=200, deadline=None)
@given(p=point, c=point, r=st.floats(0.5, 15))
def test_point_sphere_signed_distance(p, c, r):
    got = distance.sphere_signed_distance(p[None], c[None], np.array([r]))[0, 0]
    assert math.isclose(got, math.dist(p, c) - r, rel_tol=1e-12, abs_tol=1e-12)
    scalar = distance.point_sphere_signed_distance(*p, *c, r)
    assert math.isclose(scalar, got, rel_tol=1e-12, abs_tol=1e-12)


def test_obstacle_signed_distance_orders_spheres_then_boxes():
    sc, sr = np.array([[0.0, 0, 0]]), np.array([1.0])
    blo, bhi = np.array([[10.0, 10, 10]]), np.array([[12.0, 12, 12]])
    p = (11.0, 11.0, 14.0)
    assert distance.obstacle_signed_distance(*p, sc, sr, blo, bhi, 0) == pytest.approx(
        math.dist(p, (0, 0, 0)) - 1.0
    )
    assert distance.obstacle_signed_distance(*p, sc, sr, blo, bhi, 1) == pytest.approx(2.0)
    assert distance.obstacle_signed_distance(11.0, 11.5, 11.0, sc, sr, blo, bhi, 1) == -0.5


def _dense_segment(A, B):
    t = np.linspace(0.0, 1.0, N_DENSE)
    return A + t[:, None] * (B - A)


@settings(max_examples=100, deadline=None)
@given(A=point, B=point, c=point, r=st.floats(0.5, 15))
def test_segment_sphere_clearance_matches_dense_sampling(A, B, c, r):
    got = distance.segment_sphere_clearance(A[None], B[None], c[None], np.array([r]))[0, 0]
    dense = float((np.linalg.norm(_dense_segment(A, B) - c, axis=1) - r).min())
    step = np.linalg.norm(B - A) / (N_DENSE - 1)
    assert got <= dense + 1e-9
    assert got >= dense - step - 1e-9
    D = B - A
    scalar = distance.sphere_clearance(*A, *D, float(D @ D), *c, r)
    assert math.isclose(scalar, got, rel_tol=1e-12, abs_tol=1e-12)


@settings(max_examples=60, deadline=None)
@given(A=point, B=point, lo=point, s=size)
def test_segment_box_distance_matches_dense_sampling(A, B, lo, s):
    hi = lo + s
    dense_sd = distance.box_signed_distance(_dense_segment(A, B), lo[None], hi[None])[:, 0]
    dense = max(float(dense_sd.min()), 0.0)
    step = np.linalg.norm(B - A) / (N_DENSE - 1)
    q, p = distance.segment_box_closest(A[None], B[None], lo[None], hi[None])
    got = float(np.linalg.norm(q - p))
    assert dense - step - 1e-6 <= got <= dense + 1e-6
    scalar = distance.segment_box_distance(*A, *(B - A), lo[None], hi[None], 0, 60)
    assert math.isclose(scalar, got, rel_tol=1e-9, abs_tol=1e-9)


@settings(max_examples=200, deadline=None)
@given(
    p=coord, q=st.just(0.0) | coord.filter(lambda v: abs(v) >= 1e-3), lo=coord, w=st.floats(0.5, 15)
)
def test_slab_clip_is_the_parameter_interval_in_the_closed_slab(p, q, lo, w):
    hi = lo + w
    t0, t1 = distance.slab_clip(p, q, lo, hi, 0.0, 1.0)
    t = np.linspace(0.0, 1.0, N_DENSE)
    x = p + t * q
    inside = t[(x >= lo) & (x <= hi)]
    dt = 1.0 / (N_DENSE - 1)
    if len(inside) == 0:
        assert t1 <= t0 + dt
    else:
        assert t0 <= inside.min() + 1e-12 and inside.min() <= t0 + dt
        assert inside.max() <= t1 + 1e-12 and t1 - dt <= inside.max()


@settings(max_examples=100, deadline=None)
@given(A=point, B=point, c=point, r=st.floats(0.5, 15), lo=point, s=size)
def test_numba_chords_equal_the_numpy_inside_lengths(A, B, c, r, lo, s):
    hi = lo + s
    D = B - A
    a = float(D @ D)
    seg = math.sqrt(a)
    sph = distance.sphere_inside_length(A[None], B[None], c[None], np.array([r]))[0, 0]
    box = distance.box_inside_length(A[None], B[None], lo[None], hi[None])[0, 0]
    if a > 0:
        assert math.isclose(
            distance.sphere_chord(*A, *D, a, seg, *c, r), sph, rel_tol=1e-12, abs_tol=1e-12
        )
    assert math.isclose(
        distance.box_chord(*A, *D, seg, *lo, *hi), box, rel_tol=1e-12, abs_tol=1e-12
    )


def test_box_face_offsets_and_margins_hand_case():
    P, lo, hi = np.array([[3.0, 0.5, -2.0]]), np.zeros((1, 3)), np.ones((1, 3))
    np.testing.assert_array_equal(distance.box_face_offsets(P, lo, hi), [[[2.0, -0.5, 2.0]]])
    # beyond "x <= 0", "y <= 0", "z <= 0", then "x >= 1", "y >= 1", "z >= 1"
    margins = distance.box_face_margins(P, lo, hi)
    np.testing.assert_array_equal(margins, [[[-3.0, -0.5, 2.0, 2.0, -0.5, -3.0]]])


# --- the problem's public obstacle object -------------------------------------------------------
@pytest.mark.parametrize("name", ["space1", "survey", "wall"])
def test_problem_obstacles_are_the_inflated_scene_and_read_only(name):
    sc = load_scenario(name)
    ob = AUVPathProblem(sc).obstacles
    assert isinstance(ob, Obstacles)
    c, r = sc.sphere_arrays(inflated=False)
    lo, hi = sc.box_arrays(inflated=False)
    m = sc.safety_margin
    np.testing.assert_array_equal(ob.sphere_centres, c.reshape(-1, 3))
    np.testing.assert_allclose(ob.sphere_radii, r + m, rtol=0, atol=1e-12)
    np.testing.assert_allclose(ob.box_lo, lo.reshape(-1, 3) - m, rtol=0, atol=1e-12)
    np.testing.assert_allclose(ob.box_hi, hi.reshape(-1, 3) + m, rtol=0, atol=1e-12)
    assert len(ob) == sc.n_obstacles
    arrays = [ob.sphere_centres, ob.sphere_radii, ob.box_lo, ob.box_hi]
    if ob.hazards is not None:
        arrays += [ob.hazards.gx, ob.hazards.gy, ob.hazards.gd]
        assert ob.hazards.min_depth == sc.min_depth
    for a in arrays:
        with pytest.raises(ValueError, match="read-only"):
            a[...] = 0.0
    with pytest.raises(AttributeError):
        AUVPathProblem(sc).obstacles = ob


def test_obstacles_survive_copies_and_pickling_read_only():
    ob = AUVPathProblem("survey").obstacles
    assert copy.deepcopy(ob) is ob and copy.copy(ob) is ob
    back = pickle.loads(pickle.dumps(ob))
    for name in ("sphere_centres", "sphere_radii", "box_lo", "box_hi"):
        np.testing.assert_array_equal(getattr(back, name), getattr(ob, name))
        assert not getattr(back, name).flags.writeable
    np.testing.assert_array_equal(back.hazards.gd, ob.hazards.gd)
    assert not back.hazards.gd.flags.writeable
    assert back.hazards.min_altitude == ob.hazards.min_altitude


def test_obstacles_do_not_freeze_the_scenario():
    sc = load_scenario("survey")
    ob = Obstacles.from_scenario(sc)
    assert ob.hazards is not None
    assert sc.seabed is None or not np.shares_memory(ob.hazards.gd, sc.seabed.depth)
    c, _ = sc.sphere_arrays(inflated=False)
    c[...] = 0.0  # the scenario's arrays stay the caller's to change
