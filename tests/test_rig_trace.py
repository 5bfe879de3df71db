"""The CAN trace says who sent each frame, on one channel name per bus, in candump's or Vector's format."""

from __future__ import annotations

from pathlib import Path

import can
import cantools
import pytest
from typer.testing import CliRunner

from orthosis_cli.cli.app import app
from orthosis_cli.cli.options import EXPERIMENT_CHOICES, TRANSPORT_CHOICES
from orthosis_cli.rig.experiments import EXPERIMENTS
from orthosis_cli.rig.protocol import dbc_path
from orthosis_cli.rig.recorder import trace_channel

runner = CliRunner()
ROOT = Path(__file__).resolve().parent.parent
PAPER = ROOT / "configs" / "paper"


def _run(tmp_path: Path, *extra: str) -> Path:
    out = tmp_path / "run.h5"
    args = ["run-rig", "--model", str(PAPER / "model.yaml"), "--controller", str(PAPER / "mbc.yaml")]
    args += ["-e", "crouch-to-stand", "--set", "experiments.crouch_to_stand.duration_s=0.2", "--out", str(out)]
    res = runner.invoke(app, [*args, *extra])
    assert res.exit_code == 0, res.output
    return out


@pytest.mark.parametrize("fmt", ["log", "asc"])
def test_the_trace_marks_host_frames_tx_and_device_frames_rx(tmp_path: Path, fmt: str) -> None:
    out = _run(tmp_path, "--trace", fmt)
    frames = list(can.LogReader(str(out.with_suffix(f".{fmt}"))))
    db = cantools.database.load_file(str(dbc_path()))
    senders = {m.frame_id: m.senders[0] for m in db.messages}
    assert len(frames) > 1000
    by_id: dict[int, set[bool]] = {}
    for f in frames:
        by_id.setdefault(f.arbitration_id, set()).add(f.is_rx)
        db.decode_message(f.arbitration_id, f.data)  # every frame decodes with the DBC
    heartbeat = db.get_message_by_name("HostHeartbeat").frame_id
    joint_state = db.get_message_by_name("JointStateLeft").frame_id
    assert by_id[heartbeat] == {False}  # the host sent it: Tx
    assert by_id[joint_state] == {True}  # the device sent it: Rx
    # and so for every message: the DBC's sender says the direction
    assert {i: d for i, d in by_id.items()} == {i: {senders[i] != "HOST"} for i in by_id}
    # one channel for the whole bus (candump keeps the name; ASC numbers channels from 1)
    assert {f.channel for f in frames} == ({"virtual0"} if fmt == "log" else {0})


def test_no_trace_is_written_with_trace_none(tmp_path: Path) -> None:
    out = _run(tmp_path, "--trace", "none")
    assert not out.with_suffix(".log").exists() and not out.with_suffix(".asc").exists()


@pytest.mark.parametrize(
    ("interface", "channel", "name"),
    [
        ("virtual", "orthosis-rig-1a2b3c4d", "virtual0"),
        ("slcan", "/dev/pts/7", "slcan0"),
        ("socketcan", "vcan0", "vcan0"),
        ("pcan", "PCAN_USBBUS1", "PCAN_USBBUS1"),
        ("kvaser", "0", "kvaser0"),
    ],
)
def test_each_bus_has_one_trace_channel_name(interface: str, channel: str, name: str) -> None:
    assert trace_channel(interface, channel) == name


def test_the_experiment_choices_of_the_cli_are_the_rigs() -> None:
    from orthosis_cli.rig.transports import TRANSPORTS

    assert tuple(EXPERIMENTS) == EXPERIMENT_CHOICES
    assert tuple(TRANSPORTS) == TRANSPORT_CHOICES
