"""ROS bags -> a sonar log (`tofmap.io.sonarlog.SonarLog`) and a laser reference map.

A ROS 1 ``.bag`` file or a ROS 2 bag folder holds what a sonar log needs: the robot's poses
(an odometry or pose topic), the raw ranges (`tofmap.io.bagmsgs`: Range topics, a SonarArray
or any ``ranges`` array, a PointCloud) and, from ``/tf`` or given, where each transducer is
mounted; and what the reference needs: the laser's scans and its mounting. Read with the
optional `rosbags` package; message types it does not know (``p2os_msgs/SonarArray``) are
registered from the definitions stored in the bag, and the standard ones fill in for a bag
that stores none.

With no topic named, the candidates are listed with their types and message counts and the
obvious one is taken (`bag_topics`, `choose`). A driver that republishes stale values (p2os)
is recognised by its preset or by its share of repeated values, and the log then says to
drop them (``drop_repeats: true``); the log itself keeps every value.
"""
from __future__ import annotations

import re
import tempfile
import warnings
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from ..progress import track
from ..validation import FormatError, InputError, InputWarning, NotAFileError, clip
from . import bagmsgs as msgs
from .baglimits import bag_files, bounded_decompression, check_chunks
from .bagrecover import needs_recovery, recover
from .files import check_limit, existing, need, shown
from .sonarlog import MOUNTING_COLUMNS, POSE_COLUMNS, RANGE_COLUMNS, SonarLog

#: Share of a transducer's values equal to its previous value above which the driver is
#: taken to republish stale values: a moving robot's sonar rarely repeats a range to the
#: millimetre (a still robot does, hence a preset or --keep-repeats can decide instead).
REPEAT_SHARE = 0.5


@dataclass(frozen=True)
class BagTopic:
    """A topic of a bag: its name, message type, message count and what it holds (`kind`:
    "range", "array", "cloud", "pose", "laser", "tf" or "other"; `bagmsgs.kind_of`).

    Examples
    --------
    >>> print(BagTopic("/sonar", "p2os_msgs/msg/SonarArray", 200, "array"))
    /sonar (p2os_msgs/msg/SonarArray, 200 messages)
    """

    topic: str
    msgtype: str
    count: int
    kind: str

    def __str__(self) -> str:  # names read from the bag, escaped
        return f"{shown(self.topic)} ({shown(self.msgtype)}, {self.count} messages)"


def _bag_path(path) -> Path:
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"{shown(path)}: no such file or bag folder")
    if path.is_dir():
        if not (path / "metadata.yaml").is_file():
            existing(path / "metadata.yaml")  # a FIFO or a folder of that name: say so
            raise NotAFileError(f"{shown(path)}: is a folder but not a ROS 2 bag (no metadata.yaml)")
        bag_files(path)  # every storage file regular, before rosbags opens one
        return path
    return existing(path, "bag", sized=False)


def _bag_error(path, exc, what: str) -> FormatError:
    text = " ".join(str(exc).split()) or type(exc).__name__
    return FormatError(f"{shown(path)}: {what} ({shown(clip(text))})")


@contextmanager
def open_bag(path):
    """An open `rosbags` AnyReader, its types completed from the standard ones; every
    failure of the bag itself is a FormatError naming it, and every decompression is
    bounded (`baglimits`: ``--max-chunk-mb``, ``--max-file-mb``).

    See Also
    --------
    bag_topics : what it holds.
    bagexample.write_example_bag : a bag to open.

    Examples
    --------
    >>> import tempfile
    >>> from tofmap.io.bagexample import write_example_bag
    >>> tmp = tempfile.TemporaryDirectory()
    >>> with open_bag(write_example_bag(Path(tmp.name) / "tiny.bag")) as reader:
    ...     print(sorted(c.topic for c in reader.connections))
    ['/pose', '/scan', '/sonar', '/tf_static']
    >>> _ = (Path(tmp.name) / "broken.bag").write_bytes(b"#ROSBAG V2.0\\nnot a record")
    >>> with open_bag(Path(tmp.name) / "broken.bag"):
    ...     pass
    Traceback (most recent call last):
        ...
    tofmap.errors.FormatError: .../broken.bag: not a readable ROS bag (...)
    >>> tmp.cleanup()
    """
    need("rosbags", path)
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    path = _bag_path(path)
    default = get_typestore(Stores.LATEST)
    with bounded_decompression(path), tempfile.TemporaryDirectory(prefix="tofmap-bag-") as tmp:
        source = path
        if needs_recovery(path):  # an unfinished recording: an indexed copy of its records
            try:
                source, text = recover(path, Path(tmp) / "recovered.bag")
            except (InputError, MemoryError):
                raise
            except Exception as exc:
                raise _bag_error(path, exc, "not indexed, and its records could not be read") from None
            warnings.warn(f"{shown(path)}: {text}", InputWarning, stacklevel=3)
        try:
            reader = AnyReader([source], default_typestore=default)
            reader.open()
        except (InputError, MemoryError):  # a limit, a file that is no regular file
            raise
        except Exception as exc:  # rosbags raises its own errors for unreadable bags
            raise _bag_error(path, exc, "not a readable ROS bag") from None
        try:
            check_chunks(reader, path)
            missing = {k: v for k, v in default.fielddefs.items()
                       if k not in reader.typestore.fielddefs}
            if missing:
                reader.typestore.register(missing)
            yield reader
        except (InputError, MemoryError):
            raise
        except Exception as exc:  # a corrupt chunk ("Invalid data stream"), a bad message
            raise _bag_error(path, exc, "a message could not be read") from None
        finally:
            reader.close()


def bag_topics(reader) -> list[BagTopic]:
    """Every topic of an open bag with its type, message count and what it holds.

    See Also
    --------
    open_bag : opens the bag for it.
    choose : picks the topics to read among them.

    Examples
    --------
    >>> import tempfile
    >>> from tofmap.io.bagexample import write_example_bag
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     with open_bag(write_example_bag(Path(tmp) / "tiny_ros2", ros2=True)) as reader:
    ...         topics = bag_topics(reader)
    >>> [(t.topic, t.kind) for t in topics]
    [('/pose', 'pose'), ('/scan', 'laser'), ('/sonar', 'array'), ('/tf_static', 'tf')]
    """
    out = {}
    for c in reader.connections:
        fields = [f[0] for f in reader.typestore.fielddefs.get(c.msgtype, ([], []))[1]]
        prev = out.get(c.topic)
        count = int(getattr(c, "msgcount", 0)) + (prev.count if prev else 0)
        out[c.topic] = BagTopic(c.topic, c.msgtype, count, msgs.kind_of(c.msgtype, fields))
    return sorted(out.values(), key=lambda t: t.topic)


def choose(topics, kinds, named, what: str, option: str, path, many: bool = False) -> list:
    """The topics to read: the `named` ones (checked), or the one candidate of `kinds`;
    several or none is an error listing the candidates with their types and counts.

    Examples
    --------
    >>> topics = [BagTopic("/sonar", "p2os_msgs/msg/SonarArray", 200, "array"),
    ...           BagTopic("/pose", "nav_msgs/msg/Odometry", 200, "pose"),
    ...           BagTopic("/odom", "nav_msgs/msg/Odometry", 50, "pose")]
    >>> [t.topic for t in choose(topics, ("range", "array", "cloud"), None, "sonar", "--sonar",
    ...                          "run.bag", many=True)]
    ['/sonar']
    >>> choose(topics, ("pose",), None, "pose", "--odom", "run.bag")
    Traceback (most recent call last):
        ...
    tofmap.errors.FormatError: run.bag: several pose topics (/pose (nav_msgs/msg/Odometry, 200 messages); /odom (nav_msgs/msg/Odometry, 50 messages)); name one with --odom
    """
    by_name = {t.topic: t for t in topics}
    if named:
        named = [named] if isinstance(named, str) else list(named)
        missing = [n for n in named if n not in by_name]
        if missing:
            raise FormatError(f"{shown(path)}: topic(s) {shown(missing)} not in the bag (it has "
                              f"{'; '.join(str(t) for t in topics) or 'no topics'})")
        return [by_name[n] for n in named]
    found = [t for t in topics if t.kind in kinds]
    if many and found and all(t.kind == "range" for t in found):
        return found  # one Range topic per transducer: all of them
    if len(found) == 1:
        return found
    listing = "; ".join(str(t) for t in (found or topics)) or "no topics"
    if not found:
        raise FormatError(f"{shown(path)}: no {what} topic in the bag (it has {listing}); name one "
                          f"with {option}")
    raise FormatError(f"{shown(path)}: several {what} topics ({listing}); name one with {option}")


def _sensor_ids(range_topics) -> dict:
    """Sensor ids of Range topics: their trailing number (/sonar_3 -> 3), else their order."""
    numbers = [re.search(r"(\d+)\D*$", t) for t in range_topics]
    if all(numbers) and len({int(m.group(1)) for m in numbers}) == len(numbers):
        return {t: int(m.group(1)) for t, m in zip(range_topics, numbers)}
    return {t: i for i, t in enumerate(sorted(range_topics))}


def _mountings_table(mountings) -> pd.DataFrame | None:
    if mountings is None:
        return None
    if isinstance(mountings, dict):
        return pd.DataFrame([(k, *v) for k, v in mountings.items()], columns=list(MOUNTING_COLUMNS))
    return pd.DataFrame(mountings)[list(MOUNTING_COLUMNS)]


def _repeat_share(ranges: pd.DataFrame) -> float:
    if len(ranges) < 2:
        return 0.0
    r = ranges.sort_values(["sensor_id", "t"], kind="stable")
    same = (r["sensor_id"].to_numpy()[1:] == r["sensor_id"].to_numpy()[:-1]) & \
           (r["range"].to_numpy()[1:] == r["range"].to_numpy()[:-1])
    firsts = r["sensor_id"].nunique()
    return float(same.sum() / max(len(r) - firsts, 1))


def message_count(conns):
    """The messages of a bag's connections, for a progress bar (None where a bag does not say).

    >>> from types import SimpleNamespace as Connection
    >>> message_count([Connection(msgcount=3), Connection(msgcount=4)]), message_count([Connection()])
    (7, None)
    """
    try:
        return sum(int(c.msgcount) for c in conns)
    except (AttributeError, TypeError, ValueError):
        return None


def read_sonar_bag(path, range_topics=None, odom_topic=None, mountings=None, *, sonar_topic=None,
                   robot=None, base_frame=None, keep_repeats=None):
    """A sonar log from a ROS 1 (.bag) or ROS 2 bag, and a report of what was decided.

    Parameters
    ----------
    path : the bag
    range_topics : dict {topic: sensor_id} or list of Range topics, optional
    odom_topic : the pose topic (Odometry, PoseStamped, PoseWithCovarianceStamped), optional
    mountings : DataFrame (sensor_id, x, y, angle) or {id: (x, y, angle)}, m and rad, optional
    sonar_topic : a SonarArray / ``ranges`` array / PointCloud topic, optional
    robot : `tofmap.io.robots.Robot`, optional: mountings, theta0, no-echo value, republishing
    base_frame : the robot's frame for ``/tf`` (default: the odometry's child frame, or base_link)
    keep_repeats : True keeps republished values, False drops them, None decides
        (preset, else a repeat share above `REPEAT_SHARE`)

    Returns
    -------
    (SonarLog, report dict)
        The log's options hold ``theta0`` (preset, or half the Range ``field_of_view``) and
        ``drop_repeats``; ``max_range`` is the preset's no-echo value, or the largest
        Range ``max_range``. Ranges follow REP 117: +inf is "no echo", NaN and -inf are
        dropped, and so are negative values (counted in the report).

    See Also
    --------
    read_rosbag : the log alone.
    sonarlog.write_log : writes the log (``tofmap bag2log``).
    synthbag.write_pioneer_bag : a Pioneer bag to try it on (notebook 10 and tests/tool/io/test_bags.py).

    Examples
    --------
    The tiny bag's two transducers (0 ahead, 1 to the left), mounted as given; its 5.0 m
    readings are no echo:

    >>> import tempfile
    >>> from tofmap.io.bagexample import write_example_bag
    >>> mounts = {0: (0.1, 0.0, 0.0), 1: (0.0, 0.1, np.pi / 2)}
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     log, report = read_sonar_bag(write_example_bag(Path(tmp) / "tiny.bag"), mountings=mounts)
    >>> log.ranges["range"].tolist(), report["mountings"], report["pose"]
    ([2.0, 5.0, 1.0, 5.0], 'given', '/pose (nav_msgs/msg/Odometry, 2 messages)')
    >>> log.to_readings(max_range=5.0).los_points.round(3).tolist()  # the wall at x = 3.1
    [[3.1, 0.0], [3.1, 0.0]]
    """
    report = {"negative": 0, "notes": []}
    with open_bag(path) as reader:
        topics = bag_topics(reader)
        if isinstance(range_topics, dict):
            sonar = choose(topics, (), list(range_topics), "sonar", "--sonar", path)
            ids = dict(range_topics)
        elif range_topics:
            sonar = choose(topics, (), list(range_topics), "sonar", "--sonar", path)
            ids = {t: i for i, t in enumerate(range_topics)}
        else:
            sonar = choose(topics, ("range", "array", "cloud"), sonar_topic, "sonar", "--sonar",
                           path, many=True)
            ids = _sensor_ids([t.topic for t in sonar if t.kind == "range"])
        pose = choose(topics, ("pose",), odom_topic, "pose", "--odom", path)[0]
        report.update(sonar=[str(t) for t in sonar], pose=str(pose))
        kinds = {t.topic: t.kind for t in sonar}
        wanted = {t.topic for t in sonar} | {pose.topic} | {t.topic for t in topics if t.kind == "tf"}
        conns = [c for c in reader.connections if c.topic in wanted]
        poses, rows, clouds, tf = [], [], [], msgs.TfTree()
        frames, max_ranges, fovs, child, widths = {}, [], [], None, set()
        for conn, timestamp, raw in track(reader.messages(connections=conns), message_count(conns),
                                          f"reading {Path(path).name}", "msg"):
            msg = reader.deserialize(raw, conn.msgtype)
            if conn.topic == pose.topic:
                poses.append((msgs.stamp(msg, timestamp), *msgs.pose_of(msg)))
                child = child or str(getattr(msg, "child_frame_id", "") or "").lstrip("/") or None
                continue
            kind = kinds.get(conn.topic, "tf")
            if kind == "tf":
                tf.add(msg)
                continue
            t = msgs.stamp(msg, timestamp)
            if kind == "range":
                rows.append((t, ids[conn.topic], float(msg.range)))
                frames.setdefault(ids[conn.topic], msgs.frame_of(msg))
                max_ranges.append(float(msg.max_range))
                fovs.append(float(msg.field_of_view))
            elif kind == "array":
                values = np.asarray(msg.ranges, float)
                widths.add(len(values))
                check_limit("readings", len(rows) + len(values), path, "the bag's sonar readings")
                rows.extend((t, i, float(r)) for i, r in enumerate(values))
            else:
                clouds.append((t, msgs.frame_of(msg), msgs.cloud_xy(msg)))
            check_limit("readings", len(rows) + 16 * len(clouds), path, "the bag's sonar readings")
    base = (base_frame or child or "base_link").lstrip("/")
    table = _mountings_table(mountings)
    if table is not None:
        report["mountings"] = "given"
    elif robot is not None:
        table, report["mountings"] = robot.table(), f"robot preset {robot.name}"
        _check_preset(path, robot, sonar, widths, {ids[t.topic] for t in sonar if t.kind == "range"})
    elif frames and all(tf.lookup(base, f) is not None for f in frames.values() if f):
        table = pd.DataFrame([(i, *tf.lookup(base, f)) for i, f in sorted(frames.items())],
                             columns=list(MOUNTING_COLUMNS))
        report["mountings"] = f"/tf ({shown(base)} to each Range frame)"
    else:
        raise FormatError(f"{shown(path)}: the transducers' mountings are unknown: give --robot "
                          "(a preset), --mountings FILE or --mount ID=X,Y,ANGLE")
    if clouds:
        rows.extend(_cloud_ranges(clouds, table, tf, base, report))
    if not poses:
        raise FormatError(f"{shown(path)}: no messages on the pose topic {shown(pose.topic)}")
    if not rows:
        raise FormatError(f"{shown(path)}: no sonar readings on "
                          f"{shown(', '.join(t.topic for t in sonar))}")
    poses = pd.DataFrame(poses, columns=list(POSE_COLUMNS)).drop_duplicates("t").sort_values("t")
    ranges = pd.DataFrame(rows, columns=list(RANGE_COLUMNS))
    r = ranges["range"].to_numpy()
    negative = np.isfinite(r) & (r < 0)
    report["negative"] = int(negative.sum())
    ranges = ranges[~(np.isnan(r) | (r == -np.inf) | negative)].reset_index(drop=True)
    options = {}
    if robot is not None:
        max_range, options["theta0"] = robot.max_range, float(robot.theta0)
        options["robot"] = robot.name
    else:
        finite = [m for m in max_ranges if np.isfinite(m) and m > 0]
        max_range = max(finite) if finite else None
        half = float(np.median(fovs)) / 2 if fovs else 0.0
        if 0 < half < np.pi / 2:
            options["theta0"] = half
    share = _repeat_share(ranges)
    report["repeat_share"] = share
    if keep_repeats is not None:
        drop = not keep_repeats
    else:
        drop = bool(robot.republishes) if robot is not None else share > REPEAT_SHARE
    options["drop_repeats"] = drop
    return (SonarLog(poses.reset_index(drop=True), table, ranges, max_range, options, shown(path)),
            report)


def _check_preset(path, robot, sonar, widths, range_ids) -> None:
    """A preset whose transducers are not the sonar messages' is the wrong robot: its
    mountings would be given to other transducers, its no-echo value to another driver."""
    n = len(robot.mountings)
    topics = shown(", ".join(t.topic for t in sonar))
    if widths and widths != {n}:
        held = " or ".join(str(w) for w in sorted(widths))
        raise FormatError(f"{shown(path)}: the sonar messages on {topics} hold {held} ranges, but the "
                          f"preset {robot.name} has {n} transducers: not this robot's preset (give "
                          "the right --robot, or --mountings FILE)")
    missing = sorted(range_ids - {m[0] for m in robot.mountings})
    if missing:
        raise FormatError(f"{shown(path)}: the Range topics {topics} give sensor ids {missing[:10]}, "
                          f"which the preset {robot.name} ({n} transducers) lacks: not this robot's "
                          "preset (give the right --robot, or --mountings FILE)")


def _cloud_ranges(clouds, table, tf, base, report):
    """Ranges of PointCloud sonar: point i of a message is transducer i's echo, in the
    message's frame; its range is the distance from that transducer's mounting."""
    mounts = table.set_index("sensor_id").sort_index()
    ids = mounts.index.to_numpy()
    m = mounts[["x", "y"]].to_numpy(float)
    rows, unknown = [], set()
    for t, frame, xy in clouds:
        pose = tf.lookup(base, frame) if frame else (0.0, 0.0, 0.0)
        if pose is None:
            unknown.add(frame)
            pose = (0.0, 0.0, 0.0)
        c, s = np.cos(pose[2]), np.sin(pose[2])
        pts = xy @ np.array([[c, s], [-s, c]]) + pose[:2]
        n = min(len(pts), len(ids))
        rng = np.hypot(*(pts[:n] - m[:n]).T)
        rows.extend(zip([t] * n, ids[:n].tolist(), rng.tolist()))
    if unknown:
        report["notes"].append(f"no /tf from {shown(base)} to {shown(sorted(unknown))}: the cloud's "
                               f"points are taken to be in {shown(base)}")
    return rows


def read_rosbag(path, range_topics=None, odom_topic: str | None = None, mountings=None,
                **options) -> SonarLog:
    """A sonar log from a ROS 1 (.bag) or ROS 2 bag folder (`read_sonar_bag` without its
    report): `range_topics` ({topic: sensor_id} or a list of sensor_msgs/Range topics),
    `odom_topic`, `mountings` ({sensor_id: (x, y, angle)} or a table, m and rad).

    See Also
    --------
    read_sonar_bag : the log and the report of what was decided.

    Examples
    --------
    >>> import tempfile
    >>> from tofmap.io.bagexample import write_example_bag
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     log = read_rosbag(write_example_bag(Path(tmp) / "tiny.bag"), odom_topic="/pose",
    ...                       mountings={0: (0.1, 0.0, 0.0), 1: (0.0, 0.1, np.pi / 2)})
    >>> log.poses[["t", "x"]].values.tolist()
    [[1000.0, 1.0], [1001.0, 2.0]]
    """
    return read_sonar_bag(path, range_topics, odom_topic, mountings, **options)[0]


__all__ = ["BagTopic", "REPEAT_SHARE", "open_bag", "bag_topics", "choose", "message_count",
           "read_sonar_bag", "read_rosbag"]
