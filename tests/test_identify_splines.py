"""The csaps mapping: p (MATLAB csaps) -> lam = (1 - p) / p (scipy make_smoothing_spline)."""

from __future__ import annotations

import numpy as np
import pytest

from orthosis_cli.identify.splines import SmoothingSpline, csaps_lambda, cutoff_hz


def _reinsch(x: np.ndarray, y: np.ndarray, p: float) -> np.ndarray:
    """Natural smoothing spline values by dense linear algebra (Green & Silverman, Reinsch form).

    Minimises p * sum (y - f)^2 + (1 - p) * f^T K f with K = Q R^-1 Q^T, the roughness of the
    natural cubic interpolant of f; the minimiser is f = (p I + (1 - p) K)^-1 p y.
    """
    n = x.size
    h = np.diff(x)
    Q = np.zeros((n, n - 2))
    R = np.zeros((n - 2, n - 2))
    for j in range(1, n - 1):
        Q[j - 1, j - 1] = 1 / h[j - 1]
        Q[j, j - 1] = -1 / h[j - 1] - 1 / h[j]
        Q[j + 1, j - 1] = 1 / h[j]
        R[j - 1, j - 1] = (h[j - 1] + h[j]) / 3
        if j < n - 2:
            R[j - 1, j] = R[j, j - 1] = h[j] / 6
    K = Q @ np.linalg.solve(R, Q.T)
    return np.linalg.solve(p * np.eye(n) + (1 - p) * K, p * y)


@pytest.fixture(scope="module")
def noisy() -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(3)
    x = np.sort(rng.uniform(0.0, 2.0, 40))
    return x, np.sin(3 * x) + 0.1 * rng.standard_normal(x.size)


@pytest.mark.parametrize("p", [0.3, 0.99, 0.9999, 1 - 1e-8])
def test_spline_matches_dense_reinsch_construction(noisy: tuple[np.ndarray, np.ndarray], p: float) -> None:
    x, y = noisy
    ours = SmoothingSpline(x, y, p)(x)
    ref = _reinsch(x, y, p)
    assert np.max(np.abs(ours - ref)) < 1e-6 * max(1.0, np.max(np.abs(ref)))


@pytest.mark.parametrize("p", [0.5, 0.99, 1 - 1e-8])
def test_spline_and_derivatives_match_the_csaps_package(noisy: tuple[np.ndarray, np.ndarray], p: float) -> None:
    csaps = pytest.importorskip("csaps", reason="csaps is a test-only reference (pip install csaps)")
    x, y = noisy
    ref = csaps.CubicSmoothingSpline(x, y, smooth=p).spline
    ours = SmoothingSpline(x, y, p)
    xx = np.linspace(x[0], x[-1], 301)
    for nu, tol in ((0, 1e-8), (1, 1e-7), (2, 1e-6)):
        assert np.max(np.abs(ours(xx, nu) - ref(xx, nu))) < tol


def test_p_one_interpolates_and_the_paper_p_is_conditioned() -> None:
    t = np.arange(2000) / 1000.0
    y = np.sin(2 * np.pi * 28 * t)
    assert np.max(np.abs(SmoothingSpline(t, y, 1.0)(t) - y)) < 1e-12
    # p = 1 - 1e-8 at 1 kHz keeps a 28 Hz oscillation (gain 1 / (1 + lam dt w^4) ~ 0.99)
    s = SmoothingSpline(t, y, 1 - 1e-8)
    gain = np.std(s(t[200:-200])) / np.std(y[200:-200])
    expected = 1 / (1 + csaps_lambda(1 - 1e-8) * 1e-3 * (2 * np.pi * 28) ** 4)
    assert gain == pytest.approx(expected, abs=2e-3)
    assert 80 < cutoff_hz(1 - 1e-8, 1e-3) < 100


def test_smoothing_parameter_outside_zero_one_is_refused() -> None:
    for p in (0.0, -0.1, 1.5, float("nan")):
        with pytest.raises(ValueError, match="smoothing parameter"):
            csaps_lambda(p)
