"""Fault injection on the lock-step virtual rig: watchdog, drops, CRCs, limits, e-stop."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path
from typing import Any

import h5py
import numpy as np
import pytest
from rig_support import IDEAL, ideal_config

from orthosis_cli.control.controllers import load_controller
from orthosis_cli.model import Model
from orthosis_cli.rig.config import FaultInjection, RigConfig, SafetyLimits, Truth
from orthosis_cli.rig.protocol import State
from orthosis_cli.rig.run import RigRunSpec, run_rig
from orthosis_cli.rig.safety import Fault


def _run(model: Model, paper_dir: Path, out: Path, cfg: RigConfig, truth: Truth = IDEAL) -> dict[str, Any]:
    ctrl = load_controller(paper_dir / "mbc.yaml", model)
    return run_rig(model, ctrl, RigRunSpec("crouch-to-stand"), cfg, truth, out)


def _events(path: Path) -> list[dict[str, Any]]:
    with h5py.File(path) as fh:
        return [json.loads(e) for e in fh["events"][()]]


def test_commands_stop_gives_safe_off_within_the_watchdog_time_and_zero_torque(
    model: Model, paper_dir: Path, tmp_path: Path
) -> None:
    cfg = replace(ideal_config(1.0), faults=FaultInjection(stop_commands_after_s=0.3))
    out = tmp_path / "run.h5"
    summary = _run(model, paper_dir, out, cfg)
    assert summary["device_state"] == "safe_off"
    assert summary["device_faults"] & Fault.WATCHDOG.bit
    with h5py.File(out) as fh:
        htick, hu, hstate = fh["host/tick"][()], fh["host/u_cmd"][()], fh["host/state"][()]
        ttick, tu = fh["truth/tick"][()], fh["truth/u_applied"][()]
    last_cmd = int(htick[np.nonzero(np.abs(hu).sum(axis=(1, 2)) > 0)[0][-1]])
    safe_off = int(htick[np.nonzero(hstate == State.SAFE_OFF)[0][0]])
    fault = int(htick[np.nonzero(hstate == State.FAULT)[0][0]])
    assert fault - last_cmd == cfg.watchdog_periods + 1  # the last command's own period, then W missed
    assert safe_off - fault == cfg.fault_reaction_periods
    # the last command is held for the watchdog time, then the torque is zero for good
    after = ttick > last_cmd + cfg.watchdog_periods
    assert after.sum() > 5
    assert np.all(tu[after] == 0.0)
    assert np.any(tu[(ttick > last_cmd + 1) & ~after] != 0.0)


def test_ten_percent_dropped_commands_are_counted_and_the_run_continues(
    model: Model, paper_dir: Path, tmp_path: Path
) -> None:
    cfg = replace(ideal_config(1.5), faults=FaultInjection(drop_command_fraction=0.1))
    summary = _run(model, paper_dir, tmp_path / "run.h5", cfg)
    dropped = summary["host"]["commands_dropped"]
    assert dropped > 0.05 * summary["host"]["commands_sent"]
    lost = sum(summary["device_e2e"]["lost"].values())
    # every drop is seen through the rolling counters, except a leg's very first or last frame
    # (no frame before or after it to show the gap)
    assert dropped - 4 <= lost <= dropped
    assert 0 < summary["device"]["missed_command_periods"] <= dropped
    assert summary["device_faults"] == 0
    assert summary["device_state"] == "ready"  # disabled at the end, never faulted
    with h5py.File(tmp_path / "run.h5") as fh:
        assert fh["host/t_s"][-1] >= 1.5 - 1e-9


def test_corrupted_crcs_are_rejected_and_counted(model: Model, paper_dir: Path, tmp_path: Path) -> None:
    cfg = replace(ideal_config(1.0), faults=FaultInjection(corrupt_crc_fraction=0.1))
    summary = _run(model, paper_dir, tmp_path / "run.h5", cfg)
    corrupted = summary["host"]["commands_corrupted"]
    assert corrupted > 0
    assert sum(summary["device_e2e"]["crc_errors"].values()) == corrupted
    accepted = summary["device_e2e"]["accepted"]
    assert accepted["TorqueCmdLeft"] + accepted["TorqueCmdRight"] == summary["host"]["commands_sent"] - corrupted
    assert summary["device_faults"] == 0


def test_every_frame_corrupted_raises_the_e2e_fault(model: Model, paper_dir: Path, tmp_path: Path) -> None:
    cfg = replace(ideal_config(1.0), faults=FaultInjection(corrupt_crc_fraction=1.0))
    summary = _run(model, paper_dir, tmp_path / "run.h5", cfg)
    assert summary["device_faults"] & Fault.E2E.bit
    assert summary["device_state"] == "safe_off"


@pytest.mark.parametrize("limit", [6.0])
def test_no_torque_above_the_configured_limit_reaches_the_plant(
    model: Model, paper_dir: Path, tmp_path: Path, limit: float
) -> None:
    safety = SafetyLimits(torque_limit_nm=limit, continuous_torque_nm=3.0, peak_duration_s=0.3)
    cfg = replace(ideal_config(1.0), safety=safety)
    out = tmp_path / "run.h5"
    summary = _run(model, paper_dir, out, cfg, Truth())  # every non-ideality on, chatter included
    with h5py.File(out) as fh:
        tu = fh["truth/u_applied"][()]
        hu = fh["host/u_cmd"][()]
    assert np.abs(hu).max() > limit  # the controller asked for more
    assert np.abs(tu).max() <= limit + 1e-12
    assert summary["device"]["torque_clamped_periods"] > 0


def test_implausible_command_raises_the_torque_fault_and_cuts_the_torque(
    model: Model, paper_dir: Path, tmp_path: Path
) -> None:
    base = ideal_config(0.5)
    # the wire carries up to 32.767 Nm: a command of 40 Nm arrives saturated, still above 25
    cfg = replace(base, safety=replace(base.safety, torque_fault_nm=25.0), faults=FaultInjection(torque_offset_nm=40.0))
    out = tmp_path / "run.h5"
    summary = _run(model, paper_dir, out, cfg)
    assert summary["device_faults"] & Fault.TORQUE.bit
    with h5py.File(out) as fh:
        assert np.all(fh["truth/u_applied"][()] == 0.0)


def test_estop_goes_to_safe_off_at_once(model: Model, paper_dir: Path, tmp_path: Path) -> None:
    cfg = replace(ideal_config(1.0), faults=FaultInjection(estop_at_s=0.2))
    out = tmp_path / "run.h5"
    summary = _run(model, paper_dir, out, cfg)
    assert summary["device_state"] == "safe_off"
    ev = _events(out)
    estop = next(e for e in ev if e["source"] == "host" and e["name"] == "estop")
    off = next(e for e in ev if e["source"] == "device" and e["name"] == "safe-off")
    assert off["tick"] - estop["tick"] <= 1
    assert not any(e["kind"] == "state" and e["name"] == "fault" for e in ev)  # straight to safe-off
    assert any(e["kind"] == "fault" and e["name"] == "estop" for e in ev)
