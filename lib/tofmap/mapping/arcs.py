"""Arcs of sonar readings, arc-arc intersections and the ultrasonic arc map (UAM).

Section 3 of Barshan (2008): a reading only says that a reflector lies somewhere on the arc
of radius r (the range) centred on the transducer position s and spanning the beam,
[phi - theta0, phi + theta0] about the line of sight phi. ATM (method 2) works on the arcs'
intersections; the ultrasonic arc map that DM (method 3) reads is in `arcmap`.

Everything is vectorised over arcs: a set of n arcs is three arrays (centres (n, 2),
radii (n,), line-of-sight angles (n,)) plus the common half-angle theta0. The functions that
take `Readings` use the readings' own theta0 unless one is given (`readings.beam_of`). The geometry of
two arcs crossing is in `intersections` (its names are re-exported here).

The examples use two readings 1 m apart, both looking up (+y) at 1 m: their arcs are the
quarter-circles about (0, 0) and (1, 0), and they cross at (0.5, 0.866), 30 deg off both lines
of sight.
"""
from __future__ import annotations

import numpy as np

from ..facts import PIXEL_SIZE
from ..readings import Readings, beam_of, half_angle
from ..validation import EmptyMapError, positive
from .intersections import (MAX_PAIRS_IN_MEMORY, Intersections, _circles_meet, arc_bounding_boxes,
                            candidate_pairs, check_pairs, crossing_angle, crossing_angles,
                            intersect_arcs)


# -- checks ---------------------------------------------------------------------------
def check_theta0(theta0) -> float:
    """`theta0` as a float in (0, pi/2) radians, or ValueError.

    Examples
    --------
    >>> check_theta0(0.2129)
    0.2129
    >>> check_theta0(12.2)
    Traceback (most recent call last):
        ...
    ValueError: theta0 must lie in (0, pi/2) radians, got 12.2 (699.0 deg); is it in degrees?
    """
    return half_angle(theta0)


def as_readings(readings, who: str, theta0=None) -> tuple[Readings, float]:
    """The echoes of `readings` (the `Readings.echoes` filter) and their beam's half-angle
    (`beam_of`), or ValueError if there is no echo. (`Readings` itself refuses an echo whose
    point would overflow the float range.)

    Examples
    --------
    >>> r = Readings([[0.0, 0.0], [0.0, 0.0]], [0.0, 1.0], [1.0, 6.5], echo=[True, False])
    >>> echoes, theta0 = as_readings(r, "atm", 0.25)
    >>> len(echoes), theta0
    (1, 0.25)
    >>> as_readings(r[1:], "atm")
    Traceback (most recent call last):
        ...
    tofmap.errors.EmptyMapError: atm: the input has no echoes (1 no-echo readings); at least one reading with an echo is needed
    """
    if not isinstance(readings, Readings):
        raise ValueError(f"{who}: expected a tofmap.Readings, got {type(readings).__name__}")
    theta0 = beam_of(readings, theta0)
    r = readings.echoes()
    if len(r) == 0:
        what = "is empty" if len(readings) == 0 else f"has no echoes ({len(readings)} no-echo readings)"
        raise EmptyMapError(f"{who}: the input {what}; at least one reading with an echo is needed")
    return r, theta0


def run_index(counts) -> np.ndarray:
    """0, 1, ..., c - 1 for each count c in turn: the position of every element within its
    run, when runs of the given lengths are laid end to end (np.repeat's companion).

    Examples
    --------
    >>> run_index([3, 1, 2]).tolist()
    [0, 1, 2, 0, 0, 1]
    """
    counts = np.asarray(counts, dtype=np.int64)
    return np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts)


# -- one arc per reading --------------------------------------------------------------
def arc_points(readings: Readings, theta0: float | None = None, n: int = 25) -> np.ndarray:
    """`n` points evenly spaced along each reading's arc, shape (len(readings), n, 2).

    For drawing; the arc map uses `arc_samples`, whose spacing follows the pixel size.

    Examples
    --------
    The module's two readings, each arc's ends and middle, with theta0 = 30 deg:

    >>> r = Readings([[0.0, 0.0], [1.0, 0.0]], [np.pi / 2, np.pi / 2], [1.0, 1.0])
    >>> arc_points(r, np.pi / 6, n=3).round(4).tolist()
    [[[0.5, 0.866], [0.0, 1.0], [-0.5, 0.866]], [[1.5, 0.866], [1.0, 1.0], [0.5, 0.866]]]
    """
    theta0 = beam_of(readings, theta0)
    if int(n) < 2:
        raise ValueError(f"arc_points: n must be >= 2, got {n!r}")
    return points_on_arcs(readings, np.linspace(-theta0, theta0, int(n))[None, :])


def points_on_arcs(readings: Readings, alpha) -> np.ndarray:
    """The points at angles `alpha` (rad, from the line of sight) along each reading's arc:
    s + r (cos(phi + alpha), sin(phi + alpha)). `alpha` broadcasts against (len(readings),)
    or, 2-D, against (len(readings), k): the result has shape alpha's + (2,).

    Examples
    --------
    The module's two readings: the first on its line of sight, the second 30 deg to its left:

    >>> r = Readings([[0.0, 0.0], [1.0, 0.0]], [np.pi / 2, np.pi / 2], [1.0, 1.0])
    >>> points_on_arcs(r, [0.0, np.pi / 6]).round(4).tolist()
    [[0.0, 1.0], [0.5, 0.866]]
    >>> points_on_arcs(r, np.zeros((1, 5))).shape  # five points along each arc
    (2, 5, 2)
    """
    alpha = np.asarray(alpha, dtype=float)
    extra = (slice(None),) + (None,) * max(alpha.ndim - 1, 0)
    a = readings.los[extra] + alpha
    return (readings.sensor_xy[extra]
            + readings.range[extra][..., None] * np.stack([np.cos(a), np.sin(a)], axis=-1))


def arc_samples(centres, radii, los, theta0: float, spacing: float = PIXEL_SIZE / 2):
    """Points along every arc, no farther than `spacing` apart, both end points included.

    Parameters
    ----------
    centres : (n, 2) array, radii : (n,) array, los : (n,) array
        The arcs: transducer positions (m), ranges (m), line-of-sight angles (rad).
    theta0 : float
        Half-angle of the arcs, rad.
    spacing : float
        Largest distance along an arc between consecutive samples, m.

    Returns
    -------
    arc_id : (m,) int array
        Which arc each sample belongs to (non-decreasing: arcs are contiguous).
    alpha : (m,) array
        Angle of each sample along its arc, relative to the line of sight, in [-theta0, theta0].
    points : (m, 2) array
        The samples, m.

    See Also
    --------
    arcmap.arc_map : samples every arc a pixel apart and counts its votes.

    Examples
    --------
    An arc of radius 1 m, +-30 deg about the x axis, 0.3 m apart at most (4 steps of 0.26 m):

    >>> arc, alpha, points = arc_samples([[0.0, 0.0]], [1.0], [0.0], np.pi / 6, spacing=0.3)
    >>> arc.tolist(), np.degrees(alpha).round(1).tolist()
    ([0, 0, 0, 0, 0], [-30.0, -15.0, 0.0, 15.0, 30.0])
    >>> points[[0, 2, 4]].round(4).tolist()
    [[0.866, -0.5], [1.0, 0.0], [0.866, 0.5]]
    """
    centres = np.asarray(centres, dtype=float).reshape(-1, 2)
    radii = np.asarray(radii, dtype=float).ravel()
    los = np.asarray(los, dtype=float).ravel()
    spacing = positive(spacing, "spacing")
    # Number of intervals so that r * (2 theta0 / k) <= spacing; a zero-radius arc is one point.
    k = np.maximum(np.ceil(2 * theta0 * radii / spacing).astype(np.int64), 0)
    counts = k + 1
    arc_id = np.repeat(np.arange(len(radii)), counts)
    # np.repeat of per-arc values is much cheaper than gathering them with arc_id.
    j = run_index(counts)
    step = np.where(k > 0, 2 * theta0 / np.maximum(k, 1), 0.0)
    alpha = np.repeat(np.where(k > 0, -theta0, 0.0), counts) + j * np.repeat(step, counts)
    a = np.repeat(los, counts) + alpha
    rr = np.repeat(radii, counts)
    points = np.repeat(centres, counts, axis=0)
    points[:, 0] += rr * np.cos(a)
    points[:, 1] += rr * np.sin(a)
    return arc_id, alpha, points


def arc_intersections(readings: Readings, theta0: float | None = None, pairs=None,
                      gamma_min: float = 0.0) -> Intersections:
    """Intersections between the arcs of `readings` (all of them, no echo filter).

    Over the candidate pairs of `candidate_pairs` (or the given (m, 2) `pairs`); pairs whose
    circles do not meet, or cross at less than `gamma_min` (rad; see `crossing_angle`, which
    depends on the centre distance only), are dropped before any point is computed. Holds
    every pair in memory (see `MAX_PAIRS_IN_MEMORY`); ATM streams them (`crossing_angles`).

    See Also
    --------
    intersect_arcs : the same for arcs given as arrays.
    atm.intersection_angles : every arc's crossings as angles, streamed.

    Examples
    --------
    The module's two readings with a 60 deg beam: one crossing, 30 deg off both lines of
    sight, where the arcs cross at 60 deg; the circles' other point, below, is outside both:

    >>> r = Readings([[0.0, 0.0], [1.0, 0.0]], [np.pi / 2, np.pi / 2], [1.0, 1.0])
    >>> X = arc_intersections(r, theta0=np.pi / 3)
    >>> X.i.tolist(), X.j.tolist(), X.valid.tolist(), X.points[0, 0].round(4).tolist()
    ([0], [1], [[True, False]], [0.5, 0.866])
    >>> np.degrees([X.alpha_i[0, 0], X.alpha_j[0, 0], X.gamma[0, 0]]).round(2).tolist()
    [-30.0, 30.0, 60.0]
    >>> len(arc_intersections(r, theta0=np.radians(25)).i)  # narrower beams never meet
    0
    """
    theta0 = beam_of(readings, theta0)
    s, r, phi = readings.sensor_xy, readings.range, readings.los
    if pairs is None:
        pairs = candidate_pairs(s, r, phi, theta0)
    pairs = np.asarray(pairs, dtype=np.int64).reshape(-1, 2)
    i, j, _ = _circles_meet(s, r, pairs[:, 0], pairs[:, 1], gamma_min)
    return intersect_arcs(s[i], r[i], phi[i], s[j], r[j], phi[j], theta0, i=i, j=j)


__all__ = ["check_theta0", "beam_of", "as_readings", "run_index", "arc_points", "points_on_arcs",
           "arc_samples", "arc_bounding_boxes", "Intersections", "crossing_angle", "intersect_arcs",
           "candidate_pairs", "check_pairs", "arc_intersections", "crossing_angles",
           "MAX_PAIRS_IN_MEMORY"]
