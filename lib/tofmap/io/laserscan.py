"""A laser's scans -> the reference point map, and the laser's view, for the criteria.

The paper's reference Q is the laser's map (Section 4). A planar laser publishes scans
(``sensor_msgs/LaserScan``: ``angle_min``, ``angle_increment``, ``range_min``,
``range_max``, ``ranges``) in its own frame; with the robot's pose at each scan and the
laser's mounting on the robot, every beam's range becomes a world point:

    q = p + R(theta) (m + r (cos(a_m + alpha_i), sin(a_m + alpha_i))),
    alpha_i = angle_min + i angle_increment,

keeping only ranges with range_min <= r < range_max (a range at or beyond range_max, inf
or NaN is the laser's "nothing seen", REP 117, and is no surface). `scan_points` does that.

The laser's view, for cropping the sonar map to what the laser saw (Section 5), is its field
of view from every scan pose: angular sectors from angle_min to angle_max about the laser,
unbounded in range, the rule `tofmap.paper.evaluation.laser_view` uses. It is written beside
the reference as NAME_view.csv (`write_reference`), read back by `read_view` and made into
sectors by `tofmap.scoring.views.fov_view`.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from ..progress import track
from ..validation import FormatError, as_points
from .files import OutputPlan, check_limit, shown
from .laserbeams import posed_scans, scan_points
from .text import read_table, write_points

#: Columns of the laser-view table: the laser's pose in the world frame at each scan (s, m,
#: m, rad) and its field of view (rad) and maximum range (m).
VIEW_COLUMNS = ("t", "x", "y", "theta", "angle_min", "angle_max", "range_max")
_VIEW_MARK = "# tofmap laser view"


def view_path(reference) -> Path:
    """Where the view of a reference map NAME.csv lives: NAME_view.csv beside it.

    Examples
    --------
    >>> view_path("runs/laser.csv").as_posix()
    'runs/laser_view.csv'
    """
    reference = Path(reference)
    return reference.with_name(f"{reference.stem}_view.csv")


def _is_view(path: Path) -> bool:
    try:
        with open(path, encoding="utf-8") as fh:
            return fh.readline().startswith(_VIEW_MARK)
    except (OSError, UnicodeDecodeError):
        return False


def reference_outputs(path, inputs=()) -> OutputPlan:
    """The reference map NAME.csv (named) and its view NAME_view.csv (a sidecar, replaced
    only when it is a laser view written before).

    Examples
    --------
    >>> [target.name for target, *_ in reference_outputs("laser.csv").targets]
    ['laser.csv', 'laser_view.csv']
    """
    path = Path(path)
    if path.suffix.lower() != ".csv":
        raise FormatError(f"{shown(path)}: the laser reference is written as NAME.csv")
    plan = OutputPlan(tuple(inputs))
    plan.add(path)
    plan.add(view_path(path), named=False, belongs=_is_view, label=f"the reference {shown(path)}")
    return plan


def write_reference(path, points, view: pd.DataFrame, inputs=()) -> Path:
    """Write the laser reference map (x, y, m) and its view table, together or not at all.

    See Also
    --------
    read_view : reads the view back; `maps.read_map` reads the map.

    Examples
    --------
    >>> import tempfile
    >>> view = pd.DataFrame({"t": [0.0], "x": [0.0], "y": [0.1], "theta": [np.pi / 2],
    ...                      "angle_min": [-0.5], "angle_max": [0.5], "range_max": [5.6]})
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = write_reference(Path(tmp) / "laser.csv", [(0.48, 0.98), (0.0, 2.1)], view)
    ...     print(sorted(p.name for p in Path(tmp).iterdir()))
    ...     print(view_path(path).read_text(), end="")
    ['laser.csv', 'laser_view.csv']
    # tofmap laser view: the laser's pose and field of view at each scan of laser.csv (m, rad)
    t,x,y,theta,angle_min,angle_max,range_max
    0.0,0.0,0.1,1.5707963267948966,-0.5,0.5,5.6
    """
    path = Path(path)
    plan = reference_outputs(path, inputs).check()
    P = as_points(points, name=shown(path))
    view = view[list(VIEW_COLUMNS)]
    with plan.write() as temps:
        write_points(temps[path], P)
        with open(temps[view_path(path)], "w", encoding="utf-8", newline="\n") as fh:
            fh.write(f"{_VIEW_MARK}: the laser's pose and field of view at each scan of "
                     f"{path.name} (m, rad)\n")
            view.to_csv(fh, index=False, lineterminator="\n")
    return path


def read_view(path) -> pd.DataFrame:
    """The laser-view table (`VIEW_COLUMNS`) written by `write_reference`, checked; turn it
    into sectors with `tofmap.scoring.views.fov_view`.

    Examples
    --------
    >>> import tempfile
    >>> from tofmap.scoring.views import fov_view
    >>> view = pd.DataFrame({"t": [0.0], "x": [0.0], "y": [0.1], "theta": [np.pi / 2],
    ...                      "angle_min": [-0.5], "angle_max": [0.5], "range_max": [5.6]})
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     table = read_view(view_path(write_reference(Path(tmp) / "l.csv", [(0, 2)], view)))
    >>> sectors = fov_view(table[["x", "y", "theta"]], table["angle_min"], table["angle_max"])
    >>> sectors.contains([(0.0, 3.0), (3.0, 0.1)]).tolist()  # ahead of the laser; beside it
    [True, False]
    """
    df = read_table(path, "laser view")
    missing = [c for c in VIEW_COLUMNS if c not in df.columns]
    if missing:
        raise FormatError(f"{shown(path)}: missing column(s) {missing}; expected {list(VIEW_COLUMNS)}")
    for c in VIEW_COLUMNS:
        values = pd.to_numeric(df[c], errors="coerce").to_numpy(float)
        if not np.isfinite(values).all() and c != "range_max":
            raise FormatError(f"{shown(path)}: column {c!r} has non-numeric or infinite values")
        df[c] = values
    if len(df) == 0:
        raise FormatError(f"{shown(path)}: the view has no scans")
    if ((df["angle_max"] - df["angle_min"]) <= 0).any():
        raise FormatError(f"{shown(path)}: angle_max must exceed angle_min in every scan")
    return df[list(VIEW_COLUMNS)]


def _check_values(path, poses, scans, mount, laser_topic, pose_topic) -> None:
    """NaN or infinite poses, mountings and scan angles of a bag are the bag's fault: said
    here, naming it, not later as points at infinity of the reference about to be written."""
    bad = ~np.isfinite(poses[["t", "x", "y", "theta"]].to_numpy(float)).all(axis=1)
    if bad.any():
        first = poses["t"].iloc[int(np.argmax(bad))]
        raise FormatError(f"{shown(path)}: the pose topic {shown(pose_topic)} holds NaN or infinite "
                          f"values ({int(bad.sum())} pose(s); first at t = {first})")
    if not np.isfinite(np.asarray(mount, dtype=float)).all():
        shown_mount = ", ".join(f"{float(v):g}" for v in mount)
        raise FormatError(f"{shown(path)}: the laser's mounting ({shown_mount}) holds NaN or infinite "
                          "values")
    for t, angle_min, step, _range_min, _range_max, ranges in scans:
        if not (np.isfinite(t) and np.isfinite(angle_min) and np.isfinite(step)):
            raise FormatError(f"{shown(path)}: a scan on {shown(laser_topic)} (t = {t}) has a NaN or "
                              f"infinite angle_min or angle_increment ({angle_min}, {step})")
        if step == 0:  # its beams have no directions, its view no width (--crop refuses it)
            raise FormatError(f"{shown(path)}: a scan on {shown(laser_topic)} (t = {t}) has "
                              f"angle_increment 0 for its {len(ranges)} beams: no laser scan")


def read_laser_bag(path, scan_topic=None, odom_topic=None, mount=None, base_frame=None,
                   interpolation: str = "linear", *, preset_mount=None, delay=None):
    """The laser reference of a ROS bag: (points (N, 2) m, view table, report).

    The scans of `scan_topic` (the one LaserScan topic when not named), the robot's pose at
    each scan's time from `odom_topic` (interpolated; scans outside the poses' times are
    dropped), and the laser's mounting `mount` = (x, y, angle), m and rad, or, when not
    given, from ``/tf``/``/tf_static`` (base frame to the scans' frame), or else
    `preset_mount` = ((x, y, angle), where it comes from), a robot preset's.

    The laser's time offset against the odometry (`tofmap.io.laserdelay`): `delay` = None
    estimates it and applies it only when it is clearly better; a number (s, the stamps late
    by it) applies that. A scan stamped t is placed at the pose of t - delay.

    The report holds ``laser`` and ``pose`` (the topics), ``mount`` (where the mounting came
    from), ``preset`` (True when it is the preset's), ``scans``, ``dropped_scans``, and
    ``delay``: the `laserdelay.DelayEstimate`, or the given offset (a float).

    See Also
    --------
    scan_points : the geometry, with an example that needs no bag.
    write_reference : writes the points and the view for ``tofmap compare --crop``.
    synthbag.write_pioneer_bag : a bag to try it on (its example reads one).

    Examples
    --------
    The tiny bag (`bagexample`): the laser, 0.1 m ahead of the robot by ``/tf_static``, sees
    the wall at x = 3.1 from both poses; the robot stands still at each stamp, so no time
    offset is needed (and none is applied):

    >>> import tempfile
    >>> from tofmap.io.bagexample import write_example_bag
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     points, view, report = read_laser_bag(write_example_bag(Path(tmp) / "tiny.bag"), delay=0.0)
    >>> points.round(3).tolist(), report["mount"], report["scans"]
    ([[3.1, 0.0], [3.1, 0.0]], '/tf (base_link to laser)', 2)
    >>> view[["t", "x", "angle_min", "angle_max"]].values.tolist()
    [[1000.0, 1.1, -0.5, 0.5], [1001.0, 2.1, -0.5, 0.5]]
    """
    from . import bagmsgs as msgs
    from .laserdelay import estimate_delay
    from .rosbag import bag_topics, choose, message_count, open_bag

    scans, poses, tf, child, frame, beams = [], [], msgs.TfTree(), None, None, 0
    with open_bag(path) as reader:
        topics = bag_topics(reader)
        if scan_topic is None and not any(t.kind == "laser" for t in topics):
            raise FormatError(f"{shown(path)}: the bag has no sensor_msgs/LaserScan topic (it has "
                              f"{'; '.join(str(t) for t in topics) or 'no topics'}): no laser "
                              "reference can be made from it")
        laser = choose(topics, ("laser",), scan_topic, "laser", "--scan", path)[0]
        if laser.kind != "laser":
            raise FormatError(f"{shown(path)}: {laser} is not a sensor_msgs/LaserScan topic")
        pose = choose(topics, ("pose",), odom_topic, "pose", "--odom", path)[0]
        wanted = {laser.topic, pose.topic} | {t.topic for t in topics if t.kind == "tf"}
        conns = [c for c in reader.connections if c.topic in wanted]
        for conn, timestamp, raw in track(reader.messages(connections=conns), message_count(conns),
                                          f"reading {Path(path).name}", "msg"):
            msg = reader.deserialize(raw, conn.msgtype)
            if conn.topic == pose.topic:
                poses.append((msgs.stamp(msg, timestamp), *msgs.pose_of(msg)))
                child = child or str(getattr(msg, "child_frame_id", "") or "").lstrip("/") or None
            elif conn.topic == laser.topic:
                scans.append((msgs.stamp(msg, timestamp), *msgs.scan_of(msg)))
                frame = frame or msgs.frame_of(msg)
                beams += len(scans[-1][-1])
                check_limit("points", beams, path, "the laser's beams")
            else:
                tf.add(msg)
    report = {"laser": str(laser), "pose": str(pose), "preset": False}
    if not scans:
        raise FormatError(f"{shown(path)}: no messages on the laser topic {shown(laser.topic)}")
    if not poses:
        raise FormatError(f"{shown(path)}: no messages on the pose topic {shown(pose.topic)}")
    base = (base_frame or child or "base_link").lstrip("/")
    if mount is None:
        mount = tf.lookup(base, frame) if frame else None
        if mount is not None:
            report["mount"] = f"/tf ({shown(base)} to {shown(frame)})"
        elif preset_mount is not None:
            mount, report["mount"], report["preset"] = preset_mount[0], preset_mount[1], True
        else:
            raise FormatError(f"{shown(path)}: the laser's mounting is unknown (no /tf from "
                              f"{shown(base)} to {shown(frame or 'its frame')}): give --laser-mount "
                              "X,Y,ANGLE, or --robot NAME for a preset's")
    else:
        report["mount"] = "given"
    table = pd.DataFrame(poses, columns=["t", "x", "y", "theta"]).drop_duplicates("t").sort_values("t")
    table = table.reset_index(drop=True)
    _check_values(path, table, scans, mount, laser.topic, pose.topic)
    stamps = np.array([sc[0] for sc in scans])
    fields = pd.DataFrame([sc[1:5] for sc in scans],
                          columns=["angle_min", "angle_increment", "range_min", "range_max"])
    ranges = [sc[5] for sc in scans]
    if delay is None:
        report["delay"] = estimate_delay(table, stamps, fields, ranges, mount, interpolation)
        shift = report["delay"].applied
    else:
        shift = report["delay"] = float(delay)
    t = stamps - shift
    frame_, kept_ranges, inside = posed_scans(table, t, fields, ranges, interpolation,
                                              f"{shown(path)}: poses")
    if not inside.any():
        raise FormatError(f"{shown(path)}: no laser scan falls within the pose times")
    report["scans"], report["dropped_scans"] = int(inside.sum()), int((~inside).sum())
    points, laser_pose = scan_points(frame_, kept_ranges, mount)
    if not len(points):
        raise FormatError(f"{shown(path)}: every laser range is out of range (no surface seen)")
    first = frame_["angle_min"].to_numpy()
    last = first + np.array([step * max(len(r) - 1, 1)
                             for step, r in zip(frame_["angle_increment"], kept_ranges)])
    view = pd.DataFrame({"t": t[inside], "x": laser_pose[:, 0], "y": laser_pose[:, 1],
                         "theta": laser_pose[:, 2], "angle_min": np.minimum(first, last),
                         "angle_max": np.maximum(first, last), "range_max": frame_["range_max"]})
    return points, view, report


__all__ = ["read_laser_bag", "VIEW_COLUMNS", "scan_points", "view_path", "reference_outputs",
           "write_reference", "read_view"]
