"""The disk graph: every pair compared for small teams (a batch at once), a compiled cell list for large
ones; both against cKDTree's pair search."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import sparse
from scipy.spatial import cKDTree

from sim2d.cell_list import upper_links
from sim2d.sim.lanes import blocks, link_ends
from sim2d.sim.network import DENSE_TEAM, NetworkModel, disk_graph, disk_graphs, lose_links
from sim2d.sim.radio import delivery_probability
from sim2d.sparse import csr
from sim2d.world.geometry import Walls
from sim2d.world.schema import Network


def tree_links(position: np.ndarray, alive: np.ndarray, radius: float) -> set[tuple[int, int]]:
    """Both directions of every link cKDTree's pair search finds among the alive robots."""
    idx = np.flatnonzero(alive)
    pairs = cKDTree(position[idx]).query_pairs(radius) if len(idx) > 1 else set()
    return {(int(idx[i]), int(idx[j])) for i, j in pairs} | {(int(idx[j]), int(idx[i])) for i, j in pairs}


NO_WALLS = Walls(np.empty((0, 2, 2)), (), ())


def links(graph) -> set[tuple[int, int]]:
    rows = np.repeat(np.arange(graph.shape[0]), np.diff(graph.indptr))
    return set(zip(rows.tolist(), graph.indices.tolist(), strict=True))


@pytest.mark.parametrize("seed", range(4))
def test_each_team_of_a_batch_gets_the_graph_a_tree_search_finds(seed):
    """Random teams, some robots dead, some on a grid where pairs sit exactly at the radius."""
    rng = np.random.default_rng(seed)
    for trial in range(200):
        n = int(rng.integers(2, DENSE_TEAM + 1))
        worlds = int(rng.integers(1, 5))
        position = rng.uniform(0.0, 4.0, (worlds, n, 2))
        if trial % 2:
            position = np.round(position * 2) / 2  # distances of exactly 1, 1.5, 2 m occur
        alive = rng.random((worlds, n)) > 0.1
        radius = float(rng.choice([0.7, 1.0, 1.5, 2.0]))
        batch = disk_graphs(position, alive, radius)
        assert batch.shape == (worlds * n, worlds * n)
        for b in range(worlds):
            graph = blocks(batch, n, [b])
            assert graph.shape == (n, n)
            assert links(graph) == tree_links(position[b], alive[b], radius)
            assert np.all(np.diff(graph.indices[graph.indptr[0]:graph.indptr[1]]) > 0)  # sorted rows
            assert np.all(graph.data == 1.0)
        upper = upper_links(batch.indptr, batch.indices)
        ends = link_ends(upper, n, worlds)
        assert upper.dtype == np.int32 and len(ends) == worlds + 1
        for b in range(worlds):  # world b's links, and only they, between its ends
            mine = upper[ends[b]:ends[b + 1]]
            assert np.all((mine >= b * n) & (mine < (b + 1) * n))
            assert len(mine) == len(links(blocks(batch, n, [b]))) // 2


@pytest.mark.parametrize("layout", ["uniform", "grid", "clusters", "far apart"])
def test_the_cell_list_finds_the_links_of_a_tree_search_in_canonical_csr(layout):
    """Large teams, some robots dead: the same links as cKDTree, every row's columns sorted, one entry
    per link (the CSR arrays a sort of the tree's pairs gives); robots on one spot, pairs exactly at
    the radius, and a team spread so wide that its cells are larger than the radius."""
    rng = np.random.default_rng(11)
    n, radius = 3000, 1.0
    position = {"uniform": lambda: rng.uniform(0.0, 40.0, (n, 2)),
                "grid": lambda: np.round(rng.uniform(0.0, 30.0, (n, 2)) * 2) / 2,
                "clusters": lambda: rng.normal(0.0, 0.5, (n, 2)) + rng.integers(0, 4, (n, 1)) * 9.0,
                "far apart": lambda: rng.uniform(0.0, 20.0, (n, 2)) + rng.integers(0, 2, (n, 1)) * 5e8}[layout]()
    position[:20] = position[20]  # robots on one spot
    for alive in (np.ones(n, bool), rng.random(n) > 0.3):
        graph = disk_graph(position, alive, radius)
        assert links(graph) == tree_links(position, alive, radius)
        rows = [graph.indices[a:b] for a, b in zip(graph.indptr[:-1], graph.indptr[1:], strict=True)]
        assert all(np.all(np.diff(r) > 0) for r in rows)
        assert graph.indptr.dtype == graph.indices.dtype == np.int64 and np.all(graph.data == 1.0)


def test_large_teams_and_degenerate_cases():
    rng = np.random.default_rng(7)
    position = rng.uniform(0.0, 20.0, (DENSE_TEAM + 10, 2))
    alive = rng.random(len(position)) > 0.2
    assert links(disk_graph(position, alive, 3.0)) == tree_links(position, alive, 3.0)
    teams = np.stack([position, position[::-1]]), np.stack([alive, np.ones(len(alive), bool)])
    batch = disk_graphs(*teams, 3.0)  # a batch of large teams, each by the cell list
    for b, (p, a) in enumerate(zip(*teams, strict=True)):
        assert links(blocks(batch, len(position), [b])) == tree_links(p, a, 3.0)
    assert disk_graph(position[:1], alive[:1], 3.0).nnz == 0
    assert disk_graph(position[:5], alive[:5], 0.0).nnz == 0
    assert disk_graph(position[:5], np.zeros(5, bool), 30.0).nnz == 0


@pytest.mark.parametrize("seed", range(3))
def test_the_voronoi_graph_links_exactly_the_robots_whose_cells_share_an_edge(seed):
    import shapely

    from sim2d.sim.network import voronoi_graph

    rng = np.random.default_rng(seed)
    position = rng.uniform(0, 10, (30, 2))
    alive = rng.random(30) > 0.2
    idx = np.flatnonzero(alive)
    far = shapely.box(-1e4, -1e4, 1e4, 1e4)  # the hull's cells share edges far out
    cells = shapely.get_parts(shapely.voronoi_polygons(shapely.multipoints(position[idx]), extend_to=far,
                                                       ordered=True))
    want = set()
    for a, b in zip(*np.triu_indices(len(idx), 1), strict=True):
        if shapely.intersection(cells[a].boundary, cells[b].boundary).length > 1e-9:
            want |= {(int(idx[a]), int(idx[b])), (int(idx[b]), int(idx[a]))}
    assert links(voronoi_graph(position, alive)) == want


def test_robots_on_one_line_link_to_the_next_along_it():
    from sim2d.sim.network import voronoi_graph

    position = np.array([[3.0, 3.0], [0.0, 0.0], [2.0, 2.0], [1.0, 1.0]])
    assert links(voronoi_graph(position, np.ones(4, bool))) == {(1, 3), (3, 1), (3, 2), (2, 3), (2, 0), (0, 2)}
    assert links(voronoi_graph(position[:2], np.ones(2, bool))) == {(0, 1), (1, 0)}


def test_a_position_of_no_number_is_an_error_naming_the_robot():
    position = np.random.default_rng(0).uniform(0.0, 20.0, (DENSE_TEAM + 5, 2))
    position[7, 1] = np.nan
    with pytest.raises(ValueError, match="robot 7's position"):
        disk_graph(position, np.ones(len(position), bool), 2.0)


def reference_losses(graph, position: np.ndarray, spec: Network, rng: np.random.Generator
                     ) -> set[tuple[int, int]]:
    """One world's links kept by the i.i.d. or the distance model, drawn as a world alone drew them
    before its losses were made for a whole batch at once: a number per link of scipy's upper
    triangle, in its order."""
    upper = sparse.triu(graph, 1).tocoo()
    length = np.hypot(*(position[upper.row] - position[upper.col]).T)
    draw = rng.random(upper.nnz)
    keep = (draw >= spec.dropout if spec.loss == "iid" else
            draw < delivery_probability(length, spec.half_distance, spec.fade))
    rows, cols = upper.row[keep], upper.col[keep]
    return {(int(i), int(j)) for i, j in zip(rows, cols, strict=True)} | {
        (int(j), int(i)) for i, j in zip(rows, cols, strict=True)}


LOSSES = [dict(dropout=0.1), dict(dropout=0.5), dict(dropout=0.9),
          dict(loss="distance", half_distance=1.0, fade=0.2),
          dict(loss="gilbert_elliott", good_to_bad=0.3, bad_to_good=0.4, loss_bad=0.8),
          dict(dropout=0.2, bandwidth=2, bandwidth_order="random"), dict(bandwidth=3)]


@pytest.mark.parametrize("seed", range(3))
def test_a_batch_loses_the_links_each_world_loses_alone(seed):
    """Every world of a batch keeps the links it keeps alone, from its own generator (and its own
    burst states, over periods), and counts them; teams with no link, or no robot alive, draw
    nothing."""
    rng = np.random.default_rng(seed)
    lost = 0
    for _ in range(12):
        worlds, n = int(rng.integers(1, 6)), int(rng.integers(2, 80))
        spec = Network(**LOSSES[int(rng.integers(len(LOSSES)))])
        seeds = rng.integers(0, 2**32, worlds)
        together = [NetworkModel(spec, NO_WALLS, n, np.random.default_rng(s)) for s in seeds]
        alone = [NetworkModel(spec, NO_WALLS, n, np.random.default_rng(s)) for s in seeds]
        simple = spec.bandwidth is None and spec.loss != "gilbert_elliott"
        for _ in range(3):  # periods: the burst states carry over
            position = rng.uniform(0.0, 5.0, (worlds, n, 2))
            alive = rng.random((worlds, n)) > 0.2
            alive[rng.integers(worlds)] = rng.random() < 0.5  # a world of all alive, or of none
            batch = disk_graphs(position, alive, 1.5)
            kept = lose_links(batch, position.reshape(-1, 2), together)
            for b, (net, own) in enumerate(zip(alone, together, strict=True)):
                mine, got = blocks(batch, n, [b]), links(blocks(kept, n, [b]))
                if simple:  # scipy's order, drawn here (the generator of `alone` stands in)
                    assert got == reference_losses(mine, position[b], spec, net.rng)
                    net.in_range += mine.nnz // 2
                    net.delivered += len(got) // 2
                else:
                    assert got == links(lose_links(mine, position[b], [net]))
                assert (own.in_range, own.delivered) == (net.in_range, net.delivered)
                assert own.rng.random() == net.rng.random()  # as many numbers drawn
            lost += batch.nnz - kept.nnz
        rows = [kept.indices[a:e] for a, e in zip(kept.indptr[:-1], kept.indptr[1:], strict=True)]
        assert all(np.all(np.diff(r) > 0) for r in rows) and np.all(kept.data == 1.0)
    assert lost > 0


@pytest.mark.parametrize("dtype", [np.int64, np.int32])
@pytest.mark.parametrize("shape", [(6, 6), (6, 7), (0, 1), (3, 0)])
def test_csr_makes_what_scipys_constructor_makes(dtype, shape):
    """`sim2d.sparse.csr` against scipy's constructor: the same attributes, of the same dtypes and
    values, the index arrays kept as given on the short way (a release of scipy that made its arrays
    otherwise fails here)."""
    rng = np.random.default_rng(3)
    rows, cols = shape
    dense = (rng.random(shape) < 0.4) * rng.random(shape) if rows * cols else np.zeros(shape)
    made = sparse.csr_array(dense)
    data, indices, indptr = made.data.astype(float), made.indices.astype(dtype), made.indptr.astype(dtype)
    ours = csr(data, indices, indptr, shape)
    theirs = sparse.csr_array((data, indices, indptr), shape=shape)
    assert type(ours) is type(theirs)
    assert vars(ours).keys() == vars(theirs).keys()
    for key, value in vars(theirs).items():
        if isinstance(value, np.ndarray):
            assert getattr(ours, key).dtype == value.dtype and np.array_equal(getattr(ours, key), value), key
        else:
            assert getattr(ours, key) == value and type(getattr(ours, key)) is type(value), key
    if dtype is np.int64:
        assert ours.indices is indices and ours.indptr is indptr and ours.data is data
    assert np.array_equal(ours.toarray(), dense)
    assert np.array_equal(ours @ np.arange(cols), theirs @ np.arange(cols))


def test_a_graph_s_entries_are_one_read_only_value_that_scipy_uses_as_an_array():
    """The disk graph's entries, small team and large: ones that cannot be written (no period's
    graph is changed in place), and every product, sum and dense form equal to the graph's with
    its ones written out."""
    rng = np.random.default_rng(3)
    for n in (12, 300):
        position = rng.uniform(0.0, 6.0, (n, 2))
        graph = disk_graph(position, np.ones(n, dtype=bool), 1.5)
        written = sparse.csr_array((np.ones(len(graph.indices)), graph.indices, graph.indptr),
                                   shape=graph.shape)
        assert len(graph.data) == len(graph.indices) and (graph.data == 1.0).all()
        with pytest.raises(ValueError, match="read-only"):
            graph.data[0] = 2.0
        x = rng.normal(size=(n, 2))
        assert np.array_equal(graph @ x, written @ x)
        assert np.array_equal(graph.sum(axis=1), written.sum(axis=1))
        assert np.array_equal(graph.toarray(), written.toarray())
        assert (abs(graph @ graph - written @ written)).max() == 0.0
