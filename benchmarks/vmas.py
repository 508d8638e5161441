"""VMAS's side of the vector-env comparison: its own virtual environment and its navigation scenario.

VMAS (PyPI `vmas`, 1.5.2 when measured) is never a project dependency: it
is installed, with PyTorch's CPU build, into benchmarks/.venv-vmas on first
use, and runs in processes of its own, PyTorch on one thread.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

VENV = Path(__file__).parent / ".venv-vmas"
SCRIPT = """
import json, sys, time
import torch, vmas
torch.set_num_threads(1)
envs, steps = int(sys.argv[1]), int(sys.argv[2])
env = vmas.make_env("navigation", num_envs=envs, device="cpu", continuous_actions=True, seed=0, n_agents=6)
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


def vmas_seconds(envs: int, steps: int) -> float:
    """Seconds of `steps` steps of VMAS's navigation scenario (6 agents) over `envs` worlds, after one."""
    out = subprocess.run([str(vmas_python()), "-c", SCRIPT, str(envs), str(steps)], capture_output=True,
                         text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])["seconds"]
