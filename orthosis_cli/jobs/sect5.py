"""Sect. 5 on the virtual rig: the experiment's numbers from a rig run's truth trace, and the report section.

The paper reports, for its experiment: peak hip torques (59.4 Nm MBC, 45.6 Nm LQR), a ZMP exit of
the MBC at 0.34 s for about 0.05 s, steady state after 1.7 s (MBC) and 2.9 s (LQR) at 5.8 and 1.9
deg of hip, and in its discussion a hip oscillation of up to 30 deg with the MBC from the crouch
of Sect. 4.1.  :func:`trace_stats` measures the same quantities on the truth trace of a
``run-rig`` artefact (the left leg; with rigidly coupled legs both are one pendulum):

``peak_hip_torque_nm``
    the largest applied hip torque (after the device's clamp);
``peak_hip_command_nm``
    the largest commanded hip torque (what the controller asked for);
``zmp_first_exit_s``, ``zmp_exit_duration_s``
    when the ZMP first leaves the support region and how long that first excursion lasts;
``steady_time_s``
    the first time after which every joint stays within :data:`STEADY_BAND_DEG` of its final value
    (the mean over the last :data:`FINAL_WINDOW_S`);
``final_hip_deg``
    the hip angle from upright at the end (that mean);
``hip_oscillation_deg``
    half the hip's peak-to-peak range over the last half of the run (an oscillation's amplitude);
``duration_s``, ``fault``
    how long the run lasted, and 1 when the device faulted (0 otherwise).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

#: a joint is at steady state within this of its final value (deg)
STEADY_BAND_DEG = 1.0
#: the final value is the mean over this last stretch of the run (s)
FINAL_WINDOW_S = 0.5


def trace_stats(path: str | Path) -> dict[str, float | None]:
    """Sect. 5's quantities measured on a rig run's truth trace (left leg), see the module docstring.

    Parameters
    ----------
    path : str or Path
        An ``orthosis/rig-run`` artefact (``run-rig --out``).
    """
    from orthosis_cli.model.params import Assumptions
    from orthosis_cli.rig.recorder import read_run

    run = read_run(path)
    tr = run.truth
    # the experiment starts when the host enables the device (after its calibration at rest)
    on = np.asarray(tr["tick"]) >= int(run.attrs.get("enable_tick", 0))
    t = np.asarray(tr["t_s"], dtype=float)[on]
    t = t - t[0]
    q = np.degrees(np.asarray(tr["q"], dtype=float)[on, 0, :])
    q[:, 0] -= 90.0
    u = np.asarray(tr["u_applied"], dtype=float)[on, 0, :]
    zmp = np.asarray(tr["zmp_m"], dtype=float)[on, 0]
    out: dict[str, float | None] = {"duration_s": float(t[-1]), "fault": float(_faulted(run))}
    out["peak_hip_torque_nm"] = float(np.max(np.abs(u[:, 1])))
    cmd = run.host.get("u_cmd")
    out["peak_hip_command_nm"] = None if cmd is None else float(np.max(np.abs(np.asarray(cmd)[:, 0, 1])))
    heel, toe = run.attrs.get("support_heel_m"), run.attrs.get("support_toe_m")
    if heel is None or toe is None:
        a = Assumptions()
        heel, toe = a.support_heel_m, a.support_toe_m
    outside = (zmp < heel) | (zmp > toe)
    if outside.any():
        i0 = int(np.argmax(outside))
        back = np.flatnonzero(~outside[i0:])
        i1 = i0 + int(back[0]) if back.size else len(t) - 1
        out["zmp_first_exit_s"] = float(t[i0])
        out["zmp_exit_duration_s"] = float(t[i1] - t[i0])
    else:
        out["zmp_first_exit_s"] = None
        out["zmp_exit_duration_s"] = 0.0
    final = t >= t[-1] - FINAL_WINDOW_S
    qf = q[final].mean(axis=0)
    away = np.any(np.abs(q - qf) > STEADY_BAND_DEG, axis=1)
    last_away = np.flatnonzero(away)
    out["steady_time_s"] = 0.0 if last_away.size == 0 else float(t[min(last_away[-1] + 1, len(t) - 1)])
    out["final_hip_deg"] = float(qf[2])
    half = t >= t[-1] / 2
    out["hip_oscillation_deg"] = float(0.5 * (q[half, 2].max() - q[half, 2].min()))
    return out


def _faulted(run: Any) -> bool:
    return any(e.get("kind") == "fault" for e in run.events) or not run.complete


def fault_events(path: str | Path) -> list[dict[str, Any]]:
    """The fault events of a rig run (time, source, name, detail).

    Parameters
    ----------
    path : str or Path
        An ``orthosis/rig-run`` artefact.
    """
    from orthosis_cli.rig.recorder import read_run

    return [e for e in read_run(path).events if e.get("kind") == "fault"]
