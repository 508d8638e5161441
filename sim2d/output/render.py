"""Off-screen video of a recorded run: MP4 (imageio-ffmpeg, libx264) or GIF (pillow).

Rendering reads only the recorded trajectory, never a live simulation, so a
render that fails cannot lose or change a run's results. Frames are drawn by
matplotlib's Agg canvas on artists created once and updated in place, and
stream to imageio's writer one at a time: memory stays flat with run length.

What a frame shows: walls, boundaries, the corridor, landmarks, obstacles;
each robot as a disc of its true radius with a heading line; fading trails;
optionally each period's communication links as the run recorded them
(as delivered, lost links gone) and communication circles; for formation tasks each alive
robot's target point as recorded; a
title with the world, controller, weighting and the clock. Failed robots are
drawn grey with a cross; robots that have not joined yet are not drawn.
Frames are looked up by simulated time in the finest states recorded: the
control periods, or the states in between when the run recorded them
([run] frame_period shorter than T).
"""

from __future__ import annotations

import math
import os
import re
import sys
import tempfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import imageio.v2 as imageio
import numpy as np
import shapely
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import EllipseCollection, LineCollection
from matplotlib.figure import Figure
from matplotlib.font_manager import FontProperties
from matplotlib.lines import Line2D
from mpl_toolkits.axes_grid1.anchored_artists import AnchoredSizeBar

from sim2d.output.plots import draw_world, partition, power_partition, task_region
from sim2d.sim.ranging import ray_angles
from sim2d.types import Trajectory
from sim2d.world.events import arrival_periods
from sim2d.world.geometry import world_walls
from sim2d.world.schema import World

ROBOT_COLOURS = np.array([[0.12, 0.47, 0.71], [1.0, 0.50, 0.05], [0.17, 0.63, 0.17],
                          [0.84, 0.15, 0.16], [0.58, 0.40, 0.74], [0.55, 0.34, 0.29],
                          [0.89, 0.47, 0.76], [0.74, 0.74, 0.13], [0.09, 0.75, 0.81]])
FAILED_COLOUR = np.array([0.6, 0.6, 0.6])
SENSING_COLOUR = np.array([0.1, 0.5, 0.2])  # a covering task's sensing discs
FORMATS = (".mp4", ".gif")


class RenderError(RuntimeError):
    """A render could not be written (the run's results are untouched)."""


@dataclass(frozen=True)
class RenderOptions:
    """How a video looks: pixel size, frame rate, what is drawn."""

    width: int = 1280
    height: int = 720
    fps: float = 20.0
    trail: int = 40  # periods of fading trail; 0 for none
    links: bool = True
    comm: bool = False  # communication discs of radius R_c
    rays: bool = False  # the range sensor's rays, as recorded ([robots.range_sensor])
    labels: bool = False  # each robot's number beside it
    frame_period: float | None = None  # s of simulated time per frame (default: the world's)


@dataclass(frozen=True)
class Samples:
    """The recorded states a video is drawn from: the state rows (one per period, or per m-th with
    [run] record_every), or the finer frame rows."""

    t: np.ndarray
    position: np.ndarray
    heading: np.ndarray
    alive: np.ndarray
    per_period: int  # rows per control period

    @classmethod
    def of(cls, traj: Trajectory) -> Samples:
        """The finest states a trajectory holds."""
        if traj.frame_t is None:
            return cls(traj.t, traj.position, traj.heading, traj.alive, 1)
        per_period = (len(traj.frame_t) - 1) // max(1, len(traj.t) - 1)
        return cls(traj.frame_t, traj.frame_position, traj.frame_heading, traj.frame_alive,
                   max(1, per_period))

    def row(self, time: float) -> int:
        """The last row at or before `time` (the final row beyond the end)."""
        return int(np.clip(np.searchsorted(self.t, time + 1e-9, side="right") - 1, 0, len(self.t) - 1))


def frame_times(world: World, traj: Trajectory, frame_period: float | None) -> np.ndarray:
    """Simulated times shown as frames: every `frame_period` seconds, and always the last.

    A frame period finer than the recorded states is a RenderError telling
    how to record them.
    """
    samples = Samples.of(traj)
    every = world.run.record_every
    dt = world.run.control_period * every / samples.per_period
    period = frame_period or world.run.frame_period or dt
    if period < dt * (1 - 1e-9):
        how = ("run the world with [run] record_every = 1 to record every period" if every > 1 else
               f"run the world with [run] frame_period = {period} (sim2d run --frame-period) to record them")
        raise RenderError(f"frame period {period} s is finer than the recorded states (every {dt} s): {how}")
    idx = np.arange(0, len(samples.t), max(1, round(period / dt)))
    if idx[-1] != len(samples.t) - 1:
        idx = np.append(idx, len(samples.t) - 1)
    return samples.t[idx]


def _fit(centre: np.ndarray, size: np.ndarray, aspect: float) -> tuple[tuple, tuple]:
    size = size.copy()
    if size[0] / size[1] < aspect:
        size[0] = size[1] * aspect
    else:
        size[1] = size[0] / aspect
    half = size / 2
    return (centre[0] - half[0], centre[0] + half[0]), (centre[1] - half[1], centre[1] + half[1])


def follow_window(world: World, position: np.ndarray, alive: np.ndarray) -> tuple[np.ndarray, float]:
    """(window, margin): the (2,) size of a view that follows the team, and the margin it keeps.

    The window holds the team's largest extent over the run plus R_c (or the
    margin, 8 % of the extent and three robot radii, if larger) on every
    side, at least 1 m: a boundary or wall the robots sense stays in view.
    """
    team = np.array([np.ptp(p[a], axis=0) if a.any() else (0.0, 0.0)
                     for p, a in zip(position, alive, strict=True)]).max(axis=0)
    margin = 0.08 * team.max() + 3 * world.largest_radius
    return np.maximum(team + 2 * max(margin, world.comm_range), 1.0), margin


class Camera:
    """Axis limits per frame: a fixed view when the whole run fits, else one following the team.

    The fixed view holds every recorded position, and the walls, obstacles
    and landmarks within a window of them (whole), plus a margin of 8 % and
    three robot radii. A following window holds the team's largest extent
    plus R_c on every side (so a boundary or wall the robots sense is in
    view), centred on the alive robots each frame.
    """

    def __init__(self, world: World, samples: Samples, aspect: float) -> None:
        self.aspect = aspect
        pos = samples.position
        self.window, margin = follow_window(world, pos, samples.alive)
        everything = pos.reshape(-1, 2)
        lo, hi = everything.min(axis=0), everything.max(axis=0)
        # walls, obstacles and landmarks near the team are framed whole, never cut off
        walls = world_walls(world)
        near = np.vstack([walls.segments.reshape(-1, 2), *walls.polygons,
                          np.array([lm.at for lm in world.landmark]).reshape(-1, 2)])
        near = near[((near >= lo - self.window) & (near <= hi + self.window)).all(axis=1)]
        if len(near):
            everything = np.vstack([everything, near])
        lo, hi = everything.min(axis=0), everything.max(axis=0)
        whole = hi - lo + 2 * margin
        self.fixed = (_fit((lo + hi) / 2, whole, aspect)
                      if (whole <= 2 * self.window).all() else None)
        self.samples = samples

    def limits(self, i: int) -> tuple[tuple, tuple]:
        """(xlim, ylim) of recorded row i."""
        if self.fixed is not None:
            return self.fixed
        p, a = self.samples.position[i], self.samples.alive[i]
        p = p[a] if a.any() else p
        return _fit((p.min(axis=0) + p.max(axis=0)) / 2, self.window, self.aspect)


class RunDrawer:
    """The artists of one run on one axes, created once and updated in place."""

    def __init__(self, world: World, traj: Trajectory, options: RenderOptions, ax) -> None:
        self.world, self.options, self.ax = world, options, ax
        fig = ax.figure
        box = ax.get_position()
        self.aspect = (box.width * fig.get_figwidth()) / (box.height * fig.get_figheight())
        self.show(traj)
        ax.set_aspect("equal", adjustable="box")
        ax.set_axis_off()
        draw_world(ax, world)
        n = traj.position.shape[1]
        r = self.radius = world.per_robot("radius")
        self.arrives = arrival_periods(world)
        # a mixed team's robots are coloured by team, a team of one kind's one by one
        self.colours = ROBOT_COLOURS[(world.team_of if world.team else np.arange(n)) % len(ROBOT_COLOURS)]
        self.trails = LineCollection([], linewidths=1.2, zorder=2)
        self.links = LineCollection([], colors=[(0.3, 0.3, 0.3, 0.35)], linewidths=0.8, zorder=1)
        self.comm = EllipseCollection(np.full(n, 2 * world.comm_range), np.full(n, 2 * world.comm_range),
                                        np.zeros(n), units="xy", offsets=traj.position[0],
                                        offset_transform=ax.transData, facecolors="none",
                                        edgecolors=[(0.5, 0.5, 0.5, 0.3)], linewidths=0.6, zorder=1)
        self.discs = EllipseCollection(2 * r, 2 * r, np.zeros(n), units="xy",
                                       offsets=traj.position[0], offset_transform=ax.transData,
                                       edgecolors="black", linewidths=0.6, zorder=4)
        self.arrows = LineCollection([], colors="black", linewidths=1.2, zorder=5)
        self.failed = ax.scatter([], [], marker="x", s=40, color="black", zorder=6)
        self.goals = ax.scatter([], [], marker="+", s=60, color=(0.2, 0.2, 0.2), zorder=3)
        self.region = task_region(world)  # a covering task: its sensing discs and Voronoi cells too
        sensing = 2 * world.sensing_ranges
        self.sensing = EllipseCollection(sensing, sensing, np.zeros(n), units="xy", offsets=traj.position[0],
                                         offset_transform=ax.transData, linewidths=0.5, zorder=1)
        self.cells = LineCollection([], colors=[(0.45, 0.2, 0.6, 0.6)], linewidths=0.8, zorder=1)
        for artist in (self.trails, self.links, self.discs, self.arrows):
            ax.add_collection(artist)
        if self.region is not None:
            ax.add_collection(self.sensing)
            ax.add_collection(self.cells)
        if options.comm:
            ax.add_collection(self.comm)
        spec = world.robots.range_sensor
        self.rays = None
        if options.rays and spec is not None and traj.ranges is not None:
            self.ray_angles = ray_angles(spec.rays, spec.fov)
            self.rays = LineCollection([], colors=[(0.84, 0.15, 0.16, 0.45)], linewidths=0.6, zorder=2)
            ax.add_collection(self.rays)
        size = max(6.0, min(11.0, fig.bbox.width / 110))
        self.numbers = ([ax.text(0, 0, str(i), fontsize=0.8 * size, zorder=7, visible=False)
                         for i in range(n)] if options.labels else [])
        self.title = ax.set_title("", fontsize=size)
        self._legend(size)
        self._scale_bar(size)

    def _legend(self, size: float) -> None:
        """A key to what the frame draws beside the robots (the overlays on, targets, failures)."""
        grey = (0.3, 0.3, 0.3)
        items = [(self.options.links, Line2D([], [], color=grey, alpha=0.6, lw=0.8), "link"),
                 (self.options.comm, Line2D([], [], marker="o", ls="none", mfc="none", mec=grey, ms=9),
                  "communication range"),
                 (self.rays is not None, Line2D([], [], color=(0.84, 0.15, 0.16), alpha=0.6, lw=0.8),
                  "range-sensor rays"),
                 (self.region is not None, Line2D([], [], marker="o", ls="none", mfc=(*SENSING_COLOUR, 0.2),
                                                  mec=SENSING_COLOUR, ms=9),
                  f"sensing disc, {'power' if power_partition(self.world) else 'Voronoi'} cell"),
                 (self.traj.target is not None, Line2D([], [], marker="+", ls="none", color=grey, ms=8),
                  "target"),
                 (any(e.fail for e in self.world.event), Line2D([], [], marker="x", ls="none", color="black",
                                                                ms=7), "failed")]
        colour = ROBOT_COLOURS[np.arange(len(self.world.teams)) % len(ROBOT_COLOURS)]
        items += [(True, Line2D([], [], marker="o", ls="none", color=colour[t], ms=7),
                   f"{name} ({team.model})")  # a mixed team's teams, by colour
                  for t, (name, team) in enumerate(zip(self.world.team_names, self.world.teams, strict=True))
                  if self.world.team]
        shown = [(handle, label) for on, handle, label in items if on]
        if shown:
            self.ax.legend(*zip(*shown, strict=True), loc="upper right", fontsize=0.75 * size, framealpha=0.7)

    def _scale_bar(self, size: float) -> None:
        """A bar of a round length, lower left (the view's scale is the same in every frame)."""
        xlim, _ = self.camera.limits(0)
        want = (xlim[1] - xlim[0]) / 7
        step = 10.0 ** math.floor(math.log10(want))
        length = max(m * step for m in (1, 2, 5) if m * step <= want)
        self.ax.add_artist(AnchoredSizeBar(self.ax.transData, length, f"{length:g} m", "lower left",
                                           frameon=False, size_vertical=0, borderpad=1.0,
                                           fontproperties=FontProperties(size=0.8 * size)))

    def show(self, traj: Trajectory) -> None:
        """Draw from `traj` from now on (a run still going: its trajectory so far), the view fitted
        to it."""
        self.traj = traj
        self.samples = Samples.of(traj)
        self.camera = Camera(self.world, self.samples, self.aspect)

    def _label(self, i: int) -> str:
        c = self.world.controller
        params = ", ".join(f"{key}={value}" for key, value in c.params.items())
        digits = 1 if self.samples.per_period == 1 else 2
        period = self.traj.period[i // self.samples.per_period]
        return (f"{self.world.name}: {c.name}({params}), {self.world.model_label}\n"
                f"t = {self.samples.t[i]:.{digits}f} s, period {period}")

    def update(self, time: float) -> None:
        """Move every artist to the last recorded state at or before `time` (s)."""
        samples, opts = self.samples, self.options
        i = samples.row(time)
        row = i // samples.per_period  # the state row (links, ranges, targets) of sample row i
        period = self.traj.period[row]
        xlim, ylim = self.camera.limits(i)
        self.ax.set_xlim(*xlim)
        self.ax.set_ylim(*ylim)
        pos, alive, heading = samples.position[i], samples.alive[i], samples.heading[i]
        here = self.arrives <= period  # robots that have not joined are not drawn
        r = self.radius[:, None]
        colours = np.where(alive[:, None], self.colours, FAILED_COLOUR)
        self.discs.set_offsets(pos)
        self.discs.set_facecolor(np.column_stack([colours, here]))
        self.discs.set_edgecolor(np.column_stack([np.zeros((len(pos), 3)), here]))
        tip = pos + 1.6 * r * np.column_stack([np.cos(heading), np.sin(heading)])
        self.arrows.set_segments(np.stack([pos, tip], axis=1)[here])
        failed = here & ~alive
        self.failed.set_offsets(pos[failed] if failed.any() else np.empty((0, 2)))
        if opts.trail:
            start = samples.row(samples.t[i] - opts.trail * self.world.run.control_period)
            seg = np.stack([samples.position[start:i], samples.position[start + 1:i + 1]], axis=2)
            seg = seg.reshape(-1, 2, 2)  # (rows * robots, 2, 2), row-major
            age = np.repeat(np.arange(i - start), pos.shape[0])
            rgba = np.zeros((len(seg), 4))
            rgba[:, :3] = np.tile(self.colours, (i - start, 1))
            rgba[:, 3] = 0.8 * (age + 1) / max(1, i - start)
            self.trails.set_segments(seg)
            self.trails.set_color(rgba)
        if opts.links:
            links = self.traj.period_links(row)
            self.links.set_segments(np.stack([pos[links[:, 0]], pos[links[:, 1]]], axis=1))
        if opts.comm:
            self.comm.set_offsets(pos)
        if self.rays is not None:
            reading = self.traj.ranges[row]  # (n, rays), NaN for a robot not alive
            angle = heading[:, None] + self.ray_angles
            ends = pos[:, None] + reading[..., None] * np.stack([np.cos(angle), np.sin(angle)], axis=-1)
            seen = here & alive
            self.rays.set_segments(np.stack([np.broadcast_to(pos[:, None], ends.shape), ends], axis=2)[seen]
                                   .reshape(-1, 2, 2))
        for number, xy, shown, own in zip(self.numbers, pos, here, self.radius, strict=False):
            number.set_position(xy + 1.2 * own)
            number.set_visible(bool(shown))
        if self.region is not None:
            self._cover(pos, here & alive)
        if self.traj.target is not None:
            goal = self.traj.target[row]
            self.goals.set_offsets(goal[~np.isnan(goal[:, 0])])
        self.title.set_text(self._label(i))

    def _cover(self, pos: np.ndarray, shown: np.ndarray) -> None:
        """The shown robots' sensing discs and the edges of their cells in the task's region (`partition`)."""
        green = np.tile(SENSING_COLOUR, (len(pos), 1))
        self.sensing.set_offsets(pos)
        self.sensing.set_facecolor(np.column_stack([green, 0.12 * shown]))
        self.sensing.set_edgecolor(np.column_stack([green, 0.35 * shown]))
        if shown.sum() < 2:
            self.cells.set_segments([])
            return
        rings = [ring for cell in partition(self.world, pos, shown, self.region)
                 for part in shapely.get_parts(cell)
                 if isinstance(part, shapely.Polygon) for ring in (part.exterior, *part.interiors)]
        self.cells.set_segments([np.asarray(ring.coords) for ring in rings])



class Frames:
    """A figure of one or more runs side by side; `frame(t)` draws each at simulated time t."""

    def __init__(self, runs: list[tuple[World, Trajectory]], options: RenderOptions) -> None:
        dpi = 100
        self.fig = Figure(figsize=(options.width / dpi, options.height / dpi), dpi=dpi)
        self.canvas = FigureCanvasAgg(self.fig)
        width = 1.0 / len(runs)
        self.drawers = [
            RunDrawer(world, traj, options, self.fig.add_axes((i * width, 0.0, width, 0.9)))
            for i, (world, traj) in enumerate(runs)
        ]

    def frame(self, time: float) -> np.ndarray:
        """The (height, width, 3) uint8 image at simulated time `time` (s)."""
        for drawer in self.drawers:
            drawer.update(time)
        self.canvas.draw()
        return np.asarray(self.canvas.buffer_rgba())[..., :3].copy()


def open_writer(path: Path, fps: float):
    """A streaming imageio writer for MP4 (libx264, yuv420p) or GIF (looping), by the file's suffix.

    GIF goes through imageio's GIF-PIL writer, which writes each frame as it
    arrives; the newer pillow plugin keeps every frame until it closes. Its
    fast-octree quantizer is 3.5x faster here than the default median cut.
    """
    suffix = path.suffix.lower()
    if suffix == ".mp4":
        return imageio.get_writer(path, fps=fps, codec="libx264", quality=7, macro_block_size=1,
                                  pixelformat="yuv420p")
    if suffix == ".gif":
        return imageio.get_writer(path, format="GIF-PIL", mode="I", duration=1.0 / fps, loop=0,
                                  quantizer=2)
    raise RenderError(f"{path}: unknown video format {suffix!r} (expected {' or '.join(FORMATS)})")


@contextmanager
def _stderr_into(log) -> Iterator[None]:
    """Point file descriptor 2 at `log` for a moment (a subprocess started now writes its errors there)."""
    sys.stderr.flush()
    saved = os.dup(2)
    os.dup2(log.fileno(), 2)
    try:
        yield
    finally:
        os.dup2(saved, 2)
        os.close(saved)


CAUSES = re.compile(r"Permission denied|No space left on device|not divisible by 2|"
                    r"No such file or directory|Read-only file system|Disk quota exceeded")


def _cause(exc: Exception, log: str) -> str:
    """The one line that says why a render failed: ffmpeg's own words when it gave them."""
    lines = [ln.strip() for ln in log.splitlines() if ln.strip()]
    named = [ln for ln in lines if CAUSES.search(ln)] or [ln for ln in lines if "Error" in ln]
    if named:
        return re.sub(r"^\[[^]]*\]\s*", "", named[0])
    if isinstance(exc, OSError) and exc.strerror and exc.errno != 32:  # 32: the pipe, not the cause
        return exc.strerror
    return lines[-1] if lines else f"{type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''}"


def check_size(path: Path, options: RenderOptions) -> None:
    """An MP4 (yuv420p) needs an even width and height: refuse others before rendering."""
    if path.suffix.lower() == ".mp4" and (options.width % 2 or options.height % 2):
        raise RenderError(f"{path}: an MP4 needs an even width and height, got {options.width} x "
                          f"{options.height} (e.g. {options.width + options.width % 2} x "
                          f"{options.height + options.height % 2})")


def render_video(runs: list[tuple[World, Trajectory]], path: Path,
                 options: RenderOptions = RenderOptions(),
                 progress: Callable[[int], None] | None = None) -> int:
    """Write one run, or several side by side, as a video; returns the number of frames.

    Frames follow the longest run (a shorter one holds its last frame).
    Every failure is a RenderError naming the file and its cause in one line
    (ffmpeg's messages are caught, not printed).
    """
    path = Path(path)
    check_size(path, options)
    times = video_times(runs, options.frame_period)
    with tempfile.TemporaryFile(mode="w+") as log:
        try:
            frames = Frames(runs, options)
            with open_writer(path, options.fps) as writer:
                for done, time in enumerate(times, 1):
                    image = frames.frame(float(time))
                    if done == 1:  # the encoder starts with the first frame: its messages go to the log
                        with _stderr_into(log):
                            writer.append_data(image)
                    else:
                        writer.append_data(image)
                    if progress is not None:
                        progress(done)
        except RenderError:
            raise
        except Exception as exc:
            log.seek(0)
            raise RenderError(f"{path}: {_cause(exc, log.read())}") from exc
        log.seek(0)
        said = log.read()
        if CAUSES.search(said) or "Error" in said:  # the encoder failed as it finished the file
            raise RenderError(f"{path}: {_cause(RuntimeError('the encoder failed'), said)}")
    return len(times)


def video_times(runs: list[tuple[World, Trajectory]], frame_period: float | None) -> np.ndarray:
    """The frame times of a video of `runs`: those of the longest run."""
    world, traj = max(runs, key=lambda run: run[1].t[-1])
    return frame_times(world, traj, frame_period)
