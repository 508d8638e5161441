"""sim2d as the Robotarium: its Python API on sim2d's physics, and sim2d's laws as Robotarium experiments.

`import sim2d.robotarium as robotarium` in place of
`import rps.robotarium as robotarium` runs a Robotarium experiment script on
sim2d (`Robotarium`, `sim2d.robotarium.api`); `sim2d export robotarium`
writes a world's law as a script for the Robotarium
(`sim2d.robotarium.export`). docs/robotarium.md.
"""

from sim2d.robotarium.api import Robotarium

__all__ = ["Robotarium"]
