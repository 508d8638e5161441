"""A controller of your own (example 04): each robot heads for the centre of itself and its neighbours."""

import numpy as np

from sim2d.types import Command


class Centroid:
    """Rendezvous by local averaging: robot i moves toward the mean position of {i} and its neighbours."""

    message = ("position",)  # what each robot sends its neighbours

    def __init__(self, speed: float = 0.05) -> None:
        self.speed = speed

    def reset(self, n, rng):
        """No state."""

    def step(self, p):
        """One period for every robot at once, along the edges of the neighbour graph only."""
        g = p.neighbours
        rows = np.repeat(np.arange(p.n), np.diff(g.indptr))
        centre = p.position.copy()
        np.add.at(centre, rows, p.position[g.indices])
        step = centre / (np.diff(g.indptr) + 1.0)[:, None] - p.position
        return Command(speed=np.minimum(self.speed, np.hypot(*step.T) / p.T),
                       heading=np.arctan2(step[:, 1], step[:, 0]))
