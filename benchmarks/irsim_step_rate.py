"""Simulated robot-seconds per wall second: sim2d against IR-SIM (issue 7).

Scenario, the same in both: N differential-drive robots of radius 0.2 m on a
grid in a 100 m x 100 m arena (x in [12, 88] m, y in [2, 78] m, all heading
0), constant commands v = 0.5 m/s, w = 0.05 rad/s for 20 s of simulated
time. Every robot drives the same 10 m circle from its own start, so the
team moves in lockstep and nothing touches. IR-SIM (its own venv, see
benchmarks/irsim.py): step 0.1 s, the commands given to `env.step` for
every robot, no display. sim2d: the physical `diff_drive` model at its
default physics step (1/60 s, inside the arena's walls) and the
`ideal_unicycle` model, each with a control period of 0.1 s (IR-SIM's step:
every period pays for sensing, the neighbour search, the controller and
recording) and of 1 s (sim2d's default and the report's T; the commands
are constant, so the control period changes only how often the team is
sensed and commanded: the 60 physics steps a second are the same), and
`diff_drive` at T = 0.1 s with its physics step at IR-SIM's 0.1 s too
(`phys T=0.1 dt=0.1`: one physics step a period). Like for like with
IR-SIM are the columns at T = 0.1 s: one command and one sensing a robot
every 0.1 s in both, and with dt = 0.1 s also one integration step (IR-SIM
integrates the unicycle kinematically, sim2d's pymunk bodies collide);
`ideal T=0.1` is the closest workload (kinematic, but sim2d also builds
the neighbour graph and records every period). Only the stepping loops are
timed (set-up excluded in both): IR-SIM's `env.step` loop, and sim2d's run
loop over periods 2..K. Median of 3 interleaved rounds after a warm-up. At
N = 10 also a batch of 64 such worlds run in lockstep
(`Batch(world, seeds=range(64))`, diff_drive at dt = 1/60 s, T = 1 s
and T = 0.1 s), its robot-seconds counting every world. Targets:
diff_drive >= 10x IR-SIM at N = 100 and 300; ideal_unicycle >= 100x; at
N = 10, diff_drive T = 1 s >= 4x alone and >= 20x as a batch of 64
(issue 12), T = 0.1 s >= 5x alone and >= 30x as a batch of 64 (issue 32).
Run: python -m benchmarks.irsim_step_rate
"""

from __future__ import annotations

import math
import tempfile
from pathlib import Path

import numpy as np

from benchmarks.common import report, timed_run
from benchmarks.irsim import IRSIM_PLUGIN, SPEED, TURN_RATE, irsim_seconds
from sim2d.world.loading import validate_world

SIZES = (10, 100, 300)
BATCH = 64  # worlds in lockstep at N = 10
STEP = 0.1
STEPS = 200

SCENE = """world:
  height: 100
  width: 100
  step_time: {step}
  sample_time: {step}
robot:
  - number: {n}
    distribution: {{name: 'manual'}}
    kinematics: {{name: 'diff'}}
    shape: {{name: 'circle', radius: 0.2}}
    state: {states}
    vel_max: [1.0, 1.0]
"""

IRSIM_RUN = """
import json, time, numpy as np, irsim
env = irsim.make('scene.yaml', display=False)
n = len(env.robot_list)
action = [np.array([[{v}], [{w}]])] * n
ids = list(range(n))
t0 = time.perf_counter()
for _ in range({steps}):
    env.step(action, action_id=ids)
print(json.dumps({{"seconds": time.perf_counter() - t0}}))
"""


def grid(n: int) -> list[list[float]]:
    """n start poses [x, y, 0] on a grid in [12, 88] x [2, 78]."""
    cols = math.ceil(math.sqrt(n))
    rows = math.ceil(n / cols)
    xs = np.linspace(12.0, 88.0, cols)
    ys = np.linspace(2.0, 78.0, max(rows, 2))[:rows]
    return [[float(xs[i % cols]), float(ys[i // cols]), 0.0] for i in range(n)]


def irsim_step_seconds(n: int, work: Path) -> float:
    """Wall time of IR-SIM's stepping loop, in a fresh process of its own venv."""
    (work / "scene.yaml").write_text(SCENE.format(step=STEP, n=n, states=grid(n)))
    return irsim_seconds(IRSIM_RUN.format(v=SPEED, w=TURN_RATE, steps=STEPS), work)


def world_for(n: int, model: str, control_period: float, physics_dt: float | None = None):
    """The scenario as a sim2d world (at the model's default physics step unless given)."""
    doc = {
        "run": {"duration": STEPS * STEP, "control_period": control_period,
                **({} if physics_dt is None else {"physics_dt": physics_dt})},
        "arena": {"min": [0.0, 0.0], "max": [100.0, 100.0]},
        "robots": {"count": n, "model": model, "radius": 0.2, "comm_range": 2.0, "v_max": 1.0,
                   "w_max": 1.0, "deploy": {"poses": grid(n)}},
        "controller": {"name": "irsim:Constant"},
    }
    return validate_world(doc, f"irsim-steps-{n}", plugins=[IRSIM_PLUGIN])


def sim2d_seconds(world) -> tuple[float, int]:
    """Wall time of sim2d's run loop over periods 2..K, and the number of periods it covers."""
    return timed_run(world)[:2]


# (model, control period, physics step: None for the default 1/60 s)
CONFIGS = [*((model, T, None) for model in ("diff_drive", "ideal_unicycle") for T in (STEP, 1.0)),
           ("diff_drive", STEP, STEP)]
TARGETS = {1.0: (4, 20), STEP: (5, 30)}  # at N = 10, diff_drive at dt = 1/60 s: (alone, batch of 64)


def main() -> None:
    work = Path(tempfile.mkdtemp())
    rows, verdicts = [], []
    for n in SIZES:
        runs = {"IR-SIM": lambda n=n: (irsim_step_seconds(n, work), STEPS)}
        worlds = {config: world_for(n, *config) for config in CONFIGS}
        runs |= {config: lambda w=w: sim2d_seconds(w) for config, w in worlds.items()}
        if n == SIZES[0]:
            for T in TARGETS:
                batch_world = worlds["diff_drive", T, None]
                runs["batch", T] = lambda w=batch_world: timed_run(w, list(range(BATCH)))[:2]
        for run in runs.values():  # warm-up (and IR-SIM's venv on first use)
            run()
        rates: dict = {name: [] for name in runs}
        for _ in range(3):
            for name, run in runs.items():
                seconds, periods = run()
                period = STEP if name == "IR-SIM" else name[1]
                rates[name].append((BATCH if name[0] == "batch" else 1) * n * periods * period / seconds)
        rate = {name: float(np.median(r)) for name, r in rates.items()}
        ir = rate.pop("IR-SIM")
        for T, (alone_target, batch_target) in TARGETS.items():
            if ("batch", T) in rate:
                batched = rate.pop(("batch", T)) / ir
                alone = rate["diff_drive", T, None] / ir
                verdicts.append(
                    f"N = {n}, diff_drive, T = {T:g} s: {alone:.2f}x IR-SIM alone "
                    f"({'met' if alone >= alone_target else 'NOT met'}, target {alone_target}x), "
                    f"{batched:.2f}x as a batch of {BATCH} "
                    f"({'met' if batched >= batch_target else 'NOT met'}, target {batch_target}x)")
        rows.append([n, ir, *rate.values(), *(r / ir for r in rate.values())])
        if n >= 100:
            for (model, T, dt), r in rate.items():
                target = 10 if model == "diff_drive" else 100
                step = "" if dt is None else f", dt = {dt:g} s"
                verdicts.append(f"N = {n}, {model}, T = {T:g} s{step}: {r / ir:.2f}x IR-SIM "
                                f"({'met' if r / ir >= target else 'NOT met'}, target {target}x)")
    names = [f"{'phys' if m == 'diff_drive' else 'ideal'} T={T:g}{'' if dt is None else f' dt={dt:g}'}"
             for m, T, dt in CONFIGS]
    report("irsim_step_rate",
           f"N diff-drive robots r = 0.2 m on a grid in 100 m x 100 m, v = {SPEED} m/s, "
           f"w = {TURN_RATE} rad/s, {STEPS * STEP:g} s simulated; IR-SIM step {STEP} s; sim2d "
           "diff_drive (phys) at dt = 1/60 s (or dt as given) and ideal_unicycle, control period T; "
           "robot-seconds per wall second of the stepping loops, then the ratios to IR-SIM; median of 3 "
           "interleaved rounds after a warm-up",
           ["N", "IR-SIM", *names, *(f"{name} / IR-SIM" for name in names)], rows)
    print(*verdicts, sep="\n")


if __name__ == "__main__":
    main()
