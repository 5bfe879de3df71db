"""Ctrl-C and SIGTERM stop a run at a safe point, and the run says so."""

from __future__ import annotations

import json
import os
import signal
import threading
from pathlib import Path

import h5py
import pytest
from rig_support import IDEAL, ideal_config

from orthosis_cli.control.controllers import load_controller
from orthosis_cli.errors import InterruptedRunError
from orthosis_cli.interrupts import deferred_interrupts
from orthosis_cli.model import Model
from orthosis_cli.rig.run import RigRunSpec, run_rig


def test_a_signal_inside_the_block_sets_the_request_instead_of_raising() -> None:
    with deferred_interrupts() as req:
        os.kill(os.getpid(), signal.SIGINT)
        assert req.is_set()
        assert req.exit_code == 130
        with pytest.raises(KeyboardInterrupt):
            req.check()


def test_sigterm_asks_for_a_stop_with_its_own_exit_code() -> None:
    with deferred_interrupts() as req:
        os.kill(os.getpid(), signal.SIGTERM)
        assert req.is_set()
        assert req.exit_code == 143


def test_a_second_ctrl_c_interrupts_at_once() -> None:
    with deferred_interrupts():
        os.kill(os.getpid(), signal.SIGINT)
        with pytest.raises(KeyboardInterrupt):
            os.kill(os.getpid(), signal.SIGINT)


def test_the_previous_handlers_are_back_after_the_block() -> None:
    before = signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)
    with deferred_interrupts():
        assert signal.getsignal(signal.SIGINT) is not before[0]
    assert (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)) == before


@pytest.mark.parametrize(("signum", "code"), [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_signal_during_a_rig_run_keeps_the_data_and_disables_the_device(
    model: Model, paper_dir: Path, tmp_path: Path, signum: int, code: int
) -> None:
    ctrl = load_controller(paper_dir / "mbc.yaml", model)
    out = tmp_path / "run.h5"
    timer = threading.Timer(1.0, os.kill, (os.getpid(), signum))
    timer.start()
    try:
        with pytest.raises(InterruptedRunError) as info:
            run_rig(model, ctrl, RigRunSpec("crouch-to-stand"), ideal_config(600.0), IDEAL, out)
    finally:
        timer.cancel()
    assert info.value.exit_code == code
    assert "interrupted" in str(info.value)
    with h5py.File(out) as fh:
        assert not fh.attrs["complete"]
        assert fh["host/t_s"].shape[0] > 100
        host_events = [json.loads(e) for e in fh["events"][()]]
    commands = [e["name"] for e in host_events if e["source"] == "host" and e["kind"] == "command"]
    assert commands[-1] == "disable"
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
