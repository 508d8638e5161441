"""GIF saving rate of sim2d against IR-SIM on an equivalent 20-robot scene (issue 5).

Scenario: 20 differential-drive robots of radius 0.2 m on a 5 x 4 grid (2 m
by 3 m apart) in a 20 m square, constant commands v = 0.5 m/s,
w = 0.05 rad/s, 100 steps of 0.1 s, saved as a GIF of about 800 x 800
pixels. IR-SIM (PyPI `ir-sim`) runs in its own virtual environment, made
here under benchmarks/.venv-irsim on first use, never a project dependency:
`irsim.make(..., save_ani=True)`, step + render per frame, `env.end()` to
write the GIF. sim2d simulates with `ideal_unicycle` and renders with
`render_video`. Both times include simulating. Target: sim2d >= 3x IR-SIM's
frames per second. Run: python -m benchmarks.irsim_render
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np

from benchmarks.common import report
from benchmarks.irsim import IRSIM_PLUGIN, irsim_seconds
from sim2d.output.render import RenderOptions, render_video
from sim2d.sim.simulation import simulate
from sim2d.world.loading import validate_world

FRAMES = 100
GRID = [(1.0 + 2.0 * c, 1.0 + 3.0 * r) for r in range(4) for c in range(5)]

SCENE = """world:
  height: 20
  width: 20
  step_time: 0.1
  sample_time: 0.1
robot:
  - number: 20
    distribution: {{name: 'manual'}}
    kinematics: {{name: 'diff'}}
    shape: {{name: 'circle', radius: 0.2}}
    state: {states}
    goal: [[19, 19, 0]]
    behavior: {{name: 'dash'}}
    vel_max: [0.5, 0.05]
"""

IRSIM_RUN = """
import json, sys, time, irsim
t0 = time.perf_counter()
env = irsim.make('scene.yaml', save_ani=True, display=False)
for _ in range({frames}):
    env.step()
    env.render(0.0)
env.end(ending_time=0.0, ani_name='bench')
print(json.dumps({{"seconds": time.perf_counter() - t0}}))
"""


def irsim_gif_seconds(work: Path) -> float:
    """Wall time of IR-SIM simulating and saving the GIF, in a fresh process of its own venv."""
    states = [[x, y, 0.0] for x, y in GRID]
    (work / "scene.yaml").write_text(SCENE.format(states=states))
    return irsim_seconds(IRSIM_RUN.format(frames=FRAMES), work)


def sim2d_seconds(work: Path) -> float:
    """Wall time of sim2d simulating the scene and rendering the GIF."""
    start = time.perf_counter()
    doc = {
        "run": {"duration": (FRAMES - 1) * 0.1, "control_period": 0.1},
        "arena": {"min": [0, 0], "max": [20, 20]},
        "robots": {"count": 20, "model": "ideal_unicycle", "radius": 0.2, "comm_range": 2.5,
                   "deploy": {"poses": [[x, y, 0.0] for x, y in GRID]}},
        "controller": {"name": "irsim:Constant"},
    }
    world = validate_world(doc, "bench-irsim", plugins=[IRSIM_PLUGIN])
    render_video([(world, simulate(world).trajectory)], work / "sim2d.gif",
                 RenderOptions(width=800, height=800, fps=10))
    return time.perf_counter() - start


def main() -> None:
    work = Path(tempfile.mkdtemp())
    irsim_gif_seconds(work)  # warm-up (and the venv on first use)
    sim2d_seconds(work)
    times = {"irsim": [], "sim2d": []}
    for _ in range(3):
        times["irsim"].append(irsim_gif_seconds(work))
        times["sim2d"].append(sim2d_seconds(work))
    t_ir, t_s2 = (float(np.median(times[k])) for k in ("irsim", "sim2d"))
    report("irsim_render", f"20 robots, {FRAMES} frames, GIF about 800 x 800, simulation "
           "included; median of 3 interleaved rounds after a warm-up",
           ["simulator", "frames/s"], [["IR-SIM", FRAMES / t_ir], ["sim2d", FRAMES / t_s2]])
    print(f"sim2d / IR-SIM = {t_ir / t_s2:.2f} (target >= 3)")


if __name__ == "__main__":
    main()
