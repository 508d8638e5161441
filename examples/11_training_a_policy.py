"""11 Training a policy: PPO (Stable-Baselines3) learns heading consensus, one policy every robot runs.

Needs the train extra beside PyTorch's CPU build (docs/learning.md):
`pip install torch==2.13.0 -e '.[train]'`. It trains one shared policy on
the PettingZoo env (each robot an agent with its own observation, SuperSuit
making the team a vector of agents), then scores it over 20 evaluation
seeds against random actions and against the world's own consensus law.
"""

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import supersuit
import torch
from _short import SHORT
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.utils import set_random_seed

from sim2d.controllers import CONTROLLERS
from sim2d.envs import parallel_env
from sim2d.sim.simulation import run_rngs

WORLD = "consensus_random_66"
SET = ["robots.count=10", "run.duration=10", "robots.deploy.connected=true",  # 20 periods of 0.5 s
       "robots.model=diff_drive", "robots.w_max=1.0"]  # turning takes time: 0.5 rad a period at most
STEPS = 4_096 if SHORT else 300_000  # agent-steps of training
CHECKS = 2 if SHORT else 12  # evaluations along the way (the training curve)
SEEDS = range(1000, 1003 if SHORT else 1020)  # evaluation seeds (training draws its starts from 2**32)

torch.set_num_threads(1)


def score(policy, action="turn_rate", units="normalised"):
    """Mean and standard deviation of the team's episode return, and the median final heading spread
    (rad), over the evaluation seeds; `policy(env)` gives the function from a period's observations
    to its actions."""
    returns, spreads = [], []
    for seed in SEEDS:
        env = parallel_env(WORLD, set=SET, flat=True, action=action, units=units)
        observations, _ = env.reset(seed=seed)
        act = policy(env)
        total = 0.0
        while env.agents:
            observations, reward, *_ = env.step(act(observations))
            total += sum(reward.values())
        returns.append(total)
        spreads.append(env.sim.result().metrics["heading_spread"])
    return float(np.mean(returns)), float(np.std(returns)), float(np.median(spreads))


def learned(env):
    """The shared policy: each robot acts on its own observation."""
    return lambda observations: {a: model.predict(o, deterministic=True)[0] for a, o in observations.items()}


def random_actions(env):
    """Uniform in the action box, drawn from a generator of the episode's seed."""
    rng = np.random.default_rng(env.run_seed)
    return lambda observations: {a: rng.uniform(-1, 1, 2).astype(np.float32) for a in observations}


def the_law(env):
    """The world's controller on the perception the simulation hands it, its speeds and headings as
    actions (physical units)."""
    world = env.world
    law = CONTROLLERS.get(world.controller.name)(**world.controller.params)
    law.reset(world.team_size, run_rngs(world.with_seed(env.run_seed))[2])

    def act(observations):
        c = law.step(env.sim.observation.perception)
        return {a: np.array([c.speed[i], c.heading[i]]) for i, a in enumerate(env.possible_agents)
                if a in observations}
    return act


class Curve(BaseCallback):
    """The evaluation return from the start, every STEPS / CHECKS agent-steps (at a rollout's start: after the
    update before it)."""

    def __init__(self):
        super().__init__()
        self.points = []

    def _on_step(self):
        return True

    def _on_rollout_start(self):
        if self.num_timesteps >= len(self.points) * STEPS // CHECKS:
            self.points.append((self.num_timesteps, score(learned)[0]))
            print(f"  {self.num_timesteps:>7} agent-steps: return {self.points[-1][1]:.1f}", flush=True)


agents = supersuit.pettingzoo_env_to_vec_env_v1(parallel_env(WORLD, set=SET, flat=True))
agents = supersuit.concat_vec_envs_v1(agents, 8, num_cpus=0, base_class="stable_baselines3")  # 8 teams of 10
agents.venv.reset(seed=0)  # team i's episodes from seed i on (SuperSuit's SB3 wrapper cannot seed itself)
set_random_seed(0)  # the policy's initial weights and action noise
model = PPO("MlpPolicy", agents, n_steps=64, batch_size=512, learning_rate=3e-4, device="cpu", verbose=0)
curve = Curve()
model.learn(STEPS, callback=curve)

curve.points.append((model.num_timesteps, score(learned)[0]))  # after the last update
rows = [("learned (PPO)", score(learned)), ("random actions", score(random_actions)),
        ("the world's law", score(the_law, action="heading", units="physical"))]
print(f"\n{len(SEEDS)} evaluation seeds, {STEPS} agent-steps of training:")
print("| policy | episode return (mean +- sd) | final heading spread (median, rad) |")
print("|---|---|---|")
for name, (mean, sd, spread) in rows:
    print(f"| {name} | {mean:.1f} +- {sd:.1f} | {spread:.3f} |")

steps, returns = zip(*curve.points, strict=True)
fig, ax = plt.subplots(figsize=(6, 3.5))
ax.plot(steps, returns, "o-", label="learned (PPO), deterministic")
for name, (mean, _, _) in rows[1:]:
    ax.axhline(mean, ls="--", color="grey" if name.startswith("random") else "green", label=name)
ax.set(xlabel="agent-steps of training", ylabel=f"episode return ({len(SEEDS)} seeds)",
       title="Heading consensus, 10 diff_drive robots")
ax.legend()
fig.tight_layout()
Path("renders").mkdir(exist_ok=True)
fig.savefig("renders/11_training_curve.png", dpi=120)
print("wrote renders/11_training_curve.png")
