"""Closed-loop analysis about upright: what ``orthosis analyze`` reports."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from orthosis_cli.control.controllers import Controller
from orthosis_cli.control.linearize import augmented_closed_loop, linear_plant, nullspace_ratios
from orthosis_cli.control.objective import ObjectiveConfig, ObjectiveTerms, objective
from orthosis_cli.model import Model

Array = NDArray[Any]


@dataclass(frozen=True)
class AnalyzeConfig:
    """Objective weights/limits and how friction enters the linearisation."""

    objective: ObjectiveConfig = ObjectiveConfig()
    friction_mode: Literal["viscous", "smoothed", "paper"] = "viscous"
    #: the linearised plant's foot stiffness; false: the pendulum without the foot spring (Sect. 6)
    ankle_stiffness: bool = True


@dataclass(frozen=True)
class Analysis:
    """The closed loop linearised about upright (Eq. 20) and its objective terms (Eq. 18-19).

    ``A`` is the 6x6 state matrix (8x8 with the two integrator states of a law with integral action:
    :func:`~orthosis_cli.control.linearize.augmented_closed_loop`), ``P`` and ``D`` the controller's 2x3
    Jacobians (Nm/rad, Nm s/rad),
    ``nullspace_ratios`` the velocity ratios of Appendix 1 and ``friction_mode`` how friction entered ``A``.
    """

    A: Array
    eigenvalues: NDArray[Any]
    P: Array
    D: Array
    terms: ObjectiveTerms
    nullspace_ratios: tuple[float, float]
    friction_mode: str

    @property
    def stable(self) -> bool:
        """Every closed-loop eigenvalue strictly in the left half-plane."""
        return bool(np.all(self.eigenvalues.real < 0))

    def as_dict(self) -> dict[str, Any]:
        """The analysis as plain lists and numbers; eigenvalues as [real, imag] pairs, sorted by real part."""
        eig = sorted(self.eigenvalues, key=lambda z: (z.real, z.imag))
        return {
            "A": self.A.tolist(),
            "eigenvalues": [[float(z.real), float(z.imag)] for z in eig],
            "P": self.P.tolist(),
            "D": self.D.tolist(),
            "J": self.terms.as_dict(),
            "stable": self.stable,
            "nullspace_ratios": list(self.nullspace_ratios),
            "friction_mode": self.friction_mode,
        }


def analyze(model: Model, controller: Controller, cfg: AnalyzeConfig = AnalyzeConfig()) -> Analysis:
    """Close the linearised loop with the controller's Jacobians and evaluate J on it.

    Parameters
    ----------
    model : Model
        The identified model, linearised about upright at rest.
    controller : Controller
        The control law; only its Eq. 20 Jacobians enter.
    cfg : AnalyzeConfig
        The objective's weights and limits, and how friction enters the linearisation.
    """
    P, D = controller.jacobians()
    plant = linear_plant(model, cfg.friction_mode, cfg.ankle_stiffness)
    if getattr(controller, "n_states", 0):
        A = augmented_closed_loop(plant, P, D, controller.KI, controller.integrated)  # type: ignore[attr-defined]
    else:
        A = plant.closed_loop(P, D)
    eig = np.linalg.eigvals(A)
    terms = objective(A, P, D, cfg.objective)
    return Analysis(A, eig, P, D, terms, nullspace_ratios(model), cfg.friction_mode)
