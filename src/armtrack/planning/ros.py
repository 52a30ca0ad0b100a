"""ROS 2 export: a ``trajectory_msgs/msg/JointTrajectory`` as a bag (MCAP) or as YAML.

No ROS installation is needed: the bag is written with the pure-Python ``rosbags``
package (its MCAP writer and CDR serialiser), in the layout ``ros2 bag play DIR``
replays (``metadata.yaml`` plus one ``.mcap`` file, bag format version 8). The YAML is
the message as ``ros2 topic pub TOPIC trajectory_msgs/msg/JointTrajectory "$(cat FILE)"``
accepts it.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from armtrack.errors import InputError

__all__ = ["DEFAULT_TOPIC", "JOINT_TRAJECTORY", "check_topic", "joint_trajectory_yaml", "ros_typestore", "write_ros_bag"]

JOINT_TRAJECTORY = "trajectory_msgs/msg/JointTrajectory"
DEFAULT_TOPIC = "/joint_trajectory"
#: Bag metadata format version (8: rosbag2 of ROS 2 Jazzy and later read it).
BAG_VERSION = 8

# The message definitions (ROS 2 builtin_interfaces, std_msgs, trajectory_msgs), registered
# when a typestore lacks them; dependencies first.
_MSG_DEFS = {
    "builtin_interfaces/msg/Time": "int32 sec\nuint32 nanosec\n",
    "builtin_interfaces/msg/Duration": "int32 sec\nuint32 nanosec\n",
    "std_msgs/msg/Header": "builtin_interfaces/Time stamp\nstring frame_id\n",
    "trajectory_msgs/msg/JointTrajectoryPoint": (
        "float64[] positions\nfloat64[] velocities\nfloat64[] accelerations\nfloat64[] effort\n"
        "builtin_interfaces/Duration time_from_start\n"
    ),
    JOINT_TRAJECTORY: "std_msgs/Header header\nstring[] joint_names\nJointTrajectoryPoint[] points\n",
}


def ros_typestore(store=None):
    """A rosbags typestore that holds JointTrajectory.

    ``store``: a ``rosbags.typesys.Stores`` member (default ``ROS2_JAZZY``). Every type
    of the message the store lacks is registered from its ROS 2 definition.
    """
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    ts = get_typestore(Stores.ROS2_JAZZY if store is None else store)
    for name, text in _MSG_DEFS.items():
        if name not in ts.fielddefs:
            ts.register(get_types_from_msg(text, name))
    return ts


def check_topic(topic: str) -> str:
    """``topic`` if it is a valid ROS 2 topic name, else an InputError."""
    if not isinstance(topic, str) or not topic.startswith("/") or len(topic) < 2 or any(
        not (ch.isalnum() or ch in "_/") for ch in topic
    ) or "//" in topic or topic.endswith("/"):
        raise InputError(f"topic: must be a ROS topic name like '/joint_trajectory', got {topic!r}")
    return topic


def _message(store, msg: dict):
    Header = store.types["std_msgs/msg/Header"]
    Time = store.types["builtin_interfaces/msg/Time"]
    Duration = store.types["builtin_interfaces/msg/Duration"]
    Point = store.types["trajectory_msgs/msg/JointTrajectoryPoint"]
    Msg = store.types[JOINT_TRAJECTORY]
    h = msg["header"]
    points = [
        Point(
            positions=np.asarray(p["positions"], dtype=np.float64),
            velocities=np.asarray(p["velocities"], dtype=np.float64),
            accelerations=np.asarray(p["accelerations"], dtype=np.float64),
            effort=np.asarray(p["effort"], dtype=np.float64),
            time_from_start=Duration(sec=p["time_from_start"]["sec"], nanosec=p["time_from_start"]["nanosec"]),
        )
        for p in msg["points"]
    ]
    header = Header(stamp=Time(sec=h["stamp"]["sec"], nanosec=h["stamp"]["nanosec"]), frame_id=h["frame_id"])
    return Msg(header=header, joint_names=list(msg["joint_names"]), points=points)


def write_ros_bag(traj: Trajectory, path, joint_names, dt: float, topic: str = DEFAULT_TOPIC, *,
                  position_lower=None, position_upper=None, hint: str | None = None) -> Path:
    """Write one JointTrajectory message (``traj`` sampled every ``dt`` s) to a new bag.

    Parameters
    ----------
    traj : Trajectory
    path : path-like
        Bag folder to create; it must not exist (rosbag2's rule).
    joint_names : sequence of str, length n
    dt : float
        Sampling step of the trajectory points [s].
    topic : str
        Topic name, default ``/joint_trajectory``.
    position_lower, position_upper : array_like, shape (n,), optional
        Position limits [rad] (a robot's): a curve that leaves them anywhere is refused
        before the bag is created (:meth:`Trajectory.check_position_limits`, with ``hint``,
        default :data:`~armtrack.planning.trajectory.POSITION_HINT`).

    Returns
    -------
    Path
        The bag folder. The message is recorded at bag time 0 ns.
    """
    from rosbags.rosbag2 import StoragePlugin, Writer

    topic = check_topic(topic)
    path = Path(path)
    if path.exists():
        raise InputError(f"path: must name a new folder (rosbag2 writes into a new folder), got existing {str(path)!r}")
    if not path.parent.is_dir():
        raise InputError(f"path: must be inside an existing folder, got {str(path)!r}")
    from armtrack.planning.trajectory import POSITION_HINT

    msg = traj.to_joint_trajectory(joint_names, dt, position_lower=position_lower, position_upper=position_upper,
                                   hint=POSITION_HINT if hint is None else hint)
    store = ros_typestore()
    raw = store.serialize_cdr(_message(store, msg), JOINT_TRAJECTORY)
    with Writer(path, version=BAG_VERSION, storage_plugin=StoragePlugin.MCAP) as writer:
        conn = writer.add_connection(topic, JOINT_TRAJECTORY, typestore=store)
        writer.write(conn, 0, raw)
    return path


def joint_trajectory_yaml(msg: dict) -> str:
    """The message dict of :meth:`Trajectory.to_joint_trajectory` as YAML.

    Flow-style lists of floats written with ``repr`` (exact), keys in message field
    order: what ``ros2 topic pub`` parses into the message.
    """

    def floats(values) -> str:
        return "[" + ", ".join(repr(float(v)) for v in values) + "]"

    h = msg["header"]
    lines = [
        "header:",
        "  stamp:",
        f"    sec: {int(h['stamp']['sec'])}",
        f"    nanosec: {int(h['stamp']['nanosec'])}",
        f"  frame_id: {json.dumps(h['frame_id'])}",
        "joint_names: [" + ", ".join(json.dumps(n) for n in msg["joint_names"]) + "]",
        "points:",
    ]
    for p in msg["points"]:
        lines += [
            f"- positions: {floats(p['positions'])}",
            f"  velocities: {floats(p['velocities'])}",
            f"  accelerations: {floats(p['accelerations'])}",
            f"  effort: {floats(p['effort'])}",
            "  time_from_start:",
            f"    sec: {int(p['time_from_start']['sec'])}",
            f"    nanosec: {int(p['time_from_start']['nanosec'])}",
        ]
    return "\n".join(lines) + "\n"
