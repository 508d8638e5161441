"""A robot model of your own (example 05): the ideal unicycle, reaching only half the commanded speed."""

import numpy as np

from sim2d.robots import IdealUnicycle
from sim2d.types import Command


class Sluggish(IdealUnicycle):
    """Worn motors: every commanded speed is halved before the ideal kinematics apply it."""

    def advance(self, command, alive, T, substeps, samples=1):
        """Half the speed, the same heading."""
        halved = Command(np.asarray(command.speed) * 0.5, heading=command.heading,
                         turn_rate=command.turn_rate)
        return super().advance(halved, alive, T, substeps, samples)
