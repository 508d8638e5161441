"""Frames per second of sim2d's renderer against a bare matplotlib-Agg + imageio loop; memory.

Scenario: 100 ideal robots (Vicsek consensus, v = 0.5 m/s, R_c = 1.5 m) in a
10 m square, 300 recorded periods, a 1280x720 MP4 (libx264) with 40-period
fading trails and radio links. The bare loop draws the same artists (discs
of the true radius, heading lines, trails, links) on one Agg canvas and
streams them to the same writer, with none of sim2d's machinery: the limit.
Target (issue 5): sim2d >= 0.8 of the bare rate. Memory: peak RSS of a
2,000-frame render against a 200-frame one (MP4 and GIF, 640x360), each in a
fresh process: flat means streaming. Run: python -m benchmarks.render_rate
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import EllipseCollection, LineCollection
from matplotlib.figure import Figure

from benchmarks.common import median_times, report
from sim2d.output.render import ROBOT_COLOURS, RenderOptions, open_writer, render_video
from sim2d.sim.network import disk_graph
from sim2d.world.loading import validate_world

TRAIL = 40


def world_and_run(periods: int):
    """The benchmark world, simulated for `periods` control periods."""
    from sim2d.sim.simulation import simulate

    doc = {
        "run": {"duration": periods * 0.5, "control_period": 0.5},
        "robots": {"count": 100, "model": "ideal_unicycle", "radius": 0.1, "comm_range": 1.5,
                   "speed": 0.5, "deploy": {"region": [[0, 0], [10, 0], [10, 10], [0, 10]]}},
        "controller": {"name": "consensus", "rule": "vicsek"},
    }
    world = validate_world(doc, "bench-render")
    return world, simulate(world).trajectory


def sim2d_render(world, traj, path: Path) -> float:
    start = time.perf_counter()
    render_video([(world, traj)], path, RenderOptions(trail=TRAIL))
    return time.perf_counter() - start


def bare_render(world, traj, path: Path) -> float:
    """The same artists, updated in place on one Agg canvas, streamed to the same writer."""
    start = time.perf_counter()
    fig = Figure(figsize=(12.8, 7.2), dpi=100)
    canvas = FigureCanvasAgg(fig)
    ax = fig.add_axes((0, 0, 1, 0.9))
    ax.set_aspect("equal")
    ax.set_axis_off()
    lo, hi = traj.position.reshape(-1, 2).min(0), traj.position.reshape(-1, 2).max(0)
    ax.set_xlim(lo[0] - 1, hi[0] + 1)
    ax.set_ylim(lo[1] - 1, hi[1] + 1)
    n, r = traj.position.shape[1], world.robots.radius
    colours = ROBOT_COLOURS[np.arange(n) % len(ROBOT_COLOURS)]
    trails = LineCollection([], linewidths=1.2)
    links = LineCollection([], colors=[(0.3, 0.3, 0.3, 0.35)], linewidths=0.8)
    discs = EllipseCollection(np.full(n, 2 * r), np.full(n, 2 * r), np.zeros(n), units="xy",
                              offsets=traj.position[0], offset_transform=ax.transData,
                              facecolors=colours, edgecolors="black", linewidths=0.6)
    arrows = LineCollection([], colors="black", linewidths=1.2)
    for a in (trails, links, discs, arrows):
        ax.add_collection(a)
    title = ax.set_title("")
    with open_writer(path, 20.0) as writer:
        for k in range(len(traj.t)):
            pos, heading = traj.position[k], traj.heading[k]
            discs.set_offsets(pos)
            arrows.set_segments(np.stack([pos, pos + 1.6 * r * np.column_stack(
                [np.cos(heading), np.sin(heading)])], axis=1))
            s = max(0, k - TRAIL)
            seg = np.stack([traj.position[s:k], traj.position[s + 1:k + 1]], axis=2).reshape(-1, 2, 2)
            rgba = np.zeros((len(seg), 4))
            rgba[:, :3] = np.tile(colours, (k - s, 1))
            rgba[:, 3] = 0.8 * (np.repeat(np.arange(k - s), n) + 1) / max(1, k - s)
            trails.set_segments(seg)
            trails.set_color(rgba)
            g = disk_graph(pos, np.ones(n, dtype=bool), world.comm_range)
            rows = np.repeat(np.arange(n), np.diff(g.indptr))
            up = rows < g.indices
            links.set_segments(np.stack([pos[rows[up]], pos[g.indices[up]]], axis=1))
            title.set_text(f"t = {traj.t[k]:.1f} s, period {k}")
            canvas.draw()
            writer.append_data(np.asarray(canvas.buffer_rgba())[..., :3].copy())
    return time.perf_counter() - start


def peak_rss(periods: int, suffix: str) -> float:
    """Peak RSS (MiB) of a fresh process that simulates and renders `periods` frames."""
    code = ("import sys, tempfile, pathlib; from benchmarks.common import peak_rss_mib;"
            "from benchmarks.render_rate import *;"
            f"w, t = world_and_run({periods});"
            f"p = pathlib.Path(tempfile.mkdtemp()) / 'v{suffix}';"
            "render_video([(w, t)], p, RenderOptions(width=640, height=360, trail=TRAIL));"
            "print(peak_rss_mib())")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return float(out.stdout.strip().splitlines()[-1])


def main() -> None:
    world, traj = world_and_run(299)  # 300 recorded periods: 300 frames
    tmp = Path(tempfile.mkdtemp())
    t_sim, t_bare = median_times([lambda: sim2d_render(world, traj, tmp / "a.mp4"),
                                  lambda: bare_render(world, traj, tmp / "b.mp4")], repeats=3)
    frames = len(traj.t)
    rows = [["sim2d render_video", frames / t_sim], ["bare Agg + imageio loop", frames / t_bare]]
    report("render_rate", "300 frames, 1280x720 MP4, 100 robots, trails and links; median of 3 "
           "interleaved rounds after a warm-up", ["renderer", "frames/s"], rows)
    print(f"ratio sim2d / bare = {t_bare / t_sim:.2f} (target >= 0.8)")
    memory = {}
    for suffix in (".mp4", ".gif"):
        small, large = peak_rss(199, suffix), peak_rss(1999, suffix)
        print(f"peak RSS {suffix}: 200 frames {small:.0f} MiB, 2,000 frames {large:.0f} MiB "
              f"(ratio {large / small:.2f}; the trajectory itself grows by "
              f"{1800 * 100 * 8 * 7 / 2**20:.0f} MiB)")
        memory[suffix] = {"rss_200_frames_mib": small, "rss_2000_frames_mib": large}
    (Path(__file__).parent / "results" / "render_memory.json").write_text(json.dumps(memory) + "\n")


if __name__ == "__main__":
    main()
