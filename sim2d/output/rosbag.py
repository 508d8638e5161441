"""A run folder as an MCAP file of ROS 2 messages (`sim2d export RUN --out run.mcap`), for Foxglove,
rosbag2 and the rest of the ROS world.

Topics, stamped at the run's own times (t = 0 at period 0; frame `world`,
metres, z = 0):

- `/tf` (`tf2_msgs/TFMessage`): each recorded period, the frame
  `robot_i` of every robot, its yaw as a quaternion about z;
- `/robots` (`geometry_msgs/PoseArray`): each period, every robot's pose in
  team order (failed and not yet joined robots included, where they are);
- `/robot_i/scan` (`sensor_msgs/LaserScan`): each period, robot i's range
  sensor readings, in frame `robot_i`, when the world has
  `[robots.range_sensor]` (its rays evenly spaced, `angle_min` the first);
- `/world` (`visualization_msgs/MarkerArray`), once at t = 0: walls and
  boundaries (LINE_LIST, LINE_STRIP), obstacles (closed LINE_STRIP) and
  landmarks (SPHERE);
- `/links` (`visualization_msgs/MarkerArray`): each period, one LINE_LIST
  of the links heard, when the run recorded them;
- `/targets` (`visualization_msgs/MarkerArray`): each period, a POINTS
  marker of the alive robots' targets, for tasks with targets.

The message definitions written into the file are ROS 2 Humble's.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from mcap_ros2.writer import Writer

from sim2d.output.results import atomic_write
from sim2d.sim.ranging import ray_angles
from sim2d.types import Trajectory
from sim2d.world.geometry import world_walls
from sim2d.world.schema import World

SEPARATOR = "=" * 80
TIME = "int32 sec\nuint32 nanosec"
HEADER = "builtin_interfaces/Time stamp\nstring frame_id"
VECTOR3 = POINT = "float64 x\nfloat64 y\nfloat64 z"
QUATERNION = "float64 x\nfloat64 y\nfloat64 z\nfloat64 w"
POSE = "geometry_msgs/Point position\ngeometry_msgs/Quaternion orientation"
COLOR = "float32 r\nfloat32 g\nfloat32 b\nfloat32 a"


def _msgdef(body: str, *parts: tuple[str, str]) -> str:
    """A ROS 2 message definition with the definitions it uses appended, as MCAP's ros2msg schema."""
    return "\n".join([body, *(f"{SEPARATOR}\nMSG: {name}\n{text}" for name, text in parts)]) + "\n"


MSGDEFS = {
    "tf2_msgs/msg/TFMessage": _msgdef(
        "geometry_msgs/TransformStamped[] transforms",
        ("geometry_msgs/TransformStamped", "std_msgs/Header header\nstring child_frame_id\n"
                                           "geometry_msgs/Transform transform"),
        ("std_msgs/Header", HEADER), ("builtin_interfaces/Time", TIME),
        ("geometry_msgs/Transform", "geometry_msgs/Vector3 translation\ngeometry_msgs/Quaternion rotation"),
        ("geometry_msgs/Vector3", VECTOR3), ("geometry_msgs/Quaternion", QUATERNION)),
    "geometry_msgs/msg/PoseArray": _msgdef(
        "std_msgs/Header header\ngeometry_msgs/Pose[] poses",
        ("std_msgs/Header", HEADER), ("builtin_interfaces/Time", TIME), ("geometry_msgs/Pose", POSE),
        ("geometry_msgs/Point", POINT), ("geometry_msgs/Quaternion", QUATERNION)),
    "sensor_msgs/msg/LaserScan": _msgdef(
        "std_msgs/Header header\nfloat32 angle_min\nfloat32 angle_max\nfloat32 angle_increment\n"
        "float32 time_increment\nfloat32 scan_time\nfloat32 range_min\nfloat32 range_max\n"
        "float32[] ranges\nfloat32[] intensities",
        ("std_msgs/Header", HEADER), ("builtin_interfaces/Time", TIME)),
    "visualization_msgs/msg/MarkerArray": _msgdef(
        "visualization_msgs/Marker[] markers",
        ("visualization_msgs/Marker",
         "std_msgs/Header header\nstring ns\nint32 id\nint32 type\nint32 action\ngeometry_msgs/Pose pose\n"
         "geometry_msgs/Vector3 scale\nstd_msgs/ColorRGBA color\nbuiltin_interfaces/Duration lifetime\n"
         "bool frame_locked\ngeometry_msgs/Point[] points\nstd_msgs/ColorRGBA[] colors\n"
         "string texture_resource\nsensor_msgs/CompressedImage texture\n"
         "visualization_msgs/UVCoordinate[] uv_coordinates\nstring text\nstring mesh_resource\n"
         "visualization_msgs/MeshFile mesh_file\nbool mesh_use_embedded_materials"),
        ("std_msgs/Header", HEADER), ("builtin_interfaces/Time", TIME), ("geometry_msgs/Pose", POSE),
        ("geometry_msgs/Point", POINT), ("geometry_msgs/Quaternion", QUATERNION),
        ("geometry_msgs/Vector3", VECTOR3), ("std_msgs/ColorRGBA", COLOR),
        ("builtin_interfaces/Duration", TIME),
        ("sensor_msgs/CompressedImage", "std_msgs/Header header\nstring format\nuint8[] data"),
        ("visualization_msgs/UVCoordinate", "float32 u\nfloat32 v"),
        ("visualization_msgs/MeshFile", "string filename\nuint8[] data")),
}
LINE_STRIP, LINE_LIST, POINTS, SPHERE = 4, 5, 8, 2  # visualization_msgs/Marker types
FRAME = "world"


def nanoseconds(t: float) -> int:
    """A run time (s) as integer nanoseconds."""
    return round(t * 1e9)


def _stamp(t: float, frame: str) -> dict:
    ns = nanoseconds(t)
    return {"stamp": {"sec": ns // 10**9, "nanosec": ns % 10**9}, "frame_id": frame}


def yaw(theta: float) -> dict:
    """The quaternion of a rotation by `theta` about z."""
    return {"x": 0.0, "y": 0.0, "z": float(np.sin(theta / 2)), "w": float(np.cos(theta / 2))}


def _point(p) -> dict:
    return {"x": float(p[0]), "y": float(p[1]), "z": 0.0}


def _pose(p, theta: float = 0.0) -> dict:
    return {"position": _point(p), "orientation": yaw(theta)}


def _marker(t: float, ns: str, ident: int, kind: int, points, colour: tuple, width: float) -> dict:
    return {"header": _stamp(t, FRAME), "ns": ns, "id": ident, "type": kind, "action": 0,
            "pose": _pose((0.0, 0.0)), "scale": {"x": width, "y": width, "z": width},
            "color": dict(zip("rgba", colour, strict=True)), "lifetime": {"sec": 0, "nanosec": 0},
            "frame_locked": False, "points": [_point(p) for p in points], "colors": [],
            "texture_resource": "", "texture": {"header": _stamp(t, FRAME), "format": "", "data": b""},
            "uv_coordinates": [], "text": "", "mesh_resource": "", "mesh_file": {"filename": "", "data": b""},
            "mesh_use_embedded_materials": False}


def world_markers(world: World) -> list[dict]:
    """The world's fixed geometry as markers at t = 0."""
    walls = world_walls(world)
    grey, dark = (0.5, 0.5, 0.5, 1.0), (0.2, 0.2, 0.2, 1.0)
    markers = []
    if len(walls.segments):
        markers.append(_marker(0.0, "walls", 0, LINE_LIST, walls.segments.reshape(-1, 2), dark, 0.03))
    for i, polygon in enumerate(walls.polygons):
        markers.append(_marker(0.0, "obstacles", i, LINE_STRIP, [*polygon, polygon[0]], grey, 0.02))
    for i, boundary in enumerate(world.boundary):
        markers.append(_marker(0.0, "boundaries", i, LINE_STRIP, boundary.points, (0.1, 0.4, 0.8, 1.0), 0.02))
    for i, landmark in enumerate(world.landmark):
        markers.append({**_marker(0.0, "landmarks", i, SPHERE, [], (0.9, 0.3, 0.1, 1.0), 0.2),
                        "pose": _pose(landmark.at), "text": landmark.name})
    return markers


def write_mcap(world: World, traj: Trajectory, path: str | Path) -> dict[str, int]:
    """Write the run (`world`, `traj`) to `path` as MCAP (see the module docstring); messages per topic."""
    path = Path(path)
    counts: dict[str, int] = {}

    def write(tmp: Path) -> None:
        with tmp.open("wb") as fh:
            writer = Writer(fh)
            schemas = {name: writer.register_msgdef(name, text) for name, text in MSGDEFS.items()}

            def put(topic: str, kind: str, message: dict, t: float) -> None:
                writer.write_message(topic, schemas[kind], message, log_time=nanoseconds(t),
                                     publish_time=nanoseconds(t))
                counts[topic] = counts.get(topic, 0) + 1

            put("/world", "visualization_msgs/msg/MarkerArray", {"markers": world_markers(world)}, 0.0)
            sensor = world.robots.range_sensor
            angles = None if sensor is None or traj.ranges is None else ray_angles(sensor.rays, sensor.fov)
            for k, t in enumerate(traj.t):
                t = float(t)
                position, heading = traj.position[k], traj.heading[k]
                put("/tf", "tf2_msgs/msg/TFMessage", {"transforms": [
                    {"header": _stamp(t, FRAME), "child_frame_id": f"robot_{i}",
                     "transform": {"translation": _point(p), "rotation": yaw(h)}}
                    for i, (p, h) in enumerate(zip(position, heading, strict=True))]}, t)
                put("/robots", "geometry_msgs/msg/PoseArray", {
                    "header": _stamp(t, FRAME),
                    "poses": [_pose(p, h) for p, h in zip(position, heading, strict=True)]}, t)
                if angles is not None:
                    step = float(angles[1] - angles[0]) if len(angles) > 1 else 0.0
                    for i, ranges in enumerate(traj.ranges[k]):
                        put(f"/robot_{i}/scan", "sensor_msgs/msg/LaserScan", {
                            "header": _stamp(t, f"robot_{i}"), "angle_min": float(angles[0]),
                            "angle_max": float(angles[-1]), "angle_increment": step, "time_increment": 0.0,
                            "scan_time": 0.0, "range_min": 0.0, "range_max": float(sensor.max_range),
                            "ranges": ranges.astype(np.float32).tolist(), "intensities": []}, t)
                if traj.links is not None and k + 1 < len(traj.link_offsets):
                    pairs = traj.links[traj.link_offsets[k]:traj.link_offsets[k + 1]]
                    ends = position[pairs.reshape(-1)]
                    put("/links", "visualization_msgs/msg/MarkerArray", {"markers": [
                        _marker(t, "links", 0, LINE_LIST, ends, (0.3, 0.6, 0.3, 0.6), 0.01)]}, t)
                if traj.target is not None:
                    target = traj.target[k][traj.alive[k]]
                    put("/targets", "visualization_msgs/msg/MarkerArray", {"markers": [
                        _marker(t, "targets", 0, POINTS, target, (0.8, 0.1, 0.6, 1.0), 0.05)]}, t)
            writer.finish()

    atomic_write(path, write)
    return counts
