"""``orthosis rig-serve``: the virtual orthosis as its own process, on an emulated SLCAN adapter (or socketcan).

Line 1 of stdout is JSON with the pty path (or the socketcan channel); then one
JSON line per device event, a ``status`` line every ``chunk_periods`` enabled
periods (``enabled_periods``: how far a run has got, so that a client can wait
for progress instead of for time), and the device's statistics when it stops.
"""

from __future__ import annotations

import json
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from orthosis_cli.errors import ConfigError
from orthosis_cli.interrupts import deferred_interrupts
from orthosis_cli.rig.realtime import realtime_section


def _emit(obj: dict[str, Any]) -> None:
    sys.stdout.write(json.dumps(obj, default=float) + "\n")
    sys.stdout.flush()


def serve(
    experiment: str,
    model_path: Path | None = None,
    *,
    config: Path | None = None,
    truth_path: Path | None = None,
    sets: Sequence[str] = (),
    seed: int | None = None,
    transport: str | None = None,
    interface: str | None = None,
    channel: str | None = None,
    bitrate: int | None = None,
    bus_options: Sequence[str] = (),
    truth_out: Path | None = None,
    overwrite: bool = False,
) -> None:
    """Serve the device until SIGTERM or Ctrl-C, which end the loop between ticks (stats always emitted).

    Parameters
    ----------
    experiment : str
        Which fixture and pose to serve (as ``run-rig``).
    model_path : Path, optional
        The device's model, unless the truth file has one.
    config, truth_path : Path, optional
        The rig config and the device's ground truth.
    sets : sequence of str
        ``--set`` overrides (``truth.KEY=V`` for the truth).
    seed : int, optional
        Overrides the config's seed.
    transport : str, optional
        ``slcan`` (an emulated adapter on a pty, the default) or ``socketcan``.
    interface : str, optional
        Any python-can interface instead: the device opens that bus itself.
    channel : str, optional
        The socketcan interface, or the ``interface``'s channel.
    bitrate : int, optional
        Bit/s, for an ``interface`` that takes one.
    bus_options : sequence of str
        ``KEY=VALUE`` driver options for ``can.Bus``.
    truth_out : Path, optional
        Stream the device's ground truth to this HDF5 file.
    overwrite : bool
        Replace an existing ``truth_out``.
    """
    # installed first, so that a signal during set-up stops the device as soon as it starts
    with deferred_interrupts() as stop:
        from orthosis_cli.config import check_choice
        from orthosis_cli.model import Model
        from orthosis_cli.model.io import load_model
        from orthosis_cli.rig.config import load_rig_configs
        from orthosis_cli.rig.experiments import EXPERIMENTS
        from orthosis_cli.rig.protocol import State
        from orthosis_cli.rig.run import make_device
        from orthosis_cli.rig.transports import bus_spec, open_bus

        check_choice("--experiment", experiment, EXPERIMENTS)
        if transport is not None:
            check_choice("--transport", transport, ("slcan", "socketcan"))
        if interface == "virtual":
            raise ConfigError("rig-serve: the virtual bus lives in one process; run-rig serves it itself")
        bus_cfg = bus_spec(transport or (None if interface else "slcan"), interface, channel, bitrate, bus_options)
        if truth_out is not None:
            from orthosis_cli.artefacts import check_output

            check_output(truth_out, overwrite, ("hdf5",), option="--truth-out")
        cfg, truth = load_rig_configs(config, truth_path, sets, seed)
        if model_path is not None:
            model = load_model(model_path)
        elif truth.model is not None:
            model = Model(truth.model)
        else:
            raise ConfigError("rig-serve: --model is required when the truth file has no model section")
        from orthosis_cli.jobs.run_rig import check_legs

        check_legs(truth, model, truth_path)
        if bus_cfg.interface == "slcan" and interface is None:
            from orthosis_cli.rig.slcan_device import PtyAdapterBus

            bus: Any = PtyAdapterBus()
            _emit({"pty": bus.pty_path, "experiment": experiment, "timing": cfg.timing})
        else:
            bus = open_bus(bus_cfg)
            where = bus_cfg.channel or ("vcan0" if bus_cfg.interface == "socketcan" else None)
            _emit({bus_cfg.interface: where, "experiment": experiment, "timing": cfg.timing})
        rec = None
        if truth_out is not None:
            from orthosis_cli import artefacts
            from orthosis_cli.config import dump_yaml
            from orthosis_cli.rig.recorder import RunRecorder

            prov = artefacts.Provenance.for_inputs(
                artefacts.RIG_RUN_KIND,
                [model_path, config, truth_path],
                "# rig\n" + dump_yaml(cfg) + "# truth\n" + dump_yaml(truth),
                experiment=experiment,
                transport=bus_cfg.interface,
                role="device-truth",
            )
            rec = RunRecorder(truth_out, prov, cfg.chunk_periods, overwrite, pace="truth")

        def on_event(ev: dict[str, Any]) -> None:
            _emit(ev)
            if rec is not None:
                rec.event(ev)

        enabled_periods = 0

        def on_tick(row: dict[str, Any]) -> None:
            nonlocal enabled_periods
            if rec is not None:
                rec.row("truth", row)
            if row["state"] == State.ENABLED:
                enabled_periods += 1
                if enabled_periods % cfg.chunk_periods == 0:
                    status = {"source": "device", "kind": "status", "name": "enabled", "tick": row["tick"]}
                    _emit({**status, "t_s": row["t_s"], "enabled_periods": enabled_periods})

        device = make_device(bus, cfg, truth, model, experiment, on_event=on_event, on_tick=on_tick)
        applied: dict[str, Any] = {}
        try:
            with realtime_section(cfg.realtime, cfg.timing == "realtime") as applied:
                _emit({"source": "device", "kind": "realtime", **applied})
                device.serve_forever(stop.event)
        finally:
            stats = {
                "realtime": applied,
                "stats": device.stats.as_dict(),
                "e2e": device.proto.stats.as_dict(),
                "state": device.state.name.lower(),
            }
            if rec is not None:
                rec.attrs(timing=stats["stats"], stats=stats, period_s=cfg.period_s)
                rec.close(complete=True)
            _emit(stats)
            bus.shutdown()
