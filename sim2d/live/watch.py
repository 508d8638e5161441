"""A run driven from elsewhere, shown on the live page: a learning environment's `render_mode="human"`.

`Watch(world, note)` serves the live page (`sim2d.live.server`, the same token
and origin rules) the first time it is shown a Simulation, prints its URL
on stderr, and from then on publishes the newest period of whatever
Simulation it is shown (a new episode is a new scene). The page draws it
as it draws a live run; its controls that would steer the run are refused
with `note` (by default: a learner's actions drive it). The run is never slowed:
the page draws the newest period it can.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from typing import Any

from sim2d.live.frames import row, scene, states
from sim2d.sim.simulation import Simulation
from sim2d.world.schema import World

WATCHING = "a learner drives this run: the page only watches it"


class Watch:
    """The live page of a Simulation stepped by someone else (see the module docstring)."""

    def __init__(self, world: World, note: str = WATCHING) -> None:
        self.world = world
        self.note = note
        self.publish: Callable[[str, Any], None] = lambda kind, data: None
        self.last_scene: dict | None = None
        self.last_row: bytes | None = None
        self.server = None
        self.closed = False
        self._sim: Simulation | None = None

    def show(self, sim: Simulation) -> None:
        """Publish `sim`'s current period (and its scene, when it is a new run); nothing once closed."""
        if self.closed:
            return
        obs = sim.observation
        if sim is not self._sim:
            self._sim = sim
            self.last_scene = scene(self.world, sim.task, obs) | {"speed": 0, "paused": False}
            self.names = self.last_scene["metrics"]
            self.publish("scene", self.last_scene)
        self.last_row = row(self.world, obs, states(self.world, obs), self.names)
        if self.server is None:
            from sim2d.live.server import LiveServer

            self.server = LiveServer(self).start()
            print(f"sim2d: watching {self.world.name} at {self.server.url}", file=sys.stderr, flush=True)
        self.publish("row", self.last_row)

    def command(self, op: str, **args: Any) -> None:
        """From the page: nothing steers a run driven from elsewhere."""
        self.publish("refused", self.note)

    def close(self) -> None:
        """Stop serving the page (for good)."""
        self.closed = True
        if self.server is not None:
            self.server.close()
            self.server = None
