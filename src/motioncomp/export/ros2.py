"""Timed trajectories as a ROS 2 bag in MCAP format (``trajectory_msgs/msg/JointTrajectory``), with rosbags.

No ROS installation is needed: rosbags (pure Python) serialises the messages with its ROS 2
Humble type store. One message per trajectory on ``topic``: joint names ``fr3_joint1`` ...
``fr3_joint7``, one point per control period (positions, velocities, accelerations,
``time_from_start``), ``header.stamp`` zero ("start on receipt", as the joint trajectory
controller reads it). Message i is recorded at the bag time where trajectory i−1 ended plus
:data:`GAP_S`, so ``ros2 bag play`` sends them one after another. A ``std_msgs/msg/String``
on :data:`METADATA_TOPIC` (recorded first) and the bag's ``custom_data`` (key ``motioncomp``)
hold the same JSON: the source file, its metadata, the timing settings and the skipped
trajectories. The file is a single ``.mcap`` (rosbag2 storage, bag format version 8), written
beside its target and renamed into place.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import uuid
from pathlib import Path
from typing import Sequence

import numpy as np

from motioncomp.robot.timing import TimedTrajectory
from motioncomp.runtime.errors import MotioncompError
from motioncomp.runtime.files import json_default

TRAJECTORY_TYPE = "trajectory_msgs/msg/JointTrajectory"
STRING_TYPE = "std_msgs/msg/String"
DEFAULT_TOPIC = "/fr3_arm_controller/joint_trajectory"  # franka_ros2's joint trajectory controller
METADATA_TOPIC = "/motioncomp/metadata"
GAP_S = 1.0  # bag time between the end of one trajectory and the next message


def _typestore():
    try:
        from rosbags.typesys import Stores, get_typestore
    except ImportError:
        raise MotioncompError("ROS 2 bags need rosbags: pip install 'motioncomp[ros]'") from None

    return get_typestore(Stores.ROS2_HUMBLE)


def _duration(store, seconds: float):
    ns = int(round(seconds * 1e9))
    return store.types["builtin_interfaces/msg/Duration"](sec=ns // 10**9, nanosec=ns % 10**9)


_TOKEN = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


def check_topic(topic: str) -> str:
    """``topic`` if it is a fully qualified ROS 2 topic name (rcl's rules: starts with '/', tokens of ASCII letters,
    digits and '_' that do not start with a digit, no '//', no trailing '/'), else a one-line error."""
    if not isinstance(topic, str) or not topic.startswith("/") or topic == "/" or topic.endswith("/"):
        why = "it must start with '/' and name a topic after it"
    elif "//" in topic:
        why = "it holds an empty token ('//')"
    else:
        bad = next((t for t in topic[1:].split("/") if not _TOKEN.fullmatch(t)), None)
        if bad is None:
            return topic
        why = (f"token {bad!r} starts with a digit" if bad[:1].isdigit() else
               f"token {bad!r} holds characters other than ASCII letters, digits and '_'")
    raise MotioncompError(f"--topic {topic!r} is not a valid ROS 2 topic name: {why} "
                          "(like /arm/joint_trajectory)")


def trajectory_message(store, timed: TimedTrajectory, joint_names: Sequence[str]):
    """A ``JointTrajectory`` with one point per sample of ``timed``."""
    T = store.types
    point = T["trajectory_msgs/msg/JointTrajectoryPoint"]
    points = [point(positions=timed.q[k], velocities=timed.qd[k], accelerations=timed.qdd[k],
                    effort=np.zeros(0), time_from_start=_duration(store, float(timed.t[k])))
              for k in range(len(timed.t))]
    header = T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](sec=0, nanosec=0), frame_id="")
    return T[TRAJECTORY_TYPE](header=header, joint_names=list(joint_names), points=points)


def _write(bag_dir: Path, streams: Sequence[tuple[int, TimedTrajectory]], joint_names: Sequence[str],
           topic: str, metadata: dict) -> Path:
    from rosbags.rosbag2 import StoragePlugin, Writer

    store = _typestore()
    text = json.dumps(metadata, default=json_default)
    with Writer(bag_dir, version=8, storage_plugin=StoragePlugin.MCAP) as writer:
        writer.set_custom_data("motioncomp", text)
        meta_conn = writer.add_connection(METADATA_TOPIC, STRING_TYPE, typestore=store)
        conn = writer.add_connection(topic, TRAJECTORY_TYPE, typestore=store)
        writer.write(meta_conn, 0, store.serialize_cdr(store.types[STRING_TYPE](data=text), STRING_TYPE))
        stamp = 0.0
        for _, timed in streams:
            msg = trajectory_message(store, timed, joint_names)
            writer.write(conn, int(round(stamp * 1e9)), store.serialize_cdr(msg, TRAJECTORY_TYPE))
            stamp += timed.duration + GAP_S
    return bag_dir / f"{bag_dir.name}.mcap"


def write_ros2_bag(path: Path, streams: Sequence[tuple[int, TimedTrajectory]], joint_names: Sequence[str],
                   topic: str = DEFAULT_TOPIC, metadata: dict | None = None) -> Path:
    """Write ``streams`` ((index, timed trajectory) pairs) as one MCAP file at ``path``, atomically."""
    check_topic(topic)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    work = path.parent / f".{path.name}.{uuid.uuid4().hex[:12]}.tmp"
    work.mkdir()
    try:
        mcap = _write(work / "bag", streams, joint_names, topic, dict(metadata or {}))
        with open(mcap, "rb+") as f:
            os.fsync(f.fileno())
        os.replace(mcap, path)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return path


def read_ros2_bag(path: Path, topic: str | None = None) -> tuple[list[tuple[list[str], TimedTrajectory]], dict]:
    """(joint names, trajectory) of each message on ``topic`` (default: every ``JointTrajectory`` topic) of an
    MCAP bag, in bag order, and the metadata JSON on :data:`METADATA_TOPIC` ({} without one)."""
    from rosbags.rosbag2 import Reader

    store = _typestore()
    trajectories, metadata = [], {}
    with Reader(Path(path)) as reader:
        for conn, _, raw in reader.messages():
            if conn.topic == METADATA_TOPIC:
                metadata = json.loads(store.deserialize_cdr(raw, STRING_TYPE).data)
            elif conn.msgtype == TRAJECTORY_TYPE and (topic is None or conn.topic == topic):
                msg = store.deserialize_cdr(raw, TRAJECTORY_TYPE)
                pts = msg.points
                t = np.array([p.time_from_start.sec + p.time_from_start.nanosec * 1e-9 for p in pts])
                timed = TimedTrajectory(t, np.array([p.positions for p in pts]), np.array([p.velocities for p in pts]),
                                        np.array([p.accelerations for p in pts]))
                trajectories.append((list(msg.joint_names), timed))
    return trajectories, metadata
