"""Off-screen rendering: videos that decode, frames that show robots where they are, no lost runs."""

from __future__ import annotations

import itertools
import json
from dataclasses import replace
from pathlib import Path

import imageio.v2 as imageio
import numpy as np
import pytest
from PIL import Image

from sim2d import load_world, simulate
from sim2d.cli import main
from sim2d.output.render import ROBOT_COLOURS, Frames, RenderError, RenderOptions, render_video
from sim2d.output.results import read_trajectory, read_world, write_run
from tests.conftest import make_world

SMALL = RenderOptions(width=320, height=240, fps=10)


@pytest.fixture(scope="module")
def barrier():
    world = load_world("barrier_landmarks", ["run.duration=40"])
    return world, simulate(world).trajectory


@pytest.mark.parametrize("suffix", [".mp4", ".gif"])
def test_video_decodes_with_one_frame_per_recorded_period(barrier, tmp_path, suffix):
    world, traj = barrier
    path = tmp_path / f"v{suffix}"
    count = render_video([(world, traj)], path, SMALL)
    assert count == len(traj.t) == 41
    frames = imageio.mimread(path, memtest=False)
    assert len(frames) == 41
    assert frames[0].shape[:2] == (240, 320)
    assert np.abs(frames[0].astype(int) - frames[-1].astype(int)).sum() > 0  # robots moved


def test_frame_period_sets_the_frame_count(barrier, tmp_path):
    world, traj = barrier
    opts = RenderOptions(width=320, height=240, frame_period=5.0)
    assert render_video([(world, traj)], tmp_path / "v.mp4", opts) == 9  # t = 0, 5, ..., 40


@pytest.mark.parametrize("model", ["ideal_unicycle", "diff_drive"])
def test_frames_finer_than_the_control_period_are_recorded_without_changing_the_run(model):
    sets = ["run.duration=12", f"robots.model={model}"]
    plain = simulate(load_world("sweep_line", sets)).trajectory
    fine = simulate(load_world("sweep_line", [*sets, "run.frame_period=0.25"])).trajectory
    for name, array in plain.arrays().items():
        assert np.array_equal(array, getattr(fine, name)), name  # the run itself is unchanged
    assert plain.frame_t is None and len(fine.frame_t) == 12 * 4 + 1
    assert np.allclose(fine.frame_t, np.arange(49) * 0.25)
    assert np.array_equal(fine.frame_position[::4], plain.position)
    # between periods the robots are part of the way along each period's motion
    step = np.linalg.norm(plain.position[1:] - plain.position[:-1], axis=2)
    part = np.linalg.norm(fine.frame_position[2::4] - plain.position[:-1], axis=2)
    moving = step > 1e-3
    assert moving.sum() > 20 and (part[moving] < step[moving]).all() and (part[moving] > 0).all()
    if model == "ideal_unicycle":  # on the straight step, half-way at j = 2 of 4
        assert np.allclose(part, 0.5 * step)


def test_a_video_at_a_quarter_period_has_four_frames_per_period(tmp_path):
    world = load_world("sweep_line", ["run.duration=10", "run.frame_period=0.25"])
    traj = simulate(world).trajectory
    assert render_video([(world, traj)], tmp_path / "v.gif", SMALL) == 41
    assert render_video([(world, traj)], tmp_path / "v.gif", replace(SMALL, frame_period=0.5)) == 21
    plain = load_world("sweep_line", ["run.duration=10"])
    with pytest.raises(RenderError, match=r"frame period 0.25 s is finer than the recorded states"):
        render_video([(plain, simulate(plain).trajectory)], tmp_path / "w.gif",
                     replace(SMALL, frame_period=0.25))


def test_run_frame_period_flag_records_the_frames_it_renders(tmp_path):
    out = tmp_path / "run"
    assert main(["run", "sweep_line", "--out", str(out), "--quiet", "--no-plot", "--set",
                 "run.duration=5", "--frame-period", "0.5", "--render", str(tmp_path / "v.gif")]) == 0
    assert len(imageio.mimread(tmp_path / "v.gif")) == 11
    assert len(read_trajectory(out).frame_t) == 11


def test_a_robot_is_drawn_at_the_pixel_its_position_maps_to(small_doc):
    small_doc["robots"].update(count=1, radius=0.3, deploy={"poses": [[1.0, 2.0, 0.0]]})
    world = make_world(small_doc)
    traj = simulate(world).trajectory
    frames = Frames([(world, traj)], RenderOptions(width=400, height=300, trail=0, links=False))
    for k in (0, len(traj.t) - 1):
        image = frames.frame(traj.t[k])
        ax = frames.drawers[0].ax
        # a point half a radius behind the centre: inside the disc, clear of the heading line
        behind = traj.position[k, 0] - 0.5 * 0.3 * np.array([np.cos(traj.heading[k, 0]),
                                                             np.sin(traj.heading[k, 0])])
        x, y = ax.transData.transform(behind)
        pixel = image[round(image.shape[0] - y), round(x)]
        assert np.allclose(pixel / 255, ROBOT_COLOURS[0], atol=0.05), (k, pixel)
        x, y = ax.transData.transform(traj.position[k, 0] + np.array([0.0, 0.9]))
        assert (image[round(image.shape[0] - y), round(x)] == 255).all()  # background


def test_a_robot_is_drawn_only_once_it_has_joined():
    world = load_world("sweep_join", ["run.duration=502"])
    traj = simulate(world).trajectory
    frames = Frames([(world, traj)], RenderOptions(width=640, height=360, trail=0, links=False))
    seen = []
    for t in (499.0, 500.0):
        image = frames.frame(t)
        x, y = frames.drawers[0].ax.transData.transform(traj.position[500, 6] - [0.05, 0.0])
        seen.append(image[round(image.shape[0] - y), round(x)] / 255)
    assert np.allclose(seen[0], 1.0)  # background where the robot will appear
    assert np.allclose(seen[1], ROBOT_COLOURS[6], atol=0.05)


@pytest.mark.parametrize("suffix", [".gif", ".mp4"])
def test_frames_stream_to_the_file_while_rendering(barrier, tmp_path, monkeypatch, suffix):
    import sim2d.output.render as render

    path = tmp_path / f"v{suffix}"
    sizes = []
    real = render.open_writer

    class Spy:
        def __init__(self, writer):
            self.writer = writer

        def __enter__(self):
            self.writer.__enter__()
            return self

        def __exit__(self, *exc):
            return self.writer.__exit__(*exc)

        def append_data(self, frame):
            self.writer.append_data(frame)
            sizes.append(path.stat().st_size if path.exists() else 0)

    monkeypatch.setattr(render, "open_writer", lambda p, fps: Spy(real(p, fps)))
    world, traj = barrier
    render_video([(world, traj)], path, SMALL)
    assert len(sizes) == len(traj.t)
    if suffix == ".gif":  # every frame is on disk before the next is drawn
        assert all(b > a for a, b in itertools.pairwise(sizes))
    else:  # ffmpeg writes as it goes, in chunks
        assert 0 < sizes[len(sizes) // 2] < path.stat().st_size


def test_unknown_format_is_a_render_error(barrier, tmp_path):
    world, traj = barrier
    with pytest.raises(RenderError, match="unknown video format"):
        render_video([(world, traj)], tmp_path / "v.avi", SMALL)


def test_a_failed_render_keeps_the_run_and_exits_non_zero(tmp_path, capsys, monkeypatch):
    out = tmp_path / "run"
    calls = []

    def failing(self, time):
        calls.append(time)
        if len(calls) > 3:
            raise MemoryError("the canvas ran out of memory")
        return np.zeros((240, 320, 3), dtype=np.uint8)

    monkeypatch.setattr(Frames, "frame", failing)
    code = main(["run", "barrier_landmarks", "--out", str(out), "--quiet", "--no-plot", "--width", "320",
                 "--height", "240", "--set", "run.duration=20", "--render", str(tmp_path / "v.mp4")])
    assert code == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "render failed" in err and "the canvas ran out of memory" in err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "ok" and (out / "trajectory.npz").stat().st_size > 0


def test_a_video_that_cannot_be_written_is_refused_before_the_run(tmp_path, capsys):
    out = tmp_path / "run"
    blocked = tmp_path / "blocked"
    blocked.write_text("a file, not a folder")
    for video, width, message in ((blocked / "v.mp4", "320", "exists and is not a folder"),
                                  (tmp_path / "v.mp4", "301", "an MP4 needs an even width and height, got 301 x 200"),
                                  (tmp_path / "v.avi", "320", "unknown video format '.avi'")):
        code = main(["run", "barrier_landmarks", "--out", str(out), "--quiet", "--width", width,
                     "--height", "200", "--render", str(video)])
        err = capsys.readouterr().err
        assert code == 2 and err.count("\n") == 1 and message in err, err
        assert not out.exists()


def test_render_and_figures_of_finished_runs(tmp_path, capsys):
    a, b = tmp_path / "a", tmp_path / "b"
    for out, gain in ((a, 0.5), (b, 1.0)):
        world = load_world("barrier_landmarks", ["run.duration=20", f"controller.gain={gain}",
                                                 "diagnostics.weight_matrices=false"])
        write_run(simulate(world), out)
    assert read_world(a).controller.params["gain"] == 0.5
    video = tmp_path / "ab.mp4"
    assert main(["render", str(a), str(b), "--out", str(video), "--width", "640",
                 "--height", "240", "--quiet"]) == 0
    assert imageio.get_reader(video).get_data(0).shape == (240, 640, 3)
    assert main(["figures", str(a), "--width", "500", "--height", "400"]) == 0
    written = sorted(Path(a / "figures").glob("*.png"))
    assert [p.stem for p in written] == ["coordination", "deployment_final",
                                         "deployment_initial", "trajectories"]
    for p in written:
        assert Image.open(p).size == (500, 400) and p.stat().st_size > 5000


def test_weight_product_figure_for_diagnostic_runs(tmp_path):
    world = load_world("consensus_complete_12")
    write_run(simulate(world), tmp_path)
    assert main(["figures", str(tmp_path), "--format", "svg"]) == 0
    svg = (tmp_path / "figures" / "weight_products.svg").read_text()
    assert "rank of W(k)" in svg


def test_links_and_targets_are_drawn_as_the_run_recorded_them(small_doc):
    small_doc["robots"]["comm_range"] = 10.0  # a complete graph of 10 links ...
    small_doc["network"] = {"dropout": 0.5}  # ... of which the run drops about half
    traj = simulate(make_world(small_doc)).trajectory
    counts = np.diff(traj.link_offsets)
    assert (counts * 2 == traj.neighbour_count.sum(axis=1)).all()
    assert counts.min() < 10  # links were dropped, and the video must not draw them
    frames = Frames([(make_world(small_doc), traj)], SMALL)
    drawer = frames.drawers[0]
    for k in range(len(traj.t)):
        drawer.update(traj.t[k])
        drawn = {tuple(sorted(map(tuple, np.round(seg, 9)))) for seg in drawer.links.get_segments()}
        pos = np.round(traj.position[k], 9)
        assert drawn == {tuple(sorted([tuple(pos[i]), tuple(pos[j])])) for i, j in traj.period_links(k)}
    barrier = load_world("barrier_landmarks", ["run.duration=10"])
    traj = simulate(barrier).trajectory
    drawer = Frames([(barrier, traj)], SMALL).drawers[0]
    drawer.update(traj.t[5])
    assert np.array_equal(drawer.goals.get_offsets(), traj.target[5])


def test_a_covering_task_s_video_draws_the_sensing_discs_and_the_voronoi_cells():
    from sim2d.measure.blanket import voronoi_cells
    from sim2d.output.plots import task_region

    world = load_world("blanket_lloyd", ["run.duration=5"])
    traj = simulate(world).trajectory
    drawer = Frames([(world, traj)], SMALL).drawers[0]
    drawer.update(traj.t[-1])
    assert np.array_equal(drawer.sensing.get_offsets(), traj.position[-1])
    assert (drawer.sensing.get_facecolor()[:, 3] > 0).all()
    cells = voronoi_cells(traj.position[-1], task_region(world))
    assert len(drawer.cells.get_segments()) == sum(1 + len(c.interiors) for c in cells)
    barrier = load_world("barrier_landmarks", ["run.duration=2"])
    other = Frames([(barrier, simulate(barrier).trajectory)], SMALL).drawers[0]
    assert other.sensing not in other.ax.collections and other.cells not in other.ax.collections


def test_the_figures_of_a_covering_run_plot_its_covered_fraction_over_time(tmp_path):
    run = tmp_path / "run"
    result = simulate(load_world("blanket_lloyd", ["run.duration=10"]))
    write_run(result, run)
    assert main(["figures", str(run), "--width", "500", "--height", "400"]) == 0
    written = sorted(p.stem for p in Path(run / "figures").glob("*.png"))
    assert "covered_fraction" in written and len(written) == 5
    assert Image.open(run / "figures" / "covered_fraction.png").size == (500, 400)


def test_rays_numbers_a_scale_bar_and_a_key_are_drawn_as_asked():
    """`--ranges` draws each alive robot's recorded rays to their readings, `--comm` the
    communication discs, `--labels` the robots' numbers; the scale bar and the key are always there."""
    from matplotlib.legend import Legend
    from mpl_toolkits.axes_grid1.anchored_artists import AnchoredSizeBar

    world = load_world("corridor_obstacles", ["run.duration=8", "robots.range_sensor.rays=8",
                                              "robots.range_sensor.max_range=1.5"])
    traj = simulate(world).trajectory
    drawer = Frames([(world, traj)], replace(SMALL, comm=True, rays=True, labels=True)).drawers[0]
    drawer.update(traj.t[4])
    rays = drawer.rays.get_segments()
    assert len(rays) == 8 * traj.alive[4].sum()
    lengths = np.array([np.hypot(*(seg[1] - seg[0])) for seg in rays])
    assert np.allclose(lengths, traj.ranges[4][traj.alive[4]].reshape(-1))
    assert [t.get_text() for t in drawer.numbers] == [str(i) for i in range(traj.position.shape[1])]
    assert np.allclose(drawer.numbers[0].get_position(), traj.position[4, 0] + 1.2 * world.robots.radius)
    assert drawer.comm in drawer.ax.collections
    (legend,) = [c for c in drawer.ax.get_children() if isinstance(c, Legend)]
    assert [t.get_text() for t in legend.get_texts()] == ["link", "communication range", "range-sensor rays",
                                                          "target"]
    assert any(isinstance(a, AnchoredSizeBar) for a in drawer.ax.get_children())
    plain = Frames([(world, traj)], SMALL).drawers[0]
    assert plain.rays is None and plain.numbers == [] and plain.comm not in plain.ax.collections


def test_trajectories_png_frames_the_team_s_paths(tmp_path, monkeypatch):
    import matplotlib.figure

    from sim2d.output.plots import plot_trajectories

    world = load_world("sweep_line", ["run.duration=100"])  # its boundary runs from y = -10 to 200
    traj = simulate(world).trajectory
    limits = []
    savefig = matplotlib.figure.Figure.savefig
    monkeypatch.setattr(matplotlib.figure.Figure, "savefig",
                        lambda fig, path, **kw: (limits.append(fig.axes[0].get_ylim()), savefig(fig, path, **kw)))
    plot_trajectories(world, traj, tmp_path / "t.png")
    (low, high), = limits
    assert low > -10 and traj.position[..., 1].max() < high < 20
