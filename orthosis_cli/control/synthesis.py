r"""Controller gains by closed-loop pole placement (Sect. 3.1, 4.1): the multistart and its artefact.

Both syntheses minimise the objective of Eq. 18-19 on the closed loop linearised
about upright (:mod:`orthosis_cli.control.problems`), from ``starts`` random
feasible starts (:mod:`orthosis_cli.control.sampling`), one local optimisation
each (:mod:`orthosis_cli.control.multistart`), and keep one start by a selection
rule (:mod:`orthosis_cli.control.selection`).

The seed is split with :class:`numpy.random.SeedSequence`: one stream for the
sampler, and one child per start for its optimiser.  Each start is a pure
function of its inputs and the results are collected in start order, so the
outcome is bit-identical for any number of workers.

The nonlinear screen behind ``lowest-J-screened`` simulates the full plant,
which this package does not do: it is passed in as a callable
(:data:`ScreenFn`), and :mod:`orthosis_cli.design.synthesis` wires in
:mod:`orthosis_cli.design.screen`.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from orthosis_cli import artefacts, limits
from orthosis_cli.config import FieldError, dump_yaml, require
from orthosis_cli.control.controllers import (
    MBC_GAIN_NAMES,
    ControllerSpec,
    LinearGains,
    read_spec,
    spec_to_mapping,
)
from orthosis_cli.control.lqr import weights_from_vector
from orthosis_cli.control.multistart import (
    AnnealingConfig,
    LQRConfig,
    ProgressFn,
    StartResult,
    StartTask,
    run_starts,
)
from orthosis_cli.control.objective import ObjectiveConfig, check_gain_bounds
from orthosis_cli.control.problems import (
    Evaluation,
    IntegralPlacement,
    MBCProblem,
    Problem,
    ThirdPlacement,
    build_problem,
    is_stable,
)
from orthosis_cli.control.sampling import sample_starts
from orthosis_cli.control.selection import ScreenVerdict, select
from orthosis_cli.errors import ArtefactError, ConfigError, SynthesisError
from orthosis_cli.model import Model
from orthosis_cli.parallel import SerialExecutor

Array = NDArray[Any]

#: ``screen(problem, starts) -> verdict``: a check of every start's final gains before selection
ScreenFn = Callable[[Problem, list[StartResult]], ScreenVerdict]


@dataclass(frozen=True)
class PolePlacementConfig:
    """The pole-placement part of ``orthosis synthesize``'s config (everything but the screen)."""

    objective: ObjectiveConfig = ObjectiveConfig()
    friction_mode: Literal["viscous", "smoothed", "paper"] = "viscous"
    #: the linearised plant's foot stiffness; false: the pendulum without the foot spring (Sect. 6)
    ankle_stiffness: bool = True
    #: the MBC with integral action: k_ih and k_ik placed with the gains, on the 8x8 loop
    integral: IntegralPlacement = IntegralPlacement()
    #: the MBC with the third condition: k_nu_knee and k_nu_hip placed with the gains
    third_condition: ThirdPlacement = ThirdPlacement()
    #: the MBC's momentum terms with the foot's torque (Sect. 6)
    foot_in_momentum: bool = False
    starts: int = 100
    #: lower and upper bound of every MBC gain (the annealing box; paper: -100, 100)
    bounds: tuple[float, float] = (-100.0, 100.0)
    #: most candidate points the start sampler may draw in total
    sampling_budget: int = 200_000
    selection: Literal["lowest-J", "lowest-J-stable-feasible", "lowest-J-screened"] = "lowest-J"
    annealing: AnnealingConfig = AnnealingConfig()
    lqr: LQRConfig = LQRConfig()

    def __post_init__(self) -> None:
        require(self.starts >= 1, "starts", f"must be >= 1, got {self.starts}")
        limits.guard("starts", self.starts, "starts", f"starts {self.starts}")
        limits.guard("candidates", self.sampling_budget, "sampling_budget", f"sampling_budget {self.sampling_budget}")
        lo, hi = self.bounds
        check_gain_bounds(lo, hi, "bounds")
        if not lo < hi:
            raise FieldError("bounds", f"lower bound must be below the upper bound, got [{lo:g}, {hi:g}]")
        require(
            self.sampling_budget >= self.starts,
            "sampling_budget",
            f"must be at least starts ({self.starts}), got {self.sampling_budget}",
        )


@dataclass(frozen=True)
class SynthesisResult:
    """Every start, the chosen one and its controller."""

    kind: str
    seed: int
    cfg: PolePlacementConfig
    starts: list[StartResult]
    chosen_index: int
    chosen: Evaluation
    spec: ControllerSpec
    samples_drawn: int
    wall_time_s: float
    model_sha256: str
    executor: str
    #: LQR only: the chosen weights
    Q: Array | None = None
    R: Array | None = None
    screen: ScreenVerdict | None = None

    @property
    def chosen_start(self) -> StartResult:
        """The :class:`StartResult` that was selected."""
        return self.starts[self.chosen_index]

    @property
    def n_feasible(self) -> int:
        """How many starts ended feasible and stable."""
        return sum(s.feasible for s in self.starts)

    @property
    def stable(self) -> bool:
        """Whether the chosen closed loop is strictly stable."""
        return is_stable(self.chosen.eigenvalues)

    def sorted_eigenvalues(self) -> Array:
        """The chosen closed loop's eigenvalues, by real then imaginary part."""
        return np.array(sorted(self.chosen.eigenvalues, key=lambda z: (z.real, z.imag)))

    def gains_dict(self) -> dict[str, Any]:
        """The chosen gains by name (MBC) or as P and D (LQR)."""
        if self.spec.mbc is not None:
            out = dict(zip(MBC_GAIN_NAMES, self.spec.mbc.as_array().tolist(), strict=True))
            if self.spec.integral is not None:
                out.update(k_ih=self.spec.integral.k_ih, k_ik=self.spec.integral.k_ik)
            if self.spec.third_condition is not None:
                out.update(k_nu_knee=self.spec.third_condition.k_nu_knee, k_nu_hip=self.spec.third_condition.k_nu_hip)
            return out
        assert self.spec.linear is not None
        return {"P_nm_per_rad": self.spec.linear.P_nm_per_rad, "D_nm_s_per_rad": self.spec.linear.D_nm_s_per_rad}

    def summary(self) -> dict[str, Any]:
        """The ``--json`` summary of ``orthosis synthesize``."""
        return {
            "type": self.kind,
            "seed": self.seed,
            "J": self.chosen.terms.as_dict(),
            "stable": self.stable,
            "feasible": self.chosen.ok,
            "eigenvalues": [[float(z.real), float(z.imag)] for z in self.sorted_eigenvalues()],
            "gains": self.gains_dict(),
            "P": self.chosen.P.tolist(),
            "D": self.chosen.D.tolist(),
            "chosen_start": self.chosen_index,
            "selection": self.cfg.selection,
            "n_starts": len(self.starts),
            "n_feasible": self.n_feasible,
            "samples_drawn": self.samples_drawn,
            "friction_mode": self.cfg.friction_mode,
            "wall_time_s": self.wall_time_s,
            "executor": self.executor,
            "model_sha256": self.model_sha256,
            "screen": self.screen_summary(),
        }

    def screen_summary(self) -> dict[str, Any] | None:
        """The screen's verdict on the chosen start and on the lowest-J start (None when it did not run)."""
        if self.screen is None:
            return None
        low = select(self.starts, "lowest-J")
        return self.screen.summary(self.chosen_index, low, self.starts[low].J)


def synthesize(
    model: Model,
    kind: str,
    cfg: PolePlacementConfig | None = None,
    seed: int = 0,
    executor: Any = None,
    progress: ProgressFn | None = None,
    screen: ScreenFn | None = None,
) -> SynthesisResult:
    """Multistart synthesis of MBC or LQR gains minimising Eq. 18-19.

    Parameters
    ----------
    model : Model
        The plant model (linearised about upright in ``cfg.friction_mode``).
    kind : str
        ``"mbc"`` or ``"lqr"``.
    cfg : PolePlacementConfig, optional
        Objective, starts, optimiser settings and the selection rule.
    seed : int
        Root seed; the sampler and each start get independent child streams.
    executor : Executor, optional
        A :mod:`orthosis_cli.parallel` executor (default: in-process).
    progress : callable, optional
        Called as ``progress(done, total, best_J)`` after every finished start.
    screen : callable, optional
        ``screen(problem, starts)`` judges every start before selection; required by
        ``selection: lowest-J-screened``.
    """
    cfg = cfg if cfg is not None else PolePlacementConfig()  # built per call: guards read the limits now
    if seed < 0:
        raise SynthesisError(f"--seed: expected a non-negative integer, got {seed}")
    if cfg.selection == "lowest-J-screened" and screen is None:
        raise SynthesisError("selection lowest-J-screened: the screen did not run (screen.enabled: false)")
    t0 = time.perf_counter()
    problem = build_problem(
        model,
        kind,
        cfg.friction_mode,
        cfg.objective,
        cfg.ankle_stiffness,
        cfg.integral,
        cfg.third_condition,
        cfg.foot_in_momentum,
    )
    sampler_seq, starts_seq = np.random.SeedSequence(seed).spawn(2)
    x0s, drawn = sample_starts(
        problem,
        cfg.starts,
        np.random.default_rng(sampler_seq),
        bounds=cfg.bounds,
        lqr_start_range=cfg.lqr.start_range,
        budget=cfg.sampling_budget,
    )
    tasks = [
        StartTask(index=i, problem=problem, x0=x0, seed=s, bounds=cfg.bounds, annealing=cfg.annealing, lqr=cfg.lqr)
        for i, (x0, s) in enumerate(zip(x0s, starts_seq.spawn(len(x0s)), strict=True))
    ]
    ex = executor if executor is not None else SerialExecutor()
    starts = run_starts(tasks, ex, progress)
    verdict = screen(problem, starts) if screen is not None else None
    idx = select(starts, cfg.selection, verdict)
    x = starts[idx].x
    ev = problem.evaluate(x)
    Q = R = None
    if isinstance(problem, MBCProblem):
        what = "MBC" + (" with integral action" if problem.integral is not None else "")
        what += " with the third condition" if problem.third is not None else ""
        spec = problem.spec(
            x, f"synthesized {what} (seed {seed}, start {idx}, J = {ev.terms.J:.4f}, {cfg.friction_mode})"
        )
    else:
        K = problem.gain(x)
        Q, R = weights_from_vector(x)
        spec = ControllerSpec(
            type="linear",
            linear=LinearGains(P_nm_per_rad=K[:, :3].tolist(), D_nm_s_per_rad=K[:, 3:].tolist()),
            description=f"synthesized LQR (seed {seed}, start {idx}, J = {ev.terms.J:.4f}, {cfg.friction_mode})",
        )
    return SynthesisResult(
        kind=kind,
        seed=seed,
        cfg=cfg,
        starts=starts,
        chosen_index=idx,
        chosen=ev,
        spec=spec,
        samples_drawn=drawn,
        wall_time_s=time.perf_counter() - t0,
        model_sha256=model.digest(),
        executor=getattr(ex, "description", type(ex).__name__),
        Q=Q,
        R=R,
        screen=verdict,
    )


def yaml_path_for(out: str | Path) -> Path:
    """The default YAML copy of a synthesis artefact: same folder and stem, ``.yaml``.

    Parameters
    ----------
    out : str or Path
        The HDF5 synthesis artefact (``--out``).
    """
    return Path(out).with_suffix(".yaml")


def resolve_outputs(out: str | Path, yaml_out: str | Path | None, overwrite: bool) -> tuple[Path, Path]:
    """Check both outputs before any work: ``out`` is HDF5, the YAML copy differs from it, neither exists.

    Returns the two paths; the folders are created if missing.

    Parameters
    ----------
    out : str or Path
        The HDF5 synthesis artefact (``--out``), suffix ``.h5``.
    yaml_out : str or Path, optional
        The YAML copy of the gains (``--yaml-out``); ``None`` means :func:`yaml_path_for` of ``out``.
    overwrite : bool
        Allow replacing existing files.
    """
    out_p = Path(out)
    if not artefacts.has_hdf5_suffix(out_p):
        raise ConfigError(f"{out_p}: --out must be an HDF5 file (.h5); the YAML copy goes to --yaml-out")
    yaml_p = Path(yaml_out) if yaml_out is not None else yaml_path_for(out_p)
    if yaml_p.suffix.lower() not in artefacts.YAML_SUFFIXES:
        raise ConfigError(f"{yaml_p}: --yaml-out must be a .yaml file")
    artefacts.check_output(out_p, overwrite)
    artefacts.check_output(yaml_p, overwrite)
    return out_p, yaml_p


def _mbc_names(result: SynthesisResult) -> tuple[str, ...]:
    extra = (("k_ih", "k_ik") if result.spec.integral is not None else ()) + (
        ("k_nu_knee", "k_nu_hip") if result.spec.third_condition is not None else ()
    )
    return MBC_GAIN_NAMES + extra


def write_result(
    result: SynthesisResult,
    out: str | Path,
    yaml_out: str | Path | None,
    inputs: Sequence[str | Path | None],
    overwrite: bool = False,
) -> tuple[Path, Path]:
    """Write the HDF5 artefact (kind ``orthosis/synthesis``) and the YAML gains (kind ``orthosis/controller``).

    Both are written atomically, and neither is renamed into place unless both
    were written completely.

    Parameters
    ----------
    result : SynthesisResult
        The multistart's outcome: every start, the chosen one and its controller spec.
    out : str or Path
        The HDF5 artefact, suffix ``.h5``.
    yaml_out : str or Path, optional
        The YAML gains; ``None`` means :func:`yaml_path_for` of ``out``.
    inputs : sequence of str, Path or None
        The files the synthesis read (model, config), recorded with their SHA-256 in both
        headers; ``None`` entries are skipped.
    overwrite : bool
        Allow replacing existing files.
    """
    import yaml

    out_p, yaml_p = resolve_outputs(out, yaml_out, overwrite)
    cfg_yaml = dump_yaml(result.cfg)
    extra = {
        "seed": result.seed,
        "model_sha256": result.model_sha256,
        "synthesis_type": result.kind,
        "selection": result.cfg.selection,
        "friction_mode": result.cfg.friction_mode,
    }
    spec_map = spec_to_mapping(result.spec)
    h5_prov = artefacts.Provenance.for_inputs(artefacts.SYNTHESIS_KIND, list(inputs), cfg_yaml, **extra)
    yaml_prov = artefacts.Provenance.for_inputs(artefacts.CONTROLLER_KIND, list(inputs), cfg_yaml, **extra)
    doc = yaml_prov.as_yaml_header()
    doc.update(spec_map)
    ev = result.chosen
    eig = result.sorted_eigenvalues()
    starts = result.starts
    with artefacts.atomic_path(yaml_p, overwrite) as tmp_yaml, artefacts.write_h5(out_p, h5_prov, overwrite) as fh:
        fh["spec_yaml"] = yaml.safe_dump(spec_map, sort_keys=False, default_flow_style=None)
        g = fh.create_group("chosen")
        g.attrs["start_index"] = result.chosen_index
        g.attrs["stable"] = result.stable
        g.attrs["feasible"] = ev.ok
        for k, v in ev.terms.as_dict().items():
            g.attrs[k] = v
        if result.kind == "mbc":
            g["gains"] = np.asarray(result.chosen_start.x)
            g["gains"].attrs["names"] = ",".join(_mbc_names(result))
        else:
            assert result.spec.linear is not None and result.Q is not None and result.R is not None
            g["gains"] = np.hstack([result.spec.linear.P, result.spec.linear.D])
            g["gains"].attrs["description"] = "K (2x6) of u = -K [q - q0; qdot]; rows knee, hip"
            g["Q"] = result.Q
            g["R"] = result.R
        g["J"] = ev.terms.J
        for k, v in ev.terms.as_dict().items():
            g["J"].attrs[k] = v
        g["eigenvalues"] = np.stack([eig.real, eig.imag], axis=-1)
        g["eigenvalues"].attrs["columns"] = "real,imag"
        g["A"] = ev.A
        g["P"] = ev.P
        g["D"] = ev.D
        g["P"].attrs["description"] = "dK/dq at upright (Eq. 20), Nm/rad"
        g["D"].attrs["description"] = "dK/dqdot at upright (Eq. 20), Nm s/rad"
        s = fh.create_group("starts")
        s.attrs["samples_drawn"] = result.samples_drawn
        s.attrs["variables"] = ",".join(_mbc_names(result)) if result.kind == "mbc" else "log-Cholesky Q (21), R (3)"
        s["start_points"] = np.array([r.x0 for r in starts])
        s["final_points"] = np.array([r.x for r in starts])
        s["J"] = np.array([r.J for r in starts])
        s["iterations"] = np.array([r.iterations for r in starts], dtype=np.int64)
        s["evaluations"] = np.array([r.evaluations for r in starts], dtype=np.int64)
        s["feasible"] = np.array([r.feasible for r in starts], dtype=bool)
        if result.screen is not None:
            result.screen.write_h5(s)
            g.attrs["screen_passed"] = bool(result.screen.passed[result.chosen_index])
        tmp_yaml.write_text(yaml.safe_dump(doc, sort_keys=False, default_flow_style=None), encoding="utf-8")
    return out_p, yaml_p


@dataclass
class SynthesisArtefact:
    """An ``orthosis/synthesis`` artefact in memory."""

    #: the chosen controller (the same spec as the YAML copy)
    spec: ControllerSpec
    #: ``mbc`` or ``lqr``
    synthesis_type: str
    seed: int
    #: J of the chosen start and its parts (Eq. 18-19)
    J: dict[str, float]
    eigenvalues: Array
    A: Array
    P: Array
    D: Array
    #: per start: start_points, final_points, J, iterations, evaluations, feasible
    starts: dict[str, Array]
    #: per start and screen run: outcome (codes of outcome_names), peaks, settling, ZMP, passed; None if unscreened
    screen: dict[str, Any] | None
    attrs: dict[str, Any]
    #: LQR only: the chosen weights
    Q: Array | None = None
    R: Array | None = None


def read_synthesis(path: str | Path) -> SynthesisArtefact:
    """Read an ``orthosis/synthesis`` artefact.

    Parameters
    ----------
    path : str or Path
        The HDF5 file that ``orthosis synthesize --out`` wrote.
    """

    spec = read_spec(path)
    with artefacts.open_h5(path, artefacts.SYNTHESIS_KIND) as fh:
        try:
            g = fh["chosen"]
            eig = g["eigenvalues"][()]
            s = fh["starts"]
            starts = {k: s[k][()] for k in s if k != "screen"}
            screen = None
            if "screen" in s:
                scr = s["screen"]
                screen = {k: scr[k][()] for k in scr}
                screen.update({k: (v.tolist() if hasattr(v, "tolist") else v) for k, v in scr.attrs.items()})
            attrs = {k: (v.item() if hasattr(v, "item") else v) for k, v in fh.attrs.items()}
            return SynthesisArtefact(
                spec=spec,
                synthesis_type=str(attrs.get("synthesis_type", "")),
                seed=int(attrs.get("seed", 0)),
                J={k: float(v) for k, v in g["J"].attrs.items()},
                eigenvalues=eig[:, 0] + 1j * eig[:, 1],
                A=g["A"][()],
                P=g["P"][()],
                D=g["D"][()],
                starts=starts,
                screen=screen,
                attrs=attrs,
                Q=g["Q"][()] if "Q" in g else None,
                R=g["R"][()] if "R" in g else None,
            )
        except KeyError as exc:
            raise ArtefactError(f"{path}: synthesis artefact lacks {exc}") from None
