"""A tiny ROS bag to try the bag readers on (their examples use it): two seconds of a robot
with a two-transducer ``p2os_msgs/SonarArray`` on ``/sonar``, odometry on ``/pose``, a
three-beam laser on ``/scan`` and its mounting on ``/tf_static``, written with the optional
`rosbags` package. (The reproduction's `tofmap.paper.sim.synthbag` writes a whole simulated
Pioneer run.)

The robot stands at (1, 0) facing +x at t = 1000 s and at (2, 0) at 1001 s; transducer 0
looks ahead, transducer 1 to the left; the laser sits 0.1 m ahead of the centre and sees a
wall 2 m ahead of it straight on (its other beams: nothing within range).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .files import need

#: The p2os SonarArray message, as p2os_msgs defines it.
SONAR_ARRAY = ("p2os_msgs/msg/SonarArray", "Header header\nint32 ranges_count\nfloat64[] ranges\n")
T0 = 1000.0
LASER_MOUNT = (0.1, 0.0, 0.0)


def writer_for(path, ros2: bool, typestore):
    """(a rosbags writer of a ROS 1 bag file or a ROS 2 bag folder at `path`, the function
    that serializes a message for it: ``serialize(msg, msgtype) -> bytes``).

    Examples
    --------
    >>> import tempfile
    >>> from rosbags.typesys import Stores, get_typestore
    >>> ts = get_typestore(Stores.ROS1_NOETIC)
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     writer, serialize = writer_for(Path(tmp) / "one.bag", False, ts)
    ...     with writer:
    ...         conn = writer.add_connection("/n", "std_msgs/msg/Int32", typestore=ts)
    ...         writer.write(conn, 10**9, serialize(ts.types["std_msgs/msg/Int32"](data=7), "std_msgs/msg/Int32"))
    ...     print((Path(tmp) / "one.bag").stat().st_size > 0)
    True
    """
    path = Path(path)
    if ros2:
        from rosbags.rosbag2 import Writer
        return Writer(path, version=9), typestore.serialize_cdr
    from rosbags.rosbag1 import Writer
    return Writer(path), typestore.serialize_ros1


def write_example_bag(path, ros2: bool = False) -> Path:
    """Write the module's bag: a ROS 1 ``.bag`` file at `path`, or a ROS 2 bag folder.

    Examples
    --------
    >>> import tempfile
    >>> from tofmap.io.rosbag import bag_topics, open_bag
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     with open_bag(write_example_bag(Path(tmp) / "tiny.bag")) as reader:
    ...         print(*bag_topics(reader), sep="\\n")
    /pose (nav_msgs/msg/Odometry, 2 messages)
    /scan (sensor_msgs/msg/LaserScan, 2 messages)
    /sonar (p2os_msgs/msg/SonarArray, 2 messages)
    /tf_static (tf2_msgs/msg/TFMessage, 1 messages)
    """
    need("rosbags", path)
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    ts = get_typestore(Stores.ROS2_HUMBLE if ros2 else Stores.ROS1_NOETIC)
    ts.register(get_types_from_msg(SONAR_ARRAY[1], SONAR_ARRAY[0]))
    if "tf2_msgs/msg/TFMessage" not in ts.fielddefs:  # the ROS 1 store lacks it
        ts.register(get_types_from_msg("geometry_msgs/TransformStamped[] transforms",
                                       "tf2_msgs/msg/TFMessage"))
    T = ts.types

    def header(t, frame):
        kw = {} if ros2 else {"seq": 0}
        return T["std_msgs/msg/Header"](**kw, stamp=T["builtin_interfaces/msg/Time"](
            sec=int(t), nanosec=0), frame_id=frame)

    vec = T["geometry_msgs/msg/Vector3"]
    still = T["geometry_msgs/msg/Twist"](linear=vec(x=0.0, y=0.0, z=0.0), angular=vec(x=0.0, y=0.0, z=0.0))
    level = T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0)
    messages = [("/tf_static", "tf2_msgs/msg/TFMessage", T0, T["tf2_msgs/msg/TFMessage"](transforms=[
        T["geometry_msgs/msg/TransformStamped"](header=header(T0, "base_link"), child_frame_id="laser",
                                                transform=T["geometry_msgs/msg/Transform"](
                                                    translation=vec(x=LASER_MOUNT[0], y=0.0, z=0.3),
                                                    rotation=level))]))]
    for k, x in enumerate((1.0, 2.0)):
        t = T0 + k
        messages.append(("/pose", "nav_msgs/msg/Odometry", t, T["nav_msgs/msg/Odometry"](
            header=header(t, "odom"), child_frame_id="base_link",
            pose=T["geometry_msgs/msg/PoseWithCovariance"](pose=T["geometry_msgs/msg/Pose"](
                position=T["geometry_msgs/msg/Point"](x=x, y=0.0, z=0.0), orientation=level),
                covariance=np.zeros(36)),
            twist=T["geometry_msgs/msg/TwistWithCovariance"](twist=still, covariance=np.zeros(36)))))
        messages.append(("/sonar", SONAR_ARRAY[0], t, T[SONAR_ARRAY[0]](
            header=header(t, "base_link"), ranges_count=2, ranges=np.array([2.0 - k, 5.0]))))
        messages.append(("/scan", "sensor_msgs/msg/LaserScan", t, T["sensor_msgs/msg/LaserScan"](
            header=header(t, "laser"), angle_min=-0.5, angle_max=0.5, angle_increment=0.5,
            time_increment=0.0, scan_time=1.0, range_min=0.02, range_max=5.6,
            ranges=np.array([np.inf, 2.0 - k, 5.6], dtype=np.float32), intensities=np.zeros(0, np.float32))))
    writer, ser = writer_for(path, ros2, ts)
    with writer:
        conns = {}
        for topic, msgtype, t, msg in messages:
            if topic not in conns:
                conns[topic] = writer.add_connection(topic, msgtype, typestore=ts)
            writer.write(conns[topic], int(t * 1e9), ser(msg, msgtype))
    return Path(path)


__all__ = ["SONAR_ARRAY", "T0", "LASER_MOUNT", "writer_for", "write_example_bag"]
