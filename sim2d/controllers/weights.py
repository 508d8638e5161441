"""Neighbour-weighting schemes shared by every averaging law.

A scheme maps this period's graph to weights over the members of each robot's
average: itself, its neighbours and, where a law has one, a virtual member
(the boundary). It returns a sparse (n, n + 1) row-stochastic matrix whose last
column is the virtual member; consensus laws have none, so their last column is
empty and the first n columns are the weight matrix W of the report.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated

import numpy as np
from numba import njit
from pydantic import Field
from scipy import sparse
from scipy.sparse import csr_array

from sim2d.params import Finite
from sim2d.sparse import csr
from sim2d.types import Registry, link_rows

SCHEMES: Registry[type] = Registry("weighting scheme")
Laziness = Annotated[Finite, Field(ge=0.0, lt=1.0, description="alpha of every scheme: W' = (1 - alpha) W "
                                   "+ alpha I (0: the scheme as written)")]


def scheme_of(name: str, laziness: float, without_boundary: str | None = None) -> _Scheme:
    """The weighting scheme `name` with its laziness; for a law with no boundary (`without_boundary`
    names it, as the error says), a ValueError if the scheme needs one."""
    scheme = SCHEMES.get(name)(laziness=laziness)
    if without_boundary is not None and scheme.needs_boundary:
        raise ValueError(f"weights {name!r} need a boundary; {without_boundary} has none")
    return scheme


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


@dataclass(frozen=True)
class VirtualMember:
    """The boundary B as the report's virtual neighbour "0" of the robots that detect it.

    Robot i sees B at `point[i]` with unit normal `normal[i]`; `position` holds
    each robot's own position and `sent` the positions its neighbours receive
    (`Perception.sent_position`), so i can tell how far each member is from B
    as it sees B.
    """

    present: np.ndarray  # (n,) bool
    point: np.ndarray  # (n, 2)
    normal: np.ndarray  # (n, 2)
    position: np.ndarray  # (n, 2)
    sent: np.ndarray  # (n, 2)

    def distance(self, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        """Distance of member cols[k] from B as robot rows[k] sees it (the line through f, normal nu)."""
        member = np.where((rows == cols)[:, None], self.position[cols], self.sent[cols])
        rel = member - self.point[rows]
        return np.abs((rel * self.normal[rows]).sum(axis=1))


def mix(weights: csr_array, own: np.ndarray, sent: np.ndarray) -> np.ndarray:
    """sum_j W_ij x_j over a scheme's (n, n + 1) matrix, x_i = own[i] and x_j = sent[j] for the neighbours.

    `own` and `sent` are (n,) or (n, 2) (points: both coordinates mixed in
    one pass over the weights, each neighbour's point looked up once). The
    virtual column multiplies zero (a law adds its virtual member itself).
    Compiled: each row summed in its stored order from 0, as scipy's matrix-vector
    product sums it, then, where `own` differs from `sent`, W_ii (own_i - sent_i)
    added, so the values equal `W @ [sent, 0] + diag(W) (own - sent)` bit for bit
    (tests/controllers/test_weights.py).
    """
    shape = np.shape(own)
    if len(shape) not in (1, 2) or shape[1:] not in ((), (2,)):
        raise ValueError(f"mix: values of shape (n,) or (n, 2), got {shape}")
    kernel = _mix if len(shape) == 1 else _mix_points
    out = np.empty(shape)
    kernel(weights.indptr, weights.indices, weights.data, np.asarray(own, dtype=float),
           np.asarray(sent, dtype=float), sent is not own, out)
    return out


@njit(cache=True)
def _mix(indptr: np.ndarray, indices: np.ndarray, data: np.ndarray, own: np.ndarray, sent: np.ndarray,
         correct: bool, out: np.ndarray) -> None:
    """`mix` of (n,) values into `out`."""
    n = len(out)
    for i in range(n):
        total = 0.0
        diagonal = 0.0
        for k in range(indptr[i], indptr[i + 1]):
            j = indices[k]
            if j < n:
                total += data[k] * sent[j]
            else:
                total += data[k] * 0.0
            if j == i:
                diagonal = data[k]
        out[i] = total + diagonal * (own[i] - sent[i]) if correct else total


@njit(cache=True)
def _mix_points(indptr: np.ndarray, indices: np.ndarray, data: np.ndarray, own: np.ndarray, sent: np.ndarray,
                correct: bool, out: np.ndarray) -> None:
    """`mix` of (n, 2) points into `out`: `_mix` of each coordinate, in one pass."""
    n = len(out)
    for i in range(n):
        x = y = 0.0
        diagonal = 0.0
        for k in range(indptr[i], indptr[i + 1]):
            j = indices[k]
            if j < n:
                x += data[k] * sent[j, 0]
                y += data[k] * sent[j, 1]
            else:
                x += data[k] * 0.0
                y += data[k] * 0.0
            if j == i:
                diagonal = data[k]
        if correct:
            x += diagonal * (own[i, 0] - sent[i, 0])
            y += diagonal * (own[i, 1] - sent[i, 1])
        out[i, 0] = x
        out[i, 1] = y


def virtual_weight(weights: csr_array) -> np.ndarray:
    """Each robot's weight on the virtual member (column n), 0 where it has none: W e_n, bit for
    bit, read off the rows (compiled)."""
    out = np.zeros(weights.shape[0])
    _column_sum(weights.indptr, weights.indices, weights.data, weights.shape[0], out)
    return out


@njit(cache=True)
def _column_sum(indptr: np.ndarray, indices: np.ndarray, data: np.ndarray, column: int, out: np.ndarray
                ) -> None:
    """Per row, the sum of its entries in `column` added to `out`, in their order (as a
    matrix-vector product with the unit vector sums them: the other terms are zeros)."""
    for i in range(len(out)):
        for k in range(indptr[i], indptr[i + 1]):
            if indices[k] == column:
                out[i] += data[k]


def members(adjacency: csr_array, virtual: VirtualMember | None = None
            ) -> tuple[np.ndarray, np.ndarray]:
    """CSR pattern (indptr, indices) of each robot's average: itself first, its neighbours, then
    the virtual member (column n) where it is present.

    `adjacency` has a zero diagonal (the graph of a period). Built by writing
    the index arrays directly in one compiled pass, without sparse additions.
    """
    n = adjacency.shape[0]
    present = np.zeros(n, dtype=bool) if virtual is None else np.asarray(virtual.present, dtype=bool)
    indptr = np.empty(n + 1, dtype=np.int64)
    indices = np.empty(n + len(adjacency.indices) + int(np.count_nonzero(present)), dtype=np.int64)
    _members(adjacency.indptr, adjacency.indices, present, indptr, indices)
    return indptr, indices


@njit(cache=True)
def _members(adj_indptr: np.ndarray, adj_indices: np.ndarray, present: np.ndarray, indptr: np.ndarray,
             indices: np.ndarray) -> None:
    """`members` into `indptr` and `indices`: row i is i, its neighbours in order, then n if present."""
    n = len(adj_indptr) - 1
    at = 0
    for i in range(n):
        indptr[i] = at
        indices[at] = i
        at += 1
        for k in range(adj_indptr[i], adj_indptr[i + 1]):
            indices[at] = adj_indices[k]
            at += 1
        if present[i]:
            indices[at] = n
            at += 1
    indptr[n] = at


def row_normalised(indptr: np.ndarray, indices: np.ndarray, values: np.ndarray) -> csr_array:
    """(n, n + 1) weights on the pattern (indptr, indices) with the given entries, rows / their sums."""
    n = len(indptr) - 1
    row_sum = np.add.reduceat(values, indptr[:-1]) if len(values) else np.zeros(0)
    data = np.empty_like(values)
    _divided(values, indptr, row_sum, data)
    return csr(data, indices, indptr, (n, n + 1))


@njit(cache=True)
def _uniform(indptr: np.ndarray, out: np.ndarray) -> None:
    """Each row's entries 1 / its size, into `out`: `row_normalised` of ones, bit for bit (a sum of
    ones is exact in any order)."""
    for i in range(len(indptr) - 1):
        v = 1.0 / (indptr[i + 1] - indptr[i])
        for k in range(indptr[i], indptr[i + 1]):
            out[k] = v


@njit(cache=True)
def _divided(values: np.ndarray, indptr: np.ndarray, row_sum: np.ndarray, out: np.ndarray) -> None:
    """Each row's entries over its sum, into `out` (no repeated row sums)."""
    for i in range(len(row_sum)):
        for k in range(indptr[i], indptr[i + 1]):
            out[k] = values[k] / row_sum[i]


class _Scheme:
    """Shared by the schemes: the optional laziness alpha, and the message the scheme needs.

    `message` names what each neighbour must send beyond its coordination
    variable; "neighbours" (its neighbour list) makes the scheme two-hop.
    Laws with a virtual member (the sweep's boundary) pass a VirtualMember;
    `track_weights` are the weights of the along-track average, the same as
    the heading weights for every scheme but `boundary`.
    """

    message: tuple[str, ...] = ()
    needs_boundary = False
    track_differs = False  # whether track_weights differ from the heading weights

    def __init__(self, laziness: float = 0.0) -> None:
        if not 0.0 <= laziness < 1.0:
            raise ValueError(f"laziness must be in [0, 1), got {laziness}")
        self.laziness = laziness

    def weights(self, adjacency: csr_array, virtual: VirtualMember | None = None) -> csr_array:
        """Row-stochastic (n, n + 1) heading weights, laziness applied."""
        return lazy(self.plain_weights(adjacency, virtual), self.laziness)

    def track_weights(self, adjacency: csr_array, virtual: VirtualMember | None = None
                      ) -> csr_array:
        """Row-stochastic (n, n + 1) weights of the along-track average."""
        return self.weights(adjacency, virtual)

    def plain_weights(self, adjacency: csr_array, virtual: VirtualMember | None) -> csr_array:
        """The scheme as written (no laziness)."""
        raise NotImplementedError


@SCHEMES.register("uniform")
class Uniform(_Scheme):
    """w_ii = w_ij = 1 / (1 + |N_i|) (+ 1 for the virtual member): Jadbabaie et al. (2003).

    Message needed from each neighbour: its coordination variable only.
    """

    def plain_weights(self, adjacency: csr_array, virtual: VirtualMember | None) -> csr_array:
        """Uniform weights over each robot's members."""
        indptr, indices = members(adjacency, virtual)
        n = len(indptr) - 1
        data = np.empty(len(indices))
        _uniform(indptr, data)
        return csr(data, indices, indptr, (n, n + 1))


@SCHEMES.register("boundary")
class BoundaryRank(_Scheme):
    """The report's weighted averages for sweeping (chapter 3), by rank of distance to B.

    ## Reference
    A robot that detects B ranks the members of its average by distance to B
    as it sees B (the virtual member, distance 0, first; then the nearest
    robot ... the farthest; ties by index), K members, rank r = 0 .. K-1:
    heading weights w_r proportional to K - r (3/6, 2/6, 1/6 for K = 3, the
    report's example), along-track weights m_r proportional to r + 1 (1/6,
    2/6, 3/6). Robots that detect no boundary use uniform weights (the report:
    "w_ii = w_ij for B ∩ R_b = ∅"; its text has != by mistake).

    The ranking beyond two neighbours is sim2d's generalisation of the
    report's example (docs/algorithms.md, "Sweep"). Message needed: each neighbour's
    coordination variable and position.
    """

    needs_boundary = True
    track_differs = True

    def _ranked(self, adjacency: csr_array, virtual: VirtualMember | None, heading: bool
                ) -> csr_array:
        if virtual is None:
            raise ValueError("boundary weights need a boundary (a law with a virtual member)")
        indptr, indices = members(adjacency, virtual)
        n = len(indptr) - 1
        size = np.diff(indptr)
        rows = np.repeat(np.arange(n), size)
        robot = indices < n
        dist = np.full(len(indices), -1.0)  # the virtual member ranks first
        dist[robot] = virtual.distance(rows[robot], indices[robot])
        order = np.lexsort((indices, dist, rows))
        rank = np.empty(len(indices), dtype=np.int64)
        rank[order] = np.arange(len(indices)) - indptr[rows[order]]
        k = size[rows]
        values = (k - rank) if heading else (rank + 1)
        values = np.where(virtual.present[rows], values, 1).astype(float)
        return row_normalised(indptr, indices, values)

    def plain_weights(self, adjacency: csr_array, virtual: VirtualMember | None) -> csr_array:
        """Heading weights: nearer B weighs more."""
        return self._ranked(adjacency, virtual, heading=True)

    def track_weights(self, adjacency: csr_array, virtual: VirtualMember | None = None
                      ) -> csr_array:
        """Along-track weights: farther from B weighs more."""
        return lazy(self._ranked(adjacency, virtual, heading=False), self.laziness)


@SCHEMES.register("cosine")
class Cosine(_Scheme):
    """Weights from Salton's cosine dissimilarity of neighbour lists (report, chapter 5).

    ## Reference
    c_ij = <a_i, a_j> / (|a_i| |a_j|) on the zero-diagonal rows of the
    adjacency matrix A [eq:cos_sim], i.e. |N_i ∩ N_j| / sqrt(|N_i| |N_j|);
    w_ij = 1 - c_ij [eq:neighbour_weight]; if sum_j w_ij > 1 every w_ij is
    divided by that sum [eq:norm_edge_weight]; w_ii = 1 - sum_j w_ij
    [eq:self_weight]. A robot with no neighbours keeps w_ii = 1.

    ## Behaviour (docs/algorithms.md, "Weighting schemes")
    As written, w_ii = 0 for essentially every robot, so on bipartite graphs
    (a path, a tree, an even cycle) W has eigenvalue -1 and the headings
    oscillate forever. `laziness = 0.1` is the working variant.

    Message needed from each neighbour: its coordination variable and its
    neighbour list (two hops, still local).
    """

    message = ("neighbours",)

    def plain_weights(self, adjacency: csr_array, virtual: VirtualMember | None) -> csr_array:
        """Cosine-dissimilarity weights on each robot's neighbours, the rest on itself.

        A virtual member is one more node of the graph, adjacent to the robots
        that detect it; its own row is dropped.
        """
        if virtual is not None:
            n = adjacency.shape[0]
            hub = csr_array(virtual.present.astype(float)[:, None])
            augmented = sparse.block_array([[adjacency, hub], [hub.T, None]], format="csr")
            return csr_array(self.plain_weights(augmented, None)[:n, : n + 1])
        n = adjacency.shape[0]
        a = csr_array(adjacency, dtype=float)
        degree = np.diff(a.indptr).astype(float)
        rows = link_rows(a.indptr)
        cols = a.indices
        # |N_i ∩ N_j| per link (scipy gives no array for no links)
        shared = np.asarray(csr_array(a @ a)[rows, cols]).ravel() if len(rows) else np.zeros(0)
        w = 1.0 - shared / np.sqrt(degree[rows] * degree[cols])
        row_sum = np.bincount(rows, weights=w, minlength=n)
        w /= np.repeat(np.maximum(row_sum, 1.0), np.diff(a.indptr))
        own = 1.0 - np.minimum(row_sum, 1.0)
        indices = np.concatenate([np.arange(n), cols])
        data = np.concatenate([own, w])
        order = np.lexsort((indices, np.concatenate([np.arange(n), rows])))
        indptr = a.indptr + np.arange(n + 1)
        return csr(data[order], indices[order], indptr, (n, n + 1))

