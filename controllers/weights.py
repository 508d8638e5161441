"""Neighbour-weighting schemes shared by every averaging law.

A scheme maps this period's graph to weights over the members of each robot's
average: itself, its neighbours and, where a law has one, a virtual member
(the boundary). It returns a sparse (n, n + 1) row-stochastic matrix whose last
column is the virtual member; consensus laws have none, so their last column is
empty and the first n columns are the weight matrix W of the report.
"""

from __future__ import annotations

import numpy as np
from scipy import sparse
from scipy.sparse import csr_array

from sim2d.types import Registry

SCHEMES: Registry[type] = Registry("weighting scheme")


def lazy(weights: csr_array, laziness: float) -> csr_array:
    """W' = (1 - alpha) W + alpha I on the first n columns (alpha = `laziness`)."""
    if laziness == 0.0:
        return weights
    n = weights.shape[0]
    eye = sparse.eye_array(n, n + 1, format="csr")
    return csr_array((1.0 - laziness) * weights + laziness * eye)


def consensus_weights(scheme: object, adjacency: csr_array) -> csr_array:
    """The n x n weight matrix W of a consensus law (the scheme's matrix without its virtual column)."""
    n = adjacency.shape[0]
    w = scheme.weights(adjacency)
    if (w.indices == n).any():
        raise ValueError("a consensus law has no virtual member: the last column must be empty")
    return csr_array((w.data, w.indices, w.indptr), shape=(n, n))


def with_self(adjacency: csr_array) -> csr_array:
    """The 0/1 pattern of each robot's average, A + I, with robot i first in its row i.

    `adjacency` has a zero diagonal (the graph of a period). Built by inserting
    the diagonal into the index arrays, without a sparse addition.
    """
    n = adjacency.shape[0]
    indptr = adjacency.indptr + np.arange(n + 1)
    indices = np.empty(adjacency.nnz + n, dtype=adjacency.indices.dtype)
    own = indptr[:-1]
    others = np.ones(len(indices), dtype=bool)
    others[own] = False
    indices[own] = np.arange(n)
    indices[others] = adjacency.indices
    return csr_array((np.ones(len(indices)), indices, indptr), shape=(n, n))


def row_normalised(members: csr_array, values: np.ndarray) -> csr_array:
    """(n, n + 1) weights on the pattern of `members` with the given entries, each row / its sum."""
    n = members.shape[0]
    row_sum = np.add.reduceat(values, members.indptr[:-1]) if len(values) else np.zeros(0)
    data = values / np.repeat(row_sum, np.diff(members.indptr))
    return csr_array((data, members.indices, members.indptr), shape=(n, n + 1))


@SCHEMES.register("uniform")
class Uniform:
    """w_ii = w_ij = 1 / (1 + |N_i|): the nearest-neighbour rule of Jadbabaie et al. (2003).

    Message needed from each neighbour: its coordination variable only.
    """

    def __init__(self, laziness: float = 0.0) -> None:
        if not 0.0 <= laziness < 1.0:
            raise ValueError(f"laziness must be in [0, 1), got {laziness}")
        self.laziness = laziness

    def weights(self, adjacency: csr_array) -> csr_array:
        """Row-stochastic (n, n + 1) weights with an empty virtual column."""
        members = with_self(adjacency)
        return lazy(row_normalised(members, np.ones(members.nnz)), self.laziness)
