"""``orthosis merge``: combine viability, robustness or savable shards (``--shard K/N``) into one file."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from orthosis_cli import artefacts
from orthosis_cli.jobs import JobResult
from orthosis_cli.jobs.viability import fraction_lines
from orthosis_cli.plots.sim import viability_figure
from orthosis_cli.sim import viability_store as vs


def run(shards: Sequence[Path], out: Path, plot: Path | None = None, overwrite: bool = False) -> JobResult:
    """Merge the shards of one viability map (or robustness run, or savable map); refuses shards of different runs.

    Parameters
    ----------
    shards : sequence of Path
        Shard files written by ``viability --shard K/N``.
    out : Path
        The merged map.
    plot : Path, optional
        Also draw Fig. 11/12 of the merged map.
    overwrite : bool
        Replace existing outputs.
    """
    artefacts.check_outputs(overwrite, out, plot)
    if shards and artefacts.artefact_kind(Path(shards[0])) == artefacts.ROBUSTNESS_KIND:
        from orthosis_cli.jobs import robustness

        return robustness.merge(shards, out, plot, overwrite)
    if shards and artefacts.artefact_kind(Path(shards[0])) == artefacts.SAVABLE_KIND:
        from orthosis_cli.jobs import savable

        return savable.merge(shards, out, plot, overwrite)
    prov = artefacts.Provenance.for_inputs(artefacts.VIABILITY_KIND, list(shards))
    res = vs.merge(shards, out, prov, overwrite)
    if plot is not None:
        viability_figure(vs.read_map(out), plot)
    summary = {"out": str(out), "fractions": res.fractions}
    return JobResult(summary=summary, lines=[*fraction_lines(res.fractions), f"wrote {out}"])
