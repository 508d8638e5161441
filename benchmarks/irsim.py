"""What the IR-SIM comparisons share: IR-SIM's own virtual environment and the constant-command scene.

IR-SIM (PyPI `ir-sim`) is never a project dependency: it is installed into
benchmarks/.venv-irsim on first use and runs in processes of its own.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np

from sim2d.types import Command, Perception

VENV = Path(__file__).parent / ".venv-irsim"
IRSIM_PLUGIN = Path(__file__)  # the plugin file whose `irsim:Constant` the benchmark worlds name
SPEED, TURN_RATE = 0.5, 0.05  # the scenario's constant commands (m/s, rad/s)


def irsim_python() -> Path:
    """The Python of IR-SIM's virtual environment, made (and ir-sim installed) on first use."""
    python = VENV / "bin" / "python"
    if not python.exists():
        subprocess.run([sys.executable, "-m", "venv", str(VENV)], check=True)
        subprocess.run([str(python), "-m", "pip", "install", "-q", "ir-sim"], check=True)
    return python


def irsim_seconds(script: str, work: Path) -> float:
    """Run `script` (which prints {"seconds": ...} last) with IR-SIM's Python in `work`; the seconds."""
    out = subprocess.run([str(irsim_python()), "-c", script], cwd=work, capture_output=True,
                         text=True, check=True, env={"MPLBACKEND": "Agg"})
    return json.loads(out.stdout.strip().splitlines()[-1])["seconds"]


class Constant:
    """Constant commands v = 0.5 m/s, w = 0.05 rad/s for every robot (the scenario's)."""

    lockstep = True  # the same command for every robot: one call serves a batch's worlds

    def reset(self, n: int, rng: np.random.Generator) -> None:
        """No state."""

    def step(self, perception: Perception) -> Command:
        """The same command for every robot."""
        return Command(np.full(perception.n, SPEED), turn_rate=np.full(perception.n, TURN_RATE))
