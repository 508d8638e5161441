"""[network] loss models, line of sight and bandwidth: each measured against its stated function."""

from __future__ import annotations

import numpy as np
import pytest
import shapely

from sim2d.sim.network import NetworkModel, disk_graph, radio_graphs
from sim2d.sim.radio import delivery_probability, gilbert_elliott_rate
from sim2d.sim.simulation import Batch, simulate
from sim2d.world.geometry import WALL_RADIUS, Walls, world_walls
from sim2d.world.loading import WorldError, load_world
from sim2d.world.schema import Network

NO_WALLS = Walls(np.empty((0, 2, 2)), (), ())


def _model(n: int, walls: Walls = NO_WALLS, seed: int = 0, **keys) -> NetworkModel:
    return NetworkModel(Network(**keys), walls, n, np.random.default_rng(seed))


def _graph(model: NetworkModel, disk, alive: np.ndarray, position: np.ndarray):
    """One world's graph of a period by its radio `model`."""
    return radio_graphs(disk, position[None], alive[None], [model])


def _pairs(graph) -> set[tuple[int, int]]:
    coo = graph.tocoo()
    return {(int(i), int(j)) for i, j in zip(coo.row, coo.col, strict=True) if i < j}


def _periods(model: NetworkModel, position: np.ndarray, periods: int) -> np.ndarray:
    """(periods, links) whether each link of the complete graph on `position` was delivered."""
    n = len(position)
    alive = np.ones(n, dtype=bool)
    disk = disk_graph(position, alive, 1e3)
    links = sorted(_pairs(disk))
    out = np.zeros((periods, len(links)), dtype=bool)
    for k in range(periods):
        got = _pairs(_graph(model, disk, alive, position))
        out[k] = [pair in got for pair in links]
    return out


def test_iid_dropout_delivers_one_minus_dropout_of_the_link_periods():
    position = np.random.default_rng(1).uniform(0, 10, (20, 2))
    got = _periods(_model(20, dropout=0.3), position, 600)  # 190 links: 114,000 link-periods
    assert got.size > 1e5
    assert abs(got.mean() - 0.7) < 0.01 * 0.7  # within 1 %


def test_distance_loss_delivers_its_logistic_of_the_link_length():
    position = np.random.default_rng(2).uniform(0, 6, (20, 2))
    model = _model(20, loss="distance", half_distance=3.0, fade=0.5)
    got = _periods(model, position, 600)
    links = sorted(_pairs(disk_graph(position, np.ones(20, dtype=bool), 1e3)))
    length = np.array([np.hypot(*(position[i] - position[j])) for i, j in links])
    stated = 1.0 / (1.0 + np.exp((length - 3.0) / 0.5))
    assert delivery_probability(length, 3.0, 0.5) == pytest.approx(stated, rel=1e-15)
    assert abs(got.mean() - stated.mean()) < 0.01 * stated.mean()  # within 1 %
    for edges in (np.array([0.0, 2.0, 3.0, 4.0, 9.0]),):  # the function, bin by bin
        which = np.digitize(length, edges) - 1
        for b in range(len(edges) - 1):
            mine = which == b
            assert got[:, mine].size > 1e4
            assert abs(got[:, mine].mean() - stated[mine].mean()) < 0.01, b  # within 0.01 in each band
    assert model.delivery_rate == pytest.approx(got.mean(), rel=1e-12)


def test_a_gilbert_elliott_link_delivers_its_stationary_rate_in_bursts():
    position = np.random.default_rng(3).uniform(0, 10, (20, 2))
    keys = dict(loss="gilbert_elliott", good_to_bad=0.1, bad_to_good=0.25, loss_good=0.05, loss_bad=0.9)
    got = _periods(_model(20, **keys), position, 1000)
    rate = gilbert_elliott_rate(0.1, 0.25, 0.05, 0.9)
    assert rate == pytest.approx((0.25 / 0.35) * 0.95 + (0.1 / 0.35) * 0.1)
    assert abs(got.mean() - rate) < 0.01 * rate  # within 1 %
    # bursts: a loss follows a loss more often than the mean loss rate says (i.i.d. would give equality)
    lost = ~got
    after_loss = (lost[1:] & lost[:-1]).sum() / lost[:-1].sum()
    assert after_loss > (1 - rate) + 0.2
    # with loss only in the bad state, a run of losses is a bad spell: 1 / bad_to_good periods long
    keys.update(loss_good=0.0, loss_bad=1.0)
    lost = ~_periods(_model(20, seed=4, **keys), position, 1000)
    starts = (lost[1:] & ~lost[:-1]).sum()
    assert abs(lost[1:].sum() / starts - 1 / 0.25) < 0.1


def test_a_link_that_comes_back_into_range_starts_from_the_stationary_state():
    model = _model(2, loss="gilbert_elliott", good_to_bad=0.5, bad_to_good=0.01, loss_good=0.0, loss_bad=1.0)
    alive = np.ones(2, dtype=bool)
    near, far = np.array([[0.0, 0.0], [1.0, 0.0]]), np.array([[0.0, 0.0], [200.0, 0.0]])
    delivered = 0
    for _ in range(4000):  # in range one period, out the next: every period is a fresh draw
        delivered += _graph(model, disk_graph(near, alive, 100.0), alive, near).nnz // 2
        _graph(model, disk_graph(far, alive, 100.0), alive, far)
    assert abs(delivered / 4000 - gilbert_elliott_rate(0.5, 0.01, 0.0, 1.0)) < 0.01


def test_line_of_sight_blocks_exactly_the_links_whose_segment_meets_a_solid_polygon_or_wall():
    world = load_world("corridor_obstacles")
    walls = world_walls(world)
    assert walls.polygons and len(walls.segments)
    rng = np.random.default_rng(5)
    (x0, y0), (x1, y1) = np.min(walls.segments.reshape(-1, 2), 0), np.max(walls.segments.reshape(-1, 2), 0)
    position = np.column_stack([rng.uniform(x0, x1, 60), rng.uniform(y0 - 1, y1 + 1, 60)])
    alive = np.ones(60, dtype=bool)
    disk = disk_graph(position, alive, 4.0)
    got = _pairs(_graph(_model(60, walls, line_of_sight=True), disk, alive, position))
    solid = [shapely.Polygon(p) for p in walls.polygons]
    lines = [shapely.LineString(s) for s in walls.segments]
    blocked = 0
    for i, j in _pairs(disk):
        link = shapely.LineString([position[i], position[j]])
        hidden = (any(link.intersects(p) for p in solid)
                  or any(link.distance(w) <= WALL_RADIUS for w in lines))
        blocked += hidden
        assert ((i, j) in got) == (not hidden), (i, j)
    assert 0 < blocked < len(_pairs(disk))


def test_a_run_with_line_of_sight_records_no_link_through_an_obstacle():
    world = load_world("corridor_obstacles", ["network.line_of_sight=true"])
    result = simulate(world)
    polygons = [shapely.Polygon(p) for p in world_walls(world).polygons]
    t = result.trajectory
    links = 0
    for k in range(len(t.t)):
        for i, j in t.links[t.link_offsets[k]:t.link_offsets[k + 1]]:
            segment = shapely.LineString([t.position[k, i], t.position[k, j]])
            assert not any(segment.intersects(p) for p in polygons), (k, i, j)
            links += 1
    assert links > 0
    assert result.metrics["delivery_rate"] < 1.0


@pytest.mark.parametrize("order", ["nearest", "random"])
def test_a_bandwidth_keeps_at_most_k_links_a_robot_taken_in_its_order(order):
    position = np.random.default_rng(6).uniform(0, 5, (30, 2))
    alive = np.ones(30, dtype=bool)
    disk = disk_graph(position, alive, 2.5)
    graph = _graph(_model(30, bandwidth=3, bandwidth_order=order), disk, alive, position)
    degree = np.diff(graph.indptr)
    assert degree.max() == 3
    kept = _pairs(graph)
    assert kept <= _pairs(disk)
    length = {pair: np.hypot(*(position[pair[0]] - position[pair[1]])) for pair in _pairs(disk)}
    for i, j in _pairs(disk) - kept:  # a dropped link: one of its robots was full
        full = [r for r in (i, j) if degree[r] == 3]
        assert full, (i, j)
        if order == "nearest":  # ... with links no longer than it
            assert any(all(length[p] <= length[(i, j)] for p in kept if r in p) for r in full), (i, j)
    again = _graph(_model(30, bandwidth=3, bandwidth_order=order), disk, alive, position)
    assert _pairs(again) == kept


@pytest.mark.parametrize(("name", "keys"), [
    ("consensus_random_66", ["network.loss=gilbert_elliott", "network.good_to_bad=0.2",
                             "network.bad_to_good=0.3", "network.bandwidth=5", "network.bandwidth_order=random"]),
    ("corridor_obstacles", ["network.loss=distance", "network.half_distance=1.0", "network.fade=0.2",
                            "network.line_of_sight=true"]),
    ("consensus_two_cliques", ["network.dropout=0.2", "event=[{at = 3.0, fail = [2]}]"]),
    ("blanket_lloyd", ["network.loss=distance", "network.half_distance=1.0", "network.fade=0.3"])])
def test_each_world_of_a_batch_has_its_own_channel_equal_to_its_single_run(name, keys):
    world = load_world(name, ["run.duration=10", *keys])
    batch = Batch(world, seeds=[3, 4]).run()
    for seed, result in zip([3, 4], batch, strict=True):
        single = simulate(world.with_seed(seed))
        assert np.array_equal(result.trajectory.links, single.trajectory.links)
        assert np.array_equal(result.trajectory.heading, single.trajectory.heading)
        assert result.metrics["delivery_rate"] == single.metrics["delivery_rate"]
    assert not np.array_equal(batch[0].trajectory.links, batch[1].trajectory.links)


@pytest.mark.parametrize(("keys", "message"), [
    (["network.loss=distance"], r"network: loss = 'distance' needs half_distance"),
    (["network.loss=distance", "network.half_distance=1.0"], r"needs fade"),
    (["network.half_distance=1.0"], r"half_distance is only for loss = 'distance'"),
    (["network.loss=gilbert_elliott", "network.good_to_bad=0.1"], r"needs bad_to_good"),
    (["network.loss=distance", "network.half_distance=1.0", "network.fade=0.1", "network.dropout=0.1"],
     r"dropout is only for loss = 'iid'"),
    (["network.bandwidth_order=random"], r"bandwidth_order needs a bandwidth"),
    (["network.bandwidth=0"], r"network\.bandwidth: .*greater than or equal to 1"),
    (["network.loss=bursty"], r"network\.loss: .*'iid', 'distance' or 'gilbert_elliott'"),
])
def test_a_network_without_its_models_keys_is_an_error_naming_them(keys, message):
    with pytest.raises(WorldError, match=message):
        load_world("consensus_random_66", keys)
