"""Blanket coverage: the measures against closed forms, the Lloyd law against a per-robot reference,
and the shipped world reaching a centroidal Voronoi configuration."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import shapely

from sim2d import load_world, simulate
from sim2d.controllers import Lloyd
from sim2d.density import Density, mass_centroid, moment
from sim2d.measure.blanket import (
    centroids,
    covered_fraction,
    largest_hole,
    limited_cost,
    locational_cost,
    second_moment,
    voronoi_cells,
)
from sim2d.sim.network import disk_graph
from sim2d.types import BlanketInfo, Messages, Perception, TaskInfo
from sim2d.world.loading import WorldError

SQUARE = shapely.box(0, 0, 2, 2)
REGION = [(0.0, 0.0), (6.0, 0.0), (6.0, 2.0), (2.0, 5.0), (0.0, 5.0)]
TASK = TaskInfo(kind="blanket", blanket=BlanketInfo(region=tuple(REGION), holes=(((1.0, 1.0), (2.0, 1.0), (1.5, 2.0)),)))


def test_second_moments_match_their_closed_forms():
    assert second_moment(SQUARE, np.array([1.0, 1.0])) == pytest.approx(2 * 2 * (4 + 4) / 12)
    assert second_moment(SQUARE, np.array([0.0, 0.0])) == pytest.approx(8 / 3 + 4 * 2)  # parallel axes
    ring = shapely.Polygon([(0, 0), (4, 0), (4, 4), (0, 4)], [[(1, 1), (1, 3), (3, 3), (3, 1)]])
    assert second_moment(ring, np.array([2.0, 2.0])) == pytest.approx(16 * 32 / 12 - 4 * 8 / 12)


def test_two_robots_split_a_square_and_their_discs_cover_what_they_should():
    pts = np.array([[0.5, 1.0], [1.5, 1.0]])
    assert [c.bounds for c in voronoi_cells(pts, SQUARE)] == [(0, 0, 1, 2), (1, 0, 2, 2)]
    assert centroids(pts, SQUARE) == pytest.approx(pts)
    assert locational_cost(pts, SQUARE) == pytest.approx(2 * (1 * 2 * (1 + 4) / 12))
    assert covered_fraction(pts, SQUARE, 0.5) == pytest.approx(2 * np.pi * 0.25 / 4, rel=1e-3)
    # the discs touch at (1, 1): the uncovered part falls apart into a top and a bottom half
    assert largest_hole(pts, SQUARE, 0.5) == pytest.approx((4 - 2 * np.pi * 0.25) / 2, rel=1e-3)
    assert largest_hole(pts, SQUARE, 3.0) == 0.0 and covered_fraction(pts, SQUARE, 3.0) == 1.0


def _perception(seed: int, channel: bool) -> Perception:
    rng = np.random.default_rng(seed)
    pos = rng.uniform([0.2, 0.2], [5.5, 4.5], (14, 2))
    pos = pos[shapely.contains_xy(shapely.Polygon(REGION), *pos.T)]
    n = len(pos)
    alive = np.ones(n, dtype=bool)
    messages = Messages(pos + rng.normal(0, 0.15, pos.shape)) if channel else None
    return Perception(k=0, t=0.0, T=1.0, position=pos, heading=np.zeros(n), speed=np.zeros(n), alive=alive,
                      neighbours=disk_graph(pos, alive, 2.0), task=TASK, messages=messages)


def _reference_centroid(p: Perception, i: int, cell_range: float | None, h: float = 0.01) -> np.ndarray:
    """Robot i's cell sampled on a grid: the points of the region nearer i than each neighbour,
    weighed by the task's density (one Gaussian bump, if the task has it)."""
    g = p.neighbours
    nb = p.sent_position[g.indices[g.indptr[i]:g.indptr[i + 1]]]
    x, y = np.meshgrid(np.arange(h / 2, 6, h), np.arange(h / 2, 5, h))
    q = np.column_stack([x.ravel(), y.ravel()])
    region = shapely.Polygon(REGION, TASK.blanket.holes)
    q = q[shapely.contains_xy(region, *q.T)]
    own = np.sum((q - p.position[i]) ** 2, axis=1)
    mine = np.all(own[:, None] <= np.sum((q[:, None] - nb[None]) ** 2, axis=2), axis=1)
    if cell_range is not None:
        mine &= own <= (cell_range / 2) ** 2
    weight = np.ones(len(q))
    for bump in p.task.blanket.density:
        weight += bump["weight"] * np.exp(-np.sum((q - bump["at"]) ** 2, axis=1) / (2 * bump["sigma"] ** 2))
    return (weight[mine] @ q[mine]) / weight[mine].sum()


@pytest.mark.parametrize("density", [False, True])
@pytest.mark.parametrize("channel", [False, True])
@pytest.mark.parametrize("cell_range", [None, 2.0])
@pytest.mark.parametrize("seed", range(2))
def test_lloyd_heads_for_the_centroid_of_the_cell_it_can_compute(seed, cell_range, channel, density):
    p = _perception(seed, channel)
    if density:
        bump = {"at": (4.0, 1.5), "sigma": 0.7, "weight": 6.0}
        p = replace(p, task=replace(TASK, blanket=replace(TASK.blanket, density=(bump,))))
    law = Lloyd(gain=0.5, cells="heard" if cell_range is None else "limited", cell_range=cell_range)
    command = law.step(p)
    for i in range(p.n):
        c = _reference_centroid(p, i, cell_range)
        step = command.speed[i] * p.T * np.array([np.cos(command.heading[i]), np.sin(command.heading[i])])
        assert p.position[i] + step / 0.5 == pytest.approx(c, abs=0.01), i


def test_at_a_centroidal_configuration_nobody_moves():
    pts = np.array([[0.5, 0.5], [1.5, 0.5], [0.5, 1.5], [1.5, 1.5]])
    alive = np.ones(4, dtype=bool)
    p = Perception(k=0, t=0.0, T=1.0, position=pts, heading=np.zeros(4), speed=np.zeros(4), alive=alive,
                   neighbours=disk_graph(pts, alive, 5.0),
                   task=TaskInfo(kind="blanket", blanket=BlanketInfo(region=((0, 0), (2, 0), (2, 2), (0, 2)))))
    assert Lloyd().step(p).speed == pytest.approx(np.zeros(4), abs=1e-12)


def test_the_task_s_voronoi_and_the_law_s_agree_when_everyone_hears_everyone():
    p = _perception(3, False)
    full = replace(p, neighbours=disk_graph(p.position, p.alive, 100.0))
    region = shapely.Polygon(REGION, TASK.blanket.holes)
    assert Lloyd().centroids(full) == pytest.approx(centroids(p.position, region), abs=1e-9)
    bump = {"at": (1.0, 4.0), "sigma": 0.5, "weight": 3.0}
    dense = replace(full, task=replace(TASK, blanket=replace(TASK.blanket, density=(bump,))))
    assert Lloyd().centroids(dense) == pytest.approx(centroids(p.position, region, Density.of([bump])), abs=1e-6)


def test_integrals_under_a_density_match_a_fine_grid_and_the_flat_ones_are_exact():
    square = shapely.box(0, 0, 8, 8)
    density = Density.of([{"at": (6.0, 6.0), "sigma": 0.8, "weight": 5.0},
                          {"at": (1.0, 2.0), "sigma": 1.5, "weight": 1.0}])
    h = 0.005
    x, y = np.meshgrid(np.arange(h / 2, 8, h), np.arange(h / 2, 8, h))
    phi = density(np.stack([x, y], axis=-1))
    mass, centre = mass_centroid(square, density)
    assert mass == pytest.approx(phi.sum() * h * h, rel=1e-6)
    assert centre == pytest.approx([(phi * x).sum() / phi.sum(), (phi * y).sum() / phi.sum()], abs=1e-5)
    gap = (x - 3.0) ** 2 + (y - 5.0) ** 2
    assert moment(square, np.array([3.0, 5.0]), density) == pytest.approx((phi * gap).sum() * h * h, rel=1e-6)
    ring = shapely.Polygon([(0, 0), (4, 0), (4, 4), (0, 4)], [[(1, 1), (1, 3), (3, 3), (3, 1)]])
    flat = Density.of([{"at": (0.0, 0.0), "sigma": 100.0, "weight": 1e-12}])  # quadrature, nearly 1
    assert moment(ring, np.array([2.0, 2.0]), flat) == pytest.approx(second_moment(ring, np.array([2.0, 2.0])))


def test_a_bump_in_the_density_draws_the_team_toward_it():
    bump = "task.density=[{at = [6.0, 6.0], sigma = 1.0, weight = 8.0}]"
    runs = [simulate(load_world("blanket_lloyd", extra)) for extra in ([], [bump])]
    near = [np.median(np.hypot(*(r.trajectory.position[-1] - 6.0).T)) for r in runs]
    assert near[1] < near[0] - 0.5  # measured: 4.30 m without, 3.18 m with
    assert runs[1].metrics["periods_to_form"] is not None


def test_the_shipped_world_reaches_a_centroidal_voronoi_configuration():
    result = simulate(load_world("blanket_lloyd"))
    m, traj = result.metrics, result.trajectory
    assert m["formation_error"] < 1e-3 and m["periods_to_form"] is not None
    square = shapely.box(0, 0, 8, 8)
    assert covered_fraction(traj.position[0], square, 1.5) < 0.5 < m["covered_fraction"]
    assert locational_cost(traj.position[0], square) > 3 * m["locational_cost"]


def _costs(cells: str, seed: int) -> tuple[np.ndarray, np.ndarray, dict]:
    """H and H_{r/2} (r = R_c = 4 m) per period of 30 periods of blanket_lloyd with R_c = 4 m, and
    the run's metrics."""
    world = load_world("blanket_lloyd", [f"controller.cells={cells}", f"run.seed={seed}",
                                         "robots.comm_range=4", "run.duration=30"])
    result = simulate(world)
    square = shapely.box(0, 0, 8, 8)
    positions = result.trajectory.position
    return (np.array([locational_cost(p, square) for p in positions]),
            np.array([limited_cost(p, square, 4.0) for p in positions]), result.metrics)


@pytest.mark.parametrize("seed", [2, 6])
def test_each_kind_of_cell_decreases_its_own_cost(seed):
    # measured over 100 seeds in docs/blanket.md; seeds 2 and 6 are two where the heard cells raise H
    heard, _, _ = _costs("heard", seed)
    assert np.diff(heard).max() > 1.0  # by 1.24 and 1.36 m^4 in one period
    voronoi, _, m = _costs("voronoi", seed)
    assert np.diff(voronoi).max() < 1e-9
    assert m["links_beyond_range"] > 0  # Voronoi neighbours beyond R_c = 4 m were heard
    _, limited, m = _costs("limited", seed)
    assert np.diff(limited).max() < 1e-9
    assert "links_beyond_range" not in m


def test_the_limited_cost_is_h_where_every_cell_fits_in_its_disc_and_counts_the_rest_flat():
    pts = np.array([[0.5, 1.0], [1.5, 1.0]])
    assert limited_cost(pts, SQUARE, 10.0) == pytest.approx(locational_cost(pts, SQUARE))
    tiny = 1e-3  # discs of 0.5 mm: all the mass outside, at (r/2)^2 each
    assert limited_cost(pts, SQUARE, tiny) == pytest.approx((tiny / 2) ** 2 * SQUARE.area, rel=1e-3)


def test_the_shipped_lloyd_world_hears_every_voronoi_neighbour_by_radio():
    assert simulate(load_world("blanket_lloyd", ["run.duration=40"])).metrics["links_beyond_range"] == 0


def test_a_limited_cell_wider_than_the_radio_is_refused():
    world = load_world("blanket_lloyd", ["controller.cells=limited", "controller.cell_range=5",
                                         "robots.comm_range=4", "run.duration=2"])
    result = simulate(world)
    assert result.status == "error" and "cell_range 5" in result.error and "exceeds R_c = 4" in result.error
    with pytest.raises(WorldError, match="cell_range is the r of cells"):
        load_world("blanket_lloyd", ["controller.cell_range=2"])


def test_a_hole_outside_the_region_is_refused_by_name():
    with pytest.raises(WorldError, match=r"task\.holes\[0\]: a hole must lie inside the region"):
        load_world("blanket_lloyd", ["task.holes=[[[9, 9], [10, 9], [10, 10]]]"])


def test_robots_on_one_spot_share_their_cell():
    pts = np.array([[0.5, 1.0], [1.5, 1.0], [0.5, 1.0]])
    assert centroids(pts, SQUARE) == pytest.approx(pts)
    assert locational_cost(pts, SQUARE) == pytest.approx(locational_cost(pts[:2], SQUARE))


# the 13 spots of a team gathered on one lattice (blanket_lattice_square as written, seed 1, period
# 154): nearly cocircular, GEOS's Voronoi diagram of these exact points has broken cells
GATHERED = np.array([
    [1.0299286583972311, 1.707352015073225], [4.540211479587436, 5.538528663996757],
    [3.891035503776838, 2.609608973662049], [5.061129777506909, 3.8866678566365565],
    [1.1581863362883582, 6.288132512768131], [1.679104634207829, 4.636271705407933],
    [-0.661083913252309, 2.0821539394589137], [2.2000229321272986, 2.984410898047736],
    [6.752142349156447, 3.51186593225087], [5.582048075426377, 2.2348070492763616],
    [5.710305753317508, 6.815587546971264], [-0.5328262353611817, 6.662934437153818],
    [2.72094123004677, 1.3325500906875383]])


def test_the_cells_of_a_team_on_a_lattice_partition_the_region():
    region = shapely.box(0, 0, 6, 6)
    cells = voronoi_cells(GATHERED, region)
    assert sum(c.area for c in cells) == pytest.approx(36.0, abs=1e-9)
    assert all(c.is_valid for c in cells)
    assert np.isfinite(locational_cost(GATHERED, region))
