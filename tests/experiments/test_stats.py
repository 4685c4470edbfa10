"""Statistics of a planner comparison against hand-worked cases and scipy."""

import math
from fractions import Fraction
from pathlib import Path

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
    quantile_interval,
    quantile_ranks,
    quantile_table,
    wilson_interval,
)

SIZES = (10, 20, 50, 100, 1000)
LEVELS = ("0.01", "0.05", "0.5", "0.95", "0.99")


def _binomial_pmf(n: int, q: Fraction) -> list[Fraction]:
    """P(B = k), B ~ Binomial(n, q), exactly (rational arithmetic, no scipy)."""
    return [math.comb(n, k) * q**k * (1 - q) ** (n - k) for k in range(n + 1)]


@pytest.mark.parametrize("n", SIZES)
@pytest.mark.parametrize("level", LEVELS)
def test_quantile_interval_exact_coverage(n, level):
    """The ranks the interval picks, read back from the sample 1..n, cover the true quantile with
    exact probability >= 95 %: with B the number of values below it, [X_(l), X_(u)] covers it
    iff l <= B <= u - 1 (a missing bound: that side always covers).  A missing bound is one that
    not even the extreme order statistic gives: X_(1) misses with probability (1 - q)^n > 2.5 %."""
    q = Fraction(level)
    lo, hi = quantile_interval(np.arange(1.0, n + 1.0), float(q))
    pmf = _binomial_pmf(n, q)
    low = 0 if lo is None else int(lo)
    high = n if hi is None else int(hi) - 1
    assert lo is None or (lo == int(lo) and 1 <= lo <= n)
    assert hi is None or (hi == int(hi) and 1 <= hi <= n)
    coverage = sum(pmf[low : high + 1])
    if lo is not None or hi is not None:
        assert coverage >= Fraction(95, 100), float(coverage)
    if lo is None:
        assert pmf[0] > Fraction(25, 1000)  # P(X_(1) > ξ_q) = P(B = 0)
    if hi is None:
        assert pmf[n] > Fraction(25, 1000)  # P(X_(n) < ξ_q) = P(B = n)
    if n == 1000:  # a large sample bounds every quantile here on both sides
        assert lo is not None and hi is not None


@pytest.mark.parametrize("n", SIZES)
def test_quantile_interval_coverage_by_simulation(n):
    """4000 exponential samples of n per level: the intervals cover the true quantile -ln(1 - q)
    about as often as the exact binomial says, and at least 95 % of the time (3 sigma)."""
    rng = np.random.default_rng(n)
    reps = 4000
    X = np.sort(rng.exponential(size=(reps, n)), axis=1)
    for level in LEVELS:
        q = float(level)
        truth = -math.log1p(-q)
        lower, upper = quantile_ranks(n, q)
        for i in range(3):  # the public function reads the same order statistics
            lo, hi = quantile_interval(rng.permutation(X[i]), q)
            assert lo == (None if lower is None else X[i, lower - 1])
            assert hi == (None if upper is None else X[i, upper - 1])
        if lower is None and upper is None:
            continue
        ok = np.ones(reps, dtype=bool)
        if lower is not None:
            ok &= X[:, lower - 1] <= truth
        if upper is not None:
            ok &= X[:, upper - 1] >= truth
        pmf = np.array([float(p) for p in _binomial_pmf(n, Fraction(level))])
        exact = pmf[(0 if lower is None else lower) : (n if upper is None else upper - 1) + 1].sum()
        sigma = math.sqrt(exact * (1 - exact) / reps)
        assert abs(ok.mean() - exact) <= 4 * sigma + 1e-12, (level, ok.mean(), exact)
        assert ok.mean() >= 0.95 - 3 * math.sqrt(0.95 * 0.05 / reps), (level, ok.mean())


def test_quantile_interval_small_samples_and_bad_input():
    assert quantile_interval([], 0.5) == (None, None)
    assert quantile_interval([3.0], 0.5) == (None, None)  # never a zero-width interval
    assert quantile_interval([3.0], 0.01) == (None, 3.0)  # P(X_(1) < ξ_0.01) = 1 %
    # n = 10, median: B ~ Bin(10, 1/2), P(B <= 1) = 11/1024 <= 2.5 % < P(B <= 2) = 56/1024
    assert quantile_interval(np.arange(10.0)[::-1], 0.5) == (1.0, 8.0)
    assert quantile_interval(range(10), 0.5, confidence=0.5)[0] > 1.0  # narrower
    with pytest.raises(ValueError, match="NaN"):
        quantile_interval([1.0, math.nan], 0.5)
    for bad in (0.0, 1.0, 1.5, "0.5", True):
        with pytest.raises(ValueError, match="q = "):
            quantile_interval([1.0, 2.0], bad)
    with pytest.raises(ValueError, match="confidence = "):
        quantile_interval([1.0, 2.0], 0.5, confidence=95)


def test_quantile_table_hand_worked():
    """1..20 shuffled with non-finite values mixed in: the median is 10.5 and its 95 % interval
    [X_(6), X_(15)] (P(B <= 5) = 21700 / 2^20 = 0.0207 <= 0.025 < P(B <= 6) = 0.0577 for
    B ~ Binomial(20, 1/2), and symmetrically above); the non-finite values are left out."""
    x = np.random.default_rng(0).permutation(np.arange(1.0, 21.0))
    q, ci = quantile_table(np.concatenate([x, [math.inf, -math.inf, math.nan]]), (0.05, 0.5))
    assert q == {"0.05": pytest.approx(1.95), "0.5": 10.5}
    assert ci["0.5"] == [6.0, 15.0]
    assert ci["0.05"] == [None, 4.0]  # 0.95^20 = 0.36 > 0.025; P(B >= 4) = 0.016 for q = 0.05
    assert quantile_table([math.inf], (0.5,)) == ({"0.5": None}, {"0.5": [None, None]})


def test_one_wilson_implementation():
    """The Wilson interval is computed in auvopt.experiments.stats only; the others call it."""
    root = Path(__file__).resolve().parents[2] / "auvopt"
    from auvopt.experiments import robustness

    assert robustness.wilson_interval is wilson_interval
    for path in root.rglob("*.py"):
        if path.name == "stats.py" and path.parent.name == "experiments":
            continue
        text = path.read_text(encoding="utf-8")
        assert "proportion_ci" not in text and "def wilson" not in text, path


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
