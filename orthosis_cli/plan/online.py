"""Plan one start within a time limit, in a process of its own: what ``run-rig`` does before it enables.

A plan is IPOPT's search over the margin levels (:func:`orthosis_cli.plan.trajectory.plan`) and the
TVLQR sweep: seconds to minutes, and not interruptible from inside.  So it runs in a child process
(``spawn``: the rig's threads are not forked) and the parent waits for it at most ``time_limit_s``;
then the child is stopped and the start has no plan.  The tables come back over a pipe.
"""

from __future__ import annotations

import multiprocessing as mp
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from orthosis_cli.control.tracking import TrackingLaw
from orthosis_cli.errors import SynthesisError
from orthosis_cli.model import Model
from orthosis_cli.plan.config import PlanConfig

Array = NDArray[Any]


@dataclass(frozen=True)
class Planned:
    """A plan made for one start: its law, margin level (1-based) and how long it took, s."""

    law: TrackingLaw
    level: int
    seconds: float


def _child(conn: Any, model: Model, cfg: PlanConfig, x0: Array) -> None:
    from orthosis_cli.plan import trajectory, tvlqr

    try:
        p, tr = trajectory.plan(model, cfg, x0)
        g = tvlqr.tvlqr(model, cfg, tr, p.solution)
        conn.send(("ok", (g.t, g.x_ref, g.u_ref, g.K, g.K_upright, p.level + 1)))
    except SynthesisError as exc:
        conn.send(("no plan", str(exc)))
    except Exception as exc:  # the parent says what happened; the child has no terminal of its own
        conn.send(("error", f"{type(exc).__name__}: {exc}"))
    finally:
        conn.close()


def plan_within(model: Model, cfg: PlanConfig, x0: Array, time_limit_s: float, torque_limit_nm: float) -> Planned:
    """Plan the start ``x0`` (6,) within ``time_limit_s``, or raise :class:`SynthesisError` (exit 6).

    Parameters
    ----------
    model : Model
        The plant model the plan is for (the host's).
    cfg : PlanConfig
        The plan config.
    x0 : ndarray
        The start (6,).
    time_limit_s : float
        How long the plan may take, s, the child's start-up included.
    torque_limit_nm : float
        The tracking law's saturation, Nm.
    """
    start = time.perf_counter()
    ctx = mp.get_context("spawn")
    parent, child = ctx.Pipe(duplex=False)
    proc = ctx.Process(target=_child, args=(child, model, cfg, np.asarray(x0, dtype=float)), daemon=True)
    proc.start()
    child.close()
    try:
        if not parent.poll(time_limit_s):
            limit = f"{time_limit_s:g} s (plan_on_rig.time_limit_s)"
            raise SynthesisError(f"no plan from the measured start within {limit}")
        kind, payload = parent.recv()
    except EOFError:
        raise SynthesisError("the planning process ended without a plan") from None
    finally:
        if proc.is_alive():
            proc.terminate()
        proc.join(timeout=5.0)
        parent.close()
    if kind != "ok":
        raise SynthesisError(f"no plan from the measured start: {payload}")
    t, x_ref, u_ref, K, K_up, level = payload
    law = TrackingLaw.of(t, x_ref, u_ref, K, K_up, torque_limit_nm)
    return Planned(law, int(level), time.perf_counter() - start)
