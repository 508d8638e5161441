"""The communication graph of one control period, as a sparse 0/1 CSR matrix (how its links fail:
`sim2d.sim.radio`)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numba import njit
from scipy import sparse
from scipy.sparse import csr_array
from scipy.spatial import Delaunay, QhullError

from sim2d.cell_list import cell_list_graph, upper_links
from sim2d.sim.lanes import block_diagonal, block_rows, link_ends
from sim2d.sim.radio import GilbertElliott, LineOfSight, bandwidth_kept, delivery_probability
from sim2d.sparse import csr
from sim2d.world.geometry import Walls
from sim2d.world.schema import Network

_ONES = np.broadcast_to(np.float64(1.0), (1 << 48,))  # read-only, one value seen at every index


def _link_entries(count: int) -> np.ndarray:
    """The entries of a 0/1 graph of `count` links: ones, one read-only value seen at every index (a
    period's graph of 10^6 robots has 8.7 million: 70 MB a period written for nothing, 4-9 % of a
    consensus period at 10^6; benchmarks/README.md, "A million robots' graph in cell order, their
    points mixed in one pass"). scipy's products read it as any array."""
    return _ONES[:count]


def _symmetric(i: np.ndarray, j: np.ndarray, n: int) -> csr_array:
    """The 0/1 CSR graph of the undirected links i[k]-j[k], rows sorted, built directly."""
    rows = np.concatenate([i, j])
    cols = np.concatenate([j, i])
    order = np.argsort(rows * n + cols)
    indptr = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(np.bincount(rows, minlength=n), out=indptr[1:])
    return csr(_link_entries(len(rows)), cols[order], indptr, (n, n))


DENSE_TEAM = 64  # teams up to this size compare every pair (one compiled pass for a whole batch)


def disk_graph(position: np.ndarray, alive: np.ndarray, radius: float) -> csr_array:
    """Edges between alive robots at most `radius` apart."""
    return disk_graphs(position[None], alive[None], radius)


def disk_graphs(position: np.ndarray, alive: np.ndarray, radius: float) -> csr_array:
    """The disk graphs of B teams ((B, n, 2) positions, (B, n) alive) as one block-diagonal (B n, B n)
    graph: team b's robots are rows b n .. (b + 1) n, linked among themselves only
    (`sim2d.sim.lanes.blocks` takes a team's graph out).

    Teams of up to DENSE_TEAM robots compare every pair, all teams in one
    compiled pass (`_dense_links`): a pair is linked when dx^2 + dy^2 <=
    radius^2, the test cKDTree makes for its pairs, so both searches give the
    same graph. Larger teams are searched one at a time with a compiled cell
    list (`sim2d.cell_list`).
    """
    worlds, n = alive.shape
    size = worlds * n
    if n < 2 or radius <= 0.0:
        return csr_array((size, size))
    if n > DENSE_TEAM:
        indptr, columns = block_rows([_cell_list_links(p, a, radius)
                                      for p, a in zip(position, alive, strict=True)], n)
    else:
        indptr, columns = _dense_graph(np.ascontiguousarray(position, dtype=np.float64), alive,
                                       radius * radius)
    return csr(_link_entries(len(columns)), columns, indptr, (size, size))


@njit(cache=True)
def _dense_graph(position: np.ndarray, alive: np.ndarray, r2: float) -> tuple[np.ndarray, np.ndarray]:
    """The CSR indptr and columns of every team's pairs within sqrt(r2) (`_dense_links`' two passes,
    in one call)."""
    worlds, n = alive.shape
    indptr = np.zeros(worlds * n + 1, dtype=np.int64)
    _dense_links(position, alive, r2, indptr, indptr[:0], False)
    columns = np.empty(indptr[-1], dtype=np.int64)
    _dense_links(position, alive, r2, indptr, columns, True)
    return indptr, columns


@njit(cache=True)
def _dense_links(position: np.ndarray, alive: np.ndarray, r2: float, indptr: np.ndarray, out: np.ndarray,
                 fill: bool) -> None:
    """Every pair of alive robots of each team ((B, n, 2) positions, (B, n) alive) compared, in CSR
    order (team, then row, then column): the rows' running link counts into indptr[1:] (fill False),
    or each row's columns, numbered over the whole batch, into `out` (fill True)."""
    worlds, n = alive.shape
    at = 0
    for b in range(worlds):
        for i in range(n):
            if alive[b, i]:
                for j in range(n):
                    if j != i and alive[b, j]:
                        dx = position[b, i, 0] - position[b, j, 0]
                        dy = position[b, i, 1] - position[b, j, 1]
                        if dx * dx + dy * dy <= r2:
                            if fill:
                                out[at] = b * n + j
                            at += 1
            if not fill:
                indptr[b * n + i + 1] = at


def _cell_list_links(position: np.ndarray, alive: np.ndarray, radius: float) -> tuple[np.ndarray, np.ndarray]:
    """One team's disk graph by the compiled cell list (`sim2d.cell_list`): its CSR indptr (n + 1,)
    and columns, each row's sorted."""
    if alive.all():  # the usual case: no re-indexing
        return cell_list_graph(position, radius)
    n, idx = len(position), np.flatnonzero(alive)
    indptr = np.zeros(n + 1, dtype=np.int64)
    if len(idx) < 2:
        return indptr, np.empty(0, dtype=np.int64)
    inner, indices = cell_list_graph(position[idx], radius)
    indptr[idx + 1] = np.diff(inner)
    np.cumsum(indptr, out=indptr)
    return indptr, idx[indices]


def voronoi_graph(position: np.ndarray, alive: np.ndarray) -> csr_array:
    """Edges between alive robots whose Voronoi cells in the plane share an edge: the Delaunay
    graph (Qhull's; robots on one line link to the next along it, and robots on one spot are left
    to the radio graph: they share no edge)."""
    n = len(position)
    idx = np.flatnonzero(alive)
    if len(idx) < 2:
        return csr_array((n, n))
    points = position[idx]
    try:
        simplices = Delaunay(points).simplices
        pairs = np.vstack([simplices[:, [0, 1]], simplices[:, [1, 2]], simplices[:, [0, 2]]])
    except (QhullError, ValueError):  # fewer than three robots, or all on one line
        direction = points[np.argmax(np.hypot(*(points - points[0]).T))] - points[0]
        order = np.argsort(points @ direction, kind="stable")
        pairs = np.column_stack([order[:-1], order[1:]])
    pairs = np.unique(np.sort(pairs, axis=1), axis=0)
    return _symmetric(idx[pairs[:, 0]], idx[pairs[:, 1]], n)


def joined(a: csr_array, b: csr_array) -> csr_array:
    """The 0/1 graph of the links of either."""
    upper = sparse.triu(a + b, 1).tocoo()
    return _symmetric(upper.row, upper.col, a.shape[0])


def fixed_graphs(links: tuple[np.ndarray, np.ndarray], alive: np.ndarray) -> csr_array:
    """B worlds' fixed topology ((B, n) alive), given by its undirected links (i < j), side by side
    without the dead robots' links."""
    i, j = links
    worlds, n = alive.shape
    world, link = np.nonzero(alive[:, i] & alive[:, j])
    return _symmetric(i[link] + world * n, j[link] + world * n, worlds * n)


def radio_graphs(disk: csr_array | None, position: np.ndarray, alive: np.ndarray,
                 networks: Sequence[NetworkModel], voronoi: bool = False) -> csr_array:
    """This period's 0/1 graphs of B worlds side by side ((B, n, 2) positions, (B, n) alive; world
    b's radio networks[b]): their disk graphs (`disk`, from `disk_graphs`; None for a fixed
    network: its links among the alive robots), joined by each world's Voronoi neighbours when
    `voronoi` (for a controller that hears them, `Controller.neighbourhood`), then the links that
    fail (`lose_links`); the dead have no edges. Treat it as read-only."""
    spec = networks[0].spec
    graph = fixed_graphs(networks[0].links, alive) if disk is None else disk
    if voronoi:
        cells = [voronoi_graph(p, a) for p, a in zip(position, alive, strict=True)]
        graph = joined(graph, block_diagonal(cells))
    return lose_links(graph, position.reshape(-1, 2), networks) if spec.lossy else graph


def lose_links(graph: csr_array, position: np.ndarray, networks: Sequence[NetworkModel]) -> csr_array:
    """The links of B worlds' block-diagonal radio `graph` (of n = size / B robots each, at the
    stacked `position`) that survive this period's losses (`sim2d.sim.radio`, in its order: line of
    sight, the loss model, the bandwidth), world b's by networks[b]: its generator, its links'
    burst states and its counts of the links in range and delivered. Geometry goes over every
    link at once; each world draws from its own generator, one number a link in row order, as its
    graph alone does (its burst states and bandwidth on its own links, numbered as alone)."""
    worlds = len(networks)
    size = graph.shape[0]
    n = size // worlds
    spec = networks[0].spec
    links = upper_links(graph.indptr, graph.indices).astype(np.int64)
    ends = link_ends(links, n, worlds)
    for net, lo, hi in zip(networks, ends[:-1], ends[1:], strict=True):
        net.in_range += int(hi - lo)
    i, j = links[:, 0], links[:, 1]
    length = np.hypot(*(position[i] - position[j]).T)
    if networks[0].sight is not None:
        keep = ~networks[0].sight.blocked(position[i], position[j])
        i, j, length, ends = i[keep], j[keep], length[keep], _kept_ends(keep, ends)
    keep = np.empty(len(i), dtype=bool)
    for b, (net, lo, hi) in enumerate(zip(networks, ends[:-1], ends[1:], strict=True)):
        if spec.loss == "iid":
            keep[lo:hi] = net.rng.random(hi - lo) >= spec.dropout
        elif spec.loss == "distance":
            keep[lo:hi] = net.rng.random(hi - lo) < delivery_probability(length[lo:hi], spec.half_distance,
                                                                        spec.fade)
        else:
            keep[lo:hi] = net.bursts.delivered(i[lo:hi] - b * n, j[lo:hi] - b * n, net.rng)
    i, j, length, ends = i[keep], j[keep], length[keep], _kept_ends(keep, ends)
    if spec.bandwidth is not None:
        keep = np.concatenate([
            bandwidth_kept(i[lo:hi] - b * n, j[lo:hi] - b * n, length[lo:hi], n, spec.bandwidth,
                           spec.bandwidth_order, net.rng)
            for b, (net, lo, hi) in enumerate(zip(networks, ends[:-1], ends[1:], strict=True))])
        i, j, ends = i[keep], j[keep], _kept_ends(keep, ends)
    for net, lo, hi in zip(networks, ends[:-1], ends[1:], strict=True):
        net.delivered += int(hi - lo)
    return _symmetric(i, j, size)


def _kept_ends(keep: np.ndarray, ends: np.ndarray) -> np.ndarray:
    """Where each world's links start and end among those `keep` keeps, from where they did before."""
    return np.concatenate([[0], np.cumsum(keep)])[ends]


class NetworkModel:
    """One world's radio: its `[network]`, fixed links, line of sight and generator, its links' burst
    states, and its counts of the links in range and those delivered (`radio_graphs`)."""

    def __init__(self, spec: Network, walls: Walls, n: int, rng: np.random.Generator) -> None:
        self.spec = spec
        self.links = None if spec.adjacency is None else np.nonzero(np.triu(np.asarray(spec.adjacency), 1))
        self.rng = rng
        self.sight = LineOfSight(walls) if spec.line_of_sight else None
        self.bursts = GilbertElliott(spec, n) if spec.loss == "gilbert_elliott" else None
        self.in_range = 0  # links offered, over the periods so far
        self.delivered = 0  # links the controllers got

    @property
    def delivery_rate(self) -> float:
        """The share of the links in range the controllers got, over the periods so far."""
        return self.delivered / self.in_range if self.in_range else float("nan")
