"""``orthosis synthesize``: gains by closed-loop pole placement (Sect. 3.1, 4.1), screened on the full plant."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from orthosis_cli.config import load
from orthosis_cli.control.multistart import ProgressFn
from orthosis_cli.control.synthesis import resolve_outputs, write_result
from orthosis_cli.design.synthesis import SynthesisConfig, synthesize
from orthosis_cli.jobs import JobResult
from orthosis_cli.model.io import load_model
from orthosis_cli.parallel import make_executor
from orthosis_cli.sim.screen import describe_counts


def run(
    model: Path,
    kind: str,
    out: Path,
    config: Path | None = None,
    sets: Sequence[str] = (),
    *,
    seed: int = 0,
    workers: int | None = None,
    dask: str | None = None,
    yaml_out: Path | None = None,
    overwrite: bool = False,
    progress: ProgressFn | None = None,
) -> JobResult:
    """Gains minimising Eq. 18-19 from many feasible starts; writes every start and the chosen gains.

    Parameters
    ----------
    model : Path
        The model artefact.
    kind : str
        ``mbc`` or ``lqr``.
    out : Path
        The synthesis artefact (HDF5); the chosen gains also go to ``yaml_out``.
    config : Path, optional
        The synthesize config.
    sets : sequence of str
        ``--set`` overrides.
    seed : int
        Root seed.
    workers, dask : optional
        Local worker processes, or a Dask scheduler's address.
    yaml_out : Path, optional
        The YAML copy of the gains (default: ``out`` with the suffix ``.yaml``).
    overwrite : bool
        Replace existing outputs.
    progress : callable, optional
        ``progress(done, total, best_J)`` after every start.
    """
    cfg = load(SynthesisConfig, config, sets)
    out_p, yaml_p = resolve_outputs(out, yaml_out, overwrite)
    m = load_model(model)
    with make_executor(workers, dask) as ex:
        res = synthesize(m, kind, cfg, seed=seed, executor=ex, progress=progress)
    write_result(res, out_p, yaml_p, [model, config], overwrite)
    t = res.chosen.terms
    notes = [
        f"synthesize {kind}: {len(res.starts)} starts ({res.n_feasible} feasible) on {res.executor}, "
        f"chosen J = {t.J:.4f} (start {res.chosen_index}, {cfg.selection}, "
        f"{'stable' if res.stable else 'UNSTABLE'}) in {res.wall_time_s:.1f} s"
    ]
    sc = res.screen_summary()
    if sc is not None:
        ics = "; ".join(f"knee {k:g}, hip {h:g} deg" for k, h in sc["initial_conditions_deg"])
        low = sc["lowest_J"]
        notes += [
            f"screen on the nonlinear plant from {ics}: {sc['passed']} of {sc['screened']} feasible starts "
            f"pass ({describe_counts(sc['counts'])})",
            f"  chosen: {', '.join(sc['chosen']['outcomes'])}"
            f"{'' if sc['chosen']['passed'] else ' (fails the screen)'}; "
            f"lowest J {low['J']:.4f} (start {low['start']}): {', '.join(low['outcomes'])}",
        ]
    summary = res.summary()
    summary["out"] = str(out_p)
    summary["yaml_out"] = str(yaml_p)
    lines = [f"J = {t.J:.4f}  (real {t.real_term:.4f}, imag {t.imag_term:.4f}, penalty {t.penalty:.4g})"]
    lines += [f"  {name} = {v}" for name, v in res.gains_dict().items()]
    lines.append(f"wrote {out_p} and {yaml_p}")
    return JobResult(summary=summary, lines=lines, notes=notes)
