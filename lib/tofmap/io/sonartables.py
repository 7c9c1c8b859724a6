"""The three tables of a sonar log, checked, and turned into `Readings` in the world frame.

A time-of-flight reading only means something with the transducer's position and line of
sight (Section 3 of Barshan 2008); a robot logs instead its poses, where each transducer is
mounted, and raw ranges:

    poses      t, x, y, theta           robot pose in the world (m, rad) at time t (s)
    mountings  sensor_id, x, y, angle   transducer pose in the robot frame (m, rad)
    ranges     t, sensor_id, range      raw range (m) of one firing at time t

`check_tables` checks them (numbers, ids, units); `to_readings` puts each firing at the robot
pose interpolated at its time (`interpolate_poses`) and transforms the mounting to the world
frame. The tables come from a log on disk (`tofmap.io.sonarlog.read_log`) or a ROS bag
(`tofmap.io.rosbag.read_sonar_bag`); `tofmap.io.sonarlog` re-exports every name here.

The examples use one small log: a robot facing +y (theta = pi/2) drives 0.2 m along x in 2 s,
its one transducer 0.2 m ahead of its centre and looking ahead; a wall stands at y = 1 m, so
the echo is at 0.8 m, and 6.5 m is the sensor's no-echo value.
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from ..readings import Readings, half_angle, wrap
from ..validation import FormatError, UnitError, brief, flag, integer_ids, radians, sonar_metres
from .files import check_limit

#: The columns of each table.
POSE_COLUMNS = ("t", "x", "y", "theta")
MOUNTING_COLUMNS = ("sensor_id", "x", "y", "angle")
RANGE_COLUMNS = ("t", "sensor_id", "range")


def _table(df, columns, source) -> pd.DataFrame:
    """Check a table has numeric, finite `columns`; return a copy with a fresh index."""
    if not isinstance(df, pd.DataFrame):
        df = pd.DataFrame(df)
    missing = [c for c in columns if c not in df.columns]
    if missing:
        raise ValueError(f"{source}: missing column(s) {missing}; expected {list(columns)}")
    if len(df) == 0:
        raise ValueError(f"{source}: the table has no rows")
    df = df.reset_index(drop=True).copy()
    for c in columns:
        values = pd.to_numeric(df[c], errors="coerce")
        text = df[c].astype(str).str.strip().str.lower()
        bad = values.isna() & df[c].notna() & ~text.isin(("nan", "inf", "+inf", "-inf"))
        if bad.any():
            i = int(np.flatnonzero(bad.to_numpy())[0])
            raise FormatError(f"{source}: column {c!r} has the non-numeric value "
                              f"{brief(df[c].iloc[i])} (row {i + 1})")
        df[c] = values.astype(float)
        if c == "sensor_id":
            df[c] = integer_ids(df[c].to_numpy(), f"{source}: column 'sensor_id'")
            continue
        finite = np.isfinite(df[c].to_numpy())
        # ranges may be +inf ("no echo", REP 117); everything else must be finite
        allowed = finite | ((c == "range") & (df[c].to_numpy() == np.inf))
        if not allowed.all():
            i = int(np.flatnonzero(~allowed)[0])
            raise FormatError(f"{source}: column {c!r} has NaN or infinite values (first at row {i + 1})")
    return df


def interpolate_poses(poses, t, method: str = "linear", source: str = "poses"):
    """Robot pose (x, y, theta) at times `t`, from a pose table with increasing times.

    "linear" interpolates x, y and the unwrapped heading between the two poses around t;
    "previous" holds the last pose at or before t (odometry published at a low rate).
    Times outside [t_first, t_last] get NaN.

    Examples
    --------
    With the module's small log: half-way between the first two poses, and after the last:

    >>> poses = pd.DataFrame({"t": [0.0, 1.0, 2.0], "x": [0.0, 0.1, 0.2], "y": 0.0, "theta": np.pi / 2})
    >>> interpolate_poses(poses, [0.5, 2.5]).round(4).tolist()
    [[0.05, 0.0, 1.5708], [nan, nan, nan]]
    >>> interpolate_poses(poses, [0.5], "previous").round(4).tolist()
    [[0.0, 0.0, 1.5708]]
    """
    if method not in ("linear", "previous"):
        raise FormatError(f"{source}: unknown pose interpolation {brief(method)}; use 'linear' "
                          "or 'previous'")
    pt = poses["t"].to_numpy(float)
    if np.any(np.diff(pt) <= 0):
        i = int(np.flatnonzero(np.diff(pt) <= 0)[0])
        raise FormatError(f"{source}: times must increase strictly (row {i + 2}: t = {pt[i + 1]} "
                          f"after {pt[i]})")
    t = np.asarray(t, dtype=float)
    heading = np.unwrap(poses["theta"].to_numpy(float))
    x, y = poses["x"].to_numpy(float), poses["y"].to_numpy(float)
    inside = (t >= pt[0]) & (t <= pt[-1])
    if method == "linear":
        out = np.column_stack([np.interp(t, pt, x), np.interp(t, pt, y), np.interp(t, pt, heading)])
    else:
        k = np.clip(np.searchsorted(pt, t, side="right") - 1, 0, len(pt) - 1)
        out = np.column_stack([x[k], y[k], heading[k]])
    out[~inside] = np.nan
    return out


def check_tables(poses, mountings, ranges, source: str = "log"):
    """The three tables of a log, checked (numbers, ids, units); returns fresh copies.

    Errors (FormatError, UnitError) name the table: a sensor_id that is not an integer, a
    transducer listed twice or without a mounting, a negative range, mounting angles beyond
    2 pi (degrees given as radians), a median range above 50 m (millimetres given as metres).
    Pose headings beyond 2 pi may be unwrapped; they are a UnitError when they jump by more
    than pi between two poses (odometry never turns half a turn between two samples) or when
    most are beyond 2 pi (`tofmap.validation.radians`).

    See Also
    --------
    to_readings : checks them first.

    Examples
    --------
    The module's small log with its mounting angle in degrees, then its ranges in millimetres:

    >>> poses = pd.DataFrame({"t": [0.0, 1.0, 2.0], "x": [0.0, 0.1, 0.2], "y": 0.0, "theta": np.pi / 2})
    >>> mountings = pd.DataFrame({"sensor_id": [0], "x": [0.2], "y": [0.0], "angle": [0.0]})
    >>> ranges = pd.DataFrame({"t": [0.5, 1.0, 1.5, 2.5], "sensor_id": 0, "range": [0.8, 0.8, 6.5, 0.8]})
    >>> check_tables(poses, mountings.assign(angle=[90.0]), ranges)
    Traceback (most recent call last):
        ...
    tofmap.errors.UnitError: log: mountings: column 'angle' holds angles up to 90, beyond 2 pi: ...
    >>> check_tables(poses, mountings, ranges.assign(range=1000 * ranges["range"]), "run.yaml")
    Traceback (most recent call last):
        ...
    tofmap.errors.UnitError: run.yaml: ranges: the median range is 800, more than 50 m, ...
    """
    poses = _table(poses, POSE_COLUMNS, f"{source}: poses")
    mountings = _table(mountings, MOUNTING_COLUMNS, f"{source}: mountings")
    ranges = _table(ranges, RANGE_COLUMNS, f"{source}: ranges")
    ids = mountings["sensor_id"].to_numpy()
    if len(np.unique(ids)) != len(ids):
        raise FormatError(f"{source}: mountings: a sensor_id is listed twice")
    radians(mountings["angle"], f"{source}: mountings: column 'angle'",
            "(set angle_unit: deg in the manifest, or --angle-unit deg)")
    theta = poses["theta"].to_numpy()
    jump = float(np.abs(np.diff(theta)).max(initial=0))
    if np.abs(theta).max() > 2 * np.pi + 1e-9 and jump > np.pi and np.abs(theta).max() <= 360 + 1e-9:
        raise UnitError(f"{source}: poses: column 'theta' jumps by {jump:g} between two poses and "
                        f"reaches {np.abs(theta).max():g}: degrees, not radians? (set angle_unit: "
                        "deg in the manifest)")
    radians(theta, f"{source}: poses: column 'theta'", "(set angle_unit: deg in the manifest)",
            unwrapped=True)
    r = ranges["range"].to_numpy()
    if (r < 0).any():
        i = int(np.flatnonzero(r < 0)[0])
        raise FormatError(f"{source}: ranges: negative range {r[i]} (row {i + 1})")
    sonar_metres(r, f"{source}: ranges", "(set range_unit: mm or cm in the manifest)")
    unknown = sorted(set(ranges["sensor_id"].tolist()) - set(ids.tolist()))
    if unknown:
        raise FormatError(f"{source}: ranges: sensor_id {unknown[:10]} has no mounting")
    check_limit("readings", len(ranges), source, "the log's readings")
    return poses, mountings, ranges


def to_readings(poses, mountings, ranges, max_range: float | None = None, *,
                no_echo: str = "drop", drop_repeats: bool = False, interpolation: str = "linear",
                strict: bool = False, theta0: float | None = None, source: str = "log",
                report: dict | None = None) -> Readings:
    """Convert a sonar log to `Readings` in the world frame (Section 3 of Barshan 2008).

    Parameters
    ----------
    poses : DataFrame with columns t, x, y, theta
        Robot poses in the world frame (s, m, m, rad), times strictly increasing.
    mountings : DataFrame with columns sensor_id, x, y, angle
        Each transducer's position and line of sight in the robot frame (m, rad; x forward).
    ranges : DataFrame with columns t, sensor_id, range
        Raw readings (s, -, m); other columns (amplitude ...) are carried into `extra`.
    max_range : float, optional
        The value the sensor reports when it hears no echo; readings >= it are "no echo".
        +inf is always "no echo".
    no_echo : {"drop", "mark"}
        Drop no-echo readings, or keep them with ``echo=False`` and range = max_range.
    drop_repeats : bool
        Drop a reading equal to the previous reading of the same transducer (a driver
        re-publishing its last value). Off by default: a still robot also repeats a range.
    interpolation : {"linear", "previous"}
        How the pose at a reading's time is found (`interpolate_poses`).
    strict : bool
        Raise instead of dropping readings outside the logged pose times.
    theta0 : float, optional
        Half-angle of the transducers' beam, rad, carried by the readings to the mapping
        methods (default: unknown, the methods then assume the Polaroid 6500's).
    report : dict, optional
        Filled with what each rule did, in the order they apply, each reading counted by the
        first rule that drops it: ``in`` (the readings of the log), ``repeats``, ``no_echo``
        (dropped; with ``no_echo="mark"`` kept, and counted as ``marked``),
        ``outside_poses`` and ``out`` (the readings returned).

    Returns
    -------
    Readings
        Sensor positions s = p + R(theta) m, lines of sight theta + angle (wrapped to
        [-pi, pi)), ranges, ``pose_id`` = index of the pose at or before the reading,
        ``sensor_id``, and ``extra`` with the time ``t`` and any further range columns;
        in time order (stable).

    See Also
    --------
    sonarlog.read_log : the tables from a log on disk, and its options.
    rosbag.read_sonar_bag : the tables from a ROS bag.

    Examples
    --------
    The module's small log: the no-echo reading (6.5 m) and the one after the last pose are
    dropped; each echo lies on the wall, y = 1:

    >>> poses = pd.DataFrame({"t": [0.0, 1.0, 2.0], "x": [0.0, 0.1, 0.2], "y": 0.0, "theta": np.pi / 2})
    >>> mountings = pd.DataFrame({"sensor_id": [0], "x": [0.2], "y": [0.0], "angle": [0.0]})
    >>> ranges = pd.DataFrame({"t": [0.5, 1.0, 1.5, 2.5], "sensor_id": 0, "range": [0.8, 0.8, 6.5, 0.8]})
    >>> r = to_readings(poses, mountings, ranges, max_range=6.5)
    >>> r.sensor_xy.round(4).tolist(), r.los.round(4).tolist(), r.pose_id.tolist()
    ([[0.05, 0.2], [0.1, 0.2]], [1.5708, 1.5708], [0, 1])
    >>> r.los_points.round(4).tolist()
    [[0.05, 1.0], [0.1, 1.0]]
    >>> r = to_readings(poses, mountings, ranges, max_range=6.5, no_echo="mark")
    >>> r.echo.tolist(), r.extra["t"].tolist()
    ([True, True, False], [0.5, 1.0, 1.5])
    >>> counts = {}
    >>> _ = to_readings(poses, mountings, ranges, max_range=6.5, drop_repeats=True, report=counts)
    >>> counts
    {'in': 4, 'repeats': 1, 'no_echo': 1, 'outside_poses': 1, 'out': 1}
    """
    if no_echo not in ("drop", "mark"):
        raise FormatError(f"{source}: no_echo must be 'drop' or 'mark', got {brief(no_echo)}")
    if max_range is not None and not (np.isfinite(max_range) and max_range > 0):
        raise FormatError(f"{source}: max_range must be a finite number > 0, got {max_range!r}")
    drop_repeats = flag(drop_repeats, f"{source}: drop_repeats")
    strict = flag(strict, f"{source}: strict")
    theta0 = None if theta0 is None else half_angle(theta0, f"{source}: theta0")
    poses, mountings, ranges = check_tables(poses, mountings, ranges, source)
    ranges = ranges.sort_values("t", kind="stable").reset_index(drop=True)
    sid = ranges["sensor_id"].to_numpy().astype(np.int64)
    r = ranges["range"].to_numpy()
    keep = np.ones(len(ranges), bool)
    counts = {"in": len(ranges)}
    if drop_repeats:
        # previous reading of the same transducer, in time order
        order = np.lexsort((np.arange(len(sid)), sid))
        same = np.zeros(len(sid), bool)
        same[order[1:]] = (sid[order[1:]] == sid[order[:-1]]) & (r[order[1:]] == r[order[:-1]])
        counts["repeats"] = int(same.sum())
        keep &= ~same
    echo = np.isfinite(r) if max_range is None else (r < max_range)
    counts["no_echo" if no_echo == "drop" else "marked"] = int((keep & ~echo).sum())
    if no_echo == "drop":
        keep &= echo
    pose = interpolate_poses(poses, ranges["t"].to_numpy(), interpolation, f"{source}: poses")
    outside = np.isnan(pose[:, 0])
    counts["outside_poses"] = int((keep & outside).sum())
    if strict and (outside & keep).any():
        i = int(np.flatnonzero(outside & keep)[0])
        raise FormatError(f"{source}: ranges: reading at t = {ranges['t'].iloc[i]} lies outside"
                         f" the pose times [{poses['t'].iloc[0]}, {poses['t'].iloc[-1]}]")
    keep &= ~outside
    ranges, pose, sid, echo = ranges[keep].reset_index(drop=True), pose[keep], sid[keep], echo[keep]

    m = mountings.set_index(mountings["sensor_id"].astype(np.int64)).loc[sid]
    mx, my, ma = m["x"].to_numpy(), m["y"].to_numpy(), m["angle"].to_numpy()
    c, s = np.cos(pose[:, 2]), np.sin(pose[:, 2])
    sensor_xy = np.column_stack([pose[:, 0] + c * mx - s * my, pose[:, 1] + s * mx + c * my])
    los = wrap(pose[:, 2] + ma)
    rng = ranges["range"].to_numpy().copy()
    if max_range is not None:
        rng[~echo] = max_range
    elif (~echo).any():  # +inf without a max_range: no finite stand-in, so it is dropped
        sel = echo
        counts.pop("marked", None)
        counts["no_echo"] = int((~sel).sum())
        sensor_xy, los, rng, echo, sid, pose = sensor_xy[sel], los[sel], rng[sel], echo[sel], sid[sel], pose[sel]
        ranges = ranges[sel].reset_index(drop=True)
    if report is not None:
        report.update(counts, out=len(rng))
    pose_id = np.searchsorted(poses["t"].to_numpy(), ranges["t"].to_numpy(), side="right") - 1
    extra = ranges.drop(columns=["sensor_id", "range"])
    return Readings(sensor_xy, los, rng, echo=echo, pose_id=pose_id, sensor_id=sid, extra=extra,
                    theta0=theta0)


__all__ = ["POSE_COLUMNS", "MOUNTING_COLUMNS", "RANGE_COLUMNS", "check_tables",
           "interpolate_poses", "to_readings"]
