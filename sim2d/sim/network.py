"""The communication graph of one control period, as a sparse 0/1 CSR matrix."""

from __future__ import annotations

import numpy as np
from scipy import sparse
from scipy.sparse import csr_array
from scipy.spatial import cKDTree


def _symmetric(i: np.ndarray, j: np.ndarray, n: int) -> csr_array:
    """The 0/1 CSR graph of the undirected links i[k]-j[k], rows sorted, built directly."""
    rows = np.concatenate([i, j])
    cols = np.concatenate([j, i])
    order = np.argsort(rows * n + cols)
    indptr = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(np.bincount(rows, minlength=n), out=indptr[1:])
    return csr_array((np.ones(len(rows)), cols[order], indptr), shape=(n, n))


def disk_graph(position: np.ndarray, alive: np.ndarray, radius: float) -> csr_array:
    """Edges between alive robots at most `radius` apart (cKDTree pair search)."""
    n = len(position)
    if alive.all():  # the usual case: no re-indexing
        if n < 2 or radius <= 0.0:
            return csr_array((n, n))
        pairs = cKDTree(position).query_pairs(radius, output_type="ndarray")
        return _symmetric(pairs[:, 0], pairs[:, 1], n)
    idx = np.flatnonzero(alive)
    if len(idx) < 2 or radius <= 0.0:
        return csr_array((n, n))
    pairs = cKDTree(position[idx]).query_pairs(radius, output_type="ndarray")
    return _symmetric(idx[pairs[:, 0]], idx[pairs[:, 1]], n)


def fixed_graph(links: tuple[np.ndarray, np.ndarray], alive: np.ndarray) -> csr_array:
    """A fixed topology, given by its undirected links (i < j), without the dead robots' links."""
    i, j = links
    keep = alive[i] & alive[j]
    return _symmetric(i[keep], j[keep], len(alive))


def drop_links(graph: csr_array, p: float, rng: np.random.Generator) -> csr_array:
    """Each undirected link independently removed with probability p (both directions)."""
    if p == 0.0:
        return graph
    upper = sparse.triu(graph, 1).tocoo()
    keep = rng.random(upper.nnz) >= p
    return _symmetric(upper.row[keep], upper.col[keep], graph.shape[0])


class NetworkModel:
    """Builds each period's graph for a world: disk or fixed, then dropout."""

    def __init__(self, kind: str, comm_range: float, adjacency: list[list[int]] | None,
                 dropout: float, rng: np.random.Generator) -> None:
        self.kind = kind
        self.comm_range = comm_range
        self.links = None if adjacency is None else np.nonzero(np.triu(np.asarray(adjacency), 1))
        self.dropout = dropout
        self.rng = rng
        self._fixed: csr_array | None = None
        self._fixed_alive: np.ndarray | None = None

    def graph(self, position: np.ndarray, alive: np.ndarray) -> csr_array:
        """This period's 0/1 graph; the dead have no edges. Treat it as read-only."""
        if self.kind == "disk":
            g = disk_graph(position, alive, self.comm_range)
        else:  # a fixed topology changes only when a robot fails
            if self._fixed is None or not np.array_equal(self._fixed_alive, alive):
                self._fixed, self._fixed_alive = fixed_graph(self.links, alive), alive.copy()
            g = self._fixed
        return drop_links(g, self.dropout, self.rng)
