"""``orthosis recover-gains``: Appendix 2's MBC gains inside Eq. 22's rounding, and whether Eq. 25 is an LQR.

See :mod:`orthosis_cli.control.recovery` for the method.  Writes the central member as a controller
YAML (``--out``); the summary holds the family (central and nearest members, ranges inside the box),
the central member's eigenvalues, J and rounding check, and the inverse-LQR search for Eq. 25.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np

from orthosis_cli import artefacts
from orthosis_cli.config import FieldError, dump_yaml, load, positive, require
from orthosis_cli.control.controllers import MBC_GAIN_NAMES, MBCGains
from orthosis_cli.control.linearize import linear_plant, mbc_affine
from orthosis_cli.control.objective import ObjectiveConfig, objective
from orthosis_cli.control.recovery import family_in_box, inverse_lqr, lqr_within_rounding, recover_mbc_gains
from orthosis_cli.errors import ModelError, SynthesisError
from orthosis_cli.jobs import JobResult, naming
from orthosis_cli.model.io import load_model


@dataclass(frozen=True)
class LQRCheck:
    """The linear law to test for LQR optimality (Eq. 25) and the friction modes to test it in."""

    enabled: bool = True
    P_nm_per_rad: list[list[float]] = field(default_factory=lambda: [[51.0, 39.0, 20.0], [-20.0, -12.0, 19.0]])
    D_nm_s_per_rad: list[list[float]] = field(default_factory=lambda: [[10.0, 8.2, 4.6], [-6.2, -1.2, 2.2]])
    D_half_widths: list[list[float]] = field(default_factory=lambda: [[0.5, 0.05, 0.05], [0.05, 0.05, 0.05]])
    P_half_widths: list[list[float]] = field(default_factory=lambda: [[0.5, 0.5, 0.5], [0.5, 0.5, 0.5]])
    friction_modes: list[Literal["viscous", "smoothed", "paper"]] = field(default_factory=lambda: ["viscous", "paper"])
    #: residual evaluations of the weight fit per friction mode (about 0.3 s each)
    fit_evaluations: int = 30

    def __post_init__(self) -> None:
        require(self.fit_evaluations >= 1, "fit_evaluations", f"must be at least 1, got {self.fit_evaluations}")
        for name in ("P_nm_per_rad", "D_nm_s_per_rad", "P_half_widths", "D_half_widths"):
            m = getattr(self, name)
            require(
                len(m) == 2 and all(len(r) == 3 for r in m), name, "expected 2 rows of 3 (knee, hip x ankle, knee, hip)"
            )


@dataclass(frozen=True)
class RecoverConfig:
    """Body of ``configs/paper/recover_mbc.yaml``."""

    friction_mode: Literal["viscous", "smoothed", "paper"] = "paper"
    printed_gains: MBCGains = MBCGains(-25.8, -0.38, 1.9, -13.2, 0.0, 1.1, 2.8, 19.4)
    half_widths: MBCGains = MBCGains(0.05, 0.005, 0.05, 0.05, 0.05, 0.05, 0.05, 0.05)
    eigenvalues: list[tuple[float, float]] = field(
        default_factory=lambda: [(-49.60, 0.0), (-44.12, 0.0), (-35.88, 0.0), (-2.792, 0.0), (-2.786, 0.2052),
                                 (-2.786, -0.2052)]
    )  # fmt: skip
    ranges: bool = True
    lqr: LQRCheck = field(default_factory=LQRCheck)

    def __post_init__(self) -> None:
        require(len(self.eigenvalues) == 6, "eigenvalues", f"expected 6 eigenvalues, got {len(self.eigenvalues)}")
        z = np.array([complex(a, b) for a, b in self.eigenvalues])
        if not np.allclose(np.sort_complex(z), np.sort_complex(z.conj())):
            raise FieldError("eigenvalues", "complex eigenvalues must come with their conjugates")
        for n in MBC_GAIN_NAMES:
            positive(getattr(self.half_widths, n), f"half_widths.{n}")

    def target(self) -> np.ndarray:
        """The target eigenvalues as complex numbers."""
        return np.array([complex(a, b) for a, b in self.eigenvalues])


def _decimals(w: float) -> int:
    """The printed decimals a rounding half-width stands for (0.05 -> 1, 0.005 -> 2)."""
    return max(0, round(-np.log10(2 * w)))


def run(
    model: Path,
    config: Path | None = None,
    sets: Sequence[str] = (),
    out: Path | None = None,
    overwrite: bool = False,
) -> JobResult:
    """Recover the gains, characterise their family, check Eq. 25; write the central member to ``out``.

    Parameters
    ----------
    model : Path
        The model artefact (or ``paper:model``).
    config : Path, optional
        The recover config (``configs/paper/recover_mbc.yaml``); the defaults are the same numbers.
    sets : sequence of str
        ``--set`` overrides of the config.
    out : Path, optional
        The controller YAML to write the central member to.
    overwrite : bool
        Replace an existing ``out``.
    """
    cfg = load(RecoverConfig, config, sets)
    if out is not None:
        artefacts.check_outputs(overwrite, out, out_formats=("yaml",))
    m = load_model(model)
    with _finite(config):
        aff = mbc_affine(m, cfg.friction_mode)
        c, w, target = cfg.printed_gains.as_array(), cfg.half_widths.as_array(), cfg.target()
        if cfg.ranges:
            fam = family_in_box(aff, target, c, w)
            k = fam.central
        else:
            k = recover_mbc_gains(aff, target, c, w)
            fam = None
        A, P, D = aff.matrices(k)
        eig = sorted(np.linalg.eigvals(A), key=lambda z: (z.real, z.imag))
        terms = objective(A, P, D, ObjectiveConfig())
        rounded = [round(float(v), _decimals(h)) for v, h in zip(k, w, strict=True)]
        rounds = bool(np.allclose(rounded, c, atol=1e-12))
        summary: dict[str, Any] = {
            "friction_mode": cfg.friction_mode,
            "gains": dict(zip(MBC_GAIN_NAMES, map(float, k), strict=True)),
            "rounded": dict(zip(MBC_GAIN_NAMES, rounded, strict=True)),
            "rounds_to_printed": rounds,
            "eigenvalues": [[float(z.real), float(z.imag)] for z in eig],
            "J": terms.as_dict(),
            "family": None if fam is None else fam.as_dict(),
        }
        lines = [
            f"central member ({cfg.friction_mode} friction): "
            + ", ".join(f"{n}={v:.6g}" for n, v in zip(MBC_GAIN_NAMES, k, strict=True)),
            "eigenvalues: " + ", ".join(f"{z.real:.4f}{z.imag:+.4f}i" for z in eig),
            f"J = {terms.J:.4f}; rounds to the printed gains: {'yes' if rounds else 'no'}",
        ]
        if fam is not None:
            lines.append(
                f"family dimension {fam.null_dimension}; central max|z| = {fam.box_max_central:.3f}, nearest (L2) "
                f"max|z| = {fam.box_max_nearest:.3f} (inside the box when <= 1)"
            )
        if cfg.lqr.enabled:
            K = np.hstack([np.asarray(cfg.lqr.P_nm_per_rad), np.asarray(cfg.lqr.D_nm_s_per_rad)])
            checks = {}
            W = np.hstack([np.asarray(cfg.lqr.P_half_widths), np.asarray(cfg.lqr.D_half_widths)])
            for mode in cfg.lqr.friction_modes:
                plant = linear_plant(m, mode)
                inv = inverse_lqr(plant, K)
                # a positive-definite start for the weight fit: the best Q for the exact law, shifted
                Q0 = inv.Q + (max(0.0, -inv.min_eig_Q) + 1e-3) * np.eye(6)
                fit = lqr_within_rounding(plant, K, W, Q0, inv.R, cfg.lqr.fit_evaluations)
                checks[mode] = {
                    "exact_max_min_eigenvalue": inv.min_eig_Q,
                    "exact_is_lqr": inv.min_eig_Q > 0,
                    "weight_family_dimension": inv.x_dimension,
                    "fit_box_max": fit.box_max,
                    "fit_within_rounding": fit.box_max <= 1.0,
                    "fit_min_eig_Q": float(np.linalg.eigvalsh(fit.Q)[0]),
                    "fit_Q": fit.Q.tolist(),
                    "fit_R": fit.R.tolist(),
                    "fit_K": fit.K.tolist(),
                    "fit_evaluations": fit.evaluations,
                }
                lines.append(
                    f"Eq. 25 as an LQR ({mode}): exactly as printed, best smallest eigenvalue of (Q, R) "
                    f"{inv.min_eig_Q:.4g}; weights fitted to its rounding: largest deviation {fit.box_max:.4f} "
                    f"half-widths ({'within' if fit.box_max <= 1 else 'outside'} the rounding); "
                    f"{inv.x_dimension} free directions of (X, R) give one law"
                )
            summary["lqr"] = checks
    if out is not None:
        prov = artefacts.Provenance.for_inputs(
            artefacts.CONTROLLER_KIND,
            [model if Path(model).exists() else None, config],
            config_yaml=dump_yaml(cfg),
            derivation="the central member of the gains that place the configured eigenvalues, "
            "inside the printed gains' rounding (orthosis recover-gains)",
        )
        body = {
            "type": "mbc",
            "description": "MBC gains recovered from Appendix 2's eigenvalues inside Eq. 22's rounding",
            "mbc": {n: round(float(v), 9) for n, v in zip(MBC_GAIN_NAMES, k, strict=True)},
        }
        artefacts.write_yaml_artefact(out, prov, body, overwrite)
        summary["out"] = str(out)
        lines.append(f"wrote {out}")
    return JobResult(summary=summary, lines=lines)


@contextlib.contextmanager
def _finite(config: Path | None) -> Iterator[None]:
    # gains or eigenvalues far from any loop (1e7 N m/rad) overflow the linear algebra, or leave no gains to
    # find: errors of the file they came from, not internal ones
    where = str(config or "the built-in recover config")
    try:
        # no gains found near the printed ones: the config's numbers are why
        with naming(where, SynthesisError):
            yield
    except np.linalg.LinAlgError as exc:
        raise ModelError(f"{where}: the gains and eigenvalues given have no finite answer ({exc})") from None


def _json(out: Path, name: str) -> Any:
    import json

    f = out / f"{name}.json"
    return json.loads(f.read_text()) if f.exists() else None


def _eigs(pairs: list[list[float]]) -> str:
    return ", ".join(f"{a:.4f}{b:+.4f}i" if abs(b) > 1e-9 else f"{a:.4f}" for a, b in pairs)


def section(out: Path) -> list[str]:
    """The report section: the recovered gains, their family, and the same runs as Eq. 22's; Eq. 25's weights.

    Reads ``recover_mbc.json`` (``recover-gains``), ``analyze_mbc_appendix2.json`` and the simulate and
    viability summaries of both gain sets; empty when ``recover_mbc.json`` is missing.

    Parameters
    ----------
    out : Path
        The results folder.
    """
    d = _json(out, "recover_mbc")
    if d is None:
        return []
    cfg = RecoverConfig()
    printed = cfg.printed_gains.as_array()
    fam = d.get("family") or {}
    ranges = fam.get("ranges") or {}
    lines = [
        "",
        "## Appendix 2's gains recovered inside Eq. 22's rounding (`orthosis recover-gains`)",
        "",
        f"The closed loop of Table 6 as printed, linearised in the `{d['friction_mode']}` friction mode, is affine in "
        "the eight gains; setting its characteristic polynomial to that of Appendix 2's eigenvalues leaves a "
        f"{fam.get('null_dimension', '?')}-dimensional family of gains. Shipped member: "
        "`configs/paper/mbc_appendix2.yaml` (the central one, deepest inside the rounding box).",
        "",
        "| gain | Eq. 22 | recovered (central) | rounded | range over the family inside the box |",
        "| --- | --- | --- | --- | --- |",
    ]
    for i, n in enumerate(MBC_GAIN_NAMES):
        rng = ranges.get(n)
        rtxt = "-" if rng is None else f"{rng[0]:.5f} .. {rng[1]:.5f}"
        lines.append(f"| {n} | {printed[i]:g} | {d['gains'][n]:.6f} | {d['rounded'][n]:g} | {rtxt} |")
    lines += [
        "",
        f"- eigenvalues of the recovered gains: {_eigs(d['eigenvalues'])} (Appendix 2: -49.60, -44.12, -35.88, "
        "-2.792, -2.786±0.2052i); J (Eq. 18) = "
        f"{d['J']['J']:.4f}, the same for every member (they share the eigenvalues);",
        f"- they round to Eq. 22: {'yes' if d['rounds_to_printed'] else 'no'} (largest deviation "
        f"{fam.get('box_max_central', float('nan')):.3f} of the rounding);",
    ]
    if fam:
        inside = fam["box_max_nearest"] <= 1.0
        at_edge = [n for n, (lo, hi) in ranges.items() if min(abs(lo - hi), 1) and any(
            abs(v - (printed[MBC_GAIN_NAMES.index(n)] + s * cfg.half_widths.as_array()[MBC_GAIN_NAMES.index(n)])) < 1e-6
            for v, s in ((lo, -1), (hi, 1)))]  # fmt: skip
        lines.append(
            "- the whole family is "
            + ("not " if not inside or at_edge else "")
            + "inside the rounding box: the member nearest Eq. 22 (least squares in units of the rounding) lies "
            f"{fam['box_max_nearest']:.3f} of the rounding away"
            + (f", and the family reaches the box's edge in {', '.join(at_edge)}." if at_edge else ".")
        )
    an = _json(out, "analyze_mbc_appendix2")
    if an is not None:
        lines.append(f"- `analyze` of the shipped file ({an['friction_mode']} mode): {_eigs(an['eigenvalues'])}.")
    rows = []
    for label, sim, via in (
        ("Eq. 22 (configs/paper/mbc.yaml)", "sim_mbc", "viability_mbc"),
        ("recovered (configs/paper/mbc_appendix2.yaml)", "sim_mbc_appendix2", "viability_mbc_appendix2"),
    ):
        s, v = _json(out, sim), _json(out, via)
        if s is None or v is None:
            continue
        f = v["fractions"]
        settle = "not settled" if s["settling_time_s"] is None else f"{s['settling_time_s']:.2f} s"
        rows.append(
            f"| {label} | {s['peak_torque_nm']:.2f} Nm | {settle} | {s['final_error_deg']:.2f} deg | "
            f"{1000 * s['zmp_min_m']:.1f} mm | {100 * f['viable']:.1f}% | "
            f"{100 * (f['knee_hyperextension'] + f['both']):.1f}% | {100 * (f['zmp_exit'] + f['both']):.1f}% |"
        )
    if rows:
        lines += [
            "",
            "Both gain sets on the assembled model, crouch of Sect. 4.1 (full friction and bias, 5 s) and the default "
            "viability grid:",
            "",
            "| gains | peak torque | settling (2 deg) | error at 5 s | ZMP min | viable | hyperextend | ZMP exit |",
            "| --- | --- | --- | --- | --- | --- | --- | --- |",
            *rows,
        ]
    lqr = d.get("lqr")
    if lqr:
        lines += [
            "",
            "### Eq. 25: does the paper pin the LQR weights?",
            "",
            "| friction mode | Eq. 25 exactly: best smallest eigenvalue of (Q, R) | weights fitted to Eq. 25's "
            "rounding: largest deviation (half-widths) | within the rounding | smallest eigenvalue of the fitted Q "
            "| free directions of (X, R) per law |",
            "| --- | --- | --- | --- | --- | --- |",
        ]
        for mode, c in lqr.items():
            lines.append(
                f"| {mode} | {c['exact_max_min_eigenvalue']:.4g} | {c['fit_box_max']:.4f} | "
                f"{'yes' if c['fit_within_rounding'] else 'no'} | {c['fit_min_eig_Q']:.3g} | "
                f"{c['weight_family_dimension']} |"
            )
        ok = [m for m, c in lqr.items() if c["fit_within_rounding"]]
        dims = {c["weight_family_dimension"] for c in lqr.values()}
        lines += [
            "",
            (
                f"Eq. 25 is the Riccati gain of positive-definite weights within its printed rounding in the "
                f"{', '.join(ok)} friction mode(s) only"
                if ok
                else "No positive-definite weights found whose Riccati gain rounds to Eq. 25"
            )
            + ". The weights are not pinned by the paper: a law fixes only B^T X = R K, which leaves "
            f"{'/'.join(str(x) for x in sorted(dims))} free directions of (X, R) (trace R fixed), each giving the "
            "same gain, and Eq. 18's J depends on the gain alone; the paper prints neither Q nor R.",
        ]
    return lines
