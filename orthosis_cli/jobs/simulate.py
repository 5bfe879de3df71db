"""``orthosis simulate``: crouch-to-stand in simulation from one initial condition (Sect. 4.1)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path

from orthosis_cli import artefacts, plots
from orthosis_cli.config import dump_yaml, load
from orthosis_cli.control.controllers import make_controller, model_mismatch, read_spec, spec_to_mapping
from orthosis_cli.control.mpc import timing
from orthosis_cli.errors import ConfigError, ModelError
from orthosis_cli.jobs import JobResult, naming, value_text
from orthosis_cli.model.io import load_model
from orthosis_cli.plots.sim import trajectory_figure
from orthosis_cli.sim.simulate import SimulateConfig, simulate, write_trajectory


def run(
    model: Path,
    controller: Path,
    out: Path,
    config: Path | None = None,
    sets: Sequence[str] = (),
    model_sets: Sequence[str] = (),
    *,
    plot: Path | None = None,
    compare: bool = False,
    overwrite: bool = False,
) -> JobResult:
    """Simulate the closed loop and write the trajectory with its metrics (settling, peak torque, ZMP).

    Parameters
    ----------
    model, controller : Path
        The model and controller artefacts.
    out : Path
        The trajectory to write.
    config : Path, optional
        The simulate config.
    sets, model_sets : sequence of str
        ``--set`` overrides of the config and ``--model-set`` overrides of the model.
    plot : Path, optional
        Also draw Fig. 9/10.
    compare : bool
        On the figure, overlay the MBC's linearisation (Eq. 16) dashed, as Fig. 9 does.
    overwrite : bool
        Replace existing outputs.
    """
    cfg = load(SimulateConfig, config, sets)
    if compare and plot is None:
        raise ConfigError("--compare overlays the linearisation on the figure: it needs --plot")
    artefacts.check_outputs(overwrite, out, plot)
    if plot is not None:
        plots.require()
    m = load_model(model, model_sets)
    spec = read_spec(controller)
    if compare and spec.type != "mbc":
        raise ConfigError(f"{controller}: --compare needs an mbc controller, got type {spec.type!r}")
    # the model and the start together may have no answer (no balanced ankle in the model's range): name both
    with naming(f"{model} with {config or 'the built-in simulate config'}", ModelError, already=[str(model)]):
        traj = simulate(m, make_controller(spec, m), cfg)
    prov = artefacts.Provenance.for_inputs(
        artefacts.TRAJECTORY_KIND,
        [model, controller, config],
        dump_yaml(cfg),
        model_sha256=m.digest(),
        model_overrides=list(model_sets),
        controller_spec=spec_to_mapping(spec),
    )
    write_trajectory(out, traj, prov, overwrite)
    if plot is not None:
        ref = simulate(m, make_controller(replace(spec, type="linearized-mbc"), m), cfg) if compare else None
        trajectory_figure(traj, plot, compare=ref, model_name=m.name)
    d = traj.metrics.as_dict()
    if traj.solves:
        s = traj.solves
        d |= timing(s["seconds"], s["iterations"], s["ok"], float(s["period_s"]))
    lines = [f"{k:>30} = {value_text(k, v)}" for k, v in d.items()]
    lines.append(f"wrote {out}" + (f" and {plot}" if plot is not None else ""))
    notes = [w] if (w := model_mismatch(controller, m)) else []
    return JobResult(summary=d, lines=lines, notes=notes)
