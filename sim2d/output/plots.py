"""Static matplotlib figures of a run, drawn off-screen (a bare Figure, no pyplot, no display)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure

from sim2d.cells import power_cells
from sim2d.measure.blanket import coverage_series, distinct_points, voronoi_cells
from sim2d.types import Trajectory, covered_region
from sim2d.world.events import present
from sim2d.world.geometry import world_walls
from sim2d.world.loading import build_task
from sim2d.world.schema import World


def power_partition(world: World) -> bool:
    """Whether a world's robots share its region by power cells (a blanket task with `target = "power"`,
    a mixed team's) rather than by Voronoi cells."""
    return world.task.kind == "blanket" and world.task.params.get("target") == "power"


def partition(world: World, position: np.ndarray, shown: np.ndarray, region: Any) -> list[Any]:
    """The cells of the `shown` robots in a covering task's `region`: Voronoi cells, or the power cells
    of weights R_s^2 (`power_partition`)."""
    if power_partition(world):
        return power_cells(position[shown], world.sensing_ranges[shown] ** 2, region)
    return voronoi_cells(distinct_points(position[shown])[0], region)


def task_region(world: World):
    """The polygon a task covers, as the task says (`Task.region`), or None for a task without one."""
    return covered_region(build_task(world))


def draw_world(ax, world: World) -> None:
    """The static geometry: walls (arena, corridor, solid boundaries), boundaries as polylines
    (dashed when not solid), obstacles, named landmarks and a task's region (dotted)."""
    region = task_region(world)
    if region is not None:
        for ring in (region.exterior, *region.interiors):
            xs, ys = ring.xy
            ax.plot(xs, ys, color="#1b7837", lw=1.5, ls=":", zorder=1)
    walls = world_walls(world)
    if len(walls.segments):
        ax.add_collection(LineCollection(walls.segments, colors="0.25", linewidths=2.5, zorder=1))
    for b in world.boundary:
        xs, ys = zip(*b.points, strict=True)
        ax.plot(xs, ys, color="#8c510a", lw=3 if b.solid else 2, ls="-" if b.solid else "--",
                zorder=1, label=b.name or "boundary")
    for poly in walls.polygons:
        ax.fill(poly[:, 0], poly[:, 1], color="0.75", zorder=1)
    for lm in world.landmark:
        ax.plot(*lm.at, marker="*", ms=13, color="#d62728", zorder=3)
        ax.annotate(lm.name, lm.at, textcoords="offset points", xytext=(6, 6), fontsize=10)


def plot_trajectories(world: World, traj: Trajectory, path: Path,
                      size: tuple[int, int] = (840, 720)) -> None:
    """Robot paths (start: circle, end: filled disc), walls, boundaries and landmarks, framed on the
    team's paths (a margin of 8 % and three robot radii, and at least R_c, around them) rather than on
    the whole of a long boundary."""
    fig = Figure(figsize=(size[0] / 120, size[1] / 120), dpi=120)
    ax = fig.subplots()
    draw_world(ax, world)
    pos = traj.position
    ax.plot(pos[:, :, 0], pos[:, :, 1], lw=0.8, alpha=0.8)
    ax.scatter(pos[0, :, 0], pos[0, :, 1], s=12, facecolors="none", edgecolors="0.3",
               label="start")
    alive = traj.alive[-1]
    failed = present(world, traj.period[-1:])[0] & ~alive
    ax.scatter(pos[-1, alive, 0], pos[-1, alive, 1], s=14, color="tab:blue", label="end")
    if failed.any():
        ax.scatter(pos[-1, failed, 0], pos[-1, failed, 1], s=30, marker="x", color="k",
                   label="failed")
    seen = pos[traj.alive] if traj.alive.any() else pos[0]
    lo, hi = seen.min(axis=0), seen.max(axis=0)
    margin = max(0.08 * float((hi - lo).max()) + 3 * world.largest_radius, world.comm_range)
    ax.set_xlim(lo[0] - margin, hi[0] + margin)
    ax.set_ylim(lo[1] - margin, hi[1] + margin)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(f"{world.name}: {world.controller.name}, {world.team_size} robots, "
                 f"t = {traj.t[-1]:g} s")
    ax.legend(loc="best", fontsize=8)
    fig.tight_layout()
    fig.savefig(path)


def draw_coordination(ax, traj: Trajectory, title: str) -> None:
    """Each robot's coordination variable (heading, rad) against the control period."""
    values = traj.coordination if traj.coordination is not None else traj.heading
    ax.plot(traj.period, values, lw=0.9)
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


def _deployment(world: World, traj: Trajectory, row: int, path: Path, size: tuple[int, int]) -> None:
    fig = Figure(figsize=(size[0] / 100, size[1] / 100), dpi=100)
    ax = fig.subplots()
    draw_world(ax, world)
    k = int(traj.period[row])
    here = present(world, [k])[0]
    pos, heading, alive = traj.position[row][here], traj.heading[row][here], traj.alive[row][here]
    r = world.largest_radius
    ax.quiver(pos[alive, 0], pos[alive, 1], np.cos(heading[alive]), np.sin(heading[alive]),
              angles="xy", color="tab:green", width=0.004)
    ax.scatter(pos[alive, 0], pos[alive, 1], s=20, color="tab:blue", zorder=3)
    if (~alive).any():
        ax.scatter(pos[~alive, 0], pos[~alive, 1], marker="x", color="k", label="failed")
    pad = max(4 * r, 0.1 * max(np.ptp(pos[:, 0]), np.ptp(pos[:, 1]), 1e-9))
    ax.set_xlim(pos[:, 0].min() - pad, pos[:, 0].max() + pad)
    ax.set_ylim(pos[:, 1].min() - pad, pos[:, 1].max() + pad)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(f"{world.name}: deployment at t = {traj.t[row]:g} s (period {k})")
    fig.tight_layout()
    fig.savefig(path)


def write_figures(world: World, traj: Trajectory, out: Path, fmt: str = "png",
                  size: tuple[int, int] = (900, 700)) -> list[Path]:
    """The report's figures of a run: deployments, trajectories, a covering task's covered fraction
    over time, coordination, diagnostics."""
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    path = out / f"deployment_initial.{fmt}"
    _deployment(world, traj, 0, path, size)
    paths.append(path)
    path = out / f"trajectories.{fmt}"
    plot_trajectories(world, traj, path, size)
    paths.append(path)
    path = out / f"deployment_final.{fmt}"
    _deployment(world, traj, len(traj.t) - 1, path, size)
    paths.append(path)
    region = task_region(world)
    if region is not None:  # a covering task: its covered fraction over time
        fig = Figure(figsize=(size[0] / 100, size[1] / 100), dpi=100)
        ax = fig.subplots()
        ax.plot(traj.t, coverage_series(traj.position, traj.alive, region, world.sensing_range))
        ax.set_xlabel("t (s)")
        ax.set_ylabel("covered fraction of the region")
        ax.set_title(f"{world.name}: coverage by the sensing discs (R_s = {world.sensing_range:g} m)")
        ax.grid(alpha=0.3)
        fig.tight_layout()
        path = out / f"covered_fraction.{fmt}"
        fig.savefig(path)
        paths.append(path)
    fig = Figure(figsize=(size[0] / 100, size[1] / 100), dpi=100)
    draw_coordination(fig.subplots(), traj, f"{world.name}: coordination variables")
    fig.tight_layout()
    path = out / f"coordination.{fmt}"
    fig.savefig(path)
    paths.append(path)
    if traj.product_rank is not None:
        fig = Figure(figsize=(size[0] / 100, size[1] / 100), dpi=100)
        top, bottom = fig.subplots(2, 1, sharex=True)
        k = np.arange(1, len(traj.product_rank) + 1)
        top.step(k, traj.product_rank, where="post", color="tab:blue")
        top.set_ylabel("rank of W(k)...W(1)")
        top.set_title(f"{world.name}: products of weight matrices")
        bottom.semilogy(k, np.maximum(traj.product_kappa, 1e-300), label="kappa (proper)")
        bottom.semilogy(k, traj.product_nu, label="nu (improper: tends to 1 - max pi_j)")
        bottom.set_xlabel("iteration k (control periods)")
        bottom.set_ylabel("ergodicity coefficient")
        bottom.legend(fontsize=8)
        for ax in (top, bottom):
            ax.grid(alpha=0.3)
        fig.tight_layout()
        path = out / f"weight_products.{fmt}"
        fig.savefig(path)
        paths.append(path)
    return paths


def write_batch_figures(batch_dir: Path, out: Path, fmt: str = "png",
                        size: tuple[int, int] = (900, 700)) -> list[Path]:
    """A box plot per headline metric of the tasks over the grid cells of a batch, with counts."""
    from sim2d.output.results import read_results
    from sim2d.tasks import headline_metrics

    rows = read_results(batch_dir)
    grid_keys = sorted(k for k in rows[0] if k.startswith("grid."))
    cells: dict[str, list[dict]] = {}
    for r in rows:
        label = "\n".join(f"{k[5:]}={r[k]}" for k in grid_keys) or "all runs"
        cells.setdefault(label, []).append(r)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for metric in headline_metrics():
        if not any(r.get(metric) is not None for r in rows):
            continue
        data = [[r[metric] for r in group if r["status"] == "ok" and r.get(metric) is not None]
                for group in cells.values()]
        fig = Figure(figsize=(size[0] / 100, size[1] / 100), dpi=100)
        ax = fig.subplots()
        ax.boxplot([d if d else [np.nan] for d in data])
        ax.set_xticks(range(1, len(cells) + 1), [
            f"{label}\n{len(d)}/{len(group)} reached"
            for label, d, group in zip(cells, data, cells.values(), strict=True)], fontsize=8)
        ax.set_ylabel(metric)
        ax.set_title(f"{Path(batch_dir).name}: {metric} per grid cell")
        ax.grid(alpha=0.3, axis="y")
        fig.tight_layout()
        path = out / f"batch_{metric}.{fmt}"
        fig.savefig(path)
        paths.append(path)
    return paths
