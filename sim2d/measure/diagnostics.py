"""Consensus diagnostics of a linear rule (report chapter 6; docs/algorithms.md, "Diagnostics").

For the weight matrices W(1), W(2), ... of a run, the product
P(k) = W(k) ... W(1) tells whether consensus happens: it tends to a rank-one
matrix 1 pi^T exactly when the robots agree. Per period sim2d records

- the numerical rank of P(k) (singular values above 1e-6 of the largest),
- kappa(P) = 0.5 max_{i,j} sum_s |P_is - P_js|, the proper ergodicity
  coefficient: it tends to 0 with consensus,
- nu(P) = 1 - max_j min_i P_ij, the improper one: for a rank-one limit
  1 pi^T it tends to 1 - max_j pi_j, not to 0,

and, at the end, the second largest eigenvalue modulus of the sample mean
of W (SLEM(E W)): consensus over i.i.d. random W with a positive diagonal
entry holds iff it is below 1 (Tahbaz-Salehi & Jadbabaie 2008).

P is dense: the diagnostics are meant for teams up to a few hundred robots
(`sim2d.world.schema.MAX_DIAGNOSED_ROBOTS`); a larger world asking for them is an error.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.distance import pdist

RANK_TOL = 1e-6
KAPPA_CONSENSUS = 1e-6


def numerical_rank(p: np.ndarray, tol: float = RANK_TOL) -> int:
    """Number of singular values above `tol` times the largest."""
    s = np.linalg.svd(p, compute_uv=False)
    return int((s > tol * s[0]).sum()) if s[0] > 0 else 0


def kappa(p: np.ndarray) -> float:
    """Proper ergodicity coefficient: half the largest L1 distance between two rows."""
    if len(p) < 2:
        return 0.0
    return float(0.5 * pdist(p, "cityblock").max())


def nu(p: np.ndarray) -> float:
    """Improper ergodicity coefficient: 1 - max_j min_i P_ij."""
    return float(1.0 - p.min(axis=0).max())


def slem(w: np.ndarray) -> float:
    """Second largest eigenvalue modulus of a square matrix (1 for a 1 x 1 matrix)."""
    if len(w) < 2:
        return 1.0
    moduli = np.sort(np.abs(np.linalg.eigvals(w)))
    return float(moduli[-2])


class ProductDiagnostics:
    """Accumulates P(k) = W(k) P(k - 1) and the sum of W, period by period."""

    def __init__(self, n: int, periods: int) -> None:
        self.product = np.eye(n)
        self.total = np.zeros((n, n))
        self.count = 0
        self.rank = np.zeros(periods, dtype=np.int32)
        self.kappa = np.zeros(periods)
        self.nu = np.zeros(periods)

    def add(self, w: np.ndarray) -> None:
        """Fold in the next (dense or sparse) weight matrix."""
        w = w.toarray() if hasattr(w, "toarray") else np.asarray(w)
        self.product = w @ self.product
        self.total += w
        k = self.count
        self.rank[k] = numerical_rank(self.product)
        self.kappa[k] = kappa(self.product)
        self.nu[k] = nu(self.product)
        self.count += 1

    def arrays(self) -> dict[str, np.ndarray]:
        """Per-period series of the periods folded in so far."""
        k = self.count
        return {"product_rank": self.rank[:k].copy(), "product_kappa": self.kappa[:k].copy(),
                "product_nu": self.nu[:k].copy()}


def first_period(mask: np.ndarray) -> int | None:
    """1-based period of the first True (the product P(k) after k matrices), or None."""
    hits = np.flatnonzero(mask)
    return int(hits[0]) + 1 if len(hits) else None


def diagnostics_metrics(rank: np.ndarray, kap: np.ndarray, nu_: np.ndarray,
                        mean_w: np.ndarray | None) -> dict[str, float | int | None]:
    """Summary numbers: final values, first k with rank 1 and with kappa < 1e-6, SLEM(E W)."""
    if len(rank) == 0:
        return {}
    return {
        "product_rank_final": int(rank[-1]),
        "product_kappa_final": float(kap[-1]),
        "product_nu_final": float(nu_[-1]),
        "first_rank_one": first_period(rank == 1),
        "first_kappa_below_1e-6": first_period(kap < KAPPA_CONSENSUS),
        "slem_mean_weights": None if mean_w is None else slem(mean_w),
    }
