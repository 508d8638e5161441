"""A recorded run as one self-contained HTML page: a canvas player that needs no network.

The page (HTML, CSS and its controls' script) is `replay.html` beside this
module, the drawing `player.js` (shared with the live page, `sim2d.live`);
the run's data goes into it as JSON.

`write_replay(world, trajectory, path)` packs the run's recorded arrays
into the page (base64 of little-endian typed arrays, all script inline):
positions and targets quantized to 16 bits over the run's extent, headings
to 16 bits of a turn, a state byte per robot and period (absent, alive,
failed), each period's recorded links as pairs, and per-period metrics
(robots alive, mean neighbours, heading spread, formation error). The page
plays the run with play/pause, a period slider, a speed menu, zoom (wheel)
and pan (drag), toggles for links, trails, communication discs, targets
and robot numbers (a robot's number also shows on hover), and a scale bar.
The page holds 7 bytes per robot and period (`BYTES_PER_ROBOT_PERIOD`; 11
with targets), 4 per link (8 beyond 65,535
robots), 4 per period and metric, a third more in base64, and the player
(about 9 kB): 1,000 robots over 2,000 periods with 4 links each make about
40 MB.

A URL fragment `#k=N` opens the page at period N, `&play` plays, and
`&size=WxH` fixes the canvas at W x H pixels (else it fills the window),
`&follow=0` or `1` sets the camera.
"""

from __future__ import annotations

import base64
import html
import json
from pathlib import Path

import numpy as np

from sim2d.measure.consensus import circular_spreads
from sim2d.output.render import follow_window
from sim2d.types import Trajectory
from sim2d.world.events import present
from sim2d.world.geometry import world_walls
from sim2d.world.schema import World

REPLAY = ".html"  # the file suffix of a replay page
LEVELS = 65534  # quantization levels of a coordinate; 65535 marks "no value"
NONE = 65535
BYTES_PER_ROBOT_PERIOD = 7  # x, y, heading (2 bytes each), state (1), before base64
COLOURS = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#bcbd22",
           "#17becf"]


def _b64(array: np.ndarray) -> str:
    return base64.b64encode(np.ascontiguousarray(array).tobytes()).decode("ascii")


def period_metrics(world: World, traj: Trajectory) -> dict[str, np.ndarray]:
    """Per recorded period: robots alive, mean neighbours of the alive, heading spread, formation error."""
    alive = traj.alive
    count = alive.sum(axis=1)
    degree = np.where(count > 0, (traj.neighbour_count * alive).sum(axis=1) / np.maximum(count, 1), 0.0)
    spread = circular_spreads(traj.heading, alive)
    out = {"alive": count.astype(np.float32), "neighbours": degree.astype(np.float32),
           "heading_spread": spread.astype(np.float32)}
    if traj.target is not None:
        err = np.linalg.norm(traj.position - traj.target, axis=-1)
        out["formation_error"] = np.array([e[a].max() if a.any() else np.nan
                                           for e, a in zip(err, alive, strict=True)], dtype=np.float32)
    return out


def world_scene(world: World) -> tuple[dict, list[np.ndarray]]:
    """What the player draws of the world whatever the run (the title, sizes, walls, obstacles,
    boundaries, landmarks, colours), and the points of that geometry, which a view frames; the
    replay and the live page (`sim2d.live.frames`) both start from it."""
    walls = world_walls(world)
    c = world.controller
    scene = {
        "title": f"{world.name}: {c.name}({', '.join(f'{k}={v}' for k, v in c.params.items())}), "
                 f"{world.model_label}",
        "radius": world.largest_radius, "radii": world.per_robot("radius").tolist(),
        "sensing_ranges": world.sensing_ranges.tolist(),
        "teams": world.team_of.tolist() if world.team else None,
        "comm_range": world.comm_range,
        "walls": walls.segments.tolist(), "obstacles": [p.tolist() for p in walls.polygons],
        "boundaries": [{"points": b.points, "solid": b.solid} for b in world.boundary],
        "landmarks": [{"name": lm.name, "at": lm.at} for lm in world.landmark],
        "colours": COLOURS,
    }
    points = [walls.segments.reshape(-1, 2), *walls.polygons,
              np.array([lm.at for lm in world.landmark]).reshape(-1, 2),
              *(np.asarray(b.points, dtype=float) for b in world.boundary)]
    return scene, points


def pack(world: World, traj: Trajectory) -> dict:
    """Everything the page draws, as JSON-ready data (arrays as base64 typed arrays)."""
    scene, geometry = world_scene(world)
    points = [traj.position.reshape(-1, 2), *geometry]
    if traj.target is not None:
        points.append(traj.target.reshape(-1, 2))
    every = np.vstack([p for p in points if len(p)])
    every = every[np.isfinite(every).all(axis=1)]
    margin = 3 * world.largest_radius + 0.05 * np.ptp(every, axis=0).max()
    lo = every.min(axis=0) - margin
    step = max(float((every.max(axis=0) + margin - lo).max()) / LEVELS, 1e-9)

    def quantize(xy: np.ndarray) -> np.ndarray:
        q = np.rint((xy - lo) / step)
        return np.where(np.isfinite(q), np.clip(q, 0, LEVELS), NONE).astype("<u2")

    n, rows = traj.position.shape[1], len(traj.t)
    window = float(follow_window(world, traj.position, traj.alive)[0].max())  # as the video's camera
    seen = traj.position[traj.alive] if traj.alive.any() else traj.position[0]
    whole = float(np.ptp(seen, axis=0).max()) + 2 * margin
    state = np.where(traj.alive, 1, np.where(present(world, traj.period), 2, 0)).astype("u1")
    heading = np.rint(np.mod(traj.heading, 2 * np.pi) / (2 * np.pi) * LEVELS).astype("<u2")
    links = traj.links if traj.links is not None else np.empty((0, 2), dtype=np.int32)
    offsets = (traj.link_offsets if traj.link_offsets is not None else np.zeros(rows + 1)).astype("<u4")
    index = "<u2" if n < 65536 else "<u4"
    return scene | {
        "n": n, "rows": rows, "T": world.run.control_period, "lo": lo.tolist(), "step": step,
        "index": index[1:],
        "centre": ((seen.min(axis=0) + seen.max(axis=0)) / 2).tolist(), "span": max(whole, 1e-6),
        "window": max(window, 1e-6), "follow": bool(whole > 2 * window),
        "position": _b64(quantize(traj.position)), "heading": _b64(heading), "state": _b64(state),
        "target": None if traj.target is None else _b64(quantize(traj.target)),
        "links": _b64(links.astype(index)), "link_offsets": _b64(offsets),
        "period": _b64(traj.period.astype("<u4")),
        "metrics": {k: _b64(v.astype("<f4")) for k, v in period_metrics(world, traj).items()},
    }


# no character of a world's strings may end or re-enter the page's script element: "<", ">" and "&"
# reach the JSON as \u escapes, which JSON.parse turns back (a "<!--" or "</script" would otherwise
# change how the browser reads the element, and a landmark's name could stop the player)
SAFE = str.maketrans({"<": "\\u003c", ">": "\\u003e", "&": "\\u0026"})


def replay_html(world: World, traj: Trajectory) -> str:
    """The page: the packed run as JSON inside a non-executable script element, and the player."""
    data = json.dumps(pack(world, traj), separators=(",", ":")).translate(SAFE)
    page = (Path(__file__).with_name("replay.html")).read_text(encoding="utf-8")
    return (page.replace("__TITLE__", html.escape(world.name)).replace("__PLAYER__", player_script())
            .replace("__DATA__", data))


def player_script() -> str:
    """The player the replay and the live page share (`player.js` beside this module)."""
    return Path(__file__).with_name("player.js").read_text(encoding="utf-8")


def write_replay(world: World, traj: Trajectory, path: str | Path) -> int:
    """Write the replay page of a run (its folder created if needed); its size in bytes."""
    text = replay_html(world, traj)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text, encoding="utf-8")
    return len(text.encode("utf-8"))
