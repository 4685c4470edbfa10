"""Statistics of a planner comparison against hand-worked cases and scipy."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.stats import mannwhitneyu, norm

from auvopt.experiments.stats import (
    a12,
    deb_ranks,
    fisher_feasibility,
    holm,
    mann_whitney,
    wilson_interval,
)


def test_wilson_hand_worked():
    # Wilson (1927): centre (p + z²/2n) / (1 + z²/n),
    # half-width z sqrt(p q / n + z²/4n²) / (1 + z²/n)
    k, n = 8, 10
    z = norm.ppf(0.975)
    p = k / n
    centre = (p + z**2 / (2 * n)) / (1 + z**2 / n)
    half = z * math.sqrt(p * (1 - p) / n + z**2 / (4 * n**2)) / (1 + z**2 / n)
    lo, hi = wilson_interval(k, n)
    assert lo == pytest.approx(centre - half) and hi == pytest.approx(centre + half)
    assert (round(lo, 4), round(hi, 4)) == (0.4902, 0.9433)  # the textbook value for 8/10
    lo, hi = wilson_interval(0, 8)  # never 0-width, unlike the Wald interval
    assert lo == pytest.approx(0.0, abs=1e-12) and hi == pytest.approx(z**2 / (8 + z**2))
    assert all(math.isnan(v) for v in wilson_interval(0, 0))
    with pytest.raises(ValueError, match="k = 5"):
        wilson_interval(5, 3)


def test_fisher_hand_worked():
    # 3/3 vs 0/3: the observed table has hypergeometric probability 1 / C(6, 3) = 1/20; the only
    # table as extreme on the other side is 0/3 vs 3/3, so the two-sided p is 2/20
    assert fisher_feasibility(3, 3, 0, 3) == pytest.approx(0.1)
    # 2/4 vs 2/4 is the most probable table: p = 1
    assert fisher_feasibility(2, 4, 2, 4) == pytest.approx(1.0)
    # 8/8 vs 4/8: P(table) = C(12, 8) C(4, 0) / C(16, 8) = 495 / 12870; the other-side tail
    # (4/8 vs 8/8) is equally probable
    assert fisher_feasibility(8, 8, 4, 8) == pytest.approx(2 * 495 / 12870)
    assert math.isnan(fisher_feasibility(0, 0, 3, 4))


def test_a12_hand_worked_and_u_statistic():
    x, y = [1.0, 2.0, 3.0], [2.0, 4.0]
    # x < y in (1,2), (1,4), (2,4), (3,4); one tie (2,2): (4 + 0.5) / 6
    assert a12(x, y) == pytest.approx(0.75)
    assert a12(y, x) == pytest.approx(0.25)
    assert a12([1.0], [1.0]) == 0.5
    assert math.isnan(a12([], [1.0]))


@settings(max_examples=50, deadline=None)
@given(
    st.lists(st.integers(0, 6), min_size=1, max_size=9),
    st.lists(st.integers(0, 6), min_size=1, max_size=9),
)
def test_a12_is_u_over_mn(x, y):
    u_y = mannwhitneyu(y, x, alternative="two-sided").statistic  # U of y counts y > x
    assert a12(x, y) == pytest.approx(u_y / (len(x) * len(y)))
    assert a12(x, y) + a12(y, x) == pytest.approx(1.0)


def test_mann_whitney_exact_and_degenerate():
    # completely separated samples of 3 and 3: exact two-sided p = 2 / C(6, 3)
    assert mann_whitney([1, 2, 3], [4, 5, 6]) == pytest.approx(0.1)
    assert mann_whitney([2.0, 2.0], [2.0, 2.0]) == 1.0
    assert math.isnan(mann_whitney([], [1.0]))


def test_deb_ranks():
    # feasible by fitness, then infeasible by (penalty) fitness; a feasible run with a large
    # fitness still beats an infeasible one with a small penalty fitness
    r = deb_ranks([5.0, 1.0, 100.0, 3.0, 5.0], [True, True, False, False, True])
    assert r.tolist() == [1.0, 0.0, 3.0, 2.0, 1.0]


def test_holm_hand_worked():
    # sorted 0.01, 0.03, 0.04 -> 3 x 0.01, 2 x 0.03, 1 x 0.04 = 0.03, 0.06, 0.04 -> monotone
    out = holm([0.01, 0.04, 0.03, math.nan])
    assert out[:3] == pytest.approx([0.03, 0.06, 0.06]) and math.isnan(out[3])
    assert holm([0.5, 0.9]) == pytest.approx([1.0, 1.0])
    assert np.isnan(holm([math.nan])).all()


@settings(max_examples=50, deadline=None)
@given(st.lists(st.floats(0, 1), min_size=1, max_size=10))
def test_holm_between_raw_and_bonferroni(p):
    adj = holm(p)
    m = len(p)
    assert np.all(adj >= np.array(p) - 1e-15)
    assert np.all(adj <= np.minimum(1.0, m * np.array(p)) + 1e-15)
    # Holm rejects at alpha exactly when the step-down procedure does
    alpha = 0.05
    order = np.argsort(p, kind="stable")
    reject = np.zeros(m, bool)
    for i, j in enumerate(order):
        if p[j] <= alpha / (m - i):
            reject[j] = True
        else:
            break
    assert np.array_equal(adj <= alpha, reject)
