"""Issue 25 (MPC): the solve time per control step of the shipped ``configs/paper/mpc.yaml``, and what it is made of.

Run: ``.venv/bin/python benchmarks/bench_mpc_rti.py [--duration 5] [--repeats 1]`` (about half a minute).

Each variant runs the Sect. 4.1 crouch-to-stand in ``simulate`` on the nominal plant (the law re-plans
every 10 ms, one real-time iteration each: linearise, then one QP) and reports the distribution of
its solve times (the linearisation and the QP of each period, wall clock), the median QP iterations,
the fallbacks (a failed QP, the upright LQR's torque instead), and the motion's settling time and
peak torque.  The variants:

* ``shipped``: the config as shipped (HPIPM on the stage-structured QP, the linearisation compiled to C);
* ``vm``: the same with ``solver.compile: false`` (CasADi's virtual machine evaluates the linearisation);
* ``daqp``: the same with ``solver.qp: daqp`` (a dense active-set QP solver that ignores the stages).

The baseline of the ratios, measured in the same run, is ``vm``.  The issue's aim: a median under
2 ms and a 99th percentile under the 10 ms period.

Measured 2026-12-24 on this 2-core machine (load 1.1, nothing else running), the printout:

        vm: median 4.23 ms, p99 6.42, worst 6.52 ms over 501 solves; 7 QP iterations (median); 0 fallbacks,
            0 overruns of the 10 ms period; settled 0.439 s, peak 17.09 Nm; median / vm 1.00
   shipped: median 1.81 ms, p99 4.23, worst 4.56 ms over 501 solves; ...; median / vm 0.43
      daqp: median 30.12 ms, p99 49.33, worst 59.68 ms over 501 solves; ...; 501 overruns of the 10 ms period;
            settled 0.467 s, peak 17.09 Nm; median / vm 7.11

Both aims are met on a quiet machine, the median narrowly (docs/mpc.md).  The law then solved at the
last sample too (501 solves); it now solves once a period (500).
"""

from __future__ import annotations

from orthosis_cli.parallel import single_threaded_blas

single_threaded_blas()

import argparse
import dataclasses
from pathlib import Path

from orthosis_cli.config import load
from orthosis_cli.control.controllers import read_spec
from orthosis_cli.control.mpc import MPCLaw, MPCParams
from orthosis_cli.model.io import load_model
from orthosis_cli.sim.simulate import SimulateConfig, simulate

PAPER = Path(__file__).resolve().parent.parent / "configs" / "paper"


def variants(p: MPCParams) -> dict[str, MPCParams]:
    """The shipped config and the two it is measured against."""
    return {
        "vm": dataclasses.replace(p, solver=dataclasses.replace(p.solver, compile=False)),
        "shipped": p,
        "daqp": dataclasses.replace(p, solver=dataclasses.replace(p.solver, qp="daqp")),
    }


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--duration", type=float, default=5.0, help="seconds of the crouch-to-stand")
    args = ap.parse_args()
    model = load_model(PAPER / "model.yaml")
    spec = read_spec(PAPER / "mpc.yaml")
    cfg = load(SimulateConfig, PAPER / "simulate.yaml", [f"duration_s={args.duration:g}"])
    base = None
    for name, params in variants(spec.params).items():
        law = MPCLaw(model, params)
        traj = simulate(model, law, cfg)
        t = law.timing()
        base = base or t["solve_median_ms"]
        m = traj.metrics
        print(
            f"{name:>8}: median {t['solve_median_ms']:.2f} ms, p99 {t['solve_p99_ms']:.2f}, worst "
            f"{t['solve_worst_ms']:.2f} ms over {t['solves']} solves; {t['solve_iterations_median']:.0f} QP "
            f"iterations (median); {t['solve_fallbacks']} fallbacks, {t['solve_overruns']} overruns of the "
            f"{t['period_ms']:g} ms period; settled {m.settling_time_s} s, peak {m.peak_torque_nm:.2f} Nm; "
            f"median / vm {t['solve_median_ms'] / base:.2f}"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
