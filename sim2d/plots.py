"""Static matplotlib figures of a run, drawn off-screen (a bare Figure, no pyplot, no display)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure

from sim2d.geometry import world_walls
from sim2d.recorder import Trajectory
from sim2d.world import World


def plot_trajectories(world: World, traj: Trajectory, path: Path) -> None:
    """Robot paths (start: circle, end: filled disc), walls, boundaries and landmarks, as PNG."""
    fig = Figure(figsize=(7, 6), dpi=120)
    ax = fig.subplots()
    walls = world_walls(world)
    if len(walls.segments):
        ax.add_collection(LineCollection(walls.segments, colors="0.25", linewidths=2))
    for b in world.boundary:
        xs, ys = zip(*b.points, strict=True)
        ax.plot(xs, ys, color="tab:brown", lw=2, label=b.name or "boundary")
    for poly in walls.polygons:
        ax.fill(poly[:, 0], poly[:, 1], color="0.7")
    for lm in world.landmark:
        ax.plot(*lm.at, marker="*", ms=12, color="tab:red")
        ax.annotate(lm.name, lm.at, textcoords="offset points", xytext=(5, 5))
    pos = traj.position
    ax.plot(pos[:, :, 0], pos[:, :, 1], lw=0.8, alpha=0.8)
    ax.scatter(pos[0, :, 0], pos[0, :, 1], s=12, facecolors="none", edgecolors="0.3",
               label="start")
    alive = traj.alive[-1]
    ax.scatter(pos[-1, alive, 0], pos[-1, alive, 1], s=14, color="tab:blue", label="end")
    if (~alive).any():
        ax.scatter(pos[-1, ~alive, 0], pos[-1, ~alive, 1], s=30, marker="x", color="k",
                   label="failed")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(f"{world.name}: {world.controller.name}, {world.robots.count} robots, "
                 f"t = {traj.t[-1]:g} s")
    ax.legend(loc="best", fontsize=8)
    fig.tight_layout()
    fig.savefig(path)


def draw_coordination(ax, traj: Trajectory, title: str) -> None:
    """Each robot's coordination variable (heading, rad) against the control period."""
    values = traj.coordination if traj.coordination is not None else traj.heading
    k = np.arange(len(values))
    ax.plot(k, values, lw=0.9)
    ax.set_xlabel("iteration k (control periods)")
    ax.set_ylabel("coordination variable phi (rad)")
    ax.set_title(title)
    ax.grid(alpha=0.3)


def plot_coordination_pair(runs: list[tuple[str, Trajectory]], path: Path) -> None:
    """Side-by-side coordination plots of runs of one world (e.g. two weightings), as PNG."""
    fig = Figure(figsize=(5.2 * len(runs), 4.0), dpi=120)
    axes = fig.subplots(1, len(runs), sharey=True, squeeze=False)[0]
    for ax, (title, traj) in zip(axes, runs, strict=True):
        draw_coordination(ax, traj, title)
    fig.tight_layout()
    fig.savefig(path)
