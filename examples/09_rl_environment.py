"""09 A learning environment: the world as a PettingZoo ParallelEnv, one agent per robot."""

from _short import periods

from sim2d import load_world
from sim2d.envs import parallel_env

env = parallel_env(load_world("sweep_line", [periods(300)]))
observations, infos = env.reset(seed=0)
print(len(env.agents), "agents; observation", env.observation_space("robot_0").shape,
      "action", env.action_space("robot_0"))
total = 0.0
while env.agents:  # a random policy (replace it with yours)
    actions = {agent: env.action_space(agent).sample() for agent in env.agents}
    observations, rewards, terminations, truncations, infos = env.step(actions)
    total += sum(rewards.values())
print("summed reward", round(total, 2), "; the run:", env.sim.result().metrics["formation_error"])
