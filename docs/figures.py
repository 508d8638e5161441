"""Regenerate the figures of docs/consensus.md: `.venv/bin/python docs/figures.py`."""

from __future__ import annotations

from pathlib import Path

import imageio.v2 as imageio

from sim2d import load_world, simulate
from sim2d.plots import plot_coordination_pair
from sim2d.render import Frames, RenderOptions

IMG = Path(__file__).parent / "img"


def two_cliques_convergence(seed: int = 0) -> Path:
    """Heading convergence on the report's two-clique graph, uniform against cosine weights."""
    runs = []
    for weights in ("uniform", "cosine"):
        world = load_world("consensus_two_cliques",
                           [f"controller.weights={weights}", f"run.seed={seed}", "run.duration=125"])
        result = simulate(world)
        k = result.metrics["iterations_round4"]
        runs.append((f"{weights} weights: {k} iterations (round4)", result.trajectory))
    path = IMG / "two_cliques_convergence.png"
    plot_coordination_pair(runs, path)
    return path


def demo_frame(world_name: str = "consensus_random_66", at: float = 0.5) -> Path:
    """One frame of the README's main job, a fraction `at` of the way through the run."""
    world = load_world(world_name)
    traj = simulate(world).trajectory
    frames = Frames([(world, traj)], RenderOptions(width=960, height=540))
    path = IMG / "demo_frame.png"
    imageio.imwrite(path, frames.frame(round(at * (len(traj.t) - 1))))
    return path


if __name__ == "__main__":
    IMG.mkdir(exist_ok=True)
    print(two_cliques_convergence())
    print(demo_frame())
