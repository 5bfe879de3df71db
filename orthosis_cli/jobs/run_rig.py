"""``orthosis run-rig``: drive the virtual (or a real) orthosis over CAN through one experiment."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, cast

from numpy.typing import NDArray

from orthosis_cli import artefacts
from orthosis_cli.config import check_choice, load
from orthosis_cli.control.controllers import load_controller, model_mismatch
from orthosis_cli.errors import ModelError, RigError
from orthosis_cli.jobs import JobResult, Notify, naming, quiet
from orthosis_cli.model import Model
from orthosis_cli.model.io import load_model
from orthosis_cli.plots.rig import plot_dataset, plot_run
from orthosis_cli.resources import resolve
from orthosis_cli.rig.config import Truth, load_rig_configs
from orthosis_cli.rig.experiments import EXPERIMENTS
from orthosis_cli.rig.run import RigRunSpec, run_rig
from orthosis_cli.rig.transports import bus_spec


def summary_lines(out: Path, summary: dict[str, Any]) -> list[str]:
    """The plain-text summary: files written, device statistics, and the left leg's metrics.

    Parameters
    ----------
    out : Path
        The run's file.
    summary : dict
        :func:`orthosis_cli.rig.run.run_rig`'s summary.
    """
    lines = [f"wrote {out}" + (f" and {summary['trace']}" if "trace" in summary else "")]
    dev = summary.get("device")
    if dev:
        lines.append(
            f"device: {dev['ticks']} periods, state {summary['device_state']}, "
            f"missed command periods {dev['missed_command_periods']}, "
            f"deadline misses {dev['deadline_misses']} ({100 * dev['deadline_miss_rate']:.2f}%)"
        )
    met = summary.get("metrics", {}).get("truth_left") or summary.get("metrics", {}).get("host_left")
    if met:
        lines.append(
            f"peak torque {met['peak_torque_nm']:.2f} Nm, ZMP [{1000 * met['zmp_min_m']:.0f}, "
            f"{1000 * met['zmp_max_m']:.0f}] mm, hyperextension {met['peak_knee_hyperextension_deg']:.2f} deg"
        )
    return lines


def run(
    model: Path,
    experiment: str,
    out: Path,
    controller: Path | None = None,
    *,
    transport: str | None = None,
    interface: str | None = None,
    channel: str | None = None,
    bitrate: int | None = None,
    bus_options: Sequence[str] = (),
    config: Path | None = None,
    truth: Path | None = None,
    sets: Sequence[str] = (),
    seed: int | None = None,
    plot: Path | None = None,
    overwrite: bool = False,
    notify: Notify = quiet,
) -> JobResult:
    """Run an experiment on the rig; write the run (or dataset) HDF5 and a CAN trace with the same stem.

    A run in which the device faulted is complete and written, and exits 8, unless the host
    recovered from every fault (``faults.recover_after_s``: the device was ``enabled`` again
    after each); the faults are then in the summary and the run exits 0.

    Parameters
    ----------
    model : Path
        The model the host's controller (and, without a truth model, the device) uses.
    experiment : str
        crouch-to-stand, ankle-load, shank-release or thigh-torso-excitation.
    out : Path
        The run (or dataset) to write.
    controller : Path, optional
        The controller (crouch-to-stand).
    transport : str, optional
        The shorthand of a shipped interface: virtual (the default), slcan or socketcan.
    interface : str, optional
        Any python-can interface (pcan, kvaser...), instead of ``transport``.
    channel : str, optional
        The interface's channel (serial port, CAN interface, adapter channel).
    bitrate : int, optional
        Bit/s where the interface takes one (default 1 Mbit/s).
    bus_options : sequence of str
        ``KEY=VALUE`` driver options passed to ``can.Bus``.
    config, truth : Path, optional
        The rig config and the device's ground truth.
    sets : sequence of str
        ``--set`` overrides (``truth.KEY=V`` for the truth).
    seed : int, optional
        Overrides the config's seed.
    plot : Path, optional
        Also draw Fig. 13/14 (crouch-to-stand) or Fig. 4/5/7 (datasets).
    overwrite : bool
        Replace existing outputs.
    notify : callable
        Progress lines (stderr).
    """
    check_choice("--experiment", experiment, EXPERIMENTS)
    bus = bus_spec(transport, interface, channel, bitrate, bus_options)
    cfg, tr = load_rig_configs(config, truth, sets, seed)
    artefacts.check_outputs(overwrite, out, plot)
    m = load_model(model)
    check_legs(tr, m, truth)
    ctrl = load_controller(controller, m) if controller is not None else None
    spec = RigRunSpec(
        experiment=cast(Any, experiment),
        transport=bus.interface,
        channel=bus.channel,
        bitrate=bus.bitrate,
        options=bus.options,
    )
    summary = run_rig(
        m,
        ctrl,
        spec,
        cfg,
        tr,
        out,
        overwrite=overwrite,
        inputs=(model, controller, config, truth),
        progress=notify,
        planner=_planner(m, ctrl),
    )
    if plot is not None:
        drawn = plot_run(out, m, plot) if experiment == "crouch-to-stand" else plot_dataset(out, plot)
        summary["plot"] = str(drawn)
    # which model each side ran: the host's controller always --model's; the device the truth file's own
    # model when it has one (a truth written for another child overrides --model on the device side)
    summary["models"] = {
        "host": {"file": str(model), "model_sha256": m.digest()},
        "device": (
            {"file": str(truth), "model_sha256": _digest(tr.model), "from": "the truth file's model:"}
            if tr.model is not None
            else {"file": str(model), "model_sha256": m.digest(), "from": "--model"}
        ),
    }
    result = JobResult(summary=summary, lines=summary_lines(out, summary))
    if tr.model is not None and _digest(tr.model) != m.digest():
        result.notes.append(
            f"warning: the device simulates the truth file's model ({truth}), not {model}: the host's "
            "controller runs on --model, the plant on the truth's (drop the truth's model: to use --model for both)"
        )
    if ctrl is not None and controller is not None and (w := model_mismatch(controller, m)):
        result.notes.append(w)
    faults = summary.get("faults") or []
    faulted = [f for f in faults if not f.get("recovered")]
    recovered = [f for f in faults if f.get("recovered")]
    if recovered:
        result.lines.append(f"recovered from {len(recovered)} fault(s): {_what(recovered)}")
    if faulted:
        # the run and its data are complete, but a script must be able to tell that the device faulted
        result.exit_code = RigError.exit_code
        result.error = f"run-rig: the device faulted ({_what(faulted)}); {out} holds the run"
    return result


def _digest(params: Any) -> str:
    from orthosis_cli.model import Model

    return Model(params).digest()


def _what(faults: list[dict[str, Any]]) -> str:
    return "; ".join(f"{','.join(f['faults']) or 'fault'} at {f['t_s']:.3f} s" for f in faults)


Array = NDArray[Any]


def _planner(model: Model, controller: Any) -> Callable[[Array], tuple[Any, str]] | None:
    """The planner of a plan library's ``plan_on_rig`` (its plan config read now, before the rig starts)."""
    rig_plan = getattr(controller, "plan_on_rig", None)
    if rig_plan is None:
        return None
    from orthosis_cli.plan.config import PlanConfig
    from orthosis_cli.plan.online import plan_within

    cfg = load(PlanConfig, resolve(rig_plan.config), ())
    limit = float(controller.torque_limit_nm)

    def planner(x0: Array) -> tuple[Any, str]:
        done = plan_within(model, cfg, x0, rig_plan.time_limit_s, limit)
        return done.law, f"planned the measured start at margin level {done.level}"

    return planner


def check_legs(truth: Truth, model: Model, path: Path | None) -> None:
    """The device's two legs checked for being plants (the right leg's scales, the extra friction), naming the file.

    Parameters
    ----------
    truth : Truth
        The device's ground truth.
    model : Model
        The model the device simulates when the truth has none.
    path : Path, optional
        The truth file (None: the built-in truth and its ``--set`` overrides).
    """
    from orthosis_cli.rig.fixtures import leg_params

    where = f"{path if path is not None else '--set truth'}: legs"
    with naming(where, ModelError):
        for params in leg_params(truth, truth.model or model.params):
            Model(params).check_plant()
