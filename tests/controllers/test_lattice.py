"""Triangular lattices and the two-stage lattice law: geometry against brute force, the law's step
against a per-robot reference, its locality over several periods, and the shipped worlds' coverage."""

from __future__ import annotations

import numpy as np
import pytest
import shapely

from sim2d import lattice, load_world, simulate
from sim2d.controllers import TriangularLattice
from sim2d.measure.blanket import covered_fraction, fit_lattice, lattice_error, six_connected
from sim2d.sim.network import disk_graph
from sim2d.types import BlanketInfo, Perception, TaskInfo

A = np.sqrt(3.0)
SQUARE = [(0.0, 0.0), (6.0, 0.0), (6.0, 6.0), (0.0, 6.0)]
TASK = TaskInfo(kind="blanket", blanket=BlanketInfo(region=tuple(SQUARE)), sensing_range=1.0)
INDICES = np.array([[m, k] for m in range(-15, 16) for k in range(-15, 16)])


def test_the_nearest_vertex_is_the_nearest_of_all_vertices():
    rng = np.random.default_rng(0)
    points = rng.uniform(-6, 6, (300, 2))
    origin, angle = rng.uniform(-1, 1, (300, 2)), rng.uniform(-3, 3, 300)
    got = lattice.nearest(points, origin, angle, 1.3)
    for i in range(300):
        where = lattice.position(INDICES, origin[i], angle[i], 1.3)
        assert tuple(got[i]) == tuple(INDICES[np.argmin(np.hypot(*(where - points[i]).T))])
    assert lattice.coordinates(lattice.position(got, origin, angle, 1.3), origin, angle, 1.3) == \
        pytest.approx(got, abs=1e-12)


def test_the_covering_set_holds_every_vertex_within_r_s_of_the_region_and_covers_it():
    region = shapely.Polygon(SQUARE, [[(2, 2), (4, 2), (4, 4), (2, 4)]])
    origin, angle = np.array([0.3, -0.4]), 0.7
    cover = {tuple(v) for v in lattice.covering_set(region, origin, angle, A, 1.0)}
    distance = shapely.distance(shapely.points(lattice.position(INDICES, origin, angle, A)), region)
    assert cover == {tuple(v) for v in INDICES[distance <= 1.0]}
    discs = lattice.position(np.array(sorted(cover)), origin, angle, A)
    assert covered_fraction(discs, region, 1.0) > 1 - 1e-6  # only the discs' polygon edges miss
    assert covered_fraction(discs, region, 0.95) < 0.99  # edge sqrt(3) R_s: no disc to spare


def test_a_lattice_is_recovered_from_its_vertices():
    rng = np.random.default_rng(1)
    origin, angle = np.array([0.2, 0.9]), 0.4
    patch = INDICES[np.abs(INDICES).max(axis=1) <= 4]
    points = lattice.position(patch[rng.choice(len(patch), 50, replace=False)], origin, angle, A)
    assert fit_lattice(points, A)[1] == pytest.approx(angle)
    assert lattice_error(points, A).max() < 1e-9
    noisy = points + rng.normal(0, 0.02, points.shape)
    assert lattice_error(noisy, A).max() == pytest.approx(np.hypot(*(noisy - points).T).max(), abs=0.01)


def test_six_connectivity_counts_interior_robots_with_all_six_neighbours():
    region = shapely.Polygon(SQUARE)
    origin, angle = np.array([1.0, 1.0]), 0.2
    full = lattice.position(lattice.covering_set(region, origin, angle, A, 1.0), origin, angle, A)
    assert six_connected(full, region, 1.0, 2.0) == 1.0
    assert six_connected(full, region, 1.0, 1.5) == 0.0  # R_c below the edge: nobody hears a neighbour
    inner = np.flatnonzero(shapely.contains_xy(shapely.box(2.5, 2.5, 3.5, 3.5), *full.T))[0]
    assert six_connected(np.delete(full, inner, axis=0), region, 1.0, 2.0) < 1.0


def _team(seed: int, n: int = 24) -> Perception:
    rng = np.random.default_rng(seed)
    pos = rng.uniform(0.3, 5.7, (n, 2))
    alive = np.ones(n, dtype=bool)
    return Perception(k=0, t=0.0, T=1.0, position=pos, heading=rng.uniform(0, 2 * np.pi, n),
                      speed=np.zeros(n), alive=alive, neighbours=disk_graph(pos, alive, 2.0), task=TASK)


def _reference_stage_a(c: TriangularLattice, p: Perception, i: int, mean: str):
    """Robot i's nearest covering vertex and its averaged lattice variables, one robot at a time."""
    region = shapely.Polygon(SQUARE)
    where = [lattice.position(v, c.origin[i], c.angle[i], A) for v in INDICES
             if shapely.distance(shapely.Point(lattice.position(v, c.origin[i], c.angle[i], A)), region) <= 1.0]
    target = min(where, key=lambda w: np.hypot(*(w - p.position[i])))
    heard = [i, *p.neighbours.indices[p.neighbours.indptr[i]:p.neighbours.indptr[i + 1]]]
    origin = sum(c.origin[j] for j in heard) / len(heard)
    if mean == "linear":
        return target, sum(c.angle[j] for j in heard) / len(heard), origin
    turn = sum(np.exp(6j * c.angle[j]) for j in heard)
    return target, np.angle(turn) / 6 % (np.pi / 3), origin


@pytest.mark.parametrize("mean", ["linear", "circular"])
@pytest.mark.parametrize("seed", [0, 1])
def test_stage_a_matches_a_per_robot_reference(seed, mean):
    p = _team(seed)
    c = TriangularLattice(mean=mean)
    c.reset(p.n, np.random.default_rng(0))
    for k in range(3):  # the third step starts from lattices averaged twice
        before = TriangularLattice()
        before.angle, before.origin = c.angle.copy(), c.origin.copy()
        if k == 0:
            before.angle, before.origin = p.heading % (np.pi / 3), p.position.copy()
        command = c.step(p)
        for i in range(p.n):
            target, angle, origin = _reference_stage_a(before, p, i, mean)
            assert p.position[i] + command.speed[i] * p.T * np.array(
                [np.cos(command.heading[i]), np.sin(command.heading[i])]) == pytest.approx(target, abs=1e-9)
            assert c.angle[i] == pytest.approx(angle, abs=1e-12)
            assert c.origin[i] == pytest.approx(origin, abs=1e-12)


def _settled(rule: str, seed: int) -> tuple[TriangularLattice, Perception]:
    """A team on one lattice, some robots sharing a vertex, all in Stage B."""
    rng = np.random.default_rng(seed)
    origin, angle = np.array([0.5, 0.5]), 0.3
    cover = lattice.covering_set(shapely.Polygon(SQUARE), origin, angle, A, 1.0)
    pos = lattice.position(cover[rng.choice(len(cover), 18)], origin, angle, A)
    n, alive = len(pos), np.ones(len(pos), dtype=bool)
    p = Perception(k=5, t=5.0, T=1.0, position=pos, heading=np.zeros(n), speed=np.zeros(n), alive=alive,
                   neighbours=disk_graph(pos, alive, 2.0), task=TASK)
    c = TriangularLattice(stage_b=rule)
    c.reset(n, np.random.default_rng(seed))
    c.started[:], c.settled[:] = True, True
    c.angle[:], c.origin[:] = angle, origin
    c.goal[:] = lattice.nearest(pos, origin, angle, A)
    c.cover = [{tuple(v) for v in cover}] * n
    return c, p


def _reference_options(c: TriangularLattice, p: Perception, i: int, rule: str) -> list[tuple[int, int]]:
    """Robot i's Stage B choices at its vertex, from its neighbours' positions alone."""
    heard = p.neighbours.indices[p.neighbours.indptr[i]:p.neighbours.indptr[i + 1]]
    mine = tuple(c.goal[i])
    theirs = {j: tuple(lattice.nearest(p.position[j], c.origin[i], c.angle[i], A)) for j in heard}
    around = [(mine[0] + dm, mine[1] + dl) for dm, dl in lattice.NEIGHBOURS if (mine[0] + dm, mine[1] + dl)
              in c.cover[i]]
    free = [w for w in around if w not in theirs.values()]
    if rule == "as_written":
        return [mine, *free]
    shared = [j for j, v in theirs.items() if v == mine and j < i]  # all exactly at their vertex
    return (free or around) if shared else [mine]


@pytest.mark.parametrize("rule", ["as_written", "walk"])
@pytest.mark.parametrize("seed", [2, 3])
def test_stage_b_draws_among_the_choices_of_a_per_robot_reference(rule, seed):
    c, p = _settled(rule, seed)
    draws = np.random.default_rng(seed).random(p.n)  # the controller's first draws
    options = [_reference_options(c, p, i, rule) for i in range(p.n)]
    command = c.step(p)
    for i in range(p.n):
        want = options[i][int(draws[i] * len(options[i]))]
        end = p.position[i] + command.speed[i] * np.array([np.cos(command.heading[i]), np.sin(command.heading[i])])
        assert end == pytest.approx(lattice.position(np.array(want), c.origin[i], c.angle[i], A), abs=1e-9)
    if rule == "walk":
        assert {len(o) for o in options} != {1}  # some robots share a vertex and step off


def _tied(distances: dict[int, float]) -> tuple[TriangularLattice, Perception, tuple[int, int]]:
    """A settled team of 16 on one lattice, each robot alone at its vertex but those of `distances`
    (robot: distance in m), which stand that far from one vertex, in directions apart."""
    c, p = _settled("walk", 2)
    cover, origin, angle = sorted(c.cover[0]), c.origin[0].copy(), c.angle[0]
    shared = cover[len(cover) // 2]
    spots = [v for v in cover if v != shared][:16]
    pos = lattice.position(np.array(spots), origin, angle, A)
    centre = lattice.position(np.array(shared), origin, angle, A)
    for a, (i, d) in enumerate(distances.items()):
        pos[i] = centre + d * np.array([np.cos(2.1 * a), np.sin(2.1 * a)])
    alive = np.ones(16, dtype=bool)
    p = Perception(k=5, t=5.0, T=1.0, position=pos, heading=np.zeros(16), speed=np.zeros(16), alive=alive,
                   neighbours=disk_graph(pos, alive, 2.0), task=TASK)
    c.reset(16, np.random.default_rng(0))
    c.started[:], c.settled[:] = True, True
    c.angle[:], c.origin[:] = angle, origin
    c.goal[:] = lattice.nearest(pos, c.origin, c.angle, A)
    c.cover = [set(cover)] * 16
    return c, p, shared


@pytest.mark.parametrize("distances", [
    {14: 2.5e-6, 11: 3.4e-6, 2: 4.1e-6},  # 14 ties 11, 11 ties 2, 2 does not tie 14: 11 stays
    {3: 0.0, 2: 0.9e-6, 1: 1.8e-6, 0: 2.7e-6},  # a chain of ties: 2 ties the nearest (3), so 2 stays
    {5: 0.0, 9: 0.4e-6, 7: 3e-6},  # 5 and 9 tie, 7 is farther: 5 stays
])
def test_of_the_robots_on_one_vertex_exactly_one_stays_among_ties_with_the_nearest(distances):
    c, p, shared = _tied(distances)
    nearest = min(distances.values())
    stays = min(i for i, d in distances.items() if d <= nearest + 1e-6)
    c.step(p)
    kept = [i for i in distances if tuple(c.goal[i]) == shared]
    assert kept == [stays]


def test_over_several_periods_a_command_depends_on_robots_within_as_many_hops():
    from scipy.sparse.csgraph import shortest_path

    rng = np.random.default_rng(4)
    pos = rng.uniform([0.0, 0.0], [14.0, 3.0], (40, 2))
    alive = np.ones(40, dtype=bool)
    base = Perception(k=0, t=0.0, T=1.0, position=pos, heading=rng.uniform(0, 2 * np.pi, 40),
                      speed=np.zeros(40), alive=alive, neighbours=disk_graph(pos, alive, 2.0), task=TASK)
    hops = shortest_path(base.neighbours, unweighted=True)
    periods = 3

    def commands(position: np.ndarray, heading: np.ndarray) -> list:
        c = TriangularLattice(agreement=0.5, stage_b="walk")
        c.reset(40, np.random.default_rng(0))
        p = Perception(**{**base.__dict__, "position": position, "heading": heading})
        return [c.step(p) for _ in range(periods)]

    def same(a: list, b: list, i: int) -> bool:
        return all(x.speed[i] == y.speed[i] and x.heading[i] == y.heading[i] for x, y in zip(a, b, strict=True))

    before = commands(base.position, base.heading)
    checked = reached = 0
    for i in range(40):
        far, near = hops[i] > periods, hops[i] == 1
        if not far.any() or not near.any():
            continue
        moved, heading = base.position.copy(), base.heading.copy()
        moved[far] += rng.normal(0, 0.2, (far.sum(), 2))
        heading[far] = rng.uniform(0, 2 * np.pi, far.sum())
        assert same(commands(moved, heading), before, i), f"robot {i} heard robots {periods + 1}+ hops away"
        heading = base.heading.copy()
        heading[near] += 0.5
        reached += not same(commands(base.position, heading), before, i)
        checked += 1
    assert checked >= 20 and reached > checked // 2


def test_the_survey_s_stage_a_gathers_the_team_and_hold_keeps_it_spread():
    world = ["run.duration=30"]
    as_written = ["controller.hold=false", "controller.stage_b=as_written"]
    runs = [simulate(load_world("blanket_lattice_square", [*world, *sets])) for sets in (as_written, [])]
    fewest = [min(len(np.unique(p.round(6), axis=0)) for p in r.trajectory.position) for r in runs]
    assert fewest[0] <= 6 and fewest[1] >= 26  # of 28 robots: on a handful of spots, or spread


def test_the_lattice_law_needs_a_region_and_r_s():
    c = TriangularLattice()
    p = _team(0)
    c.reset(p.n, np.random.default_rng(0))
    with pytest.raises(ValueError, match="needs a blanket task's"):
        c.step(Perception(**{**p.__dict__, "task": TaskInfo(kind="blanket")}))
    with pytest.raises(ValueError, match=r"stage_b\n  Input should be 'as_written' or 'walk'"):
        TriangularLattice(stage_b="teleport")
    with pytest.raises(ValueError, match=r"mean\n  Input should be 'linear' or 'circular'"):
        TriangularLattice(mean="median")



@pytest.mark.slow
def test_the_plain_mean_agrees_where_the_circular_one_holds_a_twist():
    """Seed 38 of the shipped square, one of the three of 100 the circular mean never covers: its
    angles stay 9 to 60 degrees apart round a cycle of the graph; the mean as printed covers it
    (docs/blanket.md measures both over 100 seeds)."""
    linear, circular = (simulate(load_world("blanket_lattice_square", ["run.seed=38", f"controller.mean={mean}"]))
                        for mean in ("linear", "circular"))
    assert linear.metrics["periods_to_cover"] is not None and linear.metrics["lattice_error"] < 1e-6
    assert circular.metrics["periods_to_cover"] is None and circular.metrics["lattice_error"] > 0.5
