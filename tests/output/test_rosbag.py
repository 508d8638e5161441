"""`sim2d export RUN --out run.mcap`: a run folder as ROS 2 messages in MCAP, read back with the mcap
reader and decoded again by a second, independent reader (rosbags, with its own ROS 2 Humble
message definitions): counts, timestamps, poses, scans, links and targets exact."""

from __future__ import annotations

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_typestore

from sim2d import read_trajectory, read_world
from sim2d.cli import main


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    """A shipped obstacle world with range sensors, run 25 periods and exported."""
    folder = tmp_path_factory.mktemp("rosbag")
    run = folder / "run"
    assert main(["run", "barrier_obstacle", "--set", "run.duration=25", "--out", str(run), "--quiet",
                 "--no-plot"]) == 0
    assert main(["export", str(run), "--out", str(folder / "run.mcap")]) == 0
    return read_world(run), read_trajectory(run), folder / "run.mcap"


def by_topic(messages):
    out: dict[str, list] = {}
    for topic, t, message in messages:
        out.setdefault(topic, []).append((t, message))
    return out


def mcap_messages(path):
    with path.open("rb") as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        return by_topic((channel.topic, message.log_time, decoded)
                        for _, channel, message, decoded in reader.iter_decoded_messages())


def rosbags_messages(path):
    store = get_typestore(Stores.ROS2_HUMBLE)
    with Reader(path) as reader:
        return by_topic((c.topic, t, store.deserialize_cdr(raw, c.msgtype)) for c, t, raw in reader.messages())


@pytest.mark.parametrize("read", [mcap_messages, rosbags_messages])
def test_the_mcap_holds_the_run_exactly(exported, read):
    world, traj, path = exported
    topics = read(path)
    n, periods = world.team_size, traj.periods
    stamps = [round(t * 1e9) for t in traj.t]
    assert sorted(topics) == sorted(["/world", "/tf", "/robots", "/links", "/targets",
                                     *(f"/robot_{i}/scan" for i in range(n))])
    assert len(topics["/world"]) == 1
    for topic in ("/tf", "/robots", "/links", "/targets", "/robot_3/scan"):
        assert [t for t, _ in topics[topic]] == stamps, topic  # one per recorded period, at its time
    assert len(stamps) == periods + 1
    for k, (_, poses) in enumerate(topics["/robots"]):
        xy = np.array([[p.position.x, p.position.y] for p in poses.poses])
        yaw = np.array([2 * np.arctan2(p.orientation.z, p.orientation.w) for p in poses.poses])
        assert np.array_equal(xy, traj.position[k])
        assert np.allclose(np.angle(np.exp(1j * (yaw - traj.heading[k]))), 0.0, atol=1e-12)
        header = poses.header
        assert header.frame_id == "world" and header.stamp.sec * 10**9 + header.stamp.nanosec == stamps[k]
    _, tf = topics["/tf"][-1]
    assert [x.child_frame_id for x in tf.transforms] == [f"robot_{i}" for i in range(n)]
    assert tf.transforms[2].transform.translation.x == traj.position[-1, 2, 0]
    for i in range(n):
        for k, (_, scan) in enumerate(topics[f"/robot_{i}/scan"]):
            assert np.array_equal(np.asarray(scan.ranges, dtype=np.float32), traj.ranges[k, i])
    sensor = world.robots.range_sensor
    assert scan.range_max == pytest.approx(sensor.max_range) and len(scan.ranges) == sensor.rays
    assert scan.angle_increment == pytest.approx(2 * np.pi / sensor.rays)
    for k, (_, links) in enumerate(topics["/links"]):
        ends = np.array([[p.x, p.y] for p in links.markers[0].points]).reshape(-1, 2, 2)
        assert np.array_equal(ends, traj.position[k][traj.period_links(k)])
    _, targets = topics["/targets"][-1]
    assert np.array_equal(np.array([[p.x, p.y] for p in targets.markers[0].points]), traj.target[-1])
    _, scene = topics["/world"][0]
    kinds = {m.ns: m.type for m in scene.markers}
    assert kinds == {"obstacles": 4, "landmarks": 2}
    obstacle = next(m for m in scene.markers if m.ns == "obstacles")
    assert [(p.x, p.y) for p in obstacle.points] == [tuple(p) for p in
                                                     [*world.obstacle[0].polygon, world.obstacle[0].polygon[0]]]


def test_export_refuses_what_is_not_a_run_to_mcap(exported, tmp_path, capsys):
    _, _, path = exported
    assert main(["export", str(path.parent / "run"), "--out", str(tmp_path / "run.bag")]) == 2
    assert "expected a .mcap file" in capsys.readouterr().err
    assert main(["export", str(tmp_path / "nothing"), "--out", str(tmp_path / "x.mcap")]) == 2
    assert "not a run folder" in capsys.readouterr().err
