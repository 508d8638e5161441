"""The `sim2d` command line: run, check, compare, batch, render, figures, list.

Exit codes: 0 success; 1 a run that stopped on a fault or a signal (its
results are still written), a failed picture or render, a file that cannot
be written, or a batch with failed runs; 2 a bad world file or argument,
with a one-line message; 130 an interrupted batch (its finished rows are
kept) or other interrupted work. SIGTERM is handled as Ctrl-C is
(`sim2d.interrupts`, docs/reliability.md).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import signal
import sys
import webbrowser
from collections.abc import Callable
from pathlib import Path

from sim2d import __version__, interrupts
from sim2d.experiments.batch import BatchFolderError, parse_grid, run_batch
from sim2d.experiments.compare import compare, parse_seeds, table
from sim2d.experiments.executor import CHUNK
from sim2d.output.plots import plot_trajectories, write_batch_figures, write_figures
from sim2d.output.render import FORMATS, RenderError, RenderOptions, check_size, render_video, video_times
from sim2d.output.replay import REPLAY, write_replay
from sim2d.output.results import RunFolderError, atomic_write, read_trajectory, read_world, write_run
from sim2d.progress import Progress
from sim2d.sim.simulation import Simulation
from sim2d.types import task_warnings
from sim2d.world.loading import (
    WorldError,
    apply_override,
    build_task,
    list_worlds,
    load_world,
    model_class,
    parse_override,
    validate_world,
    world_of,
)
from sim2d.world.resources import world_warnings


class ArgumentError(Exception):
    """A bad command-line argument (exit code 2)."""


class Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line (and exit 2), like every other bad input."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: {message} (see {self.prog} --help)\n")


def _positive(kind: type, zero: bool = False):
    """An argparse type: a finite number of `kind` above zero (or zero and above, with `zero`)."""

    def parse(text: str):
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a {kind.__name__}, got {text!r}") from None
        if not (math.isfinite(value) and (value >= 0 if zero else value > 0)):
            raise argparse.ArgumentTypeError(f"expected a {'non-negative' if zero else 'positive'} "
                                             f"{kind.__name__}, got {text}")
        return value

    return parse


MAX_PIXELS = 8192  # on each side of a video frame or a figure (one frame of 8192 x 8192 is 200 MB)


def _pixels(text: str) -> int:
    """An argparse type: a picture's side, a positive int of at most MAX_PIXELS."""
    value = _positive(int)(text)
    if value > MAX_PIXELS:
        raise argparse.ArgumentTypeError(f"expected at most {MAX_PIXELS} pixels, got {value}")
    return value


def out_folder(path: str | Path, flag: str = "--out") -> Path:
    """A folder that results can be written into, created now; else an ArgumentError naming it."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise ArgumentError(f"{flag} {path}: exists and is not a folder")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ArgumentError(f"{flag} {path}: cannot create the folder: {exc.strerror or exc}") from None
    if not os.access(path, os.W_OK | os.X_OK):
        raise ArgumentError(f"{flag} {path}: the folder is not writable")
    return path


def run_folder(path: str | Path) -> Path:
    """A finished run folder (summary.json and trajectory.npz); else an ArgumentError naming it."""
    path = Path(path)
    missing = [f for f in ("summary.json", "trajectory.npz") if not (path / f).is_file()]
    if missing:
        what = "no such folder" if not path.is_dir() else f"no {' or '.join(missing)}"
        raise ArgumentError(f"{path}: not a run folder ({what}; sim2d run writes one)")
    return path


def _read_run(path: str | Path):
    """(world, trajectory) of a run folder, read as data; a damaged folder is an ArgumentError."""
    folder = run_folder(path)
    try:
        return read_world(folder), read_trajectory(folder)
    except (WorldError, RunFolderError):
        raise
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise ArgumentError(f"{folder}: cannot read the run folder: {type(exc).__name__}: {exc}") from None


def _overrides(args: argparse.Namespace) -> list[str]:
    sets = list(args.set or [])
    if getattr(args, "seed", None) is not None:
        sets.append(f"run.seed={args.seed}")
    if getattr(args, "frame_period", None) is not None:  # sim2d run: record the frames it asks for
        sets.append(f"run.frame_period={args.frame_period}")
    return sets


def _load(args: argparse.Namespace):
    """The world named on the command line (a world file, a shipped world's name, or a run folder,
    whose world is read as data), with its overrides and plugin files; what it may still do wrong
    is said on stderr, one line each."""
    folder = Path(args.world)
    if folder.is_dir() and (folder / "summary.json").is_file():
        world = world_of(_read_run(folder)[0], _overrides(args), args.plugin or ())
    else:
        world = load_world(args.world, _overrides(args), args.plugin or ())
    _warn(world)
    return world


def _warn(world) -> None:
    physical = bool(model_class(world).physical)
    lines = world_warnings(world, physical) + task_warnings(build_task(world), physical)
    for line in lines:
        print(f"sim2d: warning: {world.source}: {line}", file=sys.stderr)


def cmd_run(args: argparse.Namespace) -> int:
    """Simulate a world headless and write its run directory.

    A signal while the run is built waits for its first period, and one while
    its results are computed and written waits for the folder to be whole:
    either way the folder holds every period run.
    """
    if args.live:
        return cmd_live(args)
    world = _load(args)
    if args.render:
        _video_path(args)
    out = out_folder(args.out or Path("renders") / world.name)
    sim = Simulation(world)
    with Progress(world.name, "period", world.run.periods, args.quiet) as bar:
        try:
            with interrupts.held():
                sim.reset()
        except KeyboardInterrupt as exc:  # came while the run was built: it stops at period 0
            sim.interrupt(exc)
        except WorldError:
            raise
        except Exception as exc:  # a controller or model failing before period 0: nothing to keep
            print(f"sim2d: {world.source}: the run cannot start: {type(exc).__name__}: {exc}",
                  file=sys.stderr)
            return 1
        try:
            while not sim.done:
                sim.step()
                bar.update(sim.k)
        except KeyboardInterrupt as exc:  # between two periods (inside one, step itself stops the run)
            sim.interrupt(exc)
    try:
        with interrupts.held():
            result = sim.result()
            write_run(result, out)
    except KeyboardInterrupt as exc:
        print(f"sim2d: {str(exc) or 'interrupted'} after the run: its folder is whole, no pictures drawn "
              f"-> {out}", file=sys.stderr)
        return 1
    print(f"{world.name}: {result.status}, {result.trajectory.periods} periods in "
          f"{result.wall_time:.2f} s -> {out}")
    for key in build_task(world).headline:
        value = result.metrics.get(key)
        print(f"  {key} = {value}{_gloss(key, value, sim.physical)}")
    for line in warnings(world, result.metrics):
        print(f"sim2d: {line}", file=sys.stderr)
    code = 0
    if result.error:
        print(f"sim2d: run stopped: {result.error} (results so far kept in {out})", file=sys.stderr)
        code = 1
    try:
        with interrupts.held() as hold:  # a signal stops the drawing at its next picture or frame
            code = max(code, _pictures(world, result, out, args, hold.check))
    except KeyboardInterrupt as exc:  # the results are written: stop drawing, keep them
        print(f"sim2d: {str(exc) or 'interrupted'} while drawing (results kept in {out})", file=sys.stderr)
        code = 1
    return code


def cmd_live(args: argparse.Namespace) -> int:
    """Run a world live: serve a page that shows and steers it; write its run folder at the end."""
    from sim2d.live.server import LiveServer
    from sim2d.live.session import LiveRun, Refused, check_speed

    world = _load(args)
    try:
        speed = check_speed(args.speed)
    except Refused as exc:
        raise ArgumentError(f"--speed: {exc}") from None
    out = out_folder(args.out or Path("renders") / world.name)
    try:
        with interrupts.held():
            run = LiveRun(world, speed=speed, out=out)
    except WorldError:
        raise
    except Exception as exc:  # a controller or model failing before period 0: nothing to keep
        print(f"sim2d: {world.source}: the run cannot start: {type(exc).__name__}: {exc}", file=sys.stderr)
        return 1
    try:
        server = LiveServer(run, args.host, args.port).start()
    except OSError as exc:
        raise ArgumentError(f"--host {args.host} --port {args.port}: cannot listen: "
                            f"{exc.strerror or exc}") from None
    print(f"sim2d live: {world.name} at {server.url}\n  Ctrl-C, or the page's stop button, ends it; its run "
          f"folder: {out}", flush=True)
    if args.open:
        webbrowser.open(server.url)
    try:
        result = server.wait()
    except KeyboardInterrupt:
        server.close()
        result = run.result
    if result is None:
        return 1
    print(f"{world.name}: {result.status}, {result.trajectory.periods} periods -> {out}")
    return 0 if not result.error else 1


def _gloss(key: str, value, physical: bool) -> str:
    """A few words on a headline number that would otherwise puzzle: an overlap, a goal not reached."""
    if key in ("min_separation", "min_clearance") and value is not None and value < 0:
        what = "two robots' discs" if key == "min_separation" else "a robot's disc and an obstacle or wall"
        how = ("pressed together in the physics" if physical
               else "passing through each other: ideal robots have no contacts")
        return f" ({what} overlapped by up to {-value:.3g} m, {how})"
    if value is None and (key.startswith("periods_to") or key.startswith("iterations")):
        return " (not reached in this run)"
    return ""


def warnings(world, metrics: dict) -> list[str]:
    """What a finished run's numbers say the user should know (each one line)."""
    out = []
    beyond = metrics.get("links_beyond_range")
    if beyond:
        out.append(f"{beyond} link-periods joined robots farther apart than R_c = {world.comm_range:g} m "
                   f"(links_beyond_range): controller {world.controller.name!r} hears its Voronoi "
                   f"neighbours wherever they are, as Cortes et al. 2004 assume; raise robots.comm_range, "
                   f"or use controller.cells = \"limited\", which needs R_c alone")
    violations = metrics.get("obstacle_violations")
    if violations:
        out.append(f"robots overlapped obstacles or walls by more than 1 cm in {violations} "
                   f"robot-physics-steps (obstacle_violations; min_clearance = "
                   f"{metrics['min_clearance']:.3g} m)")
    return out


def _pictures(world, result, out: Path, args: argparse.Namespace, checkpoint: Callable[[], None]) -> int:
    """trajectories.png, the figures and the video a run asked for, `checkpoint()` after each
    picture and frame; 1 if one failed (reported)."""
    code = 0
    if not args.no_plot:
        try:
            plot_trajectories(world, result.trajectory, out / "trajectories.png")
        except Exception as exc:  # a picture must never cost the run its results
            print(f"sim2d: could not draw {out / 'trajectories.png'}: {exc} "
                  f"(results kept in {out})", file=sys.stderr)
            code = 1
        checkpoint()
    if args.figures:
        try:
            write_figures(world, result.trajectory, out / "figures")
        except Exception as exc:  # figures must never cost the run its results
            print(f"sim2d: could not draw the figures: {exc} (results kept in {out})",
                  file=sys.stderr)
            code = 1
        checkpoint()
    if args.render:
        code = max(code, _render([(world, result.trajectory)], Path(args.render), args, out, checkpoint))
    return code


def _options(args: argparse.Namespace) -> RenderOptions:
    return RenderOptions(width=args.width, height=args.height, fps=args.fps,
                         trail=args.trail, links=not args.no_links, comm=args.comm, rays=args.ranges,
                         labels=args.labels,
                         frame_period=args.frame_period)


def _video_path(args: argparse.Namespace, default: Path | None = None) -> Path:
    """The video file a command will write: its folder writable, its size fit for the format."""
    path = Path(getattr(args, "render", None) or args.out or default)
    if path.suffix.lower() not in (*FORMATS, REPLAY):
        raise ArgumentError(f"{path}: unknown video format {path.suffix!r} (expected "
                            f"{', '.join(FORMATS)} or {REPLAY} for an interactive replay)")
    try:
        check_size(path, _options(args))
    except RenderError as exc:
        raise ArgumentError(str(exc)) from None
    out_folder(path.parent)
    return path


def _render(runs, path: Path, args: argparse.Namespace, kept: Path | str,
            checkpoint: Callable[[], None] = lambda: None) -> int:
    """Render with a progress bar, `checkpoint()` after each frame; a failure is reported with the
    results kept (exit 1)."""
    quiet = getattr(args, "quiet", False)
    if path.suffix.lower() == REPLAY:
        if len(runs) > 1:
            print("sim2d: an HTML replay shows one run (side by side is for videos)", file=sys.stderr)
            return 2
        try:
            size = write_replay(*runs[0], path)
        except OSError as exc:
            print(f"sim2d: replay failed: {path}: {exc.strerror or exc} (results kept in {kept})",
                  file=sys.stderr)
            return 1
        periods, robots = runs[0][1].position.shape[:2]
        every = runs[0][0].run.record_every
        which = f" (every {every}-th)" if every > 1 else ""
        print(f"  replay of {periods} periods{which} x {robots} robots, {size / 1e6:.2f} MB "
              f"({size / (periods * robots):.1f} bytes per robot-period) -> {path}")
        return 0
    try:
        total = len(video_times(runs, args.frame_period))
        path.parent.mkdir(parents=True, exist_ok=True)
        with Progress("render", "frame", total, quiet) as bar:
            def progress(done: int) -> None:
                bar.update(done)
                checkpoint()

            frames = render_video(runs, path, _options(args), progress=progress)
    except (RenderError, OSError) as exc:
        print(f"sim2d: render failed: {exc} (results kept in {kept})", file=sys.stderr)
        return 1
    print(f"  {frames} frames -> {path}")
    return 0


def cmd_render(args: argparse.Namespace) -> int:
    """Render finished run directories again (two: side by side) without simulating."""
    if len(args.runs) > 2:
        raise ArgumentError("render takes one run directory, or two to show side by side")
    runs = [_read_run(d) for d in args.runs]
    out = _video_path(args, Path("renders") / f"{runs[0][0].name}.mp4")
    return _render(runs, out, args, " and ".join(args.runs))


def cmd_figures(args: argparse.Namespace) -> int:
    """Write the static figures of a run directory (or the box plots of a batch directory)."""
    run = Path(args.run)
    if (run / "results.parquet").is_file():
        out = out_folder(args.out or run / "figures")
        paths = write_batch_figures(run, out, args.format, (args.width, args.height))
    else:
        world, trajectory = _read_run(run)
        out = out_folder(args.out or run / "figures")
        paths = write_figures(world, trajectory, out, args.format, (args.width, args.height))
    if not paths:
        print(f"sim2d: nothing to draw in {run}: no run reached any of the plotted metrics",
              file=sys.stderr)
        return 1
    for p in paths:
        print(f"  {p}")
    return 0


def cmd_check(args: argparse.Namespace) -> int:
    """Validate a world, build its first period, and check any plugin class it names."""
    from sim2d.sim.checks import PluginCheckError, check_plugins
    from sim2d.sim.simulation import Simulation

    world = _load(args)
    try:
        Simulation(world).reset()
        checked = check_plugins(world)
    except WorldError:
        raise
    except PluginCheckError as exc:
        print(f"sim2d: {world.source}: {exc}", file=sys.stderr)
        return 1
    except Exception as exc:  # a plugin failing while the first period is built
        print(f"sim2d: {world.source}: the run cannot start: {type(exc).__name__}: {exc}", file=sys.stderr)
        return 1
    joining = world.team_size - world.robot_count
    team = (f"{world.robot_count} x {world.robots.model}" if not world.team else
            " + ".join(f"{t.count} x {t.model}" for t in world.teams))
    print(f"ok: {world.name} ({team}{f' + {joining} joining' if joining else ''}, "
          f"controller {world.controller.name}, {world.run.periods} periods of "
          f"{world.run.control_period:g} s)")
    for line in checked:
        print(f"  checked {line}")
    return 0


def cmd_compare(args: argparse.Namespace) -> int:
    """Run two configurations of a world over many seeds and print the paired comparison."""
    seeds = parse_seeds(args.seeds)
    with Progress("compare", "run", 2 * len(seeds), args.quiet) as bar:
        try:
            report = compare(args.world, args.set or [], args.vs or [], seeds, args.metric,
                             args.both or [], progress=bar.update,
                             plugins=args.plugin or (), chunk=args.chunk, client=args.scheduler,
                             workers=args.workers)
        except RuntimeError as exc:
            print(f"sim2d: compare stopped: {exc}", file=sys.stderr)
            return 1
    print(table(report))
    out = Path(args.json) if args.json else Path("renders") / f"compare_{report['world']}.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(report, indent=2) + "\n", encoding="utf-8")
    print(f"  -> {out}")
    return 0


def cmd_batch(args: argparse.Namespace) -> int:
    """Every grid cell x seed of a world on Dask; rows as they arrive, a summary at the end."""
    seeds = parse_seeds(args.seeds)
    grid = parse_grid(args.grid or [])
    world = load_world(args.world, args.set or [], args.plugin or ())  # a bad world or override fails here
    _warn(world)
    out_folder(args.out)
    with Progress("batch", "run", quiet=args.quiet) as bar:
        def progress(done: int, failed: int, total: int) -> None:
            bar.update(done, total, f"{failed} failed")

        try:
            rows = run_batch(args.world, seeds, grid, args.out, args.set or [],
                             client=args.scheduler, workers=args.workers, csv=args.csv,
                             keep_trajectories=args.keep_trajectories, progress=progress,
                             plugins=args.plugin or (), chunk=args.chunk, fresh=args.fresh)
        except KeyboardInterrupt as exc:
            print(f"sim2d: batch {str(exc) or 'interrupted'}; finished rows are kept in {args.out} "
                  "(run the same command again to complete it)", file=sys.stderr)
            return 130
    summary = json.loads((Path(args.out) / "summary.json").read_text())
    failed = sum(r["status"] != "ok" for r in rows)
    print(f"{summary['world']}: {len(rows)} runs, {failed} failed -> {args.out}/results.parquet")
    metric = build_task(world).converged
    for cell in summary["cells"]:
        label = " ".join(f"{k}={v}" for k, v in cell["cell"].items()) or "(world as is)"
        parts = [f"{cell['runs']} runs"]
        if metric and metric in cell:
            m = cell[metric]
            spread = (f": median {m['median']:.4g} (p5-p95 {m['p5']:.4g}-{m['p95']:.4g})"
                      if m["median"] is not None else "")
            parts.append(f"{metric} reached in {cell[f'converged ({metric})']}{spread}")
        print(f"  {label}: " + "; ".join(parts))
        p = cell.get("against_first_cell", {}).get(metric)
        if p and p["pairs_both_reached"]:
            print(f"    against the first cell, {metric}: median ratio {p['median_ratio_a_over_b']:.4g} "
                  f"(95% CI {p['ratio_ci_low']:.4g}-{p['ratio_ci_high']:.4g}), Wilcoxon p = "
                  f"{p['wilcoxon_p']:.3g} over {p['pairs_both_reached']} seeds"
                  if p["ratio_ci_low"] is not None and p["wilcoxon_p"] is not None
                  else f"    against the first cell, {metric}: no difference over "
                       f"{p['pairs_both_reached']} seeds")
    return 1 if failed else 0


def cmd_export(args: argparse.Namespace) -> int:
    """Write a run folder as MCAP, or a world's law as a Robotarium experiment script."""
    out = Path(args.out)
    if args.what == "robotarium":
        from sim2d.robotarium.export import ExportError, export_script

        if args.world is None:
            raise ArgumentError("export robotarium: name the world whose law to export")
        world = load_world(args.world, args.set or ())
        try:
            text = export_script(world)
        except ExportError as exc:
            raise ArgumentError(f"export robotarium: {exc}") from None
        atomic_write(out, lambda tmp: tmp.write_text(text, encoding="utf-8"))
        print(f"{world.name}: {world.controller.name} as a Robotarium experiment -> {out}")
        return 0
    if args.world is not None or args.set:
        raise ArgumentError("export: a run folder takes no world or --set "
                            "(a world's law: sim2d export robotarium WORLD ...)")
    if out.suffix != ".mcap":
        raise ArgumentError(f"--out {out}: a run folder exports to MCAP: expected a .mcap file")
    from sim2d.output.rosbag import write_mcap

    world, traj = _read_run(args.what)
    counts = write_mcap(world, traj, out)
    print(f"{world.name}: {sum(counts.values())} messages on {len(counts)} topics -> {out}")
    return 0


def cmd_generate(args: argparse.Namespace) -> int:
    """Draw a world of a kind from a seed, check it, and write it as TOML."""
    from sim2d.world.generate import KINDS, draw, toml_text

    if args.kind not in KINDS:
        raise ArgumentError(f"generate: unknown kind {args.kind!r}: expected one of {', '.join(KINDS)}")
    params = dict(parse_override(text) for text in args.param or [])
    try:
        doc = draw(args.kind, args.seed, **params)
    except ValueError as exc:
        raise ArgumentError(f"generate: {str(exc).splitlines()[0]}") from None
    out = Path(args.out)
    for text in args.set or []:
        apply_override(doc, *parse_override(text))
    world = validate_world(doc, str(out), out.stem)
    _warn(world)
    text = toml_text(doc)
    atomic_write(out, lambda tmp: tmp.write_text(text, encoding="utf-8"))
    print(f"{args.kind} seed {args.seed}: {world.team_size} robots, controller {world.controller.name} "
          f"-> {out}")
    return 0


def cmd_suite(args: argparse.Namespace) -> int:
    """Run the benchmark suite and write its tables."""
    from sim2d.experiments import suite

    kinds = args.kinds.split(",") if args.kinds else list(suite.LAWS)
    unknown = [k for k in kinds if k not in suite.LAWS]
    if unknown:
        raise ArgumentError(f"--kinds: unknown {', '.join(unknown)}: expected some of "
                            f"{', '.join(suite.LAWS)}")
    if args.set and not args.law:
        raise ArgumentError("--set gives your law's overrides: name it with --law LABEL")
    laws = {kind: [*suite.LAWS[kind], *([(args.law, list(args.set or []))] if args.law else [])]
            for kind in kinds}
    seeds = parse_seeds(args.seeds)
    plugins = [str(Path(p).expanduser().resolve()) for p in args.plugin or []]
    total = sum(len(v) for v in laws.values()) * len(seeds)
    with Progress("suite", "run", total, args.quiet) as bar:
        rows = suite.run_suite(kinds, seeds, args.workers, plugins, laws, lambda done, _: bar.update(done))
    out = Path(args.out or Path("renders") / "suite")
    out.parent.mkdir(parents=True, exist_ok=True)
    text = suite.tables(suite.summarise(rows))
    header = (f"sim2d suite version {suite.VERSION}, seeds {args.seeds}"
              + (f", with {args.law}" if args.law else "") + "\n\n")
    md, data = out.with_suffix(".md"), out.with_suffix(".json")
    atomic_write(md, lambda tmp: tmp.write_text(header + text, encoding="utf-8"))
    atomic_write(data, lambda tmp: tmp.write_text(json.dumps(rows, indent=1), encoding="utf-8"))
    print(text)
    print(f"-> {md}, {data}")
    return 0


def cmd_list(args: argparse.Namespace) -> int:
    """List shipped worlds, controllers, robot models, tasks and weighting schemes."""
    from sim2d.controllers import CONTROLLERS, SCHEMES
    from sim2d.robots import MODELS
    from sim2d.tasks import TASKS

    tables = {
        "worlds": list_worlds(),
        "controllers": CONTROLLERS.names(),
        "models": MODELS.names(),
        "tasks": TASKS.names(),
        "schemes": SCHEMES.names(),
    }
    for name in [args.what] if args.what else tables:
        print(f"{name}:")
        for entry in tables[name]:
            print(f"  {entry}")
    return 0


def parser() -> argparse.ArgumentParser:
    """The argument parser of `sim2d`."""
    p = Parser(prog="sim2d", description=__doc__.splitlines()[0])
    p.add_argument("--version", action="version", version=f"sim2d {__version__}")
    sub = p.add_subparsers(dest="command", required=True)

    def plugin_arg(sp: argparse.ArgumentParser) -> None:
        sp.add_argument("--plugin", action="append", metavar="FILE.py",
                        help="a .py file whose classes the world may name as STEM:Class (repeatable)")

    def world_args(sp: argparse.ArgumentParser,
                   set_help: str = "override a world key, e.g. --set controller.rule=vicsek",
                   folder: bool = True) -> None:
        sp.add_argument("world", help="world file, or the short name of a shipped world" + (
            ", or a run folder (its world, read as data)" if folder else ""))
        sp.add_argument("--set", action="append", metavar="KEY=VALUE", help=set_help)
        plugin_arg(sp)

    def live_args(sp: argparse.ArgumentParser) -> None:
        sp.add_argument("--host", default="127.0.0.1",
                        help="the interface to listen on (default loopback only)")
        sp.add_argument("--port", type=_positive(int, zero=True), default=0,
                        help="the port (default: a free one)")
        sp.add_argument("--speed", type=float, default=1.0,
                        help="real-time factor, 0.1 to 10, or 0 for as fast as possible (default 1)")
        sp.add_argument("--open", action="store_true", help="open the page in the system's browser")

    def video_args(sp: argparse.ArgumentParser) -> None:
        sp.add_argument("--width", type=_pixels, default=1280, help="video width, pixels")
        sp.add_argument("--height", type=_pixels, default=720, help="video height, pixels")
        sp.add_argument("--fps", type=_positive(float), default=20.0, help="video frames per second")
        sp.add_argument("--frame-period", type=_positive(float), help="simulated seconds per frame")
        sp.add_argument("--trail", type=_positive(int, zero=True), default=40,
                        help="periods of fading trail (0: none)")
        sp.add_argument("--no-links", action="store_true", help="do not draw radio links")
        sp.add_argument("--comm", action="store_true", help="draw communication discs (R_c)")
        sp.add_argument("--ranges", action="store_true", help="draw the range sensor's rays, as recorded")
        sp.add_argument("--labels", action="store_true", help="draw each robot's number")

    run = sub.add_parser("run", help="simulate a world headless")
    world_args(run)
    run.add_argument("--seed", type=int, help="same as --set run.seed=N")
    run.add_argument("--out", help="run directory (default renders/WORLD)")
    run.add_argument("--quiet", action="store_true", help="no progress bar")
    run.add_argument("--no-plot", action="store_true", help="skip trajectories.png")
    run.add_argument("--render", metavar="VIDEO",
                     help="also write a video (.mp4 or .gif) or an interactive replay (.html)")
    run.add_argument("--figures", action="store_true", help="also write OUT/figures/*.png")
    video_args(run)
    run.add_argument("--live", action="store_true", help="run it live: the same as sim2d live")
    live_args(run)
    run.set_defaults(func=cmd_run)

    live = sub.add_parser("live", help="run a world live, watched and steered in a browser page")
    world_args(live)
    live.add_argument("--seed", type=int, help="same as --set run.seed=N")
    live.add_argument("--out", help="run directory written when the run ends (default renders/WORLD)")
    live_args(live)
    live.set_defaults(func=cmd_live)

    ren = sub.add_parser("render", help="render run directories again (two: side by side)")
    ren.add_argument("runs", nargs="+", metavar="RUN_DIR")
    ren.add_argument("--out", help="video file, .mp4 or .gif, or a replay page, .html "
                     "(default renders/WORLD.mp4)")
    ren.add_argument("--quiet", action="store_true", help="no progress bar")
    video_args(ren)
    ren.set_defaults(func=cmd_render)

    fig = sub.add_parser("figures", help="static figures of a run (or batch) directory")
    fig.add_argument("run", metavar="RUN_DIR", help="a run directory, or a batch directory")
    fig.add_argument("--out", help="folder (default RUN_DIR/figures)")
    fig.add_argument("--format", default="png", choices=["png", "svg", "pdf"])
    fig.add_argument("--width", type=_pixels, default=900, help="pixels")
    fig.add_argument("--height", type=_pixels, default=700, help="pixels")
    fig.set_defaults(func=cmd_figures)

    check = sub.add_parser("check", help="validate a world without running it")
    world_args(check)
    check.set_defaults(func=cmd_check)

    cmp = sub.add_parser("compare", help="two configurations of a world over many seeds")
    world_args(cmp, "configuration A", folder=False)
    cmp.add_argument("--vs", action="append", metavar="KEY=VALUE", help="configuration B")
    cmp.add_argument("--both", action="append", metavar="KEY=VALUE", help="override for both")
    cmp.add_argument("--seeds", default="0:100", help="a:b (half-open) or a comma list")
    cmp.add_argument("--metric", default="iterations_to_consensus",
                     help="summary metric to compare (lower wins)")
    cmp.add_argument("--json", help="where to write the table (default renders/compare_WORLD.json)")
    cmp.add_argument("--workers", type=_positive(int), help="local workers (default: one per core)")
    cmp.add_argument("--scheduler", help="address of an existing Dask scheduler, tcp://HOST:PORT")
    cmp.add_argument("--chunk", type=_positive(int),
                     help=f"seeds a worker runs in lockstep per task (default: automatic, at most {CHUNK})")
    cmp.add_argument("--quiet", action="store_true", help="no progress bar")
    cmp.set_defaults(func=cmd_compare)

    bat = sub.add_parser("batch", help="seed sweeps and parameter grids on Dask")
    world_args(bat, "override for all runs", folder=False)
    bat.add_argument("--seeds", default="0:100", help="a:b (half-open) or a comma list")
    bat.add_argument("--grid", action="append", metavar="KEY=V1,V2,...",
                     help="a grid axis; every combination of axes is run for every seed")
    bat.add_argument("--workers", type=_positive(int), help="local workers (default: one per core)")
    bat.add_argument("--scheduler", help="address of an existing Dask scheduler, tcp://HOST:PORT")
    bat.add_argument("--out", required=True, help="batch directory")
    bat.add_argument("--chunk", type=_positive(int),
                     help="seeds a worker runs in lockstep per task (default: automatic, at most 32)")
    bat.add_argument("--csv", action="store_true", help="also write results.csv")
    bat.add_argument("--fresh", action="store_true",
                     help="start OUT again (its rows are deleted), e.g. when it holds another world's")
    bat.add_argument("--keep-trajectories", action="store_true",
                     help="also keep every run directory under OUT/runs")
    bat.add_argument("--quiet", action="store_true", help="no progress bar")
    bat.set_defaults(func=cmd_batch)

    exp = sub.add_parser("export", help="a run folder as MCAP (ROS 2 messages), or a world's law as a "
                         "Robotarium experiment")
    exp.add_argument("what", metavar="RUN_DIR|robotarium",
                     help="a run folder (written as --out, .mcap), or `robotarium` followed by a world")
    exp.add_argument("world", nargs="?", help="with robotarium: a world file or a shipped world's name")
    exp.add_argument("--set", action="append", metavar="KEY=VALUE", help="override a world key (robotarium)")
    exp.add_argument("--out", required=True, help="run.mcap, or experiment.py")
    exp.set_defaults(func=cmd_export, plugin=None)

    gen = sub.add_parser("generate", help="draw a world of a kind from a seed (checked before it is written)")
    gen.add_argument("kind", help="consensus, formation, barrier, sweep, corridor or blanket")
    gen.add_argument("--seed", type=int, required=True, help="the draw's seed (recorded in the world)")
    gen.add_argument("--out", required=True, help="the world file to write (.toml)")
    gen.add_argument("--param", action="append", metavar="KEY=VALUE",
                     help="a generator parameter, e.g. --param robots=8 --param obstacles=3")
    gen.add_argument("--set", action="append", metavar="KEY=VALUE", help="override a key of the world drawn")
    gen.set_defaults(func=cmd_generate)

    sui = sub.add_parser("suite", help="every shipped law on its task over generated worlds, as tables")
    sui.add_argument("--kinds", help="comma list (default: all)")
    sui.add_argument("--seeds", default="0:50", help="the generator's seeds, a:b or a comma list "
                     "(default 0:50)")
    sui.add_argument("--workers", type=_positive(int), help="local workers (default: one per core)")
    sui.add_argument("--law", metavar="LABEL", help="also run your law, as --set gives it, beside the "
                     "shipped ones")
    sui.add_argument("--set", action="append", metavar="KEY=VALUE", help="your law's overrides (with --law)")
    plugin_arg(sui)
    sui.add_argument("--out", help="the tables (.md) and rows (.json) as OUT.md and OUT.json "
                     "(default renders/suite)")
    sui.add_argument("--quiet", action="store_true", help="no progress bar")
    sui.set_defaults(func=cmd_suite)

    lst = sub.add_parser("list", help="list worlds, controllers, models, tasks, schemes")
    lst.add_argument("what", nargs="?", choices=["worlds", "controllers", "models", "tasks", "schemes"])
    lst.set_defaults(func=cmd_list)
    return p


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit code."""
    args = parser().parse_args(argv)
    previous = signal.getsignal(signal.SIGTERM)
    interrupts.install()
    try:
        return args.func(args)
    except (WorldError, ArgumentError, BatchFolderError, RunFolderError) as exc:
        print(f"sim2d: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as exc:
        print(f"sim2d: {str(exc) or 'interrupted'}", file=sys.stderr)
        return 130
    except OSError as exc:  # a file that cannot be written or read: the cause, in one line
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"sim2d: {where}{exc.strerror or exc}", file=sys.stderr)
        return 1
    finally:
        signal.signal(signal.SIGTERM, previous)


if __name__ == "__main__":
    sys.exit(main())
