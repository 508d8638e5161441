"""Weighting schemes: stochastic, local, and the exact values of docs/algorithms.md, "Weighting schemes"."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.sparse import csr_array

from sim2d import controllers
from sim2d.controllers.weights import VirtualMember, lazy, members, mix, square
from sim2d.measure.diagnostics import slem
from sim2d.sim.network import disk_graph
from tests.graphs import COMPLETE_12, TWO_CLIQUES, path


def dense(name: str, adjacency: np.ndarray, **params) -> np.ndarray:
    scheme = controllers.SCHEMES.get(name)(**params)
    full = scheme.weights(csr_array(adjacency))
    assert full.shape == (len(adjacency), len(adjacency) + 1)
    assert full[:, [len(adjacency)]].nnz == 0  # consensus: the virtual column stays empty
    return square(full).toarray()


def boundary_at_x0(pos: np.ndarray, present: np.ndarray) -> VirtualMember:
    """The line x = 0 as every detecting robot sees it."""
    n = len(pos)
    point = np.column_stack([np.zeros(n), pos[:, 1]])
    return VirtualMember(present, point, np.tile([1.0, 0.0], (n, 1)), pos, pos)


@pytest.mark.parametrize("name", controllers.SCHEMES.names())
@pytest.mark.parametrize("laziness", [0.0, 0.3])
@pytest.mark.parametrize("seed", range(5))
def test_rows_sum_to_one_nonnegative_and_zero_outside_the_graph(name, laziness, seed):
    rng = np.random.default_rng(seed)
    pos = rng.uniform(0, 4, (30, 2))
    alive = rng.random(30) > 0.1
    a = disk_graph(pos, alive, 1.4)
    scheme = controllers.SCHEMES.get(name)(laziness=laziness)
    present = alive & (pos[:, 0] < 1.4)
    virtual = boundary_at_x0(pos, present)
    matrices = [scheme.weights(a, virtual), scheme.track_weights(a, virtual)]
    if not scheme.needs_boundary:
        matrices.append(scheme.weights(a))
    allowed = np.hstack([a.toarray() + np.eye(30), present[:, None]]) > 0
    for full in matrices:
        w = full.toarray()
        assert w.shape == (30, 31)
        assert np.allclose(w.sum(axis=1), 1.0, atol=1e-12)
        assert (w >= -1e-15).all()
        assert (w[~allowed] == 0).all()
    if not scheme.needs_boundary:
        lonely = np.diff(a.indptr) == 0
        assert (np.diag(matrices[-1].toarray())[lonely] == 1.0).all()


def test_boundary_ranks_reproduce_the_reports_example():
    # robot 0 with one neighbour farther from B: heading 3/6, 2/6, 1/6, along-track the reverse
    a = csr_array(np.array([[0.0, 1.0], [1.0, 0.0]]))
    pos = np.array([[1.0, 0.0], [2.0, 0.0]])
    scheme = controllers.SCHEMES.get("boundary")()
    virtual = boundary_at_x0(pos, np.array([True, False]))
    assert np.allclose(scheme.weights(a, virtual).toarray()[0], [2 / 6, 1 / 6, 3 / 6])
    assert np.allclose(scheme.track_weights(a, virtual).toarray()[0], [2 / 6, 3 / 6, 1 / 6])
    assert np.allclose(scheme.weights(a, virtual).toarray()[1], [0.5, 0.5, 0.0])  # no B: uniform
    with pytest.raises(ValueError, match="need a boundary"):
        scheme.weights(a)


def test_cosine_on_the_complete_graph_has_zero_self_weight():
    w = dense("cosine", COMPLETE_12)
    assert np.allclose(w, COMPLETE_12 / 11)
    assert (np.diag(w) == 0).all()
    assert np.allclose(dense("uniform", COMPLETE_12), 1 / 12)


def test_two_clique_slems():
    assert slem(dense("cosine", TWO_CLIQUES)) == pytest.approx(0.860427, abs=1e-6)
    assert slem(dense("uniform", TWO_CLIQUES)) == pytest.approx(0.957646, abs=1e-6)


def test_cosine_on_a_bipartite_graph_has_eigenvalue_minus_one_and_laziness_removes_it():
    w = dense("cosine", path(4))
    assert np.isclose(np.linalg.eigvals(w).real.min(), -1.0)
    assert slem(w) == pytest.approx(1.0)
    lazy = dense("cosine", path(4), laziness=0.1)
    assert np.allclose(lazy, 0.9 * w + 0.1 * np.eye(4))
    assert slem(lazy) < 0.9


def test_laziness_must_be_below_one():
    with pytest.raises(ValueError, match="laziness must be in"):
        controllers.SCHEMES.get("uniform")(laziness=1.0)


@pytest.mark.parametrize("name", ["uniform", "boundary", "cosine"])
@pytest.mark.parametrize("laziness", [0.0, 0.3])
def test_rows_over_their_sums_and_the_virtual_weights_are_the_sparse_products_bit_for_bit(name, laziness):
    """The compiled row division (`row_normalised`) and `virtual_weight` against the numpy and
    scipy forms they replaced: values / repeated row sums, and W e_n."""
    from sim2d.controllers.weights import members, row_normalised, virtual_weight

    rng = np.random.default_rng(4)
    for n in (1, 7, 40):
        pos = rng.uniform(0.0, 3.0, (n, 2))
        present = rng.random(n) < 0.6
        adjacency = disk_graph(pos, np.ones(n, dtype=bool), 1.2)
        w = controllers.SCHEMES.get(name)(laziness=laziness).weights(adjacency, boundary_at_x0(pos, present))
        unit = np.zeros(n + 1)
        unit[n] = 1.0
        assert np.array_equal(virtual_weight(w), w @ unit)
        indptr, indices = members(adjacency, boundary_at_x0(pos, present))
        values = rng.uniform(0.1, 2.0, len(indices))
        row_sum = np.add.reduceat(values, indptr[:-1])
        assert np.array_equal(row_normalised(indptr, indices, values).data,
                              values / np.repeat(row_sum, np.diff(indptr)))
        if name == "uniform" and laziness == 0.0:  # its weights: the rows of ones over their sums
            ones = np.ones(len(indices))
            assert np.array_equal(w.data, ones / np.repeat(np.add.reduceat(ones, indptr[:-1]), np.diff(indptr)))


def test_cosine_weights_of_a_team_without_links_keep_each_robot_on_itself():
    """A period in which no robot hears another (scipy's entries at no links are no array: the run
    failed with a TypeError here)."""
    alone = disk_graph(np.array([[0.0, 0.0], [5.0, 5.0], [9.0, 0.0]]), np.ones(3, dtype=bool), 1.2)
    np.testing.assert_array_equal(dense("cosine", alone.toarray()), np.eye(3))
    pos = np.array([[1.0, 0.0]])
    w = controllers.SCHEMES.get("cosine")().weights(disk_graph(pos, np.ones(1, dtype=bool), 1.2),
                                                    boundary_at_x0(pos, np.array([False])))
    np.testing.assert_array_equal(w.toarray(), [[1.0, 0.0]])


def test_each_robots_members_are_itself_its_neighbours_then_the_virtual_member():
    rng = np.random.default_rng(5)
    for _ in range(50):
        n = int(rng.integers(1, 40))
        graph = disk_graph(rng.uniform(0.0, 4.0, (n, 2)), rng.random(n) > 0.2, 1.2)
        present = rng.random(n) > 0.5
        virtual = VirtualMember(present, np.zeros((n, 2)), np.zeros((n, 2)), np.zeros((n, 2)), np.zeros((n, 2)))
        for v in (None, virtual):
            indptr, indices = members(graph, v)
            rows = [[i, *graph.indices[graph.indptr[i]:graph.indptr[i + 1]].tolist(),
                     *([n] if v is not None and present[i] else [])] for i in range(n)]
            assert indptr.tolist() == np.cumsum([0] + [len(r) for r in rows]).tolist()
            assert indices.tolist() == [j for r in rows for j in r]
            assert indptr.dtype == indices.dtype == np.int64


@pytest.mark.parametrize("laziness", [0.0, 0.3])
def test_mixing_equals_scipys_product_bit_for_bit(laziness):
    """`mix` against the sparse product it stands for, W @ [sent, 0] + diag(W) (own - sent): rows with
    a virtual member, robots alone, messages equal to or apart from the robots' own values, of
    numbers and of points."""
    rng = np.random.default_rng(9)
    for _ in range(300):
        n = int(rng.integers(1, 50))
        graph = disk_graph(rng.uniform(0.0, 4.0, (n, 2)), rng.random(n) > 0.1, 1.3)
        present = rng.random(n) > 0.5
        indptr, indices = members(graph, VirtualMember(present, *np.zeros((4, n, 2))))
        data = rng.uniform(0.01, 1.0, len(indices))
        w = lazy(csr_array((data, indices, indptr), shape=(n, n + 1)), laziness)
        own = rng.normal(0.0, 3.0, n)
        for sent in (own, own + rng.normal(0.0, 0.1, n)):
            want = w @ np.append(sent, 0.0)
            if sent is not own:
                want = want + w.diagonal() * (own - sent)
            assert mix(w, own, sent).tobytes() == want.tobytes()
        points = rng.normal(0.0, 3.0, (n, 2))
        for sent in (points, points + rng.normal(0.0, 0.1, (n, 2))):
            want = w @ np.vstack([sent, np.zeros((1, 2))])
            if sent is not points:
                want = want + w.diagonal()[:, None] * (points - sent)
            got = mix(w, points, sent)
            assert got.shape == (n, 2) and got.tobytes() == np.ascontiguousarray(want).tobytes()
    with pytest.raises(ValueError, match=r"\(n,\) or \(n, 2\), got \(3, 3\)"):
        mix(w[:3], np.zeros((3, 3)), np.zeros((3, 3)))
