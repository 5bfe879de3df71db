"""The orthosis-dummy model (Sect. 2): parameters, dynamics, foot, friction, ZMP."""

from orthosis_cli.model.friction import FrictionTerms
from orthosis_cli.model.model import Q0, Model
from orthosis_cli.model.params import (
    AnkleStiffness,
    Assumptions,
    Friction,
    Inertial,
    Links,
    ModelParams,
    StandardErrors,
)

__all__ = [
    "Q0",
    "AnkleStiffness",
    "Assumptions",
    "Friction",
    "FrictionTerms",
    "Inertial",
    "Links",
    "Model",
    "ModelParams",
    "StandardErrors",
]
