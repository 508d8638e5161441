"""Regenerate the figures of the README and docs/: `.venv/bin/python docs/figures.py`."""

from __future__ import annotations

from pathlib import Path

import imageio.v2 as imageio

from sim2d import load_world, simulate
from sim2d.output.plots import plot_coordination_pair
from sim2d.output.render import Frames, RenderOptions, render_video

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


MAIN_JOB = ("sweep_arbitrary", ["robots.model=diff_drive"])  # the README's main job


def demo_frame(at: float = 0.4) -> Path:
    """One frame of the README's main job, a fraction `at` of the way through the run."""
    world = load_world(*MAIN_JOB)
    traj = simulate(world).trajectory
    frames = Frames([(world, traj)], RenderOptions(width=960, height=540))
    path = IMG / "demo_frame.png"
    imageio.imwrite(path, frames.frame(at * traj.t[-1]))
    return path


COVERAGE_GIFS = {"sweep_line": 10, "sweep_turn": 25, "sweep_worst_angle": 25, "sweep_arbitrary": 25,
                 "sweep_failure": 15, "sweep_join": 15, "barrier_landmarks": 8, "corridor_sweep": 6,
                 "sweep_obstacle": 10, "barrier_obstacle": 8, "corridor_obstacles": 6}


def coverage_gifs() -> list[Path]:
    """A small GIF of every coverage world (seed 0, as shipped), for docs/coverage.md."""
    paths = []
    for name, frame_period in COVERAGE_GIFS.items():
        world = load_world(name)
        path = IMG / f"{name}.gif"
        render_video([(world, simulate(world).trajectory)], path,
                     RenderOptions(width=480, height=300, fps=15, frame_period=frame_period, trail=20))
        paths.append(path)
    return paths


if __name__ == "__main__":
    IMG.mkdir(exist_ok=True)
    print(two_cliques_convergence())
    print(demo_frame())
    print(*coverage_gifs(), sep="\n")
