"""The learning environments: PettingZoo's and Gymnasium's own checks, seeding, bounds, the
constructors, rendering, and the world's controller as a policy."""

from __future__ import annotations

import warnings
from dataclasses import replace
from types import SimpleNamespace

import gymnasium
import imageio.v3 as iio
import numpy as np
import pytest
from gymnasium import spaces
from gymnasium.utils.env_checker import check_env
from gymnasium.wrappers import RecordVideo
from pettingzoo.test import parallel_api_test, parallel_seed_test
from scipy import sparse

from sim2d import load_world, simulate
from sim2d.controllers import CONTROLLERS
from sim2d.envs import ENV_ID, ActionLayout, ObservationLayout, central_env, parallel_env
from sim2d.sim.network import disk_graph
from sim2d.sim.simulation import run_rngs
from sim2d.world.loading import WorldError, resolve_world, with_events, world_of

SHORT = ["run.duration=60"]


@pytest.fixture
def no_warnings():
    """Every warning is an error: the checkers must pass with none."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        yield


@pytest.mark.parametrize("name", ["sweep_line", "consensus_random_66", "sweep_failure", "barrier_obstacle"])
def test_the_parallel_env_passes_pettingzoo_api_test(name, no_warnings):
    overrides = ["run.duration=600"] if name == "sweep_failure" else SHORT
    parallel_api_test(parallel_env(name, set=overrides), num_cycles=1000)


@pytest.mark.parametrize("flat", [False, True])
def test_the_parallel_env_passes_pettingzoo_seed_test(flat, no_warnings):
    parallel_seed_test(lambda: parallel_env("sweep_line", set=SHORT, flat=flat), num_cycles=50)


@pytest.mark.parametrize(("name", "options"), [
    ("barrier_landmarks", {}),
    ("sweep_line", {"flat": True, "action": "heading"}),
    ("corridor_obstacles", {"units": "physical", "dtype": np.float64}),
])
def test_the_central_env_passes_gymnasium_check_env(name, options, no_warnings):
    env = gymnasium.make(ENV_ID, world=name, set=["run.duration=20"], render_mode="rgb_array", **options)
    check_env(env.unwrapped)


def _starts(env, seed: int, episodes: int = 20) -> list[bytes]:
    """The start of each of `episodes` episodes: a seeded reset, then unseeded ones."""
    starts = []
    for e in range(episodes):
        env.reset(seed=seed if e == 0 else None)
        starts.append(env.sim.observation.state.position.tobytes())
    return starts


@pytest.mark.parametrize("make", [central_env, parallel_env])
def test_unseeded_resets_draw_new_starts_and_a_seed_repeats_them(make):
    env = make("sweep_line", set=["run.duration=5"])
    starts = _starts(env, seed=3)
    assert len(set(starts)) == 20  # every episode a new deployment
    assert _starts(make("sweep_line", set=["run.duration=5"]), seed=3) == starts
    assert _starts(env, seed=4)[0] != starts[0]


def test_a_seeded_reset_is_the_run_of_that_seed_and_says_so():
    env = central_env("sweep_line", set=SHORT)
    _, info = env.reset(seed=11)
    assert info["seed"] == 11
    reference = simulate(load_world("sweep_line", [*SHORT, "run.seed=11"])).trajectory.position[0]
    assert env.sim.observation.state.position.tobytes() == reference.tobytes()
    _, info = env.reset()
    drawn = info["seed"]
    assert drawn != 11
    assert env.sim.world.run.seed == drawn  # an unseeded episode can be run again by its seed


def test_an_unseeded_env_starts_somewhere_new_each_time():
    firsts = {central_env("sweep_line", set=SHORT).reset()[1]["seed"] for _ in range(5)}
    assert len(firsts) == 5


def test_observations_stay_within_their_finite_bounds_under_a_random_policy():
    env = central_env("sweep_failure", set=["run.duration=300", "noise.position=0.05", "noise.wheel=0.1",
                                            "robots.model=diff_drive"])
    space = env.observation_space
    assert all(np.isfinite(box.low).all() and np.isfinite(box.high).all() for box in space.spaces.values())
    obs, _ = env.reset(seed=0)
    env.action_space.seed(0)
    for _ in range(300):
        assert space.contains(obs)
        obs, reward, terminated, truncated, _ = env.step(env.action_space.sample())
        assert np.isfinite(reward)
        if terminated or truncated:
            break


def test_a_flat_observation_is_gymnasiums_flattening_of_the_dict():
    world = load_world("barrier_obstacle", SHORT)
    layout = ObservationLayout.of(world)
    flat = replace(layout, flat=True)
    env = central_env(world)
    env.reset(seed=2)
    p = env.sim.observation.perception
    parts, joined = layout.observe(p), flat.observe(p)
    assert flat.space().shape == (spaces.flatdim(layout.space()),)
    for i in range(p.n):
        one = {key: value[i] for key, value in parts.items()}
        assert np.array_equal(joined[i], spaces.flatten(layout.space(), one))


def test_observations_carry_the_messages_as_the_channel_delivers_them():
    """[network] delay = 2: each neighbour slot is where that neighbour was two periods ago, seen from
    where the robot is now, in its frame; its heading, the one it had then."""
    env = central_env("consensus_random_66", set=["run.duration=20", "network.delay=2"], units="physical",
                      dtype=np.float64, neighbours=66)
    env.reset(seed=5)
    env.action_space.seed(5)
    states = [env.sim.observation.state]
    for _ in range(6):
        obs, *_ = env.step(env.action_space.sample())
        states.append(env.sim.observation.state)
    now, then = states[-1], states[-3]
    graph = env.sim.observation.perception.neighbours
    c, s = np.cos(now.heading), np.sin(now.heading)
    differs = 0
    for i in range(len(now.heading)):
        heard = graph.indices[graph.indptr[i]:graph.indptr[i + 1]]
        d = then.position[heard] - now.position[i]
        x, y = c[i] * d[:, 0] + s[i] * d[:, 1], -s[i] * d[:, 0] + c[i] * d[:, 1]
        order = np.lexsort((heard, np.hypot(x, y)))
        rel = then.heading[heard] - now.heading[i]
        expected = np.column_stack([x, y, np.cos(rel), np.sin(rel), np.ones(len(heard))])[order]
        slots = obs["neighbours"][i]
        assert np.allclose(slots[:len(heard)], expected, atol=1e-12)
        assert not slots[len(heard):].any()
        current = now.position[heard] - now.position[i]
        differs += not np.allclose(np.sort(np.hypot(*current.T)), np.sort(np.hypot(x, y)))
    assert differs > 30  # the robots moved in two periods: the delayed slots are not the true ones


def test_observations_hold_the_range_sensor_readings():
    world = ["run.duration=10", "robots.range_sensor.rays=16", "robots.range_sensor.max_range=3.0"]
    env = central_env("corridor_obstacles", set=world)
    obs, _ = env.reset(seed=0)
    ranges = env.sim.observation.perception.ranges
    assert obs["ranges"].shape == ranges.shape
    assert np.array_equal(obs["ranges"], ranges.astype(np.float32))
    assert (ranges < 3.0).any()  # a wall or an obstacle in reach


def test_an_observation_uses_only_the_robots_own_sensors_and_messages():
    world = load_world("sweep_line", SHORT)
    layout = ObservationLayout.of(world, dtype=np.float64)
    env = central_env(world)
    env.reset(seed=0)
    p = env.sim.observation.perception
    rng = np.random.default_rng(1)
    pos = rng.uniform(0, 12, (30, 2))
    alive = np.ones(30, dtype=bool)
    graph = disk_graph(pos, alive, 2.0)
    p = replace(p, position=pos, heading=rng.uniform(0, 6, 30), speed=rng.uniform(0, 1, 30), alive=alive,
                neighbours=graph, boundary=None, obstacles=None)
    layout = replace(layout, bounds={k: v for k, v in layout.bounds.items() if k in ("own", "neighbours")})
    base = layout.observe(p)
    for i in range(30):
        far = np.setdiff1d(np.arange(30), [i, *graph.indices[graph.indptr[i]:graph.indptr[i + 1]]])
        moved_pos = pos.copy()
        moved_pos[far] += rng.normal(0, 0.05, (len(far), 2))
        heading = p.heading.copy()
        heading[far] += 1.0
        moved = layout.observe(replace(p, position=moved_pos, heading=heading))
        for key in base:
            assert moved[key][i].tobytes() == base[key][i].tobytes()


def test_actions_are_normalised_clipped_and_checked():
    world = load_world("sweep_line", SHORT)
    turn = ActionLayout.of(world)
    assert turn.space().dtype == np.float32 and (turn.space().high == 1).all()
    command = turn.command(np.array([[0.5, -1.0], [3.0, 0.25]]))
    assert command.speed.tolist() == [0.5 * turn.speed, turn.speed]  # the second clipped to 1
    assert command.turn_rate.tolist() == [-turn.turn, 0.25 * turn.turn]
    heading = ActionLayout.of(world, "heading")
    assert heading.command(np.array([[0.0, 0.5]])).heading.tolist() == [np.pi / 2]
    physical = ActionLayout.of(world, "heading", "physical", np.float64)
    assert physical.space().high.tolist() == [turn.speed, np.pi]
    with pytest.raises(ValueError, match="robot_1 is not finite"):
        turn.command(np.array([[0.0, 0.0], [np.nan, 0.0]]), ["robot_0", "robot_1"])
    with pytest.raises(ValueError, match="action must be one of"):
        ActionLayout.of(world, "wheels")


def test_every_constructor_takes_a_name_a_path_or_a_world_with_overrides(tmp_path):
    env = parallel_env("sweep_line", set=["robots.model=diff_drive", "robots.count=4"])
    assert env.world.robots.model == "diff_drive" and len(env.possible_agents) == 4
    path = tmp_path / "mine.toml"
    path.write_text(resolve_world("sweep_line").read_text())
    assert central_env(path, set=["run.duration=5"]).world.run.duration == 5
    world = load_world("sweep_line")
    assert central_env(world, set=["robots.count=3"]).world.team_size == 3
    assert world.team_size == 6  # the World given is left as it was
    with pytest.raises(WorldError, match=r"robots\.count"):
        parallel_env("sweep_line", set=["robots.count=0"])
    with pytest.raises(TypeError, match="expected a World"):
        central_env(42)


def test_rgb_array_frames_are_the_render_picture_and_record_video_writes_them(tmp_path):
    env = central_env("sweep_line", set=["run.duration=12"], render_mode="rgb_array")
    env.reset(seed=0)
    first = env.render()
    assert first.shape == (480, 640, 3) and first.dtype == np.uint8
    env.step(env.action_space.sample())
    assert not np.array_equal(env.render(), first)  # the clock and the robots moved
    recorded = RecordVideo(env, str(tmp_path / "videos"), episode_trigger=lambda e: True, name_prefix="sweep")
    recorded.reset(seed=1)
    done = False
    while not done:
        _, _, terminated, truncated, _ = recorded.step(recorded.action_space.sample())
        done = terminated or truncated
    recorded.close()
    (video,) = (tmp_path / "videos").glob("sweep*.mp4")
    frames = iio.imread(video)
    assert frames.shape[0] == 13 and frames.shape[1:] == (480, 640, 3)  # periods 0..12


@pytest.mark.parametrize("name", ["sweep_line", "barrier_landmarks", "consensus_random_66"])
def test_a_scripted_policy_reproduces_the_shipped_controller(name):
    """The world's own controller as the policy, its headings as actions in physical units: the run of
    `sim2d run`."""
    world = load_world(name, SHORT)
    reference = simulate(world).trajectory
    env = parallel_env(world, action="heading", units="physical", dtype=np.float64)
    env.reset(seed=world.run.seed)
    policy = CONTROLLERS.get(world.controller.name)(**world.controller.params)
    policy.reset(world.team_size, run_rngs(world)[2])
    while env.agents:
        command = policy.step(env.sim.observation.perception)
        assert np.abs(command.heading).max() <= np.pi  # within the action's bounds: nothing clipped
        env.step({a: np.array([command.speed[i], command.heading[i]]) for i, a in enumerate(env.possible_agents)
                  if a in env.agents})
    got = env.sim.result().trajectory
    for key in ("position", "heading", "command_heading", "links"):
        assert getattr(got, key).tobytes() == getattr(reference, key).tobytes(), key
    limit = env.actions.speed  # actions are within the robot's limits; the robot model clips the same way
    assert np.array_equal(got.command_speed, np.clip(reference.command_speed, -limit, limit))


def test_human_rendering_is_the_live_page_which_only_watches():
    from tests.watching import watch_three_steps

    env = central_env("sweep_line", set=["run.duration=20"], render_mode="human")
    env.reset(seed=3)

    def drive():
        for _ in range(3):
            env.step(env.action_space.sample())

    scene, first, later, note = watch_three_steps(env.watch.server, drive)
    env.close()
    assert scene["n"] == 6 and (first, later) == (0, 3)
    assert note == {"kind": "refused", "data": "a learner drives this run: the page only watches it"}
    assert env.render() is None and env.watch.server is None  # closed: no page again


def test_a_robot_moved_far_away_stays_within_the_observation_bounds():
    world = world_of("sweep_line", ("run.duration=6",))
    world = with_events(world, [{"at": 2.0, "move": [{"robot": 0, "to": [40.0, 30.0, 0.0]}]}])
    env = central_env(world)
    env.reset(seed=0)
    for _ in range(3):
        obs, *_ = env.step(np.zeros(env.action_space.shape, np.float32))
    assert obs["own"][0, 4:].tolist() == [40.0, 30.0]  # not clipped to the deployment's box
    assert env.observation_space.contains(obs)


def _neighbour_slots(p, c, s, k):
    """The neighbour slots written out in numpy: every link's place by lexsort, the K nearest kept."""
    n = len(p.position)
    out = np.zeros((n, k, 5))
    g = p.neighbours
    rows, cols = np.repeat(np.arange(n), np.diff(g.indptr)), g.indices
    d = p.sent_position[cols] - p.position[rows]
    x, y = c[rows] * d[:, 0] + s[rows] * d[:, 1], -s[rows] * d[:, 0] + c[rows] * d[:, 1]
    order = np.lexsort((cols, x * x + y * y, rows))
    rank = np.empty(len(order), dtype=np.int64)
    rank[order] = np.arange(len(order)) - g.indptr[rows[order]]
    keep = rank < k
    rel = p.sent_heading[cols] - p.heading[rows]
    slots = np.column_stack([x, y, np.cos(rel), np.sin(rel), np.ones(len(cols))])
    out[rows[keep], rank[keep]] = slots[keep]
    return out


def test_the_neighbour_slots_equal_numpys_lexsort_of_them_nans_and_ties_included():
    """Each robot's K nearest heard robots, nearest first, ties by index, NaN messages last: the
    compiled slots equal the numpy written out here bit for bit."""
    rng = np.random.default_rng(3)
    for _ in range(200):
        n, k = int(rng.integers(1, 12)), int(rng.integers(1, 6))
        counts = rng.integers(0, n + 1, n)
        indptr = np.concatenate([[0], np.cumsum(counts)])
        cols = np.concatenate([np.sort(rng.choice(n, c, replace=False)) for c in counts]).astype(np.int64)
        graph = sparse.csr_array((np.ones(len(cols)), cols, indptr), shape=(n, n))
        position = rng.choice([0.0, 1.0, *rng.uniform(-2, 2, 4)], (n, 2))  # ties
        sent = np.where(rng.random((n, 1)) < 0.1, np.nan, position + rng.choice([0.0, 0.5], (n, 2)))
        heading, sent_heading = rng.uniform(-3, 3, n), rng.uniform(-3, 3, n)
        p = SimpleNamespace(n=n, neighbours=graph, position=position, sent_position=sent, heading=heading,
                            sent_heading=sent_heading)
        c, s = np.cos(heading), np.sin(heading)
        got = ObservationLayout._neighbours(SimpleNamespace(neighbours=k), p, c, s)
        assert got.tobytes() == _neighbour_slots(p, c, s, k).tobytes()


def test_an_observation_is_clipped_and_blanked_as_numpy_would():
    """Within the bounds, 0 within them for NaN and the dead, in the observation's dtype: the compiled
    pass equals np.clip, isnan, where and astype value for value (NaN, infinities, values on the
    bounds, bounds of zero width; a zero's sign, which numpy's clip leaves to its loop, aside)."""
    from sim2d.envs.observations import _bounded

    rng = np.random.default_rng(4)
    for _ in range(500):
        n, m = int(rng.integers(1, 9)), int(rng.integers(1, 7))
        low = rng.choice([-2.5, -1.0, -0.0, 0.0, 0.5], m)
        high = low + rng.choice([0.0, 1.0, 3.0, np.inf], m)
        value = rng.normal(0.0, 2.0, (n, m))
        pick = rng.random((n, m))
        value[pick < 0.1] = np.nan
        value[(pick >= 0.1) & (pick < 0.2)] = rng.choice([np.inf, -np.inf, 0.0, -0.0])
        on = (pick >= 0.2) & (pick < 0.3)
        value[on] = np.broadcast_to(rng.choice([low, high]), (n, m))[on]
        alive = rng.random(n) < 0.8
        for dtype in (np.float32, np.float64):
            clipped = np.clip(value, low, high)
            blank = np.isnan(clipped) | ~alive[:, None]
            want = np.where(blank, np.clip(0.0, low, high), clipped).astype(dtype)
            got = np.empty((n, m), dtype)
            _bounded(value, alive, low, high, got)
            assert np.array_equal(got, want)
