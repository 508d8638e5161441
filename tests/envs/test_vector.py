"""The lockstep vector env: Gymnasium's vector API, seeds, next-step autoreset, and every
sub-environment equal to its own central env."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space
from gymnasium.wrappers.vector import RecordEpisodeStatistics

from sim2d.envs import ENV_ID, central_env, vector_env
from sim2d.world.loading import resolve_world


def _same(a, b) -> bool:
    """Observations equal bit for bit (dicts key by key)."""
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    return np.asarray(a).tobytes() == np.asarray(b).tobytes()


def test_the_vector_env_has_gymnasiums_batched_spaces_and_next_step_autoreset():
    envs = vector_env("sweep_line", 3, set=["run.duration=5"])
    single = central_env("sweep_line", set=["run.duration=5"])
    assert envs.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    assert envs.single_observation_space == single.observation_space
    assert envs.single_action_space == single.action_space
    assert envs.observation_space == batch_space(single.observation_space, 3)
    assert envs.action_space == batch_space(single.action_space, 3)
    obs, info = envs.reset(seed=0)
    assert envs.observation_space.contains(obs)
    assert len(set(info["seed"].tolist())) == 3  # SeedSequence children: distinct
    again, _ = vector_env("sweep_line", 3, set=["run.duration=5"]).reset(seed=0)
    assert _same(obs, again)


@pytest.mark.parametrize("model", ["ideal_unicycle", "diff_drive"])
def test_every_sub_env_is_its_central_env_across_autoresets(model):
    """Five periods an episode, twelve steps: two autoresets. Each sub-environment's observations,
    rewards and flags equal a central env's started at the same seed with the same actions, its
    later episodes drawn from the same generator."""
    overrides = ["run.duration=5", f"robots.model={model}"]
    envs = vector_env("sweep_line", 4, set=overrides)
    singles = [central_env("sweep_line", set=overrides) for _ in range(4)]
    obs, info = envs.reset(seed=7)
    expected = [env.reset(seed=int(s))[0] for env, s in zip(singles, info["seed"], strict=True)]
    rng = np.random.default_rng(0)
    ended = np.zeros(4, dtype=bool)
    resets = 0
    for _ in range(12):
        for i in range(4):
            assert _same({k: v[i] for k, v in obs.items()}, expected[i])
        actions = rng.uniform(-1, 1, envs.action_space.shape).astype(np.float32)
        obs, reward, terminated, truncated, info = envs.step(actions)
        for i, env in enumerate(singles):
            if ended[i]:  # next-step autoreset: this step started its next episode
                expected[i], first = env.reset()
                assert first["seed"] == info["seed"][i]
                assert reward[i] == 0 and not terminated[i] and not truncated[i]
                resets += 1
                continue
            expected[i], r, term, trunc, _ = env.step(actions[i])
            assert (reward[i], terminated[i], truncated[i]) == (r, term, trunc)
        ended = terminated | truncated
    assert resets == 8


def test_the_vector_env_works_under_gymnasiums_vector_wrappers_and_make_vec():
    envs = RecordEpisodeStatistics(gymnasium.make_vec(ENV_ID, num_envs=2, vectorization_mode="vector_entry_point",
                                                      world="sweep_line", set=["run.duration=3"]))
    envs.reset(seed=1)
    finished = []
    for _ in range(8):
        *_, info = envs.step(envs.action_space.sample())
        if "episode" in info:
            finished += info["episode"]["l"][info["_episode"]].tolist()
    assert finished == [3, 3, 3, 3]  # two episodes each of three steps, counted across autoresets


def _crowded_join(tmp_path) -> str:
    """A world where a robot joins at t = 2 s in the middle of 66 standing robots: for some seeds a
    robot stands where it joins, and that run ends at the join (a fault)."""
    text = resolve_world("consensus_random_66").read_text()
    text = text.replace('model = "ideal_unicycle"', 'model = "diff_drive"').replace("duration = 50.0", "duration = 4.0")
    text += "\n[[event]]\nat = 2.0\njoin = [[1.25, 1.25, 0.0]]\n"
    path = tmp_path / "crowded_join.toml"
    path.write_text(text)
    return str(path)


def test_a_sub_env_that_faults_starts_again_alone_and_the_others_run_on(tmp_path):
    world = _crowded_join(tmp_path)
    faults = {}
    for seed in range(24):
        env = central_env(world)
        env.reset(seed=seed)
        for _ in range(8):
            *_, truncated, info = env.step(np.zeros(env.action_space.shape, np.float32))
            if truncated:
                break
        faults[seed] = "error" in info
    bad = [s for s, f in faults.items() if f][:2]
    good = [s for s, f in faults.items() if not f][:2]
    assert len(bad) == 2 and len(good) == 2
    seeds = [good[0], bad[0], good[1], bad[1]]
    envs = vector_env(world, 4)
    singles = [central_env(world) for _ in range(4)]
    obs, _ = envs.reset(seed=seeds)
    expected = [env.reset(seed=s)[0] for env, s in zip(singles, seeds, strict=True)]
    zero = np.zeros(envs.action_space.shape, np.float32)
    ended = np.zeros(4, dtype=bool)
    for step in range(12):
        for i in range(4):
            assert _same({k: v[i] for k, v in obs.items()}, expected[i])
        obs, reward, terminated, truncated, info = envs.step(zero)
        for i, env in enumerate(singles):
            if ended[i]:
                expected[i], _ = env.reset()
                continue
            expected[i], r, term, trunc, single_info = env.step(zero[i])
            assert (reward[i], terminated[i], truncated[i]) == (r, term, trunc)
            assert ("error" in single_info) == bool(info.get("_error", np.zeros(4, bool))[i])
        if step == 3:  # period 4, t = 2 s, the join: the two crowded runs end there, the others go on
            assert truncated.tolist() == [False, True, False, True]
            assert "joins at (1.25, 1.25) on robot" in info["error"][1]
        if step == 4:  # the two start again, as a batch of their own
            assert envs.batches == 2
        ended = terminated | truncated
