"""How links fail: the `[network]` loss models, line of sight and bandwidth.

A period's links are those of the radio graph (the disk graph of R_c, or
the fixed topology, joined by the Voronoi neighbours of a law that hears
them). Of those, in this order:

1. `line_of_sight = true`: a link whose segment between the two robots'
   centres meets a solid obstacle polygon (touching counts) or comes within
   a wall's half-thickness of a solid wall segment is lost.
2. The loss model loses each remaining link for the period:
   - `"iid"`: independently with probability `dropout`.
   - `"distance"`: a link of length d is delivered with probability
     p(d) = 1 / (1 + exp((d - d_half) / w)), `half_distance` d_half and
     `fade` w: the logistic "transitional region" in which packet
     reception falls from near 1 to near 0 (Zuniga & Krishnamachari 2004).
   - `"gilbert_elliott"`: each link is a two-state Markov chain, good or
     bad, turning bad with probability `good_to_bad` per period and good
     again with `bad_to_good`; a good link loses the period with
     probability `loss_good`, a bad one with `loss_bad` (Gilbert 1960,
     Elliott 1963). Its mean delivery rate is
     (1 - pi_B)(1 - loss_good) + pi_B (1 - loss_bad), with
     pi_B = good_to_bad / (good_to_bad + bad_to_good), and a bad spell
     lasts 1 / bad_to_good periods on average. A link keeps its state
     while it stays in range; a link that comes (back) into range starts
     from the chain's stationary distribution.
3. `bandwidth = k`: the links are taken shortest first (`bandwidth_order =
   "nearest"`) or in a random order (`"random"`), and each is kept while
   both its robots have fewer than k kept links: every robot receives at
   most k messages a period, and links stay undirected (a robot hears
   those that hear it, as the laws' weights assume).

Every draw comes from the world's network generator, so each seed of a
batch has its own channel. docs/algorithms.md, "How links fail", measures
each against i.i.d. dropout of the same mean delivery rate.
"""

from __future__ import annotations

import numpy as np
import shapely

from sim2d.world.geometry import WALL_RADIUS, Walls
from sim2d.world.schema import Network


def delivery_probability(length: np.ndarray, half_distance: float, fade: float) -> np.ndarray:
    """The `"distance"` model's probability that a link of `length` delivers a period."""
    with np.errstate(over="ignore"):
        return 1.0 / (1.0 + np.exp((length - half_distance) / fade))


def gilbert_elliott_rate(good_to_bad: float, bad_to_good: float, loss_good: float, loss_bad: float
                         ) -> float:
    """The mean delivery rate of a Gilbert-Elliott link in its stationary distribution."""
    bad = good_to_bad / (good_to_bad + bad_to_good)
    return (1.0 - bad) * (1.0 - loss_good) + bad * (1.0 - loss_bad)


class LineOfSight:
    """Which links the solid walls and obstacles of a world block."""

    def __init__(self, walls: Walls) -> None:
        self.polygons = shapely.STRtree([shapely.Polygon(p) for p in walls.polygons])
        self.walls = shapely.STRtree(shapely.linestrings(walls.segments))

    def blocked(self, start: np.ndarray, end: np.ndarray) -> np.ndarray:
        """Whether each segment start[k]-end[k] ((m, 2) each) meets a solid polygon or wall."""
        out = np.zeros(len(start), dtype=bool)
        if not len(start):
            return out
        lines = shapely.linestrings(np.stack([start, end], axis=1))
        out[self.polygons.query(lines, predicate="intersects")[0]] = True
        out[self.walls.query(lines, predicate="dwithin", distance=WALL_RADIUS)[0]] = True
        return out


class GilbertElliott:
    """The good or bad state of each link of a team of n robots, kept between periods."""

    def __init__(self, spec: Network, n: int) -> None:
        self.good_to_bad, self.bad_to_good = spec.good_to_bad, spec.bad_to_good
        self.loss_good, self.loss_bad = spec.loss_good, spec.loss_bad
        self.stationary_bad = self.good_to_bad / (self.good_to_bad + self.bad_to_good)
        self.n = n
        self.keys = np.empty(0, dtype=np.int64)  # last period's links, i * n + j (i < j), sorted
        self.bad = np.empty(0, dtype=bool)

    def delivered(self, i: np.ndarray, j: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """Move each link's chain one period on and draw whether it delivers (links i[k] < j[k])."""
        keys = i.astype(np.int64) * self.n + j
        at = np.minimum(np.searchsorted(self.keys, keys), max(len(self.keys) - 1, 0))
        known = (self.keys[at] == keys) if len(self.keys) else np.zeros(len(keys), dtype=bool)
        turn, lose = rng.random(len(keys)), rng.random(len(keys))
        was_bad = known & self.bad[at] if len(self.keys) else known
        bad = np.where(~known, turn < self.stationary_bad,
                       np.where(was_bad, turn >= self.bad_to_good, turn < self.good_to_bad))
        order = np.argsort(keys)
        self.keys, self.bad = keys[order], bad[order]
        return lose >= np.where(bad, self.loss_bad, self.loss_good)


def bandwidth_kept(i: np.ndarray, j: np.ndarray, length: np.ndarray, n: int, k: int, order: str,
                   rng: np.random.Generator) -> np.ndarray:
    """Which links i[m]-j[m] a bandwidth of k keeps: taken shortest first or in a random order, each
    kept while both its robots have fewer than k kept links."""
    ranked = np.argsort(length, kind="stable") if order == "nearest" else rng.permutation(len(i))
    count = np.zeros(n, dtype=np.int64)
    kept = np.zeros(len(i), dtype=bool)
    for m in ranked.tolist():
        a, b = i[m], j[m]
        if count[a] < k and count[b] < k:
            kept[m] = True
            count[a] += 1
            count[b] += 1
    return kept
