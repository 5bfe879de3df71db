r"""Non-nominal joint torques of Eq. 12: damping, Coulomb friction and bias.

The identified model (Eq. 9, 10) writes the applied torque as
:math:`u = Y_n\Phi_n + Y_{sa}\Phi_{sa} + Y_{tta}\Phi_{tta}`.  These terms are what
the actuators must supply on top of the rigid-body torques; in a forward
simulation they act against the motion.

* ankle: viscous damping :math:`d_{ap}` below the threshold :math:`q_r`
  (plantarflexion) and :math:`d_{ad}` above it (dorsiflexion);
* knee and hip: viscous :math:`d`, Coulomb :math:`c\,\mathrm{sgn}(\dot q)` and a
  torque bias :math:`b`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from orthosis_cli.model.ankle import sigmoid, smooth_sign
from orthosis_cli.model.params import Assumptions, Friction
from orthosis_cli.model.pendulum import as_array

Array = NDArray[Any]


@dataclass(frozen=True)
class FrictionTerms:
    """Which non-nominal terms are active (each can be switched off)."""

    ankle_damping: bool = True
    viscous: bool = True
    coulomb: bool = True
    bias: bool = True


def ankle_damping_coefficient(fr: Friction, asm: Assumptions, q1: ArrayLike, *, smooth: bool = True) -> Array:
    """Ankle damping at ankle angle q_1: d_ap below q_r, d_ad above (blended when ``smooth``), Nm s/rad.

    Parameters
    ----------
    fr : Friction
        Supplies d_ap and d_ad (Phi_7, Phi_8 of Table 6).
    asm : Assumptions
        Supplies the threshold :math:`q_r - \\pi/2` and the width of the smooth switch.
    q1 : array_like
        Ankle joint angle, rad (pi/2 upright), any shape.
    smooth : bool
        Blend the two coefficients with a sigmoid of width ``ankle_damping_switch_width_rad``;
        otherwise switch abruptly (d_ap at q_r itself).
    """
    x = as_array(q1) - (math.pi / 2 + asm.ankle_damping_threshold_rad)
    s = sigmoid(x, asm.ankle_damping_switch_width_rad) if smooth else (x > 0).astype(float)
    return (1.0 - s) * fr.ankle_plantar_damping_nm_s_per_rad + s * fr.ankle_dorsi_damping_nm_s_per_rad


def torque(
    fr: Friction,
    asm: Assumptions,
    q: ArrayLike,
    qd: ArrayLike,
    terms: FrictionTerms = FrictionTerms(),
    *,
    smooth: bool = True,
) -> Array:
    """Non-nominal torque :math:`Y_{sa}\\Phi_{sa} + Y_{tta}\\Phi_{tta}`, shape ``(..., 3)``.

    ``smooth`` uses the paper's :math:`2S_w - 1` for sgn (and a sigmoid for the
    ankle switch); otherwise the exact discontinuous forms are used.

    Parameters
    ----------
    fr : Friction
        The non-nominal parameters Phi_7..Phi_14 (Table 6).
    asm : Assumptions
        The ankle damping threshold and the smoothing widths.
    q, qd : array_like
        Joint angles (rad) and velocities (rad/s), shape (..., 3); they broadcast together.
    terms : FrictionTerms
        Which terms are included; the others contribute zero.
    smooth : bool
        Use the smooth approximations rather than the discontinuous forms.
    """
    qa = as_array(q)
    v = as_array(qd)
    v1, v2, v3 = v[..., 0], v[..., 1], v[..., 2]
    zero = np.zeros(np.broadcast_shapes(qa.shape, v.shape)[:-1])
    t1 = zero.copy()
    t2 = zero.copy()
    t3 = zero.copy()
    if terms.ankle_damping:
        t1 = t1 + ankle_damping_coefficient(fr, asm, qa[..., 0], smooth=smooth) * v1
    if terms.viscous:
        t2 = t2 + fr.knee_viscous_nm_s_per_rad * v2
        t3 = t3 + fr.hip_viscous_nm_s_per_rad * v3
    if terms.coulomb:
        w = asm.sign_smoothing_rad_per_s
        sg2 = smooth_sign(v2, w) if smooth else np.sign(v2)
        sg3 = smooth_sign(v3, w) if smooth else np.sign(v3)
        t2 = t2 + fr.knee_coulomb_nm * sg2
        t3 = t3 + fr.hip_coulomb_nm * sg3
    if terms.bias:
        t2 = t2 + fr.knee_bias_nm
        t3 = t3 + fr.hip_bias_nm
    return np.stack([t1, t2, t3], axis=-1)
