r"""Linear-quadratic regulator of the linearised plant (Sect. 4.1, Eq. 24-25).

The open loop about upright at rest, with the state :math:`x = [q - q_0;
\dot q]` and the actuator torques :math:`u = [u_2, u_3]`, is

.. math::

    \dot x = A x + B u,\quad
    A = \begin{bmatrix} 0 & I_3 \\ K_q & K_d \end{bmatrix},\quad
    B = \begin{bmatrix} 0 \\ M^{-1}_{:,2:3} \end{bmatrix}

(the pieces of :class:`~orthosis_cli.control.linearize.LinearPlant`: pendulum,
foot stiffness and the linearised friction).  For weights :math:`Q \succ 0`
(6x6) and :math:`R \succ 0` (2x2), the cost :math:`\int x^\top Q x + u^\top R u\,dt`
is minimised by :math:`u = -Kx` with :math:`K = R^{-1}B^\top X` and :math:`X` the
stabilising solution of the continuous algebraic Riccati equation

.. math::

    A^\top X + X A - X B R^{-1} B^\top X + Q = 0.

The controller is then the ``linear`` law of Eq. 25 with ``P = K[:, :3]`` and
``D = K[:, 3:]``; its Eq. 20 Jacobians are ``-P`` and ``-D``.

Weights from decision variables
-------------------------------
The paper fills the symmetric weights with 24 decision variables (21 for the
6x6 state weight, 3 for the 2x2 input weight) and adds a penalty for
indefinite weights.  Here the 24 variables are the entries of lower-triangular
Cholesky factors whose diagonal is stored as a logarithm (log-Cholesky):
:math:`Q = L_Q L_Q^\top`, :math:`(L_Q)_{ii} = e^{x_{ii}}`.  Every real vector
maps to a positive-definite pair and every positive-definite pair has exactly
one vector, so no penalty is needed and the optimiser never sees an invalid
point.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from orthosis_cli.control.linearize import LinearPlant
from orthosis_cli.errors import SynthesisError

Array = NDArray[Any]

N_STATES = 6
N_INPUTS = 2
#: 21 for the 6x6 state weight plus 3 for the 2x2 input weight
N_WEIGHT_VARIABLES = N_STATES * (N_STATES + 1) // 2 + N_INPUTS * (N_INPUTS + 1) // 2

_TRIL_Q = np.tril_indices(N_STATES)
_TRIL_R = np.tril_indices(N_INPUTS)


def open_loop(plant: LinearPlant) -> tuple[Array, Array]:
    """(A, B) of the open loop about upright: state [q - q0; qdot], input [u2, u3].

    Parameters
    ----------
    plant : LinearPlant
        The linearised plant: Kq, Kd and the input matrix B (rows 3..5 of A and B).
    """
    A = np.zeros((N_STATES, N_STATES))
    A[:3, 3:] = np.eye(3)
    A[3:, :3] = plant.Kq
    A[3:, 3:] = plant.Kd
    B = np.zeros((N_STATES, N_INPUTS))
    B[3:, :] = plant.B
    return A, B


def _log_cholesky(v: Array, n: int, tril: tuple[Array, Array]) -> Array:
    L = np.zeros((n, n))
    L[tril] = v
    d = np.diag_indices(n)
    L[d] = np.exp(L[d])
    return L @ L.T


def weights_from_vector(x: ArrayLike) -> tuple[Array, Array]:
    """The (Q, R) pair of 24 log-Cholesky decision variables (rows of the lower triangles, Q first).

    Parameters
    ----------
    x : array_like
        21 entries of the 6x6 factor L_Q then 3 of the 2x2 factor L_R, row by row, each diagonal
        entry as its logarithm; any shape with 24 elements.
    """
    v = np.asarray(x, dtype=float).ravel()
    if v.shape != (N_WEIGHT_VARIABLES,):
        raise ValueError(f"expected {N_WEIGHT_VARIABLES} LQR weight variables, got {v.shape}")
    nq = N_STATES * (N_STATES + 1) // 2
    return _log_cholesky(v[:nq], N_STATES, _TRIL_Q), _log_cholesky(v[nq:], N_INPUTS, _TRIL_R)


def _vector_part(W: Array) -> Array:
    L = np.linalg.cholesky(W)
    L[np.diag_indices(W.shape[0])] = np.log(np.diag(L))
    return L[np.tril_indices(W.shape[0])]


def vector_from_weights(Q: ArrayLike, R: ArrayLike) -> Array:
    """Inverse of :func:`weights_from_vector` (Q, R must be symmetric positive definite).

    Parameters
    ----------
    Q : array_like
        State weight, 6x6, on [q - q0; qdot].
    R : array_like
        Input weight, 2x2, on [u2, u3].
    """
    return np.concatenate([_vector_part(np.asarray(Q, dtype=float)), _vector_part(np.asarray(R, dtype=float))])


def lqr_gain(A: ArrayLike, B: ArrayLike, Q: ArrayLike, R: ArrayLike) -> tuple[Array, Array]:
    """State-feedback gain K = R^-1 B^T X and the Riccati solution X.

    Raises :class:`~orthosis_cli.errors.SynthesisError` when the Riccati
    equation has no stabilising solution (or the solver fails numerically).

    Parameters
    ----------
    A : array_like
        Open-loop state matrix, 6x6 (see :func:`open_loop`).
    B : array_like
        Input matrix, 6x2.
    Q : array_like
        State weight, 6x6, symmetric positive (semi-)definite.
    R : array_like
        Input weight, 2x2, symmetric positive definite.
    """
    from scipy.linalg import solve_continuous_are

    Am = np.asarray(A, dtype=float)
    Bm = np.asarray(B, dtype=float)
    Rm = np.asarray(R, dtype=float)
    try:
        X = solve_continuous_are(Am, Bm, np.asarray(Q, dtype=float), Rm)
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise SynthesisError(f"Riccati equation has no stabilising solution: {exc}") from None
    K = np.linalg.solve(Rm, Bm.T @ X)
    return K, X
