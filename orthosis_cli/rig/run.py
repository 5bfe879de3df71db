"""``run-rig`` as a library call: transport, device (when in-process), host, experiment, outputs."""

from __future__ import annotations

import contextlib
import math
import threading
import time
import uuid
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from orthosis_cli import artefacts
from orthosis_cli.config import dump_yaml
from orthosis_cli.control.controllers import Controller
from orthosis_cli.errors import ConfigError, InterruptedRunError, RigError
from orthosis_cli.interrupts import StopRequest, deferred_interrupts
from orthosis_cli.model import Model
from orthosis_cli.model.plant import Plant, PlantOptions
from orthosis_cli.rig import experiments as ex
from orthosis_cli.rig.config import RigConfig, Truth
from orthosis_cli.rig.device import Device
from orthosis_cli.rig.host import Host
from orthosis_cli.rig.protocol import Command
from orthosis_cli.rig.realtime import describe as describe_realtime
from orthosis_cli.rig.realtime import realtime_section
from orthosis_cli.rig.recorder import RunRecorder, Trace, trace_channel, trace_path
from orthosis_cli.rig.sensors import Instruments
from orthosis_cli.rig.transports import BusSpec, open_bus
from orthosis_cli.sim.metrics import trajectory_metrics

RUN_KIND = artefacts.RIG_RUN_KIND
DATASET_KIND = artefacts.DATASET_KIND


@dataclass(frozen=True)
class RigRunSpec:
    """What to run and over which bus: the experiment, the python-can interface, its channel and bitrate (bit/s).

    ``transport`` is any python-can interface name (``virtual``, ``slcan`` and ``socketcan`` are
    the shipped ones).  Without a ``channel`` the virtual transport gets a channel of its own for
    the run and socketcan uses ``vcan0``; slcan needs one.  ``options`` go to ``can.Bus`` as they are.
    """

    experiment: ex.ExperimentName
    transport: str = "virtual"
    channel: str | None = None
    bitrate: int | None = 1_000_000
    options: Mapping[str, Any] = field(default_factory=dict)


def initial_pose(cfg: RigConfig) -> np.ndarray:
    """The crouch-to-stand start pose, (3,) rad: ``initial_deg`` with the ankle measured from upright (π/2).

    Parameters
    ----------
    cfg : RigConfig
        Its ``experiments.crouch_to_stand.initial_deg`` (ankle, knee, hip) gives the pose.
    """
    d = cfg.experiments.crouch_to_stand.initial_deg
    return np.array([math.pi / 2 + math.radians(d[0]), math.radians(d[1]), math.radians(d[2])])


def make_device(bus: Any, cfg: RigConfig, truth: Truth, model: Model, experiment: str, **kw: Any) -> Device:
    """A :class:`Device` on ``bus`` in the fixture of ``experiment``, at its start pose.

    The standing fixture starts at :func:`initial_pose`, the others upright (the
    upside-down fixture then holds its shank angle).

    Parameters
    ----------
    bus : can.BusABC
        The device's end of the bus.
    cfg : RigConfig
        The rig config.
    truth : Truth
        The device's ground truth.
    model : Model
        Its parameters are the device's unless ``truth`` has its own.
    experiment : str
        One of :data:`~orthosis_cli.rig.experiments.EXPERIMENTS`; it picks the fixture.
    **kw : Any
        Passed on to :class:`Device` (``on_tick``, ``on_event``).
    """
    fixture = ex.FIXTURE_OF[experiment]
    q0 = initial_pose(cfg) if fixture == "standing" else np.array([math.pi / 2, 0.0, 0.0])
    return Device(bus, cfg, truth, model.params, fixture, q0, **kw)


def host_metrics(model: Model, t: np.ndarray, q: np.ndarray, qd: np.ndarray, u: np.ndarray) -> dict[str, Any]:
    """Metrics of the host's view; the ZMP from accelerations of the dynamics model (as in Sect. 5).

    Parameters
    ----------
    model : Model
        The host's model; it gives the accelerations, the ZMP and the support region.
    t : array (n,)
        Time, s.
    q, qd : array (n, 3)
        One leg's estimated angles (rad) and velocities (rad/s).
    u : array (n, 2)
        That leg's commanded [knee, hip] torques, Nm.
    """
    qdd = Plant(model, PlantOptions()).accel(q, qd, u)
    zmp = model.zmp(q, qd, qdd)
    a = model.params.assumptions
    return trajectory_metrics(t, q, u, zmp, (a.support_heel_m, a.support_toe_m)).as_dict()


def run_rig(
    model: Model,
    controller: Controller | None,
    spec: RigRunSpec,
    cfg: RigConfig,
    truth: Truth,
    out: str | Path,
    *,
    overwrite: bool = False,
    inputs: tuple[str | Path | None, ...] = (),
    progress: Callable[[str], None] | None = None,
    planner: ex.Planner | None = None,
) -> dict[str, Any]:
    """Run one experiment on the rig and write its outputs; returns a summary.

    Ctrl-C or SIGTERM stops the run between two periods: the device is told to
    DISABLE, the data recorded so far is kept (``complete = False``) and
    :class:`InterruptedRunError` carries the exit code 128 + signal.

    Parameters
    ----------
    model : Model
        The host's model, and the device's unless ``truth`` has its own.
    controller : Controller, optional
        The controller; required for crouch-to-stand, unused by the identification experiments.
    spec : RigRunSpec
        The experiment and the transport.
    cfg : RigConfig
        The rig config.
    truth : Truth
        The in-process device's ground truth; its instruments and upside-down shank angle are
        used with every transport.
    out : str or Path
        The run (crouch-to-stand, streamed as it goes) or the dataset to write; the CAN trace
        goes next to it.
    overwrite : bool
        Replace existing outputs.
    inputs : tuple of str or Path
        The input files, for the provenance.
    progress : callable, optional
        Receives a line as the run starts.
    planner : callable, optional
        Plans a start a plan library has no plan near, before the device is enabled
        (:func:`orthosis_cli.rig.experiments.crouch_to_stand`).

    Returns
    -------
    dict
        JSON-ready: the host's (and an in-process device's) statistics and E2E counts, the
        last state seen, :func:`faults_seen`, the trace's path and, for crouch-to-stand, the metrics.
    """
    with deferred_interrupts() as stop_request:
        return _run_rig(model, controller, spec, cfg, truth, out, overwrite, inputs, progress, stop_request, planner)


def _run_rig(
    model: Model,
    controller: Controller | None,
    spec: RigRunSpec,
    cfg: RigConfig,
    truth: Truth,
    out: Path | str,
    overwrite: bool,
    inputs: tuple[str | Path | None, ...],
    progress: Callable[[str], None] | None,
    stop_request: StopRequest,
    planner: ex.Planner | None = None,
) -> dict[str, Any]:
    if spec.experiment == "crouch-to-stand" and controller is None:
        raise ConfigError("crouch-to-stand: --controller is required")
    out = Path(out)
    artefacts.check_output(out, overwrite, ("hdf5",))
    config_yaml = "# rig\n" + dump_yaml(cfg) + "# truth\n" + dump_yaml(truth)
    in_process = spec.transport == "virtual"
    channel = spec.channel or f"orthosis-rig-{uuid.uuid4().hex[:8]}"
    host_bus = open_bus(BusSpec(spec.transport, channel if in_process else spec.channel, spec.bitrate, spec.options))
    device_bus = open_bus("virtual", channel) if in_process else None
    trace = None
    if cfg.trace != "none":
        trace = Trace(trace_path(out, cfg.trace), cfg.trace, trace_channel(spec.transport, spec.channel))
    recorder: RunRecorder | None = None
    device: Device | None = None
    host: Host | None = None
    stop = threading.Event()
    thread: threading.Thread | None = None
    complete = False
    os_settings = contextlib.ExitStack()
    try:
        if spec.experiment == "crouch-to-stand":
            prov = artefacts.Provenance.for_inputs(
                RUN_KIND, list(inputs), config_yaml, experiment=spec.experiment, transport=spec.transport
            )
            recorder = RunRecorder(out, prov, cfg.chunk_periods, overwrite)
        rec = recorder

        def truth_sink(r: dict[str, Any]) -> None:
            if rec is not None:
                rec.row("truth", r)

        def event_sink(e: dict[str, Any]) -> None:
            if rec is not None:
                rec.event(e)

        # before the device's thread starts, which inherits the scheduling class and the affinity
        applied = os_settings.enter_context(realtime_section(cfg.realtime, cfg.timing == "realtime"))
        if progress:
            progress(f"run-rig: operating system: {describe_realtime(applied)}")
        pump = None
        if device_bus is not None:
            device = make_device(
                device_bus, cfg, truth, model, spec.experiment, on_tick=truth_sink, on_event=event_sink
            )
            if cfg.timing == "lockstep":
                pump = device.service
            else:
                thread = threading.Thread(target=device.serve_forever, args=(stop,), daemon=True)
                thread.start()
        host = Host(host_bus, cfg, pump=pump, trace=trace, on_event=event_sink, stop_request=stop_request)
        epoch = artefacts.source_date_epoch()
        if trace is not None and epoch is not None and cfg.timing == "lockstep":
            # a lock-step run's frames are the same every time; its wall-clock stamps are not
            stepped = host
            trace.clock = lambda: epoch + stepped.stats.periods * stepped.dt

        def host_sink(r: dict[str, Any]) -> None:
            if rec is not None:
                rec.row("host", r)

        if progress:
            progress(f"run-rig: {spec.experiment} over {spec.transport} ({cfg.timing}, {cfg.control_rate_hz:g} Hz)")
        result: Any
        # the lab instruments of the identification fixtures: their own stream of the seed
        instruments = Instruments(truth.effective().instruments, np.random.default_rng(cfg.seed + 3))
        if spec.experiment == "crouch-to-stand":
            assert controller is not None
            duration = cfg.experiments.crouch_to_stand.duration_s
            result = ex.crouch_to_stand(host, controller, duration, host_sink, planner)
        elif spec.experiment == "ankle-load":
            result = ex.ankle_load(host, model, cfg.experiments.ankle_load, instruments=instruments)
        elif spec.experiment == "shank-release":
            result = ex.shank_release(host, model, cfg.experiments.shank_release)
        else:
            shank = math.radians(truth.fixture.upside_down_shank_angle_deg)
            result = ex.thigh_torso_excitation(
                host, shank, cfg.experiments.thigh_torso_excitation, instruments=instruments
            )
        stop.set()
        if thread is not None:
            thread.join(timeout=2.0)
        summary: dict[str, Any] = {
            "out": str(out),
            "experiment": spec.experiment,
            "transport": spec.transport,
            "timing": cfg.timing,
            "control_rate_hz": cfg.control_rate_hz,
            "host": host.stats.as_dict(),
            "host_e2e": host.proto.stats.as_dict(),
            # what the host saw: the device's reports over the bus, the same for every transport
            "host_state": host.state.name.lower() if host.state is not None else None,
            "faults": faults_seen(host.events),
            "realtime": applied,
        }
        solve_timing = getattr(controller, "timing", None)
        if callable(solve_timing):
            # a sampled law's solves (the MPC's): the distribution the device period is judged by
            summary["solve_time"] = solve_timing()
        if trace is not None:
            summary["trace"] = str(trace.path)
        if device is not None:
            summary["device"] = device.stats.as_dict()
            summary["device_e2e"] = device.proto.stats.as_dict()
            summary["device_state"] = device.state.name.lower()
            summary["device_faults"] = device.faults
        if recorder is not None:
            _finish_run(recorder, model, result, host, device, summary)
        else:
            _write_dataset(out, spec.experiment, result, cfg, truth, inputs, config_yaml, overwrite)
        complete = True
        return summary
    except KeyboardInterrupt:
        if host is not None:
            _disable_quietly(host, thread is not None)
        kept = "the data recorded so far was kept (complete = False)" if recorder is not None else "nothing was written"
        err = InterruptedRunError(f"{out}: interrupted; {kept}")
        err.exit_code = stop_request.exit_code
        raise err from None
    finally:
        stop.set()
        if thread is not None:
            thread.join(timeout=2.0)
        os_settings.close()
        started = recorder is not None and recorder.periods > 0
        if recorder is not None:
            recorder.close(complete)
        if trace is not None:
            trace.close()
        if recorder is not None and not complete and not started:
            # nothing was recorded (no device answered the bring-up): leave nothing behind, so that the
            # next try is not refused as "output exists"
            recorder.path.unlink(missing_ok=True)
            if trace is not None:
                trace.path.unlink(missing_ok=True)
        host_bus.shutdown()
        if device_bus is not None:
            device_bus.shutdown()


def faults_seen(events: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Faults the host saw the device raise once it was told to enable, each once, from the host's own events.

    A fault latched from an earlier run and reset during bring-up does not count.

    Parameters
    ----------
    events : list of dict
        The host's events (``Host.events``).

    Returns
    -------
    list of dict
        ``t_s``, ``tick``, ``state`` (``fault`` or ``safe-off``), ``faults`` (their names) and
        ``recovered`` (the host saw the device ``enabled`` again later: ``faults.recover_after_s``) of each.
    """
    out: list[dict[str, Any]] = []
    enabled = False
    last = ""
    for e in events:
        # from the ENABLE command on: a fault in the very period that enables is never seen as `enabled`
        if e["kind"] == "command" and e["name"] == "enable":
            enabled = True
        if e["kind"] != "state":
            continue
        enabled = enabled or e["name"] == "enabled"
        detail = e["detail"] if e["name"] in ("fault", "safe-off") else ""
        if e["name"] == "enabled":
            for f in out:
                f["recovered"] = True
        if enabled and detail and detail != last:
            out.append(
                {
                    "t_s": e["t_s"],
                    "tick": e["tick"],
                    "state": e["name"],
                    "faults": detail.split(","),
                    "recovered": False,
                }
            )
        last = detail
    return out


def _disable_quietly(host: Host, threaded_device: bool) -> None:
    """Leave the device safe at once rather than after its heartbeat timeout; best effort.

    Sent whatever the last state seen: the interrupt may fall between ENABLE and the first enabled
    status, and a device that is not enabled ignores DISABLE.  An in-process device is given the
    chance to act on it before it stops.
    """
    try:
        host.send_control(Command.DISABLE)
        if host.pump is not None:
            host.pump()
        elif threaded_device:
            time.sleep(3 * host.dt)
    except Exception:  # the bus may already be gone; the device's watchdog still covers it
        pass


def _finish_run(
    rec: RunRecorder, model: Model, log: ex.HostLog, host: Host, device: Device | None, summary: dict[str, Any]
) -> None:
    rec.flush()
    t = log.array("t_s")
    if len(t) < 2:
        raise RigError("the run recorded fewer than two periods")
    q, qd, u = log.array("q"), log.array("qd"), log.array("u_cmd")
    metrics: dict[str, Any] = {"host_left": host_metrics(model, t, q[:, 0], qd[:, 0], u[:, 0])}
    if device is not None and "q" in rec.fh.get("truth", {}):
        tr = rec.fh["truth"]
        tick = np.asarray(rec.fh["host/tick"])
        ttick = np.asarray(tr["tick"])
        sel = np.isin(ttick, tick)
        tq, tu, tz = np.asarray(tr["q"])[sel], np.asarray(tr["u_applied"])[sel], np.asarray(tr["zmp_m"])[sel]
        tt = (ttick[sel] - tick[0]) * host.dt
        a = model.params.assumptions
        for leg, name in enumerate(("left", "right")):
            metrics[f"truth_{name}"] = trajectory_metrics(
                tt, tq[:, leg], tu[:, leg], tz[:, leg], (a.support_heel_m, a.support_toe_m)
            ).as_dict()
    for name, m in metrics.items():
        rec.metrics(name, m)
    summary["metrics"] = metrics
    timing = {k: v for k, v in summary.get("device", {}).items()} | {"host": summary["host"]}
    timing["realtime"] = summary["realtime"]
    rec.attrs(
        timing=_as_recorded(timing),
        stats=_as_recorded(summary),
        enable_tick=int(log.rows[0]["tick"]),
        period_s=host.dt,
    )


#: the summary's fields that the wall clock measured (a reproducible run records them as null)
WALL_CLOCK_FIELDS = frozenset(
    {
        "round_trip_median_s",
        "round_trip_p99_s",
        "round_trip_max_s",
        "tick_time_median_s",
        "tick_time_max_s",
        "lateness_median_s",
        "lateness_p99_s",
        "max_lateness_s",
    }
)


def _as_recorded(d: Any) -> Any:
    """``d`` as the artefact keeps it: in a reproducible run (``SOURCE_DATE_EPOCH``), wall-clock fields are null.

    The run's ``--json`` summary keeps them; a lock-step run's frames and states are the same every time.
    """
    if not artefacts.reproducible():
        return d
    if isinstance(d, dict):
        return {k: None if k in WALL_CLOCK_FIELDS else _as_recorded(v) for k, v in d.items()}
    return d


def _write_dataset(
    out: Path,
    experiment: str,
    result: Any,
    cfg: RigConfig,
    truth: Truth,
    inputs: tuple[str | Path | None, ...],
    config_yaml: str,
    overwrite: bool,
) -> None:
    prov = artefacts.Provenance.for_inputs(
        DATASET_KIND,
        list(inputs),
        config_yaml,
        experiment=experiment,
        sample_rate_hz=cfg.control_rate_hz,
        truth_yaml=dump_yaml(truth),
        seed=cfg.seed,
    )
    # gzip keeps the shipped datasets small (datasets/); shuffle helps on float64
    comp: dict[str, Any] = {"compression": "gzip", "compression_opts": 9, "shuffle": True}
    with artefacts.write_h5(out, prov, overwrite) as fh:
        if experiment == "ankle-load":
            for key in ("moment_nm", "angle_rad", "direction"):
                fh.create_dataset(key, data=result[key], **comp)
        elif experiment == "shank-release":
            for k, trial in enumerate(result):
                g = fh.create_group(f"trials/{k}")
                g.create_dataset("t_s", data=trial["t_s"], **comp)
                g.create_dataset("angle_rad", data=trial["angle_rad"], **comp)
                g.attrs["release_time_s"] = float(trial["release_time_s"])
                g.attrs["direction"] = int(trial["direction"])
        else:
            for key in ("t_s", "q_rad", "u_nm"):
                fh.create_dataset(key, data=result[key], **comp)
