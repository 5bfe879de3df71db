"""``orthosis robustness``: a controller's scores under model error, noise, lag, delay, pushes and saturation.

Criterion 2's model draws come from the identification artefacts when they are given (``--ankle``,
``--shank``, ``--thigh-torso``: their covariances carried through Eq. 11, which only adds constants,
so the three experiments' blocks sit side by side), else from the model's standard errors, else from
``criteria.identified.relative_std``.
"""

from __future__ import annotations

import hashlib
import math
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from orthosis_cli import artefacts, shards
from orthosis_cli.config import dump_yaml, load
from orthosis_cli.control.controllers import make_controller, model_mismatch, read_spec, spec_to_mapping
from orthosis_cli.errors import ArtefactError, ConfigError, InterruptedRunError
from orthosis_cli.identify.params import read_params_values
from orthosis_cli.interrupts import deferred_interrupts
from orthosis_cli.jobs import JobResult
from orthosis_cli.model import Model
from orthosis_cli.model import uncertainty as mu
from orthosis_cli.model.io import load_model
from orthosis_cli.parallel import make_executor
from orthosis_cli.sim import batch, kernel, sampled
from orthosis_cli.sim import robustness as rb
from orthosis_cli.sim import robustness_store as store
from orthosis_cli.sim.viability import initial_states


def identified_uncertainty(model: Model, ankle: Path, shank: Path, thigh_torso: Path) -> mu.Uncertainty:
    """The 20 parameters' mean (the model's) and covariance (the identifications'), checked against each other.

    Parameters
    ----------
    model : Model
        The model the identifications were assembled into.
    ankle, shank, thigh_torso : Path
        The artefacts of ``identify-ankle``, ``identify-shank`` and ``identify-thigh-torso``.
    """
    import h5py

    mean = mu.model_parameters(model)
    cov = np.zeros((20, 20))
    # identification parameter -> model parameter (Eq. 11 adds constants to Phi_1 and Phi_2 only)
    layout = {
        ankle: (artefacts.ANKLE_PARAMS_KIND, [14, 15, 16, 17, 18, 19]),
        shank: (artefacts.SHANK_PARAMS_KIND, [0, 1, 6, 7]),
        thigh_torso: (artefacts.THIGH_TORSO_PARAMS_KIND, [2, 3, 4, 5, 8, 9, 10, 11, 12, 13]),
    }
    for path, (kind, idx) in layout.items():
        values = read_params_values(path, kind)
        with artefacts.open_h5(path, kind) as fh:
            if "covariance" not in fh:
                raise ArtefactError(f"{path}: has no /covariance (write it with identify-*)")
            c = np.asarray(fh["covariance"][()], dtype=float)
            held = bool(fh.attrs.get("mass_moment_held", False)) if isinstance(fh, h5py.File) else False
        if held:  # m1 x1 was held: its row and column are zero
            c = np.pad(c, ((1, 0), (1, 0)))
        if c.shape != (len(idx), len(idx)):
            raise ArtefactError(f"{path}: /covariance is {c.shape}, expected {len(idx)}x{len(idx)}")
        for k, i in enumerate(idx):
            if i in (0, 1):
                continue  # Eq. 11 adds (m2 + m3) L1 and (m2 + m3) L1^2
            if not math.isclose(values[k], mean[i], rel_tol=1e-6, abs_tol=1e-12):
                raise ConfigError(
                    f"{path}: does not match the model: {mu.PARAMETER_NAMES[i]} is {values[k]:.6g} there and "
                    f"{mean[i]:.6g} in the model"
                )
        cov[np.ix_(idx, idx)] = c
    return mu.Uncertainty(mean=mean, cov=cov, source=f"identification ({ankle}, {shank}, {thigh_torso})")


def run(
    model: Path,
    controller: Path,
    out: Path,
    config: Path | None = None,
    sets: Sequence[str] = (),
    model_sets: Sequence[str] = (),
    *,
    seed: int = 0,
    ankle: Path | None = None,
    shank: Path | None = None,
    thigh_torso: Path | None = None,
    robust_map: bool = False,
    shard: str | None = None,
    workers: int | None = None,
    dask: str | None = None,
    plot: Path | None = None,
    overwrite: bool = False,
    progress: Callable[[int, int], None] | None = None,
) -> JobResult:
    """Run every criterion's tasks on the compiled engine and score them (see :mod:`orthosis_cli.sim.robustness`).

    Parameters
    ----------
    model, controller : Path
        The nominal model and the controller (which always uses the nominal model).
    out : Path
        The artefact (HDF5).
    config : Path, optional
        The robustness config.
    sets, model_sets : sequence of str
        ``--set`` and ``--model-set`` overrides.
    seed : int
        The root seed of every draw.
    ankle, shank, thigh_torso : Path, optional
        Identification artefacts for criterion 2 (all three, or none).
    robust_map : bool
        Also compute the robust viability map (``map.enabled``).
    shard : str, optional
        ``K/N``: compute only that share of the runs (``orthosis merge`` combines them).
    workers, dask : optional
        Local workers, or a Dask scheduler's address.
    plot : Path, optional
        A bar chart of the criteria's scores (and the map).
    overwrite : bool
        Replace existing outputs.
    progress : callable, optional
        ``progress(done, total)`` over chunks.
    """
    from dataclasses import replace

    cfg = load(rb.RobustnessConfig, config, sets)
    if robust_map:
        cfg = replace(cfg, map=replace(cfg.map, enabled=True))
    sh = shards.parse_shard(shard)
    if seed < 0 or seed >= 2**32:
        raise ConfigError(f"--seed: expected an integer in [0, 2^32), got {seed}")
    given = [p for p in (ankle, shank, thigh_torso) if p is not None]
    if given and len(given) != 3:
        raise ConfigError("--ankle, --shank and --thigh-torso: give all three identification artefacts, or none")
    artefacts.check_outputs(overwrite, out, plot)
    if plot is not None:
        from orthosis_cli import plots

        plots.require()
    m = load_model(model, model_sets)
    spec = read_spec(controller)
    ctl = make_controller(spec, m)
    is_sampled = sampled.is_sampled(ctl)
    if is_sampled:
        # a run is seconds of solves, not milliseconds: chunks small enough to spread and to show progress
        cfg = replace(cfg, chunk_rows=min(cfg.chunk_rows, sampled.ROWS_PER_TASK))
    unc = identified_uncertainty(m, *given) if given else None
    if unc is None:
        # criterion 2 from the model: an error about its draws names the file and key it came from
        rel = cfg.criteria.identified.relative_std
        unc = mu.relative_uncertainty(m, rel)
        where = (
            f"relative standard error {rel:g} (criteria.identified.relative_std of {config or 'the built-in config'})"
            if unc.source.startswith("relative")
            else f"the standard errors of {model}"
        )
        unc = replace(unc, source=where)
    tasks = rb.build_tasks(m, cfg, seed, unc)
    X0 = rb.task_cells(m, cfg)
    rows = rb.Rows.of(tasks, X0)
    n_criteria_rows = rows.n
    map_tasks: list[rb.Task] = []
    map_shape: tuple[int, int] | None = None
    map_ok = np.zeros(0, dtype=bool)
    knee_ax = hip_ax = None
    if cfg.map.enabled:
        ident_map = replace(cfg.criteria.identified, enabled=True, draws=cfg.map.draws)
        mcfg = replace(cfg, only=("identified",), criteria=replace(cfg.criteria, identified=ident_map))
        map_tasks = rb.build_tasks(m, mcfg, seed, unc)
        knee_ax, hip_ax = cfg.map.grid.axes()
        K, H = np.meshgrid(knee_ax, hip_ax)
        XM = initial_states(m, K.ravel(), H.ravel())
        map_ok = ~np.isnan(XM[:, 0])
        map_shape = K.shape
        rows = rows.then(rb.Rows.of(map_tasks, XM[map_ok]))
    ci: Any = None
    law: Any = None
    key: Any
    if is_sampled:
        C, law = np.zeros(0), ctl  # run period by period (sim/sampled.py); its spec stands for it in the digest
        key = np.frombuffer(hashlib.sha256(dump_yaml(spec_to_mapping(spec)).encode()).digest(), dtype=np.uint8)
    else:
        C, ci_rows = kernel.pack_for_starts(ctl, rows.X0)  # a plan library packs the plan each run's start picks
        if C.shape[0] == 1:
            C = C[0]
        else:
            ci = ci_rows
        key = C if ci is None else np.concatenate([C.ravel(), ci.astype(float)])
    s = rb.settings_of(cfg, stop_at_failure=is_sampled)
    n_chunks = rb.n_chunks(rows, cfg.chunk_rows)
    mine = shards.mine(n_chunks, sh)
    ident = store.tasks_digest([*tasks, *map_tasks], X0, key, s)
    with make_executor(workers, dask, threads=True) as ex:
        done_chunks: dict[int, Any] = {}
        with deferred_interrupts() as stop:
            try:
                todo = rb.chunk_tasks(rows, C, s, cfg.chunk_rows, mine, ci=ci, law=law)
                # every worker busy; each chunk's rows are the same whichever worker runs it
                for k, (i, result) in enumerate(ex.imap_unordered(batch.run_rows, todo)):
                    done_chunks[todo[i].index] = result
                    if progress is not None:
                        progress(k + 1, len(mine))
                    stop.check()
            except KeyboardInterrupt:
                err = InterruptedRunError(
                    f"robustness: interrupted after {len(done_chunks)} of {len(mine)} chunks; nothing was written"
                )
                err.exit_code = stop.exit_code
                raise err from None
    index = np.concatenate(
        [np.arange(c * cfg.chunk_rows, min((c + 1) * cfg.chunk_rows, rows.n)) for c in sorted(done_chunks)]
    )
    raw = np.concatenate([done_chunks[c] for c in sorted(done_chunks)])
    chunk_done = np.zeros(n_chunks, dtype=bool)
    chunk_done[mine] = True
    attrs: dict[str, Any] = {
        "seed": seed,
        "model_sha256": m.digest(),
        "tasks_sha256": ident,
        "n_chunks": n_chunks,
        "n_rows": rows.n,
        "n_criteria_rows": n_criteria_rows,
        "n_cells": X0.shape[0],
        "shard": shards.label(sh),
        "criteria": ",".join(cfg.active()),
        "uncertainty": (unc.source if unc is not None else "relative or the model's standard errors"),
        "horizon_s": cfg.duration_s,
        "final_band_deg": cfg.thresholds.settle_band_deg,
    }
    attrs["n_map_tasks"] = len(map_tasks)
    res = finish(tasks, len(map_tasks), X0.shape[0], index, raw, chunk_done, cfg, map_ok, knee_ax, hip_ax)
    if map_shape is not None:
        assert knee_ax is not None and hip_ax is not None
        res.map_layout = (knee_ax, hip_ax, map_ok)
    prov = artefacts.Provenance.for_inputs(
        artefacts.ROBUSTNESS_KIND,
        [model, controller, config, ankle, shank, thigh_torso],
        dump_yaml(cfg),
        controller_spec=spec_to_mapping(spec),
        model_overrides=list(model_sets),
    )
    store.write(out, res, prov, attrs, overwrite)
    summary = summarise(res, out, attrs)
    warning = model_mismatch(controller, m)
    if plot is not None and res.task_success is not None:
        from orthosis_cli.plots.robustness import robustness_figure

        robustness_figure({ctl.name: res.as_scores()}, plot)
    return JobResult(summary=summary, lines=lines_of(summary), notes=[warning] if warning else [])


def finish(
    tasks: Sequence[rb.Task],
    n_map_tasks: int,
    n_cells: int,
    index: Any,
    raw: Any,
    chunk_done: Any,
    cfg: rb.RobustnessConfig,
    map_ok: Any,
    knee_ax: Any,
    hip_ax: Any,
) -> store.RobustnessResult:
    """Score the rows when every chunk is there (a shard keeps only its rows).

    Parameters
    ----------
    tasks : sequence of Task
        The criteria's tasks.
    n_map_tasks : int
        The map's model draws (their rows follow the criteria's).
    n_cells : int
        Cells per criteria task.
    index, raw : ndarray
        The rows computed and their kernel results.
    chunk_done : ndarray
        Which chunks were computed.
    cfg : RobustnessConfig
        The thresholds.
    map_ok : ndarray
        Which map cells have a balanced start.
    knee_ax, hip_ax : ndarray
        The map's axes.
    """
    res = store.RobustnessResult(list(tasks), None, {}, math.nan, index, raw, chunk_done)
    if not bool(np.all(chunk_done)):
        return res
    order = np.argsort(index)
    ok = rb.success(raw[order], cfg)
    n_crit = len(tasks) * n_cells
    per_task = ok[:n_crit].reshape(len(tasks), n_cells).mean(axis=1) if tasks else np.zeros(0)
    res.task_success = per_task
    res.scores = rb.score_criteria(tasks, per_task, [c for c in rb.CRITERIA if any(t.criterion == c for t in tasks)])
    res.overall = rb.overall(res.scores)
    if n_map_tasks:
        n_map = int(np.count_nonzero(map_ok))
        pv = ok[n_crit:].reshape(n_map_tasks, n_map).mean(axis=0)
        full = np.full(map_ok.shape, np.nan)
        full[map_ok] = pv
        res.map_knee_deg, res.map_hip_deg = knee_ax, hip_ax
        res.map_p_viable = full.reshape(len(hip_ax), len(knee_ax))
    return res


def summarise(res: store.RobustnessResult, out: Path, attrs: dict[str, Any]) -> dict[str, Any]:
    """The ``--json`` summary.

    Parameters
    ----------
    res : RobustnessResult
        The result (or a shard's).
    out : Path
        The artefact written.
    attrs : dict
        The run's identity.
    """
    d: dict[str, Any] = {
        "out": str(out),
        "shard": attrs["shard"],
        "complete": res.task_success is not None,
        "overall_score": None if math.isnan(res.overall) else res.overall,
        "criteria": {k: v.summary() for k, v in res.scores.items()},
        "horizon_s": attrs["horizon_s"],
        "final_band_deg": attrs["final_band_deg"],
        "uncertainty": attrs["uncertainty"],
    }
    if res.map_p_viable is not None:
        d["map_mean_p_viable"] = float(np.nanmean(res.map_p_viable))
    return d


def lines_of(summary: dict[str, Any]) -> list[str]:
    """The plain-text summary: one line per criterion and the overall score.

    Parameters
    ----------
    summary : dict
        :func:`summarise`'s summary.
    """
    if not summary["complete"]:
        return [f"shard {summary['shard']} written to {summary['out']}; combine the shards with orthosis merge"]
    lines = [f"{name:>14} {100 * c['score']:6.1f} %  ({c['runs']} runs)" for name, c in summary["criteria"].items()]
    lines.append(f"{'overall':>14} {100 * summary['overall_score']:6.1f} %")
    if "map_mean_p_viable" in summary:
        lines.append(f"robust map: mean P(viable) {100 * summary['map_mean_p_viable']:.1f} %")
    lines.append(f"wrote {summary['out']}")
    return lines


def merge(shard_files: Sequence[Path], out: Path, plot: Path | None = None, overwrite: bool = False) -> JobResult:
    """Combine the shards of one robustness run into the artefact one run would have written.

    Parameters
    ----------
    shard_files : sequence of Path
        Every shard (``--shard K/N``) of the run.
    out : Path
        The merged artefact.
    plot : Path, optional
        The bar chart.
    overwrite : bool
        Replace existing outputs.
    """
    from orthosis_cli.config import from_mapping, parse_yaml

    parts = [store.read_shard(Path(p)) for p in shard_files]
    attrs, raw = store.combine_shards(parts)
    try:
        recorded = parse_yaml(str(attrs.get("config", ""))) or {}
    except ConfigError:
        recorded = None
    if not isinstance(recorded, dict):
        raise ArtefactError(f"{shard_files[0]}: damaged robustness shard (its config attribute is not a YAML mapping)")
    cfg = from_mapping(rb.RobustnessConfig, recorded, str(shard_files[0]))
    tasks, layout = store.read_task_meta(parts[0].path)
    index = np.arange(raw.shape[0])
    done = np.ones(int(attrs["n_chunks"]), dtype=bool)
    knee_ax, hip_ax, map_ok = layout if layout is not None else (None, None, np.zeros(0, dtype=bool))
    res = finish(
        tasks, int(attrs["n_map_tasks"]), int(attrs["n_cells"]), index, raw, done, cfg, map_ok, knee_ax, hip_ax
    )
    res.map_layout = layout
    header = ("kind", "schema_version", "created", "tool_version", "inputs", "config", "complete", "overall_score")
    keep = {k: v for k, v in attrs.items() if k not in header}
    keep["shard"] = "1/1"
    prov = artefacts.Provenance.for_inputs(artefacts.ROBUSTNESS_KIND, list(shard_files), str(attrs.get("config", "")))
    store.write(out, res, prov, keep, overwrite)
    if plot is not None:
        from orthosis_cli.plots.robustness import robustness_figure

        robustness_figure({"controller": res.as_scores()}, plot)
    summary = summarise(res, out, keep)
    return JobResult(summary=summary, lines=lines_of(summary))
