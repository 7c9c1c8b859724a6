"""Arc-arc intersections: the geometry ATM (method 2 of Barshan 2008, Section 3) rests on.

Two readings' arcs (circles of radius r about the transducer positions, each spanning
+-theta0 about its line of sight) meet where their circles cross inside both angular extents.
Only pairs of arcs whose bounding boxes overlap are candidates (`candidate_pairs`, through the
grid of `pairs`), never all n^2 pairs. `intersect_arcs` computes the points of given pairs,
with their angles along both arcs and the crossing angle; `crossing_angles` is the same
computation in columns, the lean inner step ATM streams block by block (`crossings`).

`tofmap.mapping.arcs` re-exports every name here. The examples use two arcs of radius 1 m
about (0, 0) and (1, 0), both looking up (+y); with a beam of +-60 deg they cross at
(0.5, 0.866), 30 deg off both lines of sight, at a crossing angle of 60 deg.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..readings import half_angle, wrap
from .pairs import PairGrid, pair_grid

#: Most raw candidate pairs (`pairs.PairGrid.n_raw`) of the functions that hold every pair or
#: intersection in memory (`candidate_pairs`, `arc_intersections`): about 1e7 pairs need 1-2 GB
#: there. ATM streams its pairs in blocks and has its own limits (`atm.MAX_PAIRS`).
MAX_PAIRS_IN_MEMORY = 2e7


def arc_bounding_boxes(centres, radii, los, theta0: float) -> np.ndarray:
    """Exact axis-aligned bounding box of each arc, shape (n, 4): xmin, ymin, xmax, ymax.

    The extremes of an arc are its end points and any of the four axis directions
    (0, pi/2, pi, 3 pi/2) that lie inside its angular extent.

    Examples
    --------
    An arc looking along x reaches x = r on its axis; one looking up, y = r:

    >>> arc_bounding_boxes([[0, 0], [0, 0]], [1, 1], [0, np.pi / 2], np.pi / 6).round(4).tolist()
    [[0.866, -0.5, 1.0, 0.5], [-0.5, 0.866, 0.5, 1.0]]
    """
    centres = np.asarray(centres, dtype=float).reshape(-1, 2)
    radii = np.asarray(radii, dtype=float).ravel()
    los = np.asarray(los, dtype=float).ravel()
    cand = np.concatenate([(los - theta0)[:, None], (los + theta0)[:, None],
                           np.broadcast_to(np.arange(4) * np.pi / 2, (len(los), 4))], axis=1)
    inside = np.abs(wrap(cand - los[:, None])) <= theta0
    inside[:, :2] = True
    x = centres[:, :1] + radii[:, None] * np.cos(cand)
    y = centres[:, 1:] + radii[:, None] * np.sin(cand)
    big = np.inf
    return np.column_stack([np.where(inside, x, big).min(1), np.where(inside, y, big).min(1),
                            np.where(inside, x, -big).max(1), np.where(inside, y, -big).max(1)])


# -- arc-arc intersection -------------------------------------------------------------
@dataclass(frozen=True)
class Intersections:
    """Intersections of pairs of arcs (i[k], j[k]), two candidate points per pair.

    Attributes
    ----------
    i, j : (m,) int arrays
        The pairs of arcs.
    points : (m, 2, 2) array
        The two circle-circle intersection points of each pair (equal when tangent).
    valid : (m, 2) bool array
        The point exists and lies inside both arcs' angular extents (a tangent pair has one).
    alpha_i, alpha_j : (m, 2) arrays
        Angle of each point along arc i (resp. j), relative to that arc's line of sight
        (NaN where the point is not valid).
    gamma : (m, 2) array
        Crossing angle of the arcs at each point, in [0, pi/2]: cos gamma =
        (X - s_i).(X - s_j) / (r_i r_j), folded as min(gamma, pi - gamma).

    See Also
    --------
    intersect_arcs : makes them (more examples there).

    Examples
    --------
    The module's two arcs, as one pair: the first of its two points is valid, the second
    (below the centre line, behind both transducers) is not:

    >>> X = intersect_arcs([[0, 0]], [1.0], [np.pi / 2], [[1, 0]], [1.0], [np.pi / 2], np.pi / 3)
    >>> X.i.tolist(), X.j.tolist(), X.points.shape, X.valid.tolist(), np.isnan(X.alpha_i).tolist()
    ([0], [0], (1, 2, 2), [[True, False]], [[False, True]])
    >>> np.degrees(X.gamma).round(2).tolist()  # the same crossing angle at both points
    [[60.0, 60.0]]
    """

    i: np.ndarray
    j: np.ndarray
    points: np.ndarray
    valid: np.ndarray
    alpha_i: np.ndarray
    alpha_j: np.ndarray
    gamma: np.ndarray


def crossing_angle(d, r1, r2) -> np.ndarray:
    """Crossing angle gamma in [0, pi/2] of two circles with centre distance d, rad.

    The radii to an intersection point X and the centre line form a triangle with sides
    r1, r2, d, so cos gamma = (r1^2 + r2^2 - d^2) / (2 r1 r2) (law of cosines), the same
    at both intersection points and equal to (X - s_i).(X - s_j) / (r_i r_j); the angle
    between the tangents equals the angle between the radii, folded as min(gamma, pi - gamma).

    Examples
    --------
    Unit circles 1, sqrt 2 and 2 apart cross at 60 and 90 deg, and touch (0 deg):

    >>> np.degrees(crossing_angle([1.0, np.sqrt(2), 2.0], 1.0, 1.0)).round(4).tolist()
    [60.0, 90.0, 0.0]
    """
    d, r1, r2 = (np.asarray(v, dtype=float) for v in (d, r1, r2))
    cosg = (r1 ** 2 + r2 ** 2 - d ** 2) / np.maximum(2 * r1 * r2, 1e-300)
    g = np.arccos(np.clip(cosg, -1.0, 1.0))
    return np.minimum(g, np.pi - g)


def intersect_arcs(c1, r1, phi1, c2, r2, phi2, theta0: float,
                   i=None, j=None, rtol: float = 1e-9) -> Intersections:
    """Circle-circle intersections of arc pairs, kept only inside both angular extents.

    Vectorised over m pairs. Two circles with centre distance d meet when
    |r1 - r2| <= d <= r1 + r2 (and d > 0); with a = (r1^2 - r2^2 + d^2) / (2 d) along the
    centre line and h = sqrt(r1^2 - a^2) across it, the points are c1 + a e +- h e_perp.
    Tangent circles (h within sqrt(`rtol`) r of 0) give a single point. A point counts only
    if its angle along each arc is within theta0 of that arc's line of sight [paper, Section 3].

    Parameters
    ----------
    c1, c2 : (m, 2) arrays; r1, r2, phi1, phi2 : (m,) arrays
        Centres, radii and line-of-sight angles of the two arcs of each pair.
    theta0 : float
        Half-angle of the arcs, rad.
    i, j : (m,) int arrays, optional
        Labels of the pairs, stored in the result (default 0..m-1 for both).
    rtol : float
        Relative tolerance for tangency and for the extent test (round-off only).

    Returns
    -------
    Intersections

    See Also
    --------
    arcs.arc_intersections : the same for the arcs of `Readings`, over their candidate pairs.
    crossing_angles : the lean form ATM streams.

    Examples
    --------
    The module's two arcs: one point inside both extents, the circles' other point (below)
    outside; then two arcs that touch head on, at one point:

    >>> X = intersect_arcs([[0, 0]], [1.0], [np.pi / 2], [[1, 0]], [1.0], [np.pi / 2], np.pi / 3)
    >>> X.valid.tolist(), X.points.round(4).tolist()
    ([[True, False]], [[[0.5, 0.866], [0.5, -0.866]]])
    >>> np.degrees([X.alpha_i[0, 0], X.alpha_j[0, 0], X.gamma[0, 0]]).round(2).tolist()
    [-30.0, 30.0, 60.0]
    >>> X = intersect_arcs([[0, 0]], [1.0], [0.0], [[2, 0]], [1.0], [np.pi], np.pi / 6)
    >>> X.valid.tolist(), X.points[0, 0].round(4).tolist()
    ([[True, False]], [1.0, 0.0])
    """
    theta0 = half_angle(theta0)
    c1 = np.asarray(c1, dtype=float).reshape(-1, 2)
    c2 = np.asarray(c2, dtype=float).reshape(-1, 2)
    r1, r2, phi1, phi2 = (np.asarray(v, dtype=float).ravel() for v in (r1, r2, phi1, phi2))
    m = len(c1)
    if not (len(c2) == len(r1) == len(r2) == len(phi1) == len(phi2) == m):
        raise ValueError("intersect_arcs: c1, r1, phi1, c2, r2, phi2 must describe the same number of pairs")
    i = np.arange(m) if i is None else np.asarray(i)
    j = np.arange(m) if j is None else np.asarray(j)
    delta = c2 - c1
    d = np.hypot(delta[:, 0], delta[:, 1])
    scale = np.maximum(np.maximum(r1, r2), 1e-300)
    tol = rtol * scale
    meet = (d > tol) & (d <= r1 + r2 + tol) & (d >= np.abs(r1 - r2) - tol) & (r1 > 0) & (r2 > 0)
    ds = np.where(meet, d, 1.0)
    e = delta / ds[:, None]
    a = (r1 ** 2 - r2 ** 2 + ds ** 2) / (2 * ds)
    h2 = r1 ** 2 - a ** 2
    tangent = h2 <= (np.sqrt(rtol) * scale) ** 2
    h = np.where(meet, np.sqrt(np.maximum(h2, 0.0)), 0.0)
    base = c1 + a[:, None] * e
    perp = np.column_stack([-e[:, 1], e[:, 0]])
    points = np.stack([base + h[:, None] * perp, base - h[:, None] * perp], axis=1)
    v1 = points - c1[:, None, :]
    v2 = points - c2[:, None, :]
    # Inside the extent <=> the angle to the LOS is <= theta0 <=> cos(angle) >= cos(theta0):
    # a dot product per point, no arctan2 for the (many) rejected points.
    cmin = np.cos(theta0 * (1 + rtol) + 1e-12)
    u1 = np.column_stack([np.cos(phi1), np.sin(phi1)])
    u2 = np.column_stack([np.cos(phi2), np.sin(phi2)])
    valid = (meet[:, None]
             & (v1[..., 0] * u1[:, :1] + v1[..., 1] * u1[:, 1:] >= cmin * r1[:, None])
             & (v2[..., 0] * u2[:, :1] + v2[..., 1] * u2[:, 1:] >= cmin * r2[:, None]))
    valid[:, 1] &= ~tangent  # a tangent pair touches once
    alpha_i = np.full(valid.shape, np.nan)
    alpha_j = np.full(valid.shape, np.nan)
    alpha_i[valid] = wrap(np.arctan2(v1[..., 1], v1[..., 0]) - phi1[:, None])[valid]
    alpha_j[valid] = wrap(np.arctan2(v2[..., 1], v2[..., 0]) - phi2[:, None])[valid]
    gamma = np.repeat(crossing_angle(np.where(meet, d, r1 + r2), r1, r2)[:, None], 2, axis=1)
    return Intersections(i, j, points, valid, alpha_i, alpha_j, gamma)


def candidate_pairs(centres, radii, los, theta0: float, cell=None,
                    max_pairs: float | None = None) -> np.ndarray:
    """Pairs of arcs whose bounding boxes overlap, shape (m, 2), i < j: never all n^2 pairs.

    Two arcs can only meet where both are, so only pairs with overlapping bounding boxes
    are candidates (this also implies centre distance <= r_i + r_j). The boxes are
    registered in a uniform grid of `cell`-sized squares and enumerated in blocks
    (`pairs.pair_grid`); a pair is reported once, by the cell holding the lower-left corner
    of the two boxes' overlap. Work and memory grow with the number of overlapping pairs,
    not n^2.

    Parameters
    ----------
    cell : float, optional
        Grid cell size, m; default the median box size (each box then covers a few cells).
    max_pairs : float, optional
        Refuse (ValueError) when the grid holds more raw pairs than this; default
        `MAX_PAIRS_IN_MEMORY` (the result is held in memory).

    Examples
    --------
    The module's two arcs and a third 5 m away: only the first two are a candidate pair.

    >>> candidate_pairs([[0, 0], [1, 0], [5, 0]], [1, 1, 1], [np.pi / 2] * 3, np.pi / 3).tolist()
    [[0, 1]]
    """
    theta0 = half_angle(theta0)
    box = arc_bounding_boxes(centres, radii, los, theta0)
    if len(box) < 2:
        return np.empty((0, 2), dtype=np.int64)
    grid = pair_grid(box, cell)
    check_pairs(grid, f"candidate_pairs: {len(box)} arcs",
                MAX_PAIRS_IN_MEMORY if max_pairs is None else max_pairs)
    return np.concatenate(list(grid.blocks()) or [np.empty((0, 2), dtype=np.int64)])


def check_pairs(grid: PairGrid, what: str, limit: float) -> None:
    """ValueError, before any pair is made, when `grid` holds more than `limit` raw pairs;
    the message starts with `what` (e.g. "atm: 40000 readings").

    Examples
    --------
    >>> grid = pair_grid(arc_bounding_boxes([[0, 0], [1, 0]], [1, 1], [np.pi / 2] * 2, np.pi / 3))
    >>> check_pairs(grid, "atm: 2 readings", limit=1)  # one raw pair: within the limit
    >>> check_pairs(grid, "atm: 2 readings", limit=0)
    Traceback (most recent call last):
        ...
    ValueError: atm: 2 readings: 1 pairs of nearby arcs to test (up to 2 arcs in one square ...
    """
    if grid.n_raw > limit:
        raise ValueError(
            f"{what}: {grid.n_raw:.3g} pairs of nearby arcs to test (up to {grid.densest} "
            f"arcs in one square of {grid.cell:.3g} m), more than the limit "
            f"{limit:.3g}. So many arcs in one place come from a robot that stands still or "
            "passes the same place many times: thin the readings (e.g. one reading per "
            "transducer and pose), map the run in parts, or raise max_pairs to wait longer (on "
            "the command line --param max_pairs=N)")


def _circles_meet(s, r, i, j, gamma_min):
    """The pairs (i, j) whose circles meet (with a relative slack of 1e-9) and cross at
    `gamma_min` or more, and their centre distances."""
    d = np.hypot(*(s[j] - s[i]).T)
    ok = (d <= (r[i] + r[j]) * (1 + 1e-9)) & (d >= np.abs(r[i] - r[j]) * (1 - 1e-9))
    if gamma_min > 0:
        ok &= crossing_angle(d, r[i], r[j]) >= gamma_min
    return i[ok], j[ok], d[ok]


def crossing_angles(s, r, phi, u, i, j, theta0: float, gamma_min: float = 0.0, rtol: float = 1e-9):
    """The valid intersections of the arc pairs (i, j), as angles along both arcs.

    The same points, tests and floating-point operations as `arc_intersections` followed by
    `intersect_arcs` (so the angles are bit-identical to their `alpha_i`, `alpha_j`), on
    columns instead of (m, 2, 2) arrays and only for the pairs whose circles meet: the lean
    inner step of ATM, which calls it block by block.

    Parameters
    ----------
    s, r, phi : (n, 2), (n,), (n,) arrays
        Centres, radii and line-of-sight angles of all the arcs.
    u : (n, 2) array
        (cos phi, sin phi) of every arc.
    i, j : (m,) int arrays
        The pairs.

    Returns
    -------
    arc : (k,) int array, alpha : (k,) array
        For every valid point, its angle along arc i and, after all of those, along arc j
        (each crossing appears for both arcs; order otherwise unspecified).

    Examples
    --------
    The module's two arcs: their one crossing, 30 deg right of arc 0's line of sight and
    30 deg left of arc 1's:

    >>> s, r, phi = np.array([[0.0, 0.0], [1.0, 0.0]]), np.ones(2), np.full(2, np.pi / 2)
    >>> u = np.column_stack([np.cos(phi), np.sin(phi)])
    >>> arc, alpha = crossing_angles(s, r, phi, u, np.array([0]), np.array([1]), np.pi / 3)
    >>> arc.tolist(), np.degrees(alpha).round(2).tolist()
    ([0, 1], [-30.0, 30.0])
    """
    i, j, d = _circles_meet(s, r, i, j, gamma_min)
    r1, r2 = r[i], r[j]
    c1x, c1y, c2x, c2y = s[i, 0], s[i, 1], s[j, 0], s[j, 1]
    dx, dy = c2x - c1x, c2y - c1y
    scale = np.maximum(np.maximum(r1, r2), 1e-300)
    tol = rtol * scale
    meet = (d > tol) & (d <= r1 + r2 + tol) & (d >= np.abs(r1 - r2) - tol) & (r1 > 0) & (r2 > 0)
    if not meet.all():
        i, j, d, r1, r2, c1x, c1y, c2x, c2y, dx, dy, scale = (
            v[meet] for v in (i, j, d, r1, r2, c1x, c1y, c2x, c2y, dx, dy, scale))
    ex, ey = dx / d, dy / d
    a = (r1 ** 2 - r2 ** 2 + d ** 2) / (2 * d)
    h2 = r1 ** 2 - a ** 2
    tangent = h2 <= (np.sqrt(rtol) * scale) ** 2
    h = np.sqrt(np.maximum(h2, 0.0))
    bx, by = c1x + a * ex, c1y + a * ey
    hx, hy = h * ey, h * ex  # h * perp = (-hx, hy); IEEE negation is exact
    cmin = np.cos(theta0 * (1 + rtol) + 1e-12)
    u1, u2, p1, p2 = u[i], u[j], phi[i], phi[j]
    arcs_out, alphas = [[], []], [[], []]
    for px, py, single in ((bx - hx, by + hy, None), (bx + hx, by - hy, tangent)):
        v1x, v1y, v2x, v2y = px - c1x, py - c1y, px - c2x, py - c2y
        ok = ((v1x * u1[:, 0] + v1y * u1[:, 1] >= cmin * r1)
              & (v2x * u2[:, 0] + v2y * u2[:, 1] >= cmin * r2))
        if single is not None:
            ok &= ~single  # a tangent pair touches once
        arcs_out[0].append(i[ok])
        arcs_out[1].append(j[ok])
        alphas[0].append(wrap(np.arctan2(v1y[ok], v1x[ok]) - p1[ok]))
        alphas[1].append(wrap(np.arctan2(v2y[ok], v2x[ok]) - p2[ok]))
    return np.concatenate(arcs_out[0] + arcs_out[1]), np.concatenate(alphas[0] + alphas[1])


__all__ = ["MAX_PAIRS_IN_MEMORY", "arc_bounding_boxes", "Intersections", "crossing_angle",
           "intersect_arcs", "candidate_pairs", "check_pairs", "crossing_angles"]
