"""Consensus diagnostics on hand-built sequences of W (docs/algorithms.md, "Diagnostics")."""

from __future__ import annotations

import numpy as np
import pytest

from sim2d.measure.diagnostics import ProductDiagnostics, diagnostics_metrics, kappa, nu, slem
from sim2d.sim.network import disk_graph
from tests.graphs import path


def run(ws: list[np.ndarray]) -> ProductDiagnostics:
    d = ProductDiagnostics(len(ws[0]), len(ws))
    for w in ws:
        d.add(w)
    return d


def connected_geometric(n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    while True:
        a = disk_graph(rng.uniform(0, 3, (n, 2)), np.ones(n, dtype=bool), 1.4).toarray()
        reach = np.linalg.matrix_power(a + np.eye(n), n)
        if (reach > 0).all():
            return a


def test_connected_graph_with_a_positive_diagonal_reaches_rank_one():
    a = connected_geometric(12, 0)
    w = a / a.sum(axis=1, keepdims=True)  # zero diagonal ...
    w[0] = 0.5 * w[0]
    w[0, 0] = 0.5  # ... but robot 0 keeps some of its own value
    d = run([w] * 400)
    m = diagnostics_metrics(d.rank, d.kappa, d.nu, w)
    assert m["product_rank_final"] == 1
    assert m["product_kappa_final"] < 1e-6
    assert m["first_rank_one"] is not None and m["first_kappa_below_1e-6"] is not None
    assert m["slem_mean_weights"] < 1
    assert (np.diff(d.kappa) <= 1e-12).all()  # kappa(AB) <= kappa(A) kappa(B) <= kappa(B)
    assert (d.kappa <= d.nu + 1e-12).all()


def test_two_robots_that_listen_only_to_themselves():
    d = run([np.eye(2)] * 50)
    assert (d.kappa == 1.0).all() and (d.rank == 2).all()
    assert diagnostics_metrics(d.rank, d.kappa, d.nu, np.eye(2))["first_rank_one"] is None


def test_swapping_pair_never_reaches_consensus():
    d = run([np.array([[0.0, 1.0], [1.0, 0.0]])] * 51)
    assert (d.kappa == 1.0).all() and (d.rank == 2).all()
    assert slem(np.array([[0.0, 1.0], [1.0, 0.0]])) == pytest.approx(1.0)


def test_bipartite_path_without_self_weight_keeps_rank_two():
    a = path(6).astype(float)
    w = a / a.sum(axis=1, keepdims=True)
    d = run([w] * 300)
    assert d.rank[-1] == 2 and d.kappa[-1] == pytest.approx(1.0)


def test_nu_of_a_converged_product_is_one_minus_the_largest_weight():
    a = connected_geometric(12, 1)
    w = (a + np.eye(12)) / (a + np.eye(12)).sum(axis=1, keepdims=True)
    d = run([w] * 400)
    p = d.product
    pi = p[0]
    assert kappa(p) < 1e-9
    assert nu(p) == pytest.approx(1 - pi.max(), abs=1e-9)
    assert nu(p) > 0.5  # not 0: figures must not suggest otherwise
