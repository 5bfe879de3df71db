r"""Integrators for the closed loop of Fig. 8: plant (Eq. 1, 8, 12) + controller (Eq. 15, 16, 25).

Two routes, one set of equations:

* :class:`ClosedLoop` is the reference right-hand side.  It calls
  :meth:`~orthosis_cli.model.plant.Plant.accel` and the controller's
  ``torques`` -- the reference dynamics path of the project -- vectorised over
  any batch of states.  :func:`rk4` steps it with numpy; ``simulate`` uses it.
* :mod:`orthosis_cli.sim.kernel` is a compiled (C) copy of the same closed
  loop for the viability engine and the rig's standing legs; it is
  pinned to this path by ``tests/test_integrate.py``.

The state is ``x = [q1, q2, q3, qd1, qd2, qd3]`` (rad, rad/s), followed by the integrator states
``z`` (rad s) for a law with integral action.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from orthosis_cli.control.controllers import Controller
from orthosis_cli.model.plant import Plant

Array = NDArray[Any]


class ClosedLoop:
    """The closed loop ``xdot = [qd, Plant.accel(q, qd, u), dz/dt]`` with ``u = controller.torques(q, qd, z)``.

    The state is ``[q, qd]`` (..., 6) for a static law and ``[q, qd, z]`` (..., 9) for one with
    integrator states z (``controller.n_states``).  Vectorised over any batch.

    Parameters
    ----------
    plant : Plant
        The plant.
    controller : Controller
        The law.
    """

    def __init__(self, plant: Plant, controller: Controller) -> None:
        self.plant = plant
        self.controller = controller
        self.n_states = 6 + int(getattr(controller, "n_states", 0))

    def _split(self, x: ArrayLike) -> tuple[Array, Array, Array | None]:
        xa = np.asarray(x, dtype=float)
        z = xa[..., 6:9] if self.n_states > 6 else None
        return xa[..., :3], xa[..., 3:6], z

    def torques(self, x: ArrayLike, t: ArrayLike | None = None) -> Array:
        """Actuator torques [u2, u3] before saturation, (..., 2).

        Parameters
        ----------
        x : array_like
            States, shape (..., n_states).
        t : array_like, optional
            Their times, s (broadcast with the batch shape), for a time-varying law.
        """
        q, qd, z = self._split(x)
        return self.controller.torques(q, qd, z, t)

    def accel(self, x: ArrayLike, t: ArrayLike | None = None) -> Array:
        """Joint accelerations qdd (..., 3) under the law's torques.

        Parameters
        ----------
        x : array_like
            States, shape (..., n_states).
        t : array_like, optional
            Their times, s, for a time-varying law.
        """
        q, qd, z = self._split(x)
        return self.plant.accel(q, qd, self.controller.torques(q, qd, z, t))

    def rhs(self, t: float, x: ArrayLike) -> Array:
        """``f(t, x)`` for any batch shape (..., n_states); also accepts scipy's flat state.

        Parameters
        ----------
        t : float
            Time, s (a time-varying law's clock; a static law's loop is autonomous).
        x : array_like
            States, shape (..., n_states).
        """
        q, qd, z = self._split(x)
        u = self.controller.torques(q, qd, z, t)
        parts = [qd, self.plant.accel(q, qd, u)]
        if z is not None:
            parts.append(self.controller.state_rate(q, qd, z, u))
        return np.concatenate(parts, axis=-1)

    def project(self, x: Array) -> Array:
        """The state with its integrators clamped to their limit (after each step of a fixed-step method).

        Parameters
        ----------
        x : ndarray
            States, shape (..., n_states).
        """
        if self.n_states == 6:
            return x
        out = np.array(x, dtype=float)
        out[..., 6:9] = self.controller.clamp_states(out[..., 6:9])
        return out

    def outputs(self, x: ArrayLike, t: ArrayLike | None = None) -> dict[str, Array]:
        """qdd, applied torques [u1, u2, u3], ZMP and momentum L at states (..., n_states).

        Parameters
        ----------
        x : array_like
            States, shape (..., n_states).
        t : array_like, optional
            Their times, s (broadcast with the batch shape), for a time-varying law.
        """
        q, qd, z = self._split(x)
        return self.outputs_of(x, self.controller.torques(q, qd, z, t))

    def outputs_of(self, x: ArrayLike, u_act: ArrayLike) -> dict[str, Array]:
        """:meth:`outputs` under given commands ``u_act`` (..., 2) (a sampled law's held torques).

        Parameters
        ----------
        x : array_like
            States, shape (..., n_states).
        u_act : array_like
            The commanded knee and hip torques, Nm.
        """
        q, qd, _ = self._split(x)
        qdd = self.plant.accel(q, qd, u_act)
        model = self.plant.model
        L, _, _ = model.momentum(q, qd)
        return {
            "qdd": qdd,
            "u": self.plant.applied_torques(q, qd, u_act),
            "zmp": model.zmp(q, qd, qdd),
            "L": L,
        }


def rk4(
    f: Callable[[float, Array], Array],
    x0: ArrayLike,
    dt: float,
    n_steps: int,
    every: int = 1,
    project: Callable[[Array], Array] | None = None,
) -> Array:
    """Classical fixed-step RK4 of ``f`` from ``x0`` (any batch shape); returns every ``every``-th state.

    The output has shape ``(n_steps // every + 1, *x0.shape)`` and starts with ``x0``.  ``project``
    (e.g. :meth:`ClosedLoop.project`) is applied after each step.

    Parameters
    ----------
    f : callable
        Right-hand side ``f(t, x) -> xdot``, returning an array of ``x``'s shape.
    x0 : array_like
        Initial state, any batch shape (e.g. (..., 6)).
    dt : float
        Step, s.
    n_steps : int
        Number of steps; the last state is at ``n_steps * dt``.
    every : int
        Keep every ``every``-th state (the output's sample interval in steps).
    project : callable, optional
        Applied to the state after each step (the integrators' clamp).
    """
    x = np.array(x0, dtype=float)
    out = np.empty((n_steps // every + 1, *x.shape))
    out[0] = x
    t = 0.0
    h2 = 0.5 * dt
    for k in range(1, n_steps + 1):
        k1 = f(t, x)
        k2 = f(t + h2, x + h2 * k1)
        k3 = f(t + h2, x + h2 * k2)
        k4 = f(t + dt, x + dt * k3)
        x = x + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        if project is not None:
            x = project(x)
        t = k * dt
        if k % every == 0:
            out[k // every] = x
    return out
