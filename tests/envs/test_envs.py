"""The learning environments: PettingZoo's and Gymnasium's own checks, determinism, locality, equivalence."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from pettingzoo.test import parallel_api_test

from sim2d import load_world, simulate
from sim2d.controllers import CONTROLLERS
from sim2d.envs import central_env, observe, parallel_env, vector_env
from sim2d.sim.network import disk_graph
from sim2d.sim.simulation import run_rngs

SHORT = ["run.duration=60"]


@pytest.mark.parametrize("name", ["sweep_line", "consensus_random_66", "sweep_failure"])
def test_the_parallel_env_passes_pettingzoo_api_test(name):
    world = load_world(name, ["run.duration=600"] if name == "sweep_failure" else SHORT)
    parallel_api_test(parallel_env(world), num_cycles=1000)


def test_the_central_env_passes_gymnasium_check_env():
    check_env(central_env(load_world("barrier_landmarks", SHORT)), skip_render_check=True)


def test_a_seed_gives_the_same_episode():
    env = parallel_env(load_world("sweep_line", SHORT))
    runs = []
    for _ in range(2):
        obs, _ = env.reset(seed=7)
        rng = np.random.default_rng(0)
        total = 0.0
        while env.agents:
            actions = {a: env.action_space(a).low + rng.random(2) * 0.5 for a in env.agents}
            obs, rew, _, _, _ = env.step(actions)
            total += sum(rew.values())
        runs.append((total, obs["robot_0"].tobytes()))
    assert runs[0] == runs[1]
    other, _ = env.reset(seed=8)
    first, _ = env.reset(seed=7)
    assert other["robot_0"].tobytes() != first["robot_0"].tobytes()


def test_random_policy_for_a_few_hundred_steps():
    env = parallel_env(load_world("sweep_failure", ["run.duration=600"]))
    env.reset(seed=0)
    steps = 0
    while env.agents and steps < 300:
        obs, rew, _, _, _ = env.step({a: env.action_space(a).sample() for a in env.agents})
        assert all(env.observation_space(a).contains(o) for a, o in obs.items())
        assert all(np.isfinite(r) for r in rew.values())
        steps += 1
    assert steps == 300


@pytest.mark.parametrize("name", ["sweep_line", "barrier_landmarks", "consensus_random_66"])
def test_a_scripted_policy_reproduces_the_shipped_controller(name):
    """The world's own controller as the policy, its headings as actions: the run of `sim2d run`."""
    world = load_world(name, SHORT)
    reference = simulate(world).trajectory
    env = parallel_env(world, action="heading")
    env.reset(seed=world.run.seed)
    policy = CONTROLLERS.get(world.controller.name)(**world.controller.params)
    policy.reset(world.team_size, run_rngs(world)[2])
    while env.agents:
        command = policy.step(env.sim.observation.perception)
        env.step({a: np.array([command.speed[i], command.heading[i]]) for i, a in enumerate(env.possible_agents)
                  if a in env.agents})
    got = env.sim.result().trajectory
    for key in ("position", "heading", "command_heading", "links"):
        assert getattr(got, key).tobytes() == getattr(reference, key).tobytes(), key
    limit = env.v_limit  # actions are within the robot's limits; the robot model clips the same way
    assert np.array_equal(got.command_speed, np.clip(reference.command_speed, -limit, limit))


def test_the_vector_env_runs_one_world_per_seed():
    envs = vector_env(load_world("sweep_line", SHORT), seeds=[0, 1, 2])
    obs, _ = envs.reset(seed=[0, 1, 2])
    assert obs.shape == (3, 6, 36)
    assert not np.array_equal(obs[0], obs[1])
    obs, rew, term, _, _ = envs.step(envs.action_space.sample())
    assert rew.shape == (3,) and not term.any()
    envs.close()


def test_an_observation_uses_only_the_robots_own_sensors_and_messages():
    world = load_world("sweep_line", SHORT)
    env = parallel_env(world)
    env.reset(seed=0)
    p = env.sim.observation.perception
    rng = np.random.default_rng(1)
    pos = rng.uniform(0, 12, (30, 2))
    alive = np.ones(30, dtype=bool)
    graph = disk_graph(pos, alive, 2.0)
    p = replace(p, position=pos, heading=rng.uniform(0, 6, 30), speed=rng.uniform(0, 1, 30), alive=alive,
                neighbours=graph, boundary=None)
    base = observe(p)
    for i in range(30):
        far = np.setdiff1d(np.arange(30), [i, *graph.indices[graph.indptr[i]:graph.indptr[i + 1]]])
        moved_pos = pos.copy()
        moved_pos[far] += rng.normal(0, 0.05, (len(far), 2))
        heading = p.heading.copy()
        heading[far] += 1.0
        moved = observe(replace(p, position=moved_pos, heading=heading))
        assert moved[i].tobytes() == base[i].tobytes()
