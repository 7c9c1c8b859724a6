"""Small ROS bags for the hostile-input tests, made by the tests: a robot with two poses, a
Range sonar, a laser and its /tf mounting, written plain or compressed, and the bombs and
crafted parts of the second sweep (a chunk that inflates to gigabytes, a PointCloud2 that
claims 4e9 points, names with escape bytes). Every file is kilobytes."""
import bz2
import functools
import sqlite3

import lz4.frame
import numpy as np
import pytest

pytest.importorskip("rosbags")
from rosbags.rosbag2 import Writer as Writer2  # noqa: E402
from rosbags.rosbag2.enums import CompressionFormat, CompressionMode, StoragePlugin  # noqa: E402

from tests.tool.io.test_bags import T0, Bag  # noqa: E402

try:  # the zstd rosbags uses
    from compression import zstd  # noqa: F401
except ImportError:
    from backports import zstd

MOUNTS = ["--mount", "0=0.2,0.1,0.5"]


def robot(ros2=False, topic="/sonar_0", frame="laser", base="base_link", scan=None, pose=None,
          mount=(0.1, 0.0, 0.0)):
    """A Bag: two poses on /odom, two Range readings on `topic`, two scans on /scan in
    `frame`, the laser's mounting on /tf_static (`base` -> `frame`). `scan` and `pose` update
    the fields of every scan and the second pose."""
    bag = Bag(ros2)
    T = bag.T
    x1, y1, yaw1 = pose or (2.0, 1.0, np.pi / 2)
    for t, (x, y, yaw) in ((T0, (1.0, 0.0, 0.0)), (T0 + 1, (x1, y1, yaw1))):
        vec = T["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0)
        bag.add("/odom", "nav_msgs/msg/Odometry", t, T["nav_msgs/msg/Odometry"](
            header=bag.header(t, "odom"), child_frame_id=base,
            pose=T["geometry_msgs/msg/PoseWithCovariance"](pose=bag.pose(x, y, yaw),
                                                           covariance=np.zeros(36)),
            twist=T["geometry_msgs/msg/TwistWithCovariance"](
                twist=T["geometry_msgs/msg/Twist"](linear=vec, angular=vec), covariance=np.zeros(36))))
    bag.tf(T0, base, frame, *mount)
    for t, r in ((0.25, 1.5), (0.75, 2.0)):
        bag.add(topic, "sensor_msgs/msg/Range", T0 + t, T["sensor_msgs/msg/Range"](
            header=bag.header(T0 + t, "sonar_0_link"), radiation_type=0, field_of_view=0.42,
            min_range=0.15, max_range=5.0, range=r))
    fields = dict(angle_min=-np.pi / 2, angle_max=np.pi / 2, angle_increment=np.pi / 2,
                  time_increment=0.0, scan_time=0.1, range_min=0.05, range_max=4.0)
    fields.update(scan or {})
    for t in (0.0, 1.0):
        bag.add("/scan", "sensor_msgs/msg/LaserScan", T0 + t, T["sensor_msgs/msg/LaserScan"](
            header=bag.header(T0 + t, frame), ranges=np.array([1.0, 2.0, 4.0], dtype=np.float32),
            intensities=np.zeros(0, np.float32), **fields))
    return bag


def write1(bag, path, compression=None, compressor=None):
    """A ROS 1 bag, its chunks compressed by `compression` ("bz2", "lz4"); `compressor`
    replaces the writer's compressor (the bytes it returns are stored as each chunk)."""
    from rosbags.rosbag1 import Writer

    writer = Writer(path)
    if compression:
        writer.set_compression(getattr(Writer.CompressionFormat, compression.upper()))
    if compressor:
        writer.compressor = compressor
    _write(bag, writer, bag.ts.serialize_ros1)
    return path


def write2(bag, path, mode=None, compressor=None):
    """A ROS 2 bag folder, zstd-compressed by `mode`: "file" or "message" (sqlite3), or
    "mcap" (an MCAP file, its chunks compressed; `compressor` replaces the compressor)."""
    mcap = mode == "mcap"
    writer = Writer2(path, version=9, **({"storage_plugin": StoragePlugin.MCAP} if mcap else {}))
    if mode:
        writer.set_compression(CompressionMode.STORAGE if mcap else getattr(CompressionMode, mode.upper()),
                               CompressionFormat.ZSTD)

    def patch(w):
        if compressor:
            w.storage.compressor = compressor
    _write(bag, writer, bag.ts.serialize_cdr, patch)
    return path


def _write(bag, writer, serialize, after_open=None):
    conns = {}
    with writer:
        if after_open:
            after_open(writer)
        for topic, kind, t, msg in sorted(bag.messages, key=lambda m: m[2]):
            if topic not in conns:
                conns[topic] = writer.add_connection(topic, kind, typestore=bag.ts)
            writer.write(conns[topic], int(t * 1e9), serialize(msg, kind))


@functools.cache
def streams(compress, piece: int, count: int) -> bytes:
    """`count` copies of one compressed stream of `piece` zero bytes: a few kilobytes that
    inflate to piece x count bytes (bz2, lz4 and zstd read concatenated streams)."""
    return compress(b"\0" * piece) * count


def bz2_bomb(count=500):
    return streams(bz2.compress, 9_000_000, count)  # 45 bytes a stream: 4.5 GB from 22 KB


def lz4_bomb(count=64):
    return streams(lz4.frame.compress, 1 << 20, count)  # 4 KB a MiB


def zstd_bomb(count=128):
    return streams(zstd.compress, 8 << 20, count)  # 1 GiB from about 40 KB


def bomb_ros2_file(path):
    """A ROS 2 bag compressed file by file whose storage file inflates to 1 GiB."""
    write2(robot(True), path, "file")
    (storage,) = path.glob("*.zstd")
    storage.write_bytes(zstd_bomb())
    return path


def bomb_ros2_message(path, count=128):
    """A ROS 2 bag compressed message by message, one message of which inflates to
    `count` x 8 MiB."""
    write2(robot(True), path, "message")
    (db,) = path.glob("*.db3")
    with sqlite3.connect(db) as con:
        con.execute("UPDATE messages SET data = ? WHERE id = (SELECT MIN(id) FROM messages)",
                    (zstd_bomb(count),))
    return path


def cloud_bag(path, width=10**9, height=4):
    """A ROS 1 bag with a PointCloud2 sonar message that claims width x height points in
    48 bytes of data."""
    bag = robot(False)
    F = bag.T["sensor_msgs/msg/PointField"]
    bag.add("/sonar", "sensor_msgs/msg/PointCloud2", T0 + 0.5, bag.T["sensor_msgs/msg/PointCloud2"](
        header=bag.header(T0 + 0.5), height=height, width=width,
        fields=[F(name=n, offset=4 * i, datatype=7, count=1) for i, n in enumerate("xyz")],
        is_bigendian=False, point_step=12, row_step=12, data=np.zeros(48, np.uint8),
        is_dense=True))
    bag.messages = [m for m in bag.messages if m[0] != "/sonar_0"]
    return write1(bag, path)
