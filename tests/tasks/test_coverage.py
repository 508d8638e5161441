"""Coverage formations: regression against golden metrics, and the laws' measured behaviour."""

from __future__ import annotations

import numpy as np
import pytest

from sim2d import Simulation, load_world, simulate
from sim2d.world.geometry import WALL_RADIUS
from sim2d.world.loading import build_task, model_class
from tests import goldens

pytestmark = pytest.mark.slow  # the shipped formation worlds at full length, and their goldens

CASES = [(w, m, k) for w in goldens.coverage_worlds() for m, k in goldens.configurations(w)]


@pytest.mark.parametrize(("name", "model", "weights"), CASES,
                         ids=[f"{w}-{goldens.key(m, k)}" for w, m, k in CASES])
def test_coverage_world_matches_its_goldens(name, model, weights):
    world = load_world(name, [f"robots.model={model}"] if model else [])
    physical = bool(model_class(world).physical)
    tol = world.task.physical_tolerance if physical else world.task.tolerance
    got = goldens.measure(name, model, weights)
    region = build_task(world).region() if world.task.kind == "blanket" else None
    if world.task.params.get("target") == "lattice":  # the blanket worlds shown by what they cover (their
        # lattice error is measured); on diff_drive the spare robots push each other off the vertices
        # and only some seeds cover (docs/blanket.md), seed 0 not: its goldens say how near it comes
        assert physical or got["periods_to_cover"] is not None
    elif region is not None and region.area < 0.99 * region.convex_hull.area:
        # Lloyd's law in rooms (a map's free space, not convex): a cell's centroid may lie behind a
        # wall, which no robot reaches, so no run forms (docs/worlds.md, "Maps"); shown by what the
        # discs cover, against all they could: n pi R_s^2 / area
        bound = world.team_size * np.pi * world.sensing_range ** 2 / region.area
        assert got["covered_fraction"] > 0.85 * min(1.0, bound)
    else:
        assert got["formation_error"] < tol
        assert got["periods_to_form"] is not None
    if world.safety is not None:  # the worlds with obstacles in the way: no contact at any physics step
        assert got["min_clearance"] > 0 and got["obstacle_violations"] == 0
    stored = goldens.load(name)
    config = goldens.key(model, weights)
    where = f"goldens measured in {stored.get('environment')}, this run in {goldens.environment()}"
    assert not goldens.compare(name, config, got, stored), where


@pytest.mark.parametrize(("name", "mutation"), [
    ("blanket_lattice_square", "controller.hold=false"),  # the survey's Stage A: the team gathers
    ("blanket_vff", "controller.gain=0.02"),  # forces at 0.4 of the shipped gain: covers 4x later
])
def test_a_chaotic_golden_still_catches_a_law_that_got_worse(name, mutation):
    """On diff_drive these configurations follow the CPU's last bits, so their goldens are compared
    within a spread (tests/goldens.py); a worse law is still far outside it."""
    model, config = "diff_drive", "diff_drive/default"
    assert config in goldens.CHAOTIC[name]
    world = load_world(name, [f"robots.model={model}", mutation])
    sim = Simulation(world)
    result = sim.run()
    keys = [*sim.task.metrics(result.trajectory, sim.physical), "min_separation", "min_clearance",
            "obstacle_violations"]
    found = goldens.mismatches(name, config, {k: result.metrics[k] for k in keys}, goldens.load(name)[config])
    assert any(m.startswith(("covered_fraction", "periods_to_cover")) for m in found), found


@pytest.mark.parametrize("weights", ["uniform", "boundary"])
def test_ideal_robots_form_the_moving_line_from_random_starts(weights):
    # 8 seeds here; 50 per weighting measured with sim2d compare (docs/coverage.md)
    for seed in range(8):
        world = load_world("sweep_line", [f"controller.weights={weights}", f"run.seed={seed}"])
        m = simulate(world).metrics
        assert m["formation_error"] < 1e-6, seed
        assert m["heading_error"] < 1e-6 and m["sweep_speed_error"] < 1e-9
        assert m["periods_across_boundary"] == 0


def test_the_printed_boundary_rule_crosses_the_boundary():
    crossed = 0
    for seed in range(10):
        world = load_world("sweep_line", ["controller.boundary_rule=as_written",
                                          f"run.seed={seed}", "run.duration=300"])
        m = simulate(world).metrics
        crossed += m["periods_across_boundary"] > 0
        assert m["formation_error"] > 1.0
    assert crossed >= 8  # measured: 10 of 10


def test_with_a_solid_boundary_the_printed_rule_presses_physical_robots_on_it():
    world = load_world("sweep_line", ["controller.boundary_rule=as_written", "run.duration=100",
                                      "robots.model=diff_drive"])
    m = simulate(world).metrics
    assert m["periods_across_boundary"] == 0
    assert m["periods_against_boundary"] >= 90  # measured: every period after the first


@pytest.mark.parametrize("n", [3, 6, 12])
def test_barrier_robots_end_at_evenly_spaced_points(n):
    world = load_world("barrier_landmarks", [f"robots.count={n}", "run.duration=1500"])
    m = simulate(world).metrics
    assert m["formation_error"] < 1e-6


def order_changes(traj, l1, u) -> int:
    ranks = np.argsort(np.argsort((traj.position - l1) @ u, axis=1), axis=1)
    return int((np.diff(ranks, axis=0) != 0).any(axis=1).sum())


TIGHT = ["robots.comm_range=1.2", "robots.deploy.connected=false", "robots.radius=0.05"]


def coincident(traj) -> bool:
    p = traj.position[-1]
    gap = np.hypot(*(p[:, None] - p[None]).transpose(2, 0, 1)) + 9 * np.eye(len(p))
    return bool(gap.min() < 1e-6)


def test_barrier_jump_to_the_midpoint_swaps_the_order_and_fails():
    # R_c = 1.2 m, just above the spacing D / (n + 1) = 1 m: g = 0.5 forms the barrier in 8 of 8
    # seeds, g = 1 in none (measured; with the shipped R_c = 2 m both gains form it)
    u, l1 = np.array([1.0, 0.0]), np.array([0.0, 0.0])
    swaps = {0.5: 0, 1.0: 0}
    formed = {0.5: 0, 1.0: 0}
    together = 0
    for seed in range(8):
        for gain in swaps:
            result = simulate(load_world("barrier_landmarks", [
                f"run.seed={seed}", f"controller.gain={gain}", *TIGHT]))
            swaps[gain] += order_changes(result.trajectory, l1, u)
            formed[gain] += result.metrics["formation_error"] < 1e-6
            together += gain == 1.0 and coincident(result.trajectory)
    assert formed[0.5] == 8 and formed[1.0] == 0
    assert swaps[1.0] > 5 * swaps[0.5]  # measured: 211 against 29
    assert together >= 1  # measured: 2 runs end with two robots on the same spot


@pytest.mark.parametrize("model", ["ideal_unicycle", "diff_drive"])
def test_corridor_robots_stay_inside_and_space_evenly(model):
    world = load_world("corridor_sweep", [f"robots.model={model}"])
    traj = simulate(world).trajectory
    _, normal, d2, d1 = build_task(world).info.corridor.frame()
    q = traj.position @ normal
    margin = world.robots.radius + WALL_RADIUS - 0.015 if model == "diff_drive" else 0.0
    assert (q > d2 + margin).all() and (q < d1 - margin).all()
    gaps = np.diff(np.sort(q[-1]))
    assert np.allclose(gaps, (d1 - d2) / (world.robots.count + 1), atol=1e-6)


def test_a_failure_in_the_middle_splits_a_chain_wider_than_the_radio_range():
    # sweep_failure uses d = 0.9 so that the gap (2d) stays within R_c = 2 m and the team
    # re-forms; with d = 1.5 the gap is 3 m and the two groups never meet again
    reformed = simulate(load_world("sweep_failure")).metrics
    assert reformed["formation_error_before_event"] < 1e-5
    assert reformed["periods_to_reform"] is not None and reformed["formation_error"] < 1e-6
    split = simulate(load_world("sweep_failure", ["task.spacing=1.5"])).metrics
    assert split["periods_to_reform"] is None and split["formation_error"] > 1.0


def test_a_robot_joining_the_sweep_is_taken_into_the_line():
    traj_result = simulate(load_world("sweep_join"))
    m, traj = traj_result.metrics, traj_result.trajectory
    assert not traj.alive[:500, 6].any() and traj.alive[500:].all()
    assert m["formation_error_before_event"] < 1e-5  # six formed, measured 7.0e-7
    assert m["periods_to_reform"] is not None and m["formation_error"] < 1e-6  # seven formed: 511
    gaps = np.diff(np.sort(traj.position[-1, :, 0]))
    assert np.allclose(gaps, 0.9, atol=1e-6)


def test_slowing_while_turning_forms_where_the_plain_drive_does_not():
    # seed 17 is one of the 16 of 100 seeds where physical robots with uniform weights do not form
    # the line; slowing by cos(heading error) forms it in 99 of the 100 (docs/coverage.md)
    sets = ["run.seed=17", "robots.model=diff_drive", "controller.weights=uniform"]
    plain = simulate(load_world("sweep_line", sets)).metrics
    slowed = simulate(load_world("sweep_line", [*sets, "robots.diff_drive.slow_while_turning=true"])).metrics
    assert plain["periods_to_form"] is None and plain["formation_error"] > 0.1
    assert slowed["periods_to_form"] is not None and slowed["formation_error"] < 0.02


@pytest.mark.parametrize("name", ["sweep_line", "sweep_arbitrary"])
def test_sweep_targets_of_many_teams_are_each_team_s_own_bit_for_bit(name):
    """`Sweep.team_targets` (one call over a lockstep batch's worlds) gives every team exactly what
    `targets` gives it alone, whatever the other teams and whichever robots are down (teams of 11
    robots, some of them down)."""
    task = build_task(load_world(name))
    rng = np.random.default_rng(5)
    lo, hi = np.min(task.polyline.start, axis=0) - 3.0, np.max(task.polyline.start, axis=0) + 3.0
    for _ in range(20):
        position = rng.uniform(lo, hi, (6, 11, 2))
        alive = rng.random((6, 11)) < 0.8
        alive[np.arange(6), rng.integers(0, 11, 6)] = True
        together = task.team_targets(position, alive)
        for b in range(6):
            alone = task.targets(position[b][alive[b]])
            assert together[b][alive[b]].tobytes() == alone.tobytes()
            assert np.isnan(together[b][~alive[b]]).all()


def test_a_configuration_of_several_levels_matches_one_levels_numbers_whole():
    """`goldens.compare` takes the numbers of one SIMD level whole: a mix of two levels' numbers, or a
    level's numbers with one moved, match none."""
    name, config = "blanket_lloyd_office", "ideal_unicycle/default"
    stored = goldens.load(name)
    other = stored["other_levels"]["X86_V3 X86_V4 AVX512_ICL"][config]
    assert goldens.compare(name, config, stored[config], stored) == []
    assert goldens.compare(name, config, other, stored) == []
    mixed = dict(stored[config], turning_worst=other["turning_worst"])
    assert goldens.compare(name, config, mixed, stored) == [
        f"turning_worst: got {other['turning_worst']!r}, golden {stored[config]['turning_worst']!r} "
        "(within 2e-05 x golden + 1e-09)"]
    assert goldens.compare(name, config, dict(other, turning_mean=other["turning_mean"] * 1.001), stored)
