"""``orthosis identify-ankle``, ``identify-shank`` and ``identify-thigh-torso`` (Sect. 2.3-2.5).

Each reads its dataset (HDF5 or CSV), fits its equation, writes the parameter
artefact (and a figure with ``plot``), and ends the same way: a warning for each
estimate the data hardly determine, then the estimates.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from orthosis_cli import artefacts
from orthosis_cli.config import dump_yaml, load
from orthosis_cli.errors import ConfigError
from orthosis_cli.identify import ankle as ankle_id
from orthosis_cli.identify import shank as shank_id
from orthosis_cli.identify import thigh_torso as thigh_torso_id
from orthosis_cli.identify.data import read_ankle, read_shank, read_thigh_torso
from orthosis_cli.identify.lab_csv import CsvLayout
from orthosis_cli.identify.params import PARAM_KINDS, AnkleParams, ShankParams, ThighTorsoParams, read_params
from orthosis_cli.jobs import JobResult, Notify, quiet
from orthosis_cli.plots.identify import ankle_figure, shank_figure, thigh_torso_figure

#: a standard error above this share of the estimate means the data hardly determine it
UNDETERMINED_RELATIVE_ERROR = 0.25


@dataclass(frozen=True)
class CsvOptions:
    """The command line's ``--columns``, ``--units`` and ``--delimiter``: a CSV layout over the config's."""

    columns: str | None = None
    units: str | None = None
    delimiter: str | None = None

    def layout(self, cfg: Any, data: Path) -> CsvLayout:
        """The layout to read ``data`` with: the config's ``columns``/``units``/``delimiter``, then these.

        Parameters
        ----------
        cfg : dataclass
            The identify command's config.
        data : Path
            The dataset; the options are refused for an HDF5 dataset, whose layout is fixed.
        """
        given = [
            o for o, v in (("--columns", self.columns), ("--units", self.units), ("--delimiter", self.delimiter)) if v
        ]
        if given and Path(data).suffix.lower() not in (".csv", ".txt"):
            raise ConfigError(f"{data}: {', '.join(given)} describe a CSV file; an HDF5 dataset is in SI units already")
        return CsvLayout.of(cfg).with_options(self.columns, self.units, self.delimiter)


def undetermined_warnings(params: dict[str, float], errors: dict[str, float]) -> list[str]:
    """A warning for each estimate with a relative standard error above 25% (held ones have 0).

    Parameters
    ----------
    params : dict
        Estimate by name.
    errors : dict
        Standard error by name.
    """
    out = []
    for n, v in params.items():
        se = errors.get(n, 0.0)
        if se > UNDETERMINED_RELATIVE_ERROR * abs(v):
            out.append(
                f"warning: {n} = {v:.5g} ± {se:.2g} is hardly determined by these data "
                f"({100 * se / max(abs(v), 1e-300):.0f}% standard error); hold it at a measured value "
                "if the command's config allows (see docs/identification.md)"
            )
    return out


def estimate_lines(params: dict[str, float], errors: dict[str, float]) -> list[str]:
    """One line per identified parameter: value and standard error, names right-aligned.

    Parameters
    ----------
    params : dict
        Estimate by name.
    errors : dict
        Standard error by name.
    """
    width = max(len(n) for n in params)
    return [f"{n:>{width}} = {v: .5g} ± {errors[n]:.2g}" for n, v in params.items()]


def _result(out: Path, summary: dict[str, Any], closing: list[str]) -> JobResult:
    lines = [*estimate_lines(summary["params"], summary["standard_errors"]), *closing]
    return JobResult(
        summary={"out": str(out), **summary},
        lines=lines,
        notes=undetermined_warnings(summary["params"], summary["standard_errors"]),
    )


def identify_ankle(
    data: Path,
    out: Path,
    config: Path | None = None,
    sets: Sequence[str] = (),
    plot: Path | None = None,
    overwrite: bool = False,
    notify: Notify = quiet,
    csv: CsvOptions = CsvOptions(),
) -> JobResult:
    """Fit the ankle stiffness model (Eq. 8, six parameters) by nonlinear least squares.

    Parameters
    ----------
    data : Path
        An ankle-load dataset (HDF5) or CSV.
    out : Path
        The parameter artefact to write.
    config : Path, optional
        The identify-ankle config.
    sets : sequence of str
        ``--set`` overrides.
    plot : Path, optional
        Also draw Fig. 4 here.
    overwrite : bool
        Replace existing outputs.
    notify : callable
        Progress lines (stderr).
    csv : CsvOptions
        ``--columns``, ``--units`` and ``--delimiter`` of a CSV input.
    """
    cfg = load(ankle_id.AnkleIdentConfig, config, sets)
    artefacts.check_outputs(overwrite, out, plot)
    d = read_ankle(
        data, max_angle_span_rad=cfg.max_angle_span_rad, min_points=cfg.min_points, layout=csv.layout(cfg, data)
    )
    notify(f"fitting Eq. 8 to {d.angle.size} points of {data}")
    res = ankle_id.identify(d, cfg)
    prov = artefacts.Provenance.for_inputs(PARAM_KINDS[AnkleParams], [data, config], dump_yaml(cfg))
    ankle_id.write(out, res, prov, overwrite)
    if plot is not None:
        ankle_figure(res, plot, overwrite)
    s = ankle_id.summary(res)
    return _result(out, s, [f"RMS moment error {s['rms_nm']:.4f} Nm; wrote {out}"])


def identify_shank(
    data: Path,
    ankle: Path,
    out: Path,
    config: Path | None = None,
    sets: Sequence[str] = (),
    plot: Path | None = None,
    overwrite: bool = False,
    notify: Notify = quiet,
    csv: CsvOptions = CsvOptions(),
) -> JobResult:
    """Identify the shank pendulum (Eq. 9: m1 x1, inertia, ankle damping, q_r) by linear regression.

    Parameters
    ----------
    data : Path
        A shank-release dataset (HDF5) or CSV.
    ankle : Path
        The ankle stiffness (the input of Eq. 9).
    out : Path
        The parameter artefact to write.
    config : Path, optional
        The identify-shank config.
    sets : sequence of str
        ``--set`` overrides.
    plot : Path, optional
        Also draw Fig. 5 here.
    overwrite : bool
        Replace existing outputs.
    notify : callable
        Progress lines (stderr).
    csv : CsvOptions
        ``--columns``, ``--units`` and ``--delimiter`` of a CSV input.
    """
    cfg = load(shank_id.ShankIdentConfig, config, sets)
    artefacts.check_outputs(overwrite, out, plot)
    ankle_params = read_params(AnkleParams, ankle)
    d = read_shank(
        data, max_angle_span_rad=cfg.max_angle_span_rad, min_samples=cfg.min_samples, layout=csv.layout(cfg, data)
    )
    notify(f"regressing Eq. 9 on {len(d.trials)} release trial(s) of {data}")
    res = shank_id.identify(d, ankle_params, cfg)
    prov = artefacts.Provenance.for_inputs(PARAM_KINDS[ShankParams], [data, ankle, config], dump_yaml(cfg))
    shank_id.write(out, res, prov, overwrite, cfg.smoothing_p)
    if plot is not None:
        shank_figure(res, plot, overwrite)
    s = shank_id.summary(res)
    held = " (m1 x1 held from the config)" if s["mass_moment_held"] else ""
    closing = [
        f"q_r - pi/2 = {s['damping_threshold_rad']:.4g} rad; RMS moment error {s['rms_nm']:.4f} Nm{held}",
        f"wrote {out}",
    ]
    return _result(out, s, closing)


def identify_thigh_torso(
    data: Path,
    out: Path,
    config: Path | None = None,
    sets: Sequence[str] = (),
    plot: Path | None = None,
    overwrite: bool = False,
    notify: Notify = quiet,
    csv: CsvOptions = CsvOptions(),
) -> JobResult:
    """Identify the thigh-torso double pendulum (Eq. 10: inertia, friction, bias) by linear regression.

    Parameters
    ----------
    data : Path
        A thigh-torso-excitation dataset (HDF5) or CSV.
    out : Path
        The parameter artefact to write.
    config : Path, optional
        The identify-thigh-torso config.
    sets : sequence of str
        ``--set`` overrides.
    plot : Path, optional
        Also draw Fig. 7 here.
    overwrite : bool
        Replace existing outputs.
    notify : callable
        Progress lines (stderr).
    csv : CsvOptions
        ``--columns``, ``--units`` and ``--delimiter`` of a CSV input.
    """
    cfg = load(thigh_torso_id.ThighTorsoIdentConfig, config, sets)
    artefacts.check_outputs(overwrite, out, plot)
    d = read_thigh_torso(
        data, max_angle_span_rad=cfg.max_angle_span_rad, min_samples=cfg.min_samples, layout=csv.layout(cfg, data)
    )
    notify(f"regressing Eq. 10 on {d.t.size} samples of {data}")
    res = thigh_torso_id.identify(d, cfg)
    prov = artefacts.Provenance.for_inputs(PARAM_KINDS[ThighTorsoParams], [data, config], dump_yaml(cfg))
    thigh_torso_id.write(out, res, prov, overwrite, cfg.smoothing_p)
    if plot is not None:
        thigh_torso_figure(res, plot, overwrite)
    s = thigh_torso_id.summary(res)
    closing = [
        f"RMS torque error knee {s['rms_nm']['knee']:.3f} Nm, hip {s['rms_nm']['hip']:.3f} Nm; "
        f"condition number {s['condition_number']:.3g} (unit-norm columns {s['condition_number_scaled']:.3g})",
        f"wrote {out}",
    ]
    return _result(out, s, closing)
