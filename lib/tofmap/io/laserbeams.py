"""The geometry of a planar laser's scans: every beam's range -> a world point.

A scan (``sensor_msgs/LaserScan``) holds ranges in the laser's frame; with the robot's pose
at the scan and the laser's mounting on the robot, beam i's range r becomes

    q = p + R(theta) (m + r (cos(a_m + alpha_i), sin(a_m + alpha_i))),
    alpha_i = angle_min + i angle_increment,

keeping only ranges with range_min <= r < range_max (REP 117). `tofmap.io.laserscan` builds
the reference map with it, `tofmap.io.laserdelay` the maps it judges the laser's timing by.
"""
from __future__ import annotations

import numpy as np
import pandas as pd


def scan_points(scans: pd.DataFrame, ranges: list, mount=(0.0, 0.0, 0.0)):
    """World points of laser scans and the laser's pose at each scan.

    Parameters
    ----------
    scans : DataFrame with columns x, y, theta (the robot's pose at each scan, world frame),
        angle_min, angle_increment, range_min, range_max (the scan's own fields)
    ranges : list of 1-D arrays, one per scan (m)
    mount : (x, y, angle) of the laser in the robot frame (m, m, rad)

    Returns
    -------
    points : (N, 2) array, m
    laser_pose : (S, 3) array, the laser's (x, y, heading) at each scan

    See Also
    --------
    read_laser_bag : the same from a ROS bag's scans, poses and ``/tf``.

    Examples
    --------
    One scan of three beams (-0.5, 0, +0.5 rad) from a robot at the origin facing +y, the
    laser 0.1 m ahead of its centre; the third range is the laser's maximum (nothing seen):

    >>> scans = pd.DataFrame({"x": [0.0], "y": [0.0], "theta": [np.pi / 2], "angle_min": [-0.5],
    ...                       "angle_increment": [0.5], "range_min": [0.02], "range_max": [5.6]})
    >>> points, pose = scan_points(scans, [np.array([1.0, 2.0, 5.6])], mount=(0.1, 0.0, 0.0))
    >>> points.round(4).tolist(), (pose.round(4) + 0.0).tolist()
    ([[0.4794, 0.9776], [0.0, 2.1]], [[0.0, 0.1, 1.5708]])
    """
    mx, my, ma = (float(v) for v in mount)
    th = scans["theta"].to_numpy(float)
    c, s = np.cos(th), np.sin(th)
    lx = scans["x"].to_numpy(float) + c * mx - s * my
    ly = scans["y"].to_numpy(float) + s * mx + c * my
    heading = th + ma
    counts = np.array([len(r) for r in ranges], dtype=np.int64)
    if counts.sum() == 0:
        return np.empty((0, 2)), np.column_stack([lx, ly, heading])
    r = np.concatenate([np.asarray(v, dtype=float) for v in ranges])
    scan = np.repeat(np.arange(len(scans)), counts)
    index = np.arange(len(r)) - np.repeat(np.cumsum(counts) - counts, counts)
    alpha = (scans["angle_min"].to_numpy(float)[scan]
             + index * scans["angle_increment"].to_numpy(float)[scan])
    with np.errstate(invalid="ignore"):
        good = (np.isfinite(r) & (r >= scans["range_min"].to_numpy(float)[scan])
                & (r < scans["range_max"].to_numpy(float)[scan]))
    a = heading[scan] + alpha
    pts = np.column_stack([lx[scan] + r * np.cos(a), ly[scan] + r * np.sin(a)])[good]
    return pts, np.column_stack([lx, ly, heading])


def posed_scans(poses: pd.DataFrame, t, scans: pd.DataFrame, ranges: list, interpolation: str,
                source: str):
    """The scans stamped `t` that fall within the pose times, each with the robot's pose at
    its stamp: (the scans' fields with x, y, theta, their ranges, the mask of those kept), the
    frame and ranges `scan_points` takes. `source` names the poses in error messages.

    Examples
    --------
    Poses from t = 0 to 1 s, turning at 1 rad/s; a scan at 0.5 s is kept, one at 2 s is not:

    >>> poses = pd.DataFrame({"t": [0.0, 1.0], "x": 0.0, "y": 0.0, "theta": [0.0, 1.0]})
    >>> scans = pd.DataFrame({"angle_min": [0.0, 0.0], "angle_increment": 0.01, "range_min": 0.02,
    ...                       "range_max": 5.0})
    >>> frame, kept, inside = posed_scans(poses, [0.5, 2.0], scans, [np.ones(1), np.ones(2)],
    ...                                   "linear", "poses")
    >>> frame["theta"].tolist(), len(kept), inside.tolist()
    ([0.5], 1, [True, False])
    """
    from .sonartables import interpolate_poses

    at = interpolate_poses(poses, np.asarray(t, dtype=float), interpolation, source)
    inside = ~np.isnan(at[:, 0])
    frame = scans[inside].reset_index(drop=True).assign(x=at[inside, 0], y=at[inside, 1],
                                                        theta=at[inside, 2])
    return frame, [r for r, ok in zip(ranges, inside) if ok], inside


__all__ = ["scan_points", "posed_scans"]
