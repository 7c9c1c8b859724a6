"""The ROS messages robots publish, decoded into plain numbers (for `tofmap.io.rosbag`).

Sonar, in the forms real drivers use:

- ``sensor_msgs/Range``: one message per transducer and firing (``range``, ``max_range``,
  ``field_of_view``), one topic per transducer;
- ``p2os_msgs/SonarArray`` and any message with a ``ranges`` array (other than a laser
  scan): one element per transducer, element i being transducer i;
- ``sensor_msgs/PointCloud`` and ``PointCloud2`` (RosAria's ``/sonar``): one point per
  transducer, in the frame of the message; the range of transducer i is the distance from
  its mounting to point i.

Poses (``nav_msgs/Odometry``, ``geometry_msgs/PoseStamped``, ``PoseWithCovarianceStamped``),
laser scans (``sensor_msgs/LaserScan``) and transforms (``tf2_msgs/TFMessage`` on ``/tf`` and
``/tf_static``, kept as a tree of 2-D rigid motions, `TfTree`).
"""
from __future__ import annotations

from collections import deque

import numpy as np

RANGE = "sensor_msgs/msg/Range"
LASER = "sensor_msgs/msg/LaserScan"
CLOUDS = ("sensor_msgs/msg/PointCloud", "sensor_msgs/msg/PointCloud2")
POSES = ("nav_msgs/msg/Odometry", "geometry_msgs/msg/PoseStamped",
         "geometry_msgs/msg/PoseWithCovarianceStamped")
TF = "tf2_msgs/msg/TFMessage"
_LASERS = (LASER, "sensor_msgs/msg/MultiEchoLaserScan")


def kind_of(msgtype: str, fields=None) -> str:
    """What a topic of this message type holds: "range", "array", "cloud" (sonar), "laser",
    "pose", "tf" or "other". `fields` (the type's field names) finds "any message with a
    ranges array".

    Examples
    --------
    >>> kind_of("sensor_msgs/msg/LaserScan"), kind_of("p2os_msgs/msg/SonarArray", ["header", "ranges"])
    ('laser', 'array')
    >>> kind_of("std_msgs/msg/String", ["data"])
    'other'
    """
    if msgtype == RANGE:
        return "range"
    if msgtype in CLOUDS:
        return "cloud"
    if msgtype in _LASERS:
        return "laser"
    if msgtype in POSES:
        return "pose"
    if msgtype == TF:
        return "tf"
    if fields is not None and "ranges" in fields:
        return "array"
    return "other"


def stamp(msg, fallback_ns: int) -> float:
    """The message's header time, s; the bag's record time when the stamp is zero (unset).

    Examples
    --------
    >>> from types import SimpleNamespace as M
    >>> msg = M(header=M(stamp=M(sec=1000, nanosec=500_000_000)))
    >>> stamp(msg, 7 * 10**9), stamp(M(header=M(stamp=M(sec=0, nanosec=0))), 7 * 10**9)
    (1000.5, 7.0)
    """
    header = getattr(msg, "header", None)
    if header is not None:
        st = header.stamp
        t = st.sec + st.nanosec * 1e-9
        if t > 0:
            return t
    return fallback_ns * 1e-9


def yaw(q) -> float:
    """Heading of a quaternion (rotation about z), as ROS tf does it.

    Examples
    --------
    >>> from types import SimpleNamespace as M
    >>> round(float(np.degrees(yaw(M(x=0.0, y=0.0, z=np.sin(np.pi / 4), w=np.cos(np.pi / 4))))), 6)
    90.0
    """
    return float(np.arctan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z)))


def pose_of(msg) -> tuple[float, float, float]:
    """(x, y, heading) of an Odometry, PoseStamped or PoseWithCovarianceStamped message.

    Examples
    --------
    An Odometry's pose is nested twice (pose.pose), a PoseStamped's once:

    >>> from types import SimpleNamespace as M
    >>> pose = M(position=M(x=1.0, y=2.0, z=0.0), orientation=M(x=0.0, y=0.0, z=0.0, w=1.0))
    >>> pose_of(M(pose=M(pose=pose))), pose_of(M(pose=pose))
    ((1.0, 2.0, 0.0), (1.0, 2.0, 0.0))
    """
    pose = msg.pose
    while hasattr(pose, "pose"):
        pose = pose.pose
    return float(pose.position.x), float(pose.position.y), yaw(pose.orientation)


def frame_of(msg) -> str:
    """The frame of the message's header, without a leading slash ("" when it has none).

    Examples
    --------
    >>> from types import SimpleNamespace as M
    >>> frame_of(M(header=M(frame_id="/laser"))), frame_of(M(data=1))
    ('laser', '')
    """
    header = getattr(msg, "header", None)
    return str(getattr(header, "frame_id", "") or "").lstrip("/")


def cloud_xy(msg) -> np.ndarray:
    """The (x, y) of every point of a PointCloud or PointCloud2 message, in its frame.

    A PointCloud2's size claims (width x height points of point_step bytes, fields at their
    offsets) are checked against the bytes it holds before anything is allocated: a 2 KB
    message may claim 4e9 points.

    Examples
    --------
    >>> from types import SimpleNamespace as M
    >>> data = np.array([[1.0, 2.0], [3.0, 4.0]], "<f4").view(np.uint8).ravel()
    >>> fields = [M(name="x", offset=0, datatype=7), M(name="y", offset=4, datatype=7)]
    >>> cloud = M(fields=fields, is_bigendian=False, width=2, height=1, point_step=8, data=data)
    >>> cloud_xy(cloud).tolist()
    [[1.0, 2.0], [3.0, 4.0]]
    >>> cloud_xy(M(fields=fields, is_bigendian=False, width=10**9, height=4, point_step=8, data=data))
    Traceback (most recent call last):
        ...
    ValueError: a PointCloud2 claims 4,000,000,000 points of 8 bytes, but holds 16 bytes
    """
    if hasattr(msg, "points"):  # sensor_msgs/PointCloud: geometry_msgs/Point32[]
        return np.array([(p.x, p.y) for p in msg.points], dtype=float).reshape(-1, 2)
    fields = {f.name: f for f in msg.fields}
    if "x" not in fields or "y" not in fields:
        raise ValueError("the PointCloud2 has no x and y fields")
    types = {7: "f4", 8: "f8"}  # PointField FLOAT32, FLOAT64
    order = ">" if msg.is_bigendian else "<"
    n, step = int(msg.width) * int(msg.height), int(msg.point_step)
    data = np.asarray(msg.data, dtype=np.uint8).tobytes()
    for name in "xy":
        f = fields[name]
        if f.datatype not in types:
            raise ValueError(f"the PointCloud2 field {name} has datatype {f.datatype}, not a float")
        if not 0 <= int(f.offset) <= step - np.dtype(types[f.datatype]).itemsize:
            raise ValueError(f"the PointCloud2 field {name} lies at offset {f.offset}, outside its "
                             f"points of {step} bytes")
    if n and n * step > len(data):
        raise ValueError(f"a PointCloud2 claims {n:,} points of {step} bytes, but holds "
                         f"{len(data):,} bytes")
    out = np.empty((n, 2))
    for col, name in enumerate("xy"):
        f = fields[name]
        out[:, col] = np.ndarray((n,), dtype=order + types[f.datatype], buffer=data,
                                 offset=int(f.offset), strides=(step,))
    return out


def scan_of(msg):
    """(angle_min, angle_increment, range_min, range_max, ranges) of a LaserScan.

    Examples
    --------
    >>> from types import SimpleNamespace as M
    >>> *fields, ranges = scan_of(M(angle_min=-0.5, angle_increment=0.5, range_min=0.02,
    ...                             range_max=5.6, ranges=[1.0, float("inf"), 2.0]))
    >>> fields, ranges.tolist()
    ([-0.5, 0.5, 0.02, 5.6], [1.0, inf, 2.0])
    """
    return (float(msg.angle_min), float(msg.angle_increment), float(msg.range_min),
            float(msg.range_max), np.asarray(msg.ranges, dtype=float))


class TfTree:
    """The transforms of ``/tf`` and ``/tf_static`` as 2-D rigid motions (x, y, yaw), the last
    value of each parent -> child edge; `lookup` chains them between two frames.

    Examples
    --------
    base_link -> laser_mount 0.1 m ahead, laser_mount -> laser turned 90 deg; and odom ->
    base_link, so that base_link is reached backwards from odom:

    >>> from types import SimpleNamespace as M
    >>> def tr(parent, child, x, turn):
    ...     q = M(x=0.0, y=0.0, z=np.sin(turn / 2), w=np.cos(turn / 2))
    ...     return M(header=M(frame_id=parent), child_frame_id=child,
    ...              transform=M(translation=M(x=x, y=0.0, z=0.0), rotation=q))
    >>> tf = TfTree()
    >>> tf.add(M(transforms=[tr("base_link", "laser_mount", 0.1, 0.0), tr("laser_mount", "laser", 0.0, np.pi / 2)]))
    >>> tf.add(M(transforms=[tr("odom", "base_link", 2.0, 0.0)]))
    >>> [round(float(v), 4) + 0.0 for v in tf.lookup("base_link", "laser")]
    [0.1, 0.0, 1.5708]
    >>> [round(float(v), 4) + 0.0 for v in tf.lookup("laser_mount", "odom")], tf.lookup("base_link", "map")
    ([-2.1, 0.0, 0.0], None)
    """

    def __init__(self):
        self.edges = {}

    def add(self, msg) -> None:
        for tr in msg.transforms:
            parent = str(tr.header.frame_id).lstrip("/")
            child = str(tr.child_frame_id).lstrip("/")
            t = tr.transform
            self.edges[(parent, child)] = (float(t.translation.x), float(t.translation.y),
                                           yaw(t.rotation))

    @staticmethod
    def _compose(a, b):
        c, s = np.cos(a[2]), np.sin(a[2])
        return (a[0] + c * b[0] - s * b[1], a[1] + s * b[0] + c * b[1], a[2] + b[2])

    @staticmethod
    def _inverse(a):
        c, s = np.cos(a[2]), np.sin(a[2])
        return (-(c * a[0] + s * a[1]), s * a[0] - c * a[1], -a[2])

    def lookup(self, base: str, frame: str):
        """The pose (x, y, yaw) of `frame` in `base`, or None when no chain of transforms
        joins them."""
        base, frame = base.lstrip("/"), frame.lstrip("/")
        if base == frame:
            return (0.0, 0.0, 0.0)
        links = {}
        for (p, c), m in self.edges.items():
            links.setdefault(p, []).append((c, m))
            links.setdefault(c, []).append((p, self._inverse(m)))
        seen, todo = {base: (0.0, 0.0, 0.0)}, deque([base])
        while todo:
            here = todo.popleft()
            for there, m in links.get(here, []):
                if there not in seen:
                    seen[there] = self._compose(seen[here], m)
                    if there == frame:
                        return seen[there]
                    todo.append(there)
        return None


__all__ = ["RANGE", "LASER", "CLOUDS", "POSES", "TF", "kind_of", "stamp", "yaw", "pose_of",
           "frame_of", "cloud_xy", "scan_of", "TfTree"]
