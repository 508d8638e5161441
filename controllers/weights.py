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


def square(weights: csr_array) -> csr_array:
    """The n x n weight matrix W of a consensus law: a scheme's (n, n + 1) matrix, virtual column dropped."""
    n = weights.shape[0]
    if (weights.indices == n).any():
        raise ValueError("a consensus law has no virtual member: the last column must be empty")
    return csr_array((weights.data, weights.indices, weights.indptr), shape=(n, n))


def with_self(adjacency: csr_array) -> tuple[np.ndarray, np.ndarray]:
    """CSR pattern (indptr, indices) of each robot's average, A + I, robot i first in row i.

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
    return indptr, indices


def row_normalised(indptr: np.ndarray, indices: np.ndarray, values: np.ndarray) -> csr_array:
    """(n, n + 1) weights on the pattern (indptr, indices) with the given entries, rows / their sums."""
    n = len(indptr) - 1
    row_sum = np.add.reduceat(values, indptr[:-1]) if len(values) else np.zeros(0)
    data = values / np.repeat(row_sum, np.diff(indptr))
    return csr_array((data, indices, indptr), shape=(n, n + 1))


class _Scheme:
    """Shared by the schemes: the optional laziness alpha, and the message the scheme needs.

    `message` names what each neighbour must send beyond its coordination
    variable; "neighbours" (its neighbour list) makes the scheme two-hop.
    """

    message: tuple[str, ...] = ()

    def __init__(self, laziness: float = 0.0) -> None:
        if not 0.0 <= laziness < 1.0:
            raise ValueError(f"laziness must be in [0, 1), got {laziness}")
        self.laziness = laziness

    def weights(self, adjacency: csr_array) -> csr_array:
        """Row-stochastic (n, n + 1) weights with an empty virtual column, laziness applied."""
        return lazy(self.plain_weights(adjacency), self.laziness)

    def plain_weights(self, adjacency: csr_array) -> csr_array:
        """The scheme as written (no laziness)."""
        raise NotImplementedError


@SCHEMES.register("uniform")
class Uniform(_Scheme):
    """w_ii = w_ij = 1 / (1 + |N_i|): the nearest-neighbour rule of Jadbabaie et al. (2003).

    Message needed from each neighbour: its coordination variable only.
    """

    def plain_weights(self, adjacency: csr_array) -> csr_array:
        """Uniform weights over each robot and its neighbours."""
        indptr, indices = with_self(adjacency)
        return row_normalised(indptr, indices, np.ones(len(indices)))


@SCHEMES.register("cosine")
class Cosine(_Scheme):
    """Weights from Salton's cosine dissimilarity of neighbour lists (report, chapter 5).

    ## Reference
    c_ij = <a_i, a_j> / (|a_i| |a_j|) on the zero-diagonal rows of the
    adjacency matrix A [eq:cos_sim], i.e. |N_i ∩ N_j| / sqrt(|N_i| |N_j|);
    w_ij = 1 - c_ij [eq:neighbour_weight]; if sum_j w_ij > 1 every w_ij is
    divided by that sum [eq:norm_edge_weight]; w_ii = 1 - sum_j w_ij
    [eq:self_weight]. A robot with no neighbours keeps w_ii = 1.

    ## Behaviour (ALGORITHMS.md 1.3)
    As written, w_ii = 0 for essentially every robot, so on bipartite graphs
    (a path, a tree, an even cycle) W has eigenvalue -1 and the headings
    oscillate forever. `laziness = 0.1` is the working variant.

    Message needed from each neighbour: its coordination variable and its
    neighbour list (two hops, still local).
    """

    message = ("neighbours",)

    def plain_weights(self, adjacency: csr_array) -> csr_array:
        """Cosine-dissimilarity weights on each robot's neighbours, the rest on itself."""
        n = adjacency.shape[0]
        a = csr_array(adjacency, dtype=float)
        degree = np.diff(a.indptr).astype(float)
        rows = np.repeat(np.arange(n), np.diff(a.indptr))
        cols = a.indices
        shared = np.asarray(csr_array(a @ a)[rows, cols]).ravel()  # |N_i ∩ N_j| per link
        w = 1.0 - shared / np.sqrt(degree[rows] * degree[cols])
        row_sum = np.bincount(rows, weights=w, minlength=n)
        w /= np.repeat(np.maximum(row_sum, 1.0), np.diff(a.indptr))
        own = 1.0 - np.minimum(row_sum, 1.0)
        indices = np.concatenate([np.arange(n), cols])
        data = np.concatenate([own, w])
        order = np.lexsort((indices, np.concatenate([np.arange(n), rows])))
        indptr = a.indptr + np.arange(n + 1)
        return csr_array((data[order], indices[order], indptr), shape=(n, n + 1))

