"""Regenerate the figures of docs/consensus.md: `.venv/bin/python docs/figures.py`."""

from __future__ import annotations

from pathlib import Path

from sim2d import load_world, simulate
from sim2d.plots import plot_coordination_pair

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


if __name__ == "__main__":
    IMG.mkdir(exist_ok=True)
    print(two_cliques_convergence())
