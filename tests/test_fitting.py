"""Tests of tofmap.fitting: fits recover known curves and sample them densely."""
import numpy as np
import pytest

from tofmap import metrics
from tofmap.fitting import circle_fit, line_fit, polynomial_fit


def test_polynomial_recovers_exact_cubic():
    x = np.linspace(-1.5, 2.0, 40)
    y = 0.3 - 0.2 * x + 0.05 * x**3
    fit = polynomial_fit(np.column_stack([x, y]), 3)
    np.testing.assert_allclose(fit.residuals(np.column_stack([x, y])), 0, atol=1e-12)
    s = fit.sample(0.01)
    assert s[0, 0] == pytest.approx(-1.5) and s[-1, 0] == pytest.approx(2.0)
    assert np.max(np.diff(s[:, 0])) <= 0.01 + 1e-12


def test_ninth_order_fit_well_conditioned_on_metre_data():
    x = np.linspace(-1.8, 1.8, 500)
    y = 1.0 + 0.1 * np.sin(2 * x)
    fit = polynomial_fit(np.column_stack([x, y]), 9)
    assert fit.order == 9
    assert np.abs(fit.residuals(np.column_stack([x, y]))).max() < 1e-4


def test_polynomial_axis_y():
    y = np.linspace(0, 1, 20)
    fit = polynomial_fit(np.column_stack([2 + y**2, y]), 2, axis="y")
    np.testing.assert_allclose(fit.sample(0.1)[:, 0], 2 + fit.sample(0.1)[:, 1] ** 2, atol=1e-12)


def test_polynomial_needs_enough_points():
    with pytest.raises(ValueError, match="cannot fix"):
        polynomial_fit([(0, 0), (1, 1), (2, 0)], 3)
    with pytest.raises(ValueError, match="order"):
        polynomial_fit([(0, 0), (1, 1)], -1)


def test_line_fit_orthogonal():
    t = np.linspace(0, 3, 31)
    pts = np.column_stack([1 + t, 2 - 0.5 * t])
    fit = line_fit(pts)
    np.testing.assert_allclose(fit.distances(pts), 0, atol=1e-12)
    assert abs(fit.direction @ np.array([1, -0.5]) / np.hypot(1, 0.5)) == pytest.approx(1.0)
    assert fit.hi - fit.lo == pytest.approx(3 * np.hypot(1, 0.5))


def test_circle_fit_short_noisy_arc():
    rng = np.random.default_rng(6)
    a = np.linspace(-0.6, 0.9, 80)
    pts = np.column_stack([1.0 + 0.15 * np.cos(a), -2.0 + 0.15 * np.sin(a)])
    pts += rng.normal(0, 0.001, pts.shape)
    fit = circle_fit(pts)
    np.testing.assert_allclose(fit.centre, [1.0, -2.0], atol=0.005)
    assert fit.radius == pytest.approx(0.15, abs=0.005)
    assert fit.start == pytest.approx(-0.6, abs=0.05) and fit.end == pytest.approx(0.9, abs=0.05)


def test_goodness_of_fit_with_the_criterion():
    # case (iii): map points against their own fit; noise of sigma raises E_mean to ~ sigma
    rng = np.random.default_rng(7)
    x = np.linspace(0, 2, 2000)
    pts = np.column_stack([x, 0.5 * x + rng.normal(0, 0.01, x.size)])
    e = metrics.compare(pts, line_fit(pts).sample(0.0005))
    assert 0.4 * 0.01 < e.mean_pq < 1.2 * 0.01
