r"""Start points of the multistart: random points that satisfy the constraints of Eq. 19.

A start must give a stable closed loop with every ``|P_jk|`` and ``|D_jk|``
within its limit; starts are found by rejection sampling.  For the MBC, ``P``
and ``D`` are affine in the gains, so the set meeting the gain limits lies
inside a parallelepiped spanned by eight of the twelve limits.  Points are drawn
uniformly from that parallelepiped (or from the bounds box, whichever is
smaller) and kept if they meet every constraint and the bounds: the accepted
points are uniform over the feasible part of the box, exactly as plain sampling
in the box would give, at a far higher acceptance rate (uniform sampling in
[-100, 100]^8 meets the D limits about once in 10^8 draws).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from orthosis_cli.control.problems import MBCProblem, Problem
from orthosis_cli.errors import SynthesisError

Array = NDArray[Any]

#: candidate points drawn per sampling round (the LQR checks each with a Riccati solve, ~1 ms)
_SAMPLE_BATCH = {"mbc": 4096, "lqr": 64}


@dataclass(frozen=True)
class Proposal:
    """Uniform candidates on a parallelepiped ``k = offset + T u`` with ``u`` in [-1, 1]^n."""

    offset: Array
    T: Array
    volume: float

    def draw(self, rng: np.random.Generator, n: int) -> Array:
        """``n`` candidates uniform on the parallelepiped, one a row, shape (n, len(offset)).

        Parameters
        ----------
        rng : numpy.random.Generator
            The sampler's stream.
        n : int
            Number of candidates.
        """
        u = rng.uniform(-1.0, 1.0, size=(n, self.T.shape[1]))
        return self.offset + u @ self.T.T


def mbc_proposal(problem: MBCProblem, bounds: tuple[float, float]) -> Proposal:
    """The smaller of the bounds box and the tightest parallelepiped of eight gain limits.

    Each choice of eight of the twelve entries of P and D whose map from the
    gains is invertible bounds the gains to a parallelepiped containing every
    point that meets the limits; its volume is prod(2 limit) / |det|.

    Parameters
    ----------
    problem : MBCProblem
        Supplies the affine map from the gains to the entries of P and D, and their limits.
    bounds : (float, float)
        Lower and upper bound of every gain (the box ``[lo, hi]^8``).
    """
    if problem.n_variables > 8:
        # the gains' parallelepiped times the variants' box (the integral gains do not enter P or D; the
        # third condition's do, and the feasibility check judges their sum)
        base = mbc_proposal(replace(problem, W=problem.W[:8], integral=None, third=None), bounds)
        boxes = problem.variable_bounds(bounds)[8:]
        ilo = np.array([b[0] for b in boxes])
        ihi = np.array([b[1] for b in boxes])
        T = np.zeros((problem.n_variables, problem.n_variables))
        T[:8, :8] = base.T
        T[8:, 8:] = np.diag((ihi - ilo) / 2)
        return Proposal(np.concatenate([base.offset, (ilo + ihi) / 2]), T, base.volume * float(np.prod(ihi - ilo)))
    lo, hi = bounds
    n = problem.n_variables
    box = Proposal(offset=np.full(n, (lo + hi) / 2), T=np.eye(n) * (hi - lo) / 2, volume=(hi - lo) ** n)
    y0, M, lim = problem.gain_map()
    best: Proposal | None = None
    for rows in itertools.combinations(range(M.shape[0]), n):
        S = M[list(rows)]
        det = abs(float(np.linalg.det(S)))
        if det < 1e-12 * max(1.0, float(np.abs(S).max())) ** n:
            continue
        vol = float(np.prod(2 * lim[list(rows)])) / det
        if best is None or vol < best.volume:
            Sinv = np.linalg.inv(S)
            # y_S = y0_S + S k in [-lim_S, lim_S]  =>  k = S^-1 (u * lim_S - y0_S)
            best = Proposal(offset=-Sinv @ y0[list(rows)], T=Sinv * lim[list(rows)], volume=vol)
    return best if best is not None and best.volume < box.volume else box


def sample_starts(
    problem: Problem,
    n: int,
    rng: np.random.Generator,
    *,
    bounds: tuple[float, float],
    lqr_start_range: float,
    budget: int,
) -> tuple[Array, int]:
    """``n`` feasible start points (in draw order) and the number of candidates drawn.

    Parameters
    ----------
    problem : MBCProblem or LQRProblem
        Decides feasibility (:meth:`feasible_batch`).
    n : int
        Number of starts wanted.
    rng : numpy.random.Generator
        The sampler's stream.
    bounds : (float, float)
        The MBC gain box.
    lqr_start_range : float
        LQR starts are uniform in ``[-r, r]^24``.
    budget : int
        Most candidates drawn in total (``sampling_budget``).
    """
    if isinstance(problem, MBCProblem):
        proposal = mbc_proposal(problem, bounds)
        vb = np.array(problem.variable_bounds(bounds))
        lo, hi = vb[:, 0], vb[:, 1]
        batch = _SAMPLE_BATCH["mbc"]
    else:
        batch = _SAMPLE_BATCH["lqr"]
        r = lqr_start_range
        nv = problem.n_variables
        proposal = Proposal(offset=np.zeros(nv), T=np.eye(nv) * r, volume=(2 * r) ** nv)
        lo, hi = np.full(nv, -math.inf), np.full(nv, math.inf)
    found: list[Array] = []
    drawn = 0
    while len(found) < n and drawn < budget:
        n_draw = min(batch, budget - drawn)
        cand = proposal.draw(rng, n_draw)
        drawn += n_draw
        inside = np.all((cand >= lo) & (cand <= hi), axis=1)
        ok = np.zeros(len(cand), dtype=bool)
        if np.any(inside):
            ok[inside] = problem.feasible_batch(cand[inside])
        found.extend(cand[ok][: n - len(found)])
    if not found:
        raise SynthesisError(
            f"no feasible start found in {drawn} samples (sampling_budget): no point met Eq. 19's constraints "
            f"(stable, |P| <= {problem.objective.p_limit_nm_per_rad:g}, "
            f"|D| <= {problem.objective.d_limit_nm_s_per_rad:g}); "
            "raise it with --set sampling_budget=N"
        )
    if len(found) < n:
        raise SynthesisError(
            f"only {len(found)} of {n} feasible starts found in {drawn} samples (sampling_budget); "
            "raise it with --set sampling_budget=N or lower starts"
        )
    return np.array(found), drawn
