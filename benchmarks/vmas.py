"""VMAS's side of the side-by-side benchmark: its own virtual environment and two of its worlds.

VMAS (PyPI `vmas`, 1.5.2 when measured) is never a project dependency: it
is installed, with PyTorch's CPU build, into benchmarks/.venv-vmas on first
use, and runs in processes of its own, PyTorch on one thread. Its worlds:

- `navigation`: VMAS's own scenario (holonomic point masses with
  collisions, 12-ray lidar, goals; a step of 0.1 s in 2 substeps);
- `diff_drive`: a scenario written here on VMAS's API, every agent with
  VMAS's differential-drive dynamics (`DiffDrive`, rk4) and collisions, no
  sensors, spawned at random in [-1, 1]^2; a step of 0.1 s in 6 substeps,
  so its physics step is sim2d's default 1/60 s.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

VENV = Path(__file__).parent / ".venv-vmas"
SCENARIOS = ("navigation", "diff_drive")
SCRIPT = """
import json, sys, time
import torch, vmas
from vmas.simulator.core import Agent, World
from vmas.simulator.dynamics.diff_drive import DiffDrive
from vmas.simulator.scenario import BaseScenario
from vmas.simulator.utils import ScenarioUtils
torch.set_num_threads(1)


class DiffDriveTeam(BaseScenario):
    def make_world(self, batch_dim, device, **kwargs):
        world = World(batch_dim, device, dt=0.1, substeps=6)
        for i in range(kwargs.pop("n_agents")):
            world.add_agent(Agent(name=f"robot_{i}", collide=True, u_range=[1.0, 1.0],
                                  dynamics=DiffDrive(world, integration="rk4")))
        return world

    def reset_world_at(self, env_index=None):
        ScenarioUtils.spawn_entities_randomly(self.world.agents, self.world, env_index,
                                              min_dist_between_entities=0.1,
                                              x_bounds=(-1, 1), y_bounds=(-1, 1))

    def reward(self, agent):
        return torch.zeros(self.world.batch_dim, device=self.world.device)

    def observation(self, agent):
        return torch.cat([agent.state.pos, agent.state.vel, agent.state.rot], dim=-1)


name, envs, agents, steps = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4])
scenario = DiffDriveTeam() if name == "diff_drive" else name
env = vmas.make_env(scenario, num_envs=envs, device="cpu", continuous_actions=True, seed=0, n_agents=agents)
env.reset()
actions = [[env.get_random_action(agent) for agent in env.agents] for _ in range(steps)]
env.step(actions[0])
started = time.perf_counter()
for a in actions:
    env.step(a)
print(json.dumps({"seconds": time.perf_counter() - started}))
"""


def vmas_python() -> Path:
    """The Python of VMAS's virtual environment, made (torch 2.13.0's CPU build, then vmas) on first use."""
    python = VENV / "bin" / "python"
    if not python.exists():
        subprocess.run([sys.executable, "-m", "venv", str(VENV)], check=True)
        subprocess.run([str(python), "-m", "pip", "install", "-q", "torch==2.13.0", "vmas"], check=True)
    return python


def vmas_seconds(scenario: str, envs: int, agents: int, steps: int) -> float:
    """Seconds of `steps` steps of VMAS's `scenario` (one of SCENARIOS) with `agents` agents over `envs`
    worlds, after one."""
    out = subprocess.run([str(vmas_python()), "-c", SCRIPT, scenario, str(envs), str(agents), str(steps)],
                         capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])["seconds"]
