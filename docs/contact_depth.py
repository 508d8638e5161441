"""How deep a diff_drive disc goes into a wall, against the model `sim2d check` holds worlds to
(docs/algorithms.md, "Contacts"): one robot of radius 0.15 m drives at a solid wall from a run-up
long enough to reach its top speed; the deepest it goes, over four start offsets within one step.

    .venv/bin/python docs/contact_depth.py
"""

from __future__ import annotations

import numpy as np

from sim2d.robots.diff_drive import DiffDrive
from sim2d.sim.space import build_space
from sim2d.types import Command, RobotSpec
from sim2d.world.geometry import WALL_RADIUS, Walls
from sim2d.world.resources import COLLISION_BIAS, COLLISION_SLOP, contact_depth

RADIUS = 0.15
LIMIT = 0.5 * RADIUS


def deepest(speed: float, accel: float, dt: float, start: float) -> float:
    """The deepest the disc goes into the wall (m), driving at it at `speed`."""
    spec = RobotSpec(radius=RADIUS, v_max=speed, w_max=3.0, accel_max=accel, wheel_speed_max=1e4)
    run_up = speed * speed / (2 * accel) + 3 * speed * dt + 0.5
    face = start + run_up
    wall = face + RADIUS + WALL_RADIUS
    model = DiffDrive(spec, np.array([[start, 0.0, 0.0]]), build_space(
        Walls(np.array([[[wall, -50.0], [wall, 50.0]]]), ("wall",), ())))
    model.set_command(Command(np.array([speed]), heading=np.array([0.0])), np.array([True]))
    depth = 0.0
    for _ in range(int((2 * speed / accel + 2.0) / dt) + 200):
        model.step_physics(dt)
        depth = max(depth, model.state().position[0, 0] - face)
    return depth


def main() -> None:
    fine = 1 / 160
    most = (LIMIT - COLLISION_SLOP) * (1 - COLLISION_BIAS**fine) / fine**2  # the largest accel_max allowed
    cases = [(0.8, 100.0, 1 / 60), (0.8, 100.0, 1 / 250), (2.0, 1000.0, fine), (4.5, 1000.0, 1 / 60),
             (4.5, 1000.0, 1 / 250), (12.0, most, fine), ((LIMIT - COLLISION_SLOP) / 2 * 60, 1000.0, 1 / 60),
             (4.5, 4.0, 1 / 60)]
    print("| v, m/s | accel_max, m/s^2 | dt, s | model, m | measured, m |")
    print("|---|---|---|---|---|")
    for speed, accel, dt in cases:
        measured = max(deepest(speed, accel, dt, x) for x in np.linspace(0, speed * dt, 4, endpoint=False))
        print(f"| {speed:.3g} | {accel:.3g} | 1/{1 / dt:.0f} | {max(contact_depth(speed, accel, dt)):.4f} | "
              f"{measured:.4f} |")


if __name__ == "__main__":
    main()
