"""The laser's time offset against the odometry, estimated from the sharpness of its map.

A laser driver may stamp a scan when its last byte arrives rather than when it was taken:
the scan taken at time t then carries the stamp t + d, and the robot's pose looked up at the
stamp is the pose d seconds later. Standing still it does not matter; while the robot turns
at omega rad/s every point at range r lands r omega d away from its wall (45 deg/s, 70 ms,
3 m: 16 cm), so the walls seen from different poses smear.

The map built with the right offset is the sharpest: each wall seen from every pose falls on
one line, so the points occupy the fewest cells. `estimate_delay` builds the laser's map for
offsets from -`SPAN` to +`SPAN` in steps of `STEP` (every `COARSE`-th first, then the
steps around the sharpest), counts the occupied cells of
`facts.PIXEL_SIZE` (averaged over two placements of the grid, half a cell apart, so that
the count does not depend on where the cell edges fall), and refines around the least count
with a parabola through it and its neighbours.

The estimate is applied only when it is clearly better than no offset: the map at the offset
must occupy fewer cells than at zero by more than `NOISE_FACTOR` times the count's own noise
(the difference between the two grid placements at zero, a change of the count that does
not change the map), and the least count must lie inside the searched span (a minimum at
its edge is no estimate). `tofmap bag2laser` says which, and ``--laser-delay`` sets it.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from ..facts import PIXEL_SIZE

#: Offsets searched, s: from -SPAN to +SPAN in steps of STEP.
SPAN, STEP = 0.2, 0.005
#: The first pass searches every COARSE-th offset of the grid (the sharpness falls steadily
#: towards its least over tens of ms), the second the grid around its least count.
COARSE = 4
#: How many times the count's noise an estimate must gain to be applied.
NOISE_FACTOR = 3.0


@dataclass(frozen=True)
class DelayEstimate:
    """What `estimate_delay` found: the offset (s, the stamps late by it), the occupied
    cells at zero and at the offset, the count's noise (cells), and whether it is applied.

    Examples
    --------
    >>> est = DelayEstimate(0.07, 0.07, 52000.0, 41000.0, 120.0, True, "clearly sharper")
    >>> print(est)
    0.070 s (the map occupies 41000 cells of 1 cm at 0.070 s against 52000 at 0 s, noise 120 cells): applied
    """

    delay: float          # the estimate, s
    applied: float        # the offset applied, s (the estimate, or 0)
    cells_zero: float     # occupied cells of PIXEL_SIZE with no offset
    cells_best: float     # occupied cells at the estimate
    noise: float          # the count's noise, cells
    accepted: bool
    why: str

    def __str__(self) -> str:
        return (f"{self.delay:.3f} s (the map occupies {self.cells_best:.0f} cells of "
                f"{PIXEL_SIZE * 100:g} cm at {self.delay:.3f} s against {self.cells_zero:.0f} at 0 s, "
                f"noise {self.noise:.0f} cells): {'applied' if self.accepted else 'not applied'}")


def occupied_cells(points, cell: float = PIXEL_SIZE, phase: float = 0.0) -> int:
    """The number of square cells of side `cell` that hold at least one of `points` (N, 2),
    with the grid shifted by `phase` cells along both axes.

    Examples
    --------
    >>> occupied_cells([(0.001, 0.001), (0.004, 0.002), (0.012, 0.0)])
    2
    >>> occupied_cells([(0.004, 0.0), (0.006, 0.0)], phase=0.5)  # 0.005 m is a cell edge now
    2
    """
    P = np.asarray(points, dtype=float).reshape(-1, 2)
    if not len(P):
        return 0
    ij = np.floor(P / cell + phase).astype(np.int64)
    ij -= ij.min(axis=0)
    width = int(ij[:, 1].max()) + 1
    key = ij[:, 0] * width + ij[:, 1]
    cells = (int(ij[:, 0].max()) + 1) * width
    if cells > 8 * len(key) + 10**6:  # a sparse map over a large area: sort, not a bitmap
        return int(len(np.unique(key)))
    seen = np.zeros(cells, dtype=bool)
    seen[key] = True
    return int(np.count_nonzero(seen))


def laser_map(poses: pd.DataFrame, t, scans: pd.DataFrame, ranges: list, mount, offset: float = 0.0,
              interpolation: str = "linear"):
    """The laser's points (N, 2) with each scan's pose looked up at its stamp minus `offset`
    (s); scans whose time falls outside the poses are left out.

    Parameters
    ----------
    poses : DataFrame t, x, y, theta (s, m, m, rad), times increasing
    t : (S,) the scans' stamps, s
    scans : DataFrame angle_min, angle_increment, range_min, range_max, one row per scan
    ranges : list of S arrays of ranges, m
    mount : the laser's (x, y, angle) in the robot frame, m, m, rad

    Examples
    --------
    A robot turning at 1 rad/s about the origin, a beam straight ahead hitting a point 1 m
    away; the stamp 0.1 s late puts the point 0.1 rad off, the offset puts it back:

    >>> poses = pd.DataFrame({"t": [0.0, 1.0], "x": 0.0, "y": 0.0, "theta": [0.0, 1.0]})
    >>> scans = pd.DataFrame({"angle_min": [0.0], "angle_increment": [0.01], "range_min": [0.02],
    ...                       "range_max": [5.0]})
    >>> late = laser_map(poses, [0.6], scans, [np.array([1.0])], (0.0, 0.0, 0.0))
    >>> right = laser_map(poses, [0.6], scans, [np.array([1.0])], (0.0, 0.0, 0.0), offset=0.1)
    >>> [round(float(np.degrees(np.arctan2(p[0, 1], p[0, 0]))), 2) for p in (late, right)]
    [34.38, 28.65]
    """
    from .laserbeams import posed_scans, scan_points

    frame, kept, _ = posed_scans(poses, np.asarray(t, dtype=float) - offset, scans, ranges,
                                 interpolation, "poses")
    return scan_points(frame, kept, mount)[0]


def estimate_delay(poses: pd.DataFrame, t, scans: pd.DataFrame, ranges: list, mount,
                   interpolation: str = "linear", span: float = SPAN, step: float = STEP) -> DelayEstimate:
    """The laser's time offset against the odometry that makes its map sharpest (the
    module's docstring: the search, the refinement, and the rule for applying it).

    Only the scans whose shifted stamps fall inside the poses' times for every offset
    searched are used, so every offset is judged on the same scans.

    See Also
    --------
    laser_map : the map at one offset.

    Examples
    --------
    A robot turning in place at 1 rad/s for 3 s, then standing still, inside a room 4 m
    across, its scans stamped 50 ms late (and then on time):

    >>> t = np.arange(0.0, 6.01, 0.1)
    >>> poses = pd.DataFrame({"t": t, "x": 0.0, "y": 0.0, "theta": np.minimum(t, 3.0)})
    >>> alpha = np.radians(np.arange(-90.0, 90.0, 0.5))
    >>> def room(heading):  # ranges to the walls x = -1.537, 2.473 and y = -1.716, 2.291
    ...     c, s = np.cos(heading + alpha), np.sin(heading + alpha)
    ...     with np.errstate(divide="ignore"):
    ...         return np.minimum(np.where(c > 0, 2.473, -1.537) / c, np.where(s > 0, 2.291, -1.716) / s)
    >>> t_true = np.arange(0.5, 5.5, 0.1)
    >>> ranges = [room(min(th, 3.0)) for th in t_true]
    >>> scans = pd.DataFrame({"angle_min": alpha[0], "angle_increment": np.radians(0.5),
    ...                       "range_min": 0.02, "range_max": 5.0}, index=range(len(t_true)))
    >>> late = estimate_delay(poses, t_true + 0.05, scans, ranges, (0.0, 0.0, 0.0))
    >>> print(late)
    0.050 s (the map occupies 1437 cells of 1 cm at 0.050 s against 1792 at 0 s, noise 10 cells): applied
    >>> on_time = estimate_delay(poses, t_true, scans, ranges, (0.0, 0.0, 0.0))
    >>> on_time.accepted, on_time.applied
    (False, 0.0)
    """
    t = np.asarray(t, dtype=float)
    lo, hi = float(poses["t"].iloc[0]), float(poses["t"].iloc[-1])
    usable = (t - span >= lo) & (t + span <= hi)
    if usable.sum() < 2:
        return DelayEstimate(0.0, 0.0, np.nan, np.nan, np.nan, False,
                             "too few scans inside the pose times to judge")
    scans = scans[usable].reset_index(drop=True)
    ranges = [r for r, ok in zip(ranges, usable) if ok]
    t = t[usable]
    built = {}

    def pair(d):
        """(cells at phase 0, at phase 0.5) of the map at offset d: each offset built once."""
        if d not in built:
            m = laser_map(poses, t, scans, ranges, mount, d, interpolation)
            built[d] = (occupied_cells(m), occupied_cells(m, phase=0.5))
        return built[d]

    def cells(d):
        a, b = pair(d)
        return 0.5 * (a + b)

    counts = {}

    def least(offsets):
        for d in np.round(offsets, 9):
            if d not in counts:
                counts[d] = cells(d)
        return min(np.round(offsets, 9), key=lambda d: (counts[d], abs(d)))

    # every fourth offset of the grid first, then the grid around the least count
    coarse = least(np.arange(-span, span + step / 2, COARSE * step))
    k = least(np.arange(coarse - COARSE * step, coarse + COARSE * step + step / 2, step))
    c0, c5 = pair(0.0)  # built already when the grid holds 0
    cells_zero, noise = 0.5 * (c0 + c5), abs(c0 - c5)
    if abs(k) > span - step / 2:
        return DelayEstimate(float(k), 0.0, cells_zero, float(counts[k]), float(noise),
                             False, f"the sharpest map lies at the edge of the search (+-{span:g} s)")
    # the parabola through the least count and its two neighbours
    y0, y1, y2 = (counts[np.round(k + j * step, 9)] if np.round(k + j * step, 9) in counts
                  else cells(k + j * step) for j in (-1, 0, 1))
    curve = y0 - 2 * y1 + y2
    shift = 0.5 * (y0 - y2) / curve if curve > 0 else 0.0
    delay = float(k + np.clip(shift, -0.5, 0.5) * step)
    best = cells(delay)
    gain = cells_zero - best
    if gain > NOISE_FACTOR * max(noise, 1.0):
        return DelayEstimate(delay, delay, cells_zero, best, float(noise), True,
                             f"{gain:.0f} fewer cells than with no offset")
    return DelayEstimate(delay, 0.0, cells_zero, best, float(noise), False,
                         f"{gain:.0f} fewer cells than with no offset, within {NOISE_FACTOR:g} times "
                         "the count's noise")


__all__ = ["SPAN", "STEP", "COARSE", "NOISE_FACTOR", "DelayEstimate", "occupied_cells", "laser_map",
           "estimate_delay"]
