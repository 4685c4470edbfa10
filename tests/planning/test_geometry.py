"""Exact inside-lengths and angle terms (§4) against dense sampling and hand-worked cases."""

import math

import numpy as np
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from auvopt.planning import distance, geometry, kernel

N_SAMPLES = 100_000
coord = st.floats(-50, 50, allow_nan=False, allow_infinity=False)
point = st.tuples(coord, coord, coord).map(np.array)
radius = st.floats(0.5, 40)


def sampled_inside(A, B, inside_fn):
    """Midpoint-rule length of A->B inside a set; error <= crossings * |AB| / N_SAMPLES."""
    t = (np.arange(N_SAMPLES) + 0.5) / N_SAMPLES
    P = A + t[:, None] * (B - A)
    return inside_fn(P).mean() * np.linalg.norm(B - A)


def tol(A, B):
    return 2.0 * np.linalg.norm(B - A) / N_SAMPLES + 1e-9


def kernel_inside(A, B, sc, sr, blo, bhi):
    W = np.array([[A, B, B]])  # second segment has zero length
    return kernel.evaluate_paths(W, sc, sr, blo, bhi, 1.0, 1.0)[0, 2]


@settings(max_examples=150, deadline=None)
@given(A=point, B=point, c=point, r=radius)
def test_sphere_inside_length_matches_sampling(A, B, c, r):
    exact = distance.sphere_inside_length(A[None], B[None], c[None], np.array([r]))[0, 0]
    dense = sampled_inside(A, B, lambda P: np.linalg.norm(P - c, axis=1) < r)
    assert abs(exact - dense) <= tol(A, B)
    k = kernel_inside(A, B, c[None], np.array([r]), np.zeros((0, 3)), np.zeros((0, 3)))
    assert math.isclose(k, exact, rel_tol=1e-9, abs_tol=1e-9)


@settings(max_examples=150, deadline=None)
@given(A=point, B=point, lo=point, size=st.tuples(radius, radius, radius).map(np.array))
def test_box_inside_length_matches_sampling(A, B, lo, size):
    hi = lo + size
    exact = distance.box_inside_length(A[None], B[None], lo[None], hi[None])[0, 0]
    dense = sampled_inside(A, B, lambda P: np.all((P > lo) & (P < hi), axis=1))
    assert abs(exact - dense) <= tol(A, B)
    k = kernel_inside(A, B, np.zeros((0, 3)), np.zeros(0), lo[None], hi[None])
    assert math.isclose(k, exact, rel_tol=1e-9, abs_tol=1e-9)


@settings(max_examples=100, deadline=None)
@given(c=point, r=radius, u=point, v=point, s=st.floats(-2, 2), e=st.floats(0.1, 3))
def test_segment_tangent_to_sphere_has_zero_length(c, r, u, v, s, e):
    # tangent line: touch point c + r n, direction d perpendicular to n
    assume(np.linalg.norm(u) > 1e-3)
    n = u / np.linalg.norm(u)
    d = v - (v @ n) * n
    assume(np.linalg.norm(d) > 1e-3)
    d /= np.linalg.norm(d)
    A, B = c + r * n + s * r * d, c + r * n + (s + e) * r * d
    got = distance.sphere_inside_length(A[None], B[None], c[None], np.array([r]))[0, 0]
    assert got <= 1e-6 * r


@settings(max_examples=100, deadline=None)
@given(
    lo=point,
    size=st.tuples(radius, radius, radius).map(np.array),
    f=st.floats(0, 1),
    g=st.floats(0, 1),
    axis=st.integers(0, 2),
    a=st.floats(-0.5, 1.5),
    b=st.floats(-0.5, 1.5),
)
def test_segment_parallel_to_box_face(lo, size, f, g, axis, a, b):
    """A segment parallel to the faces normal to `axis`: inside length = overlap of [a, b]
    with [0, 1] along that axis when the other coordinates are strictly inside, else 0."""
    hi = lo + size
    others = [k for k in range(3) if k != axis]
    A, B = lo + np.array([f, f, f]) * size, lo + np.array([f, f, f]) * size
    A[others[1]] = B[others[1]] = lo[others[1]] + g * size[others[1]]
    A[axis], B[axis] = lo[axis] + a * size[axis], lo[axis] + b * size[axis]
    lo_ab, hi_ab = min(a, b), max(a, b)
    strictly_inside = all(lo[k] < A[k] < hi[k] for k in others)  # as stored in floats
    want = max(0.0, min(hi_ab, 1) - max(lo_ab, 0)) * size[axis] if strictly_inside else 0.0
    got = distance.box_inside_length(A[None], B[None], lo[None], hi[None])[0, 0]
    assert math.isclose(got, want, rel_tol=1e-9, abs_tol=1e-9)
    k = kernel_inside(A, B, np.zeros((0, 3)), np.zeros(0), lo[None], hi[None])
    assert math.isclose(k, want, rel_tol=1e-9, abs_tol=1e-9)


def test_segment_starting_or_ending_inside():
    c, r = np.zeros(3), 10.0
    A, B = np.zeros(3), np.array([20.0, 0, 0])
    s = distance.sphere_inside_length
    assert math.isclose(s(A[None], B[None], c[None], np.array([r]))[0, 0], 10.0)
    assert math.isclose(s(B[None], A[None], c[None], np.array([r]))[0, 0], 10.0)
    inside_only = s(np.array([[1.0, 0, 0]]), np.array([[2.0, 1, 0]]), c[None], np.array([r]))
    assert math.isclose(inside_only[0, 0], math.sqrt(2))
    lo, hi = np.array([[-1.0, -1, -1]]), np.array([[1.0, 1, 1]])
    got = distance.box_inside_length(np.zeros((1, 3)), np.array([[3.0, 3, 0]]), lo, hi)
    assert math.isclose(got[0, 0], math.sqrt(2))


def test_heading_wraps_at_pi():
    # headings +170 deg then -170 deg: a 20 deg turn, not 340
    a = math.radians(170)
    W = np.array([[[0, 0, 0], [math.cos(a), math.sin(a), 0], [math.cos(a) * 2, 0, 0]]])
    W[0, 2] = W[0, 1] + np.array([math.cos(-a), math.sin(-a), 0])
    psi, _ = geometry.segment_angles(W)
    dpsi = geometry.wrap_angle(np.diff(psi, axis=-1))
    assert math.isclose(abs(dpsi[0, 0]), math.radians(20))
    terms = geometry.path_terms(
        W,
        np.zeros((0, 3)),
        np.zeros(0),
        np.zeros((0, 3)),
        np.zeros((0, 3)),
        math.radians(60),
        math.radians(30),
    )
    assert math.isclose(terms.smoothness[0], math.radians(20) / math.pi)
    assert terms.v_psi[0] == 0.0
    k = kernel.evaluate_paths(
        W,
        np.zeros((0, 3)),
        np.zeros(0),
        np.zeros((0, 3)),
        np.zeros((0, 3)),
        math.radians(60),
        math.radians(30),
    )
    assert math.isclose(k[0, 1], math.radians(20) / math.pi)


def test_wrap_angle_range():
    a = np.linspace(-20, 20, 10001)
    w = geometry.wrap_angle(a)
    assert np.all(w > -np.pi) and np.all(w <= np.pi)
    assert np.allclose(np.cos(w), np.cos(a)) and np.allclose(np.sin(w), np.sin(a))
    assert geometry.wrap_angle(np.pi) == np.pi and geometry.wrap_angle(-np.pi) == np.pi


def test_zero_horizontal_segment_keeps_previous_heading():
    # first segment heading 90 deg, second vertical (no heading), third heading 90 deg again
    W = np.array([[[0, 0, 0], [0, 10, 0], [0, 10, 5], [0, 20, 5]]], dtype=float)
    psi, theta = geometry.segment_angles(W)
    assert np.allclose(psi, [[np.pi / 2] * 3])
    assert np.allclose(theta, [[0, -np.pi / 2, 0]])
    W0 = np.array([[[0, 0, 0], [0, 0, 5], [10, 0, 5]]], dtype=float)
    psi0, _ = geometry.segment_angles(W0)
    assert np.allclose(psi0, [[0.0, 0.0]])  # a first vertical segment has heading 0


def test_clearance_hand_worked():
    W = np.array([[[0, 0, 0], [10, 0, 0]]], dtype=float)
    c = geometry.path_clearance(
        W,
        np.array([[5.0, 7, 0]]),
        np.array([2.0]),
        np.array([[20.0, -1, -1]]),
        np.array([[30.0, 1, 1]]),
    )
    assert math.isclose(c[0], 5.0, rel_tol=1e-9)
    c2 = geometry.path_clearance(
        W, np.zeros((0, 3)), np.zeros(0), np.array([[3.0, 4, 4]]), np.array([[6.0, 8, 8]])
    )
    assert math.isclose(c2[0], math.hypot(4, 4), rel_tol=1e-7)
    assert (
        geometry.path_clearance(
            W, np.zeros((0, 3)), np.zeros(0), np.zeros((0, 3)), np.zeros((0, 3))
        )[0]
        == np.inf
    )


@settings(max_examples=40, deadline=None)
@given(A=point, B=point, lo=point, size=st.tuples(radius, radius, radius).map(np.array))
def test_box_clearance_matches_sampling(A, B, lo, size):
    hi = lo + size
    W = np.array([[A, B]])
    got = geometry.path_clearance(W, np.zeros((0, 3)), np.zeros(0), lo[None], hi[None])[0]
    t = np.linspace(0, 1, 20001)
    P = A + t[:, None] * (B - A)
    d = np.linalg.norm(np.maximum(np.maximum(lo - P, P - hi), 0), axis=1).min()
    assert got <= d + 1e-7
    assert got >= d - np.linalg.norm(B - A) / 20000 - 1e-7
