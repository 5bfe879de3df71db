"""The Riccati gain against closed forms, and the log-Cholesky weights of the 24 LQR variables."""

from __future__ import annotations

import math

import numpy as np
import pytest

from orthosis_cli.control.controllers import LinearController
from orthosis_cli.control.linearize import linear_plant
from orthosis_cli.control.lqr import (
    N_WEIGHT_VARIABLES,
    lqr_gain,
    open_loop,
    vector_from_weights,
    weights_from_vector,
)
from orthosis_cli.control.objective import ObjectiveConfig
from orthosis_cli.control.problems import LQRProblem
from orthosis_cli.errors import SynthesisError
from orthosis_cli.model import Model


@pytest.mark.parametrize(("a", "b", "q", "r"), [(0.0, 1.0, 1.0, 1.0), (2.0, 0.5, 3.0, 0.1), (-1.5, 2.0, 0.2, 4.0)])
def test_scalar_gain_matches_riccati_closed_form(a: float, b: float, q: float, r: float) -> None:
    # 2 a X - X^2 b^2 / r + q = 0, X > 0  =>  X = r (a + sqrt(a^2 + b^2 q / r)) / b^2, K = b X / r
    root = math.sqrt(a * a + b * b * q / r)
    K, X = lqr_gain([[a]], [[b]], [[q]], [[r]])
    assert X[0, 0] == pytest.approx(r * (a + root) / b**2, rel=1e-12)
    assert K[0, 0] == pytest.approx((a + root) / b, rel=1e-12)
    # the closed loop a - b K = -sqrt(a^2 + b^2 q / r) is stable even for an unstable a
    assert a - b * K[0, 0] == pytest.approx(-root, rel=1e-12)


def test_double_integrator_gain_matches_closed_form() -> None:
    # x'' = u, Q = diag(q1, q2), R = r:  K = [sqrt(q1/r), sqrt(q2/r + 2 sqrt(q1/r))]
    q1, q2, r = 4.0, 0.5, 0.25
    K, _ = lqr_gain([[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]], np.diag([q1, q2]), [[r]])
    k1 = math.sqrt(q1 / r)
    np.testing.assert_allclose(K[0], [k1, math.sqrt(q2 / r + 2 * k1)], rtol=1e-12)


def test_unstabilisable_plant_is_a_synthesis_error() -> None:
    with pytest.raises(SynthesisError, match="Riccati"):
        lqr_gain([[1.0]], [[0.0]], [[1.0]], [[1.0]])


def test_every_weight_vector_gives_symmetric_positive_definite_weights() -> None:
    rng = np.random.default_rng(7)
    for _ in range(50):
        x = rng.uniform(-2, 2, N_WEIGHT_VARIABLES)
        Q, R = weights_from_vector(x)
        assert Q.shape == (6, 6) and R.shape == (2, 2)
        for W in (Q, R):
            np.testing.assert_array_equal(W, W.T)
            assert np.all(np.linalg.eigvalsh(W) > 0)


def test_weight_vector_round_trips_through_the_weights() -> None:
    x = np.random.default_rng(3).uniform(-2, 2, N_WEIGHT_VARIABLES)
    np.testing.assert_allclose(vector_from_weights(*weights_from_vector(x)), x, atol=1e-12)
    assert N_WEIGHT_VARIABLES == 24


def test_wrong_number_of_weight_variables_is_rejected() -> None:
    with pytest.raises(ValueError, match="24"):
        weights_from_vector(np.zeros(23))


def test_lqr_closed_loop_is_the_linear_controllers_closed_loop(model: Model) -> None:
    # u = -K x as the `linear` law of Eq. 25 gives the same A that analyze builds from its Jacobians
    plant = linear_plant(model, "viscous")
    problem = LQRProblem.build(model, "viscous", ObjectiveConfig())
    x = np.random.default_rng(11).uniform(-1, 1, N_WEIGHT_VARIABLES)
    ev = problem.evaluate(x)
    K = problem.gain(x)
    P, D = LinearController(K[:, :3], K[:, 3:]).jacobians()
    np.testing.assert_allclose(ev.A, plant.closed_loop(P, D), atol=1e-9)
    np.testing.assert_array_equal(ev.P, P)
    np.testing.assert_array_equal(ev.D, D)
    assert np.all(ev.eigenvalues.real < 0)  # an LQR closes a stable loop


def test_riccati_solution_satisfies_the_equation_on_the_paper_plant(model: Model) -> None:
    A, B = open_loop(linear_plant(model, "viscous"))
    Q, R = weights_from_vector(np.random.default_rng(5).uniform(-1, 1, N_WEIGHT_VARIABLES))
    K, X = lqr_gain(A, B, Q, R)
    residual = A.T @ X + X @ A - X @ B @ np.linalg.solve(R, B.T @ X) + Q
    assert np.abs(residual).max() < 1e-8 * max(1.0, np.abs(X).max())
    np.testing.assert_allclose(K, np.linalg.solve(R, B.T @ X))
