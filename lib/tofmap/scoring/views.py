"""Sectoral views: which points a sensor could have seen (Section 5 of Barshan 2008).

The criterion compares two maps over the same part of the scene: "in case the sensing
modalities take partial views or scans of the environment, we assume that they correspond to
the same sectoral scan" (Section 5). Each firing of a sonar sees a sector of half-angle
theta0 about its line of sight, out to its first echo (`sonar_view`); the laser sees its
field of view. `in_sectors` tells which points lie inside at least one of a set of sectors,
so that both maps can be cropped to the region both sensors viewed (`crop_to_common_view`).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..readings import beam_of
from ..validation import EmptyMapError, as_points


def _sector_test(X, O, u, cos_half, rmax):
    """The one predicate: x inside sector k (rows matched), as every path computes it."""
    v = X - O
    dist = np.hypot(v[..., 0], v[..., 1])
    along = v[..., 0] * u[..., 0] + v[..., 1] * u[..., 1]    # |v| cos(angle to axis)
    return (along >= cos_half * dist - 1e-12) & (dist <= rmax)


def _per_sector(value, name, K):
    arr = np.asarray(value, float)
    if arr.ndim > 1 or (arr.ndim == 1 and arr.shape != (K,)):
        raise ValueError(f"{name}: expected a scalar or shape ({K},) (one per origin), "
                         f"got shape {arr.shape}")
    return np.broadcast_to(arr, (K,))


def in_sectors(points, origins, headings, half_angle, max_range=np.inf,
               chunk: int = 4_000_000) -> np.ndarray:
    """Boolean mask: does each point lie inside at least one sector?

    Sector k is the set of x with |angle(x - o_k) - heading_k| <= half_angle_k and
    |x - o_k| <= max_range_k.

    Parameters
    ----------
    points : array_like (M, 2)
    origins : array_like (K, 2)
        Sector apexes (sensor positions).
    headings : array_like (K,)
        Sector axes (lines of sight), radians.
    half_angle : float or array_like (K,)
        Half-angles, radians, in (0, pi].
    max_range : float or array_like (K,)
        Radii of the sectors (default: unbounded, i.e. angular sectors).
    chunk : int
        Point-sector pairs tested at once (bounds memory; the answer does not depend on it).

    Notes
    -----
    Small problems (M K <= chunk) test every pair. Larger ones bin the points into square
    cells: a cell whose corners all lie inside a (convex part of a) sector is inside without
    testing its points, a cell the sector's enclosing circle does not reach is never looked
    at, and only the points of the cells a sector's edge crosses are tested, with the same
    predicate; so 1e6 points against thousands of beams take about a second, with the answer
    of the pairwise test.

    See Also
    --------
    View.contains : the same for a `View`.

    Examples
    --------
    One sector along +x, +-30 deg, unbounded, then out to 2 m; then a second one along +y:

    >>> points = [(1.0, 0.0), (1.0, 0.5), (0.0, 1.0), (3.0, 0.0), (-1.0, 0.0)]
    >>> in_sectors(points, [(0.0, 0.0)], [0.0], np.radians(30)).tolist()
    [True, True, False, True, False]
    >>> in_sectors(points, [(0.0, 0.0)], [0.0], np.radians(30), max_range=2.0).tolist()
    [True, True, False, False, False]
    >>> in_sectors(points, [(0, 0), (0, 0)], [0.0, np.pi / 2], np.radians(30), 2.0).tolist()
    [True, True, True, False, False]
    """
    X = as_points(points, "points")
    O = as_points(origins, "origins")
    if X.shape[1] != 2 or O.shape[1] != 2:
        raise ValueError("in_sectors works on 2-D points and origins")
    K = len(O)
    h = _per_sector(headings, "headings", K)
    half = _per_sector(half_angle, "half_angle", K)
    rmax = _per_sector(max_range, "max_range", K)
    if not np.isfinite(h).all():
        raise ValueError("headings must be finite")
    if not ((half > 0) & (half <= np.pi)).all():
        raise ValueError("half_angle must lie in (0, pi]")
    if not (rmax > 0).all():
        raise ValueError("max_range must be > 0")
    cos_half = np.cos(half)
    u = np.column_stack([np.cos(h), np.sin(h)])
    if len(X) * K <= chunk:
        inside = np.zeros(len(X), bool)
        step = max(1, int(chunk) // max(K, 1))
        for start in range(0, len(X), step):
            sl = slice(start, start + step)
            inside[sl] = _sector_test(X[sl, None, :], O[None], u[None], cos_half, rmax).any(axis=1)
        return inside
    return _in_sectors_by_cells(X, O, u, half, cos_half, rmax, int(chunk))


def _in_sectors_by_cells(X, O, u, half, cos_half, rmax, chunk):
    from scipy.spatial import cKDTree

    lo, hi = X.min(axis=0), X.max(axis=0)
    corners_box = np.array([[lo[0], lo[1]], [lo[0], hi[1]], [hi[0], lo[1]], [hi[0], hi[1]]])
    # an unbounded sector reaches no farther than the farthest corner of the points' box
    reach = np.hypot(*(corners_box[None] - O[:, None]).transpose(2, 0, 1)).max(axis=1) * 1.001 + 1e-9
    r = np.where(np.isfinite(rmax), np.minimum(rmax, reach), reach)
    # enclosing circle of each sector: through apex and arc ends when narrow, else the disc
    narrow = half < np.pi / 3
    R = np.where(narrow, r / (2 * np.cos(np.minimum(half, np.pi / 3))), r)
    centre = O + u * np.where(narrow, R, 0.0)[:, None]
    R = R * (1 + 1e-9) + 1e-9
    extent = float(max(hi - lo)) or 1.0
    # cells: small enough that few points share a cell a sector's edge crosses, large enough
    # that a sector's circle holds few cells (about 2 extent / sqrt(M): a cell per point or two
    # along a wall), and never larger than a quarter of a typical sector
    size = min(float(np.median(R)) / 4, max(2 * extent / np.sqrt(len(X)), extent / 4096))
    size = max(size, 1e-9 * max(1.0, float(np.abs(X).max())))
    ij = np.floor((X - lo) / size).astype(np.int64)
    ny = int(ij[:, 1].max()) + 1
    cells, cell_of, counts = np.unique(ij[:, 0] * ny + ij[:, 1], return_inverse=True,
                                       return_counts=True)
    order = np.argsort(cell_of, kind="stable")
    starts = np.cumsum(counts) - counts
    ci = np.column_stack([cells // ny, cells % ny]).astype(float)
    cell_lo = lo + ci * size
    cell_tree = cKDTree(cell_lo + size / 2)
    # corners of each cell, and the two convex halves of a sector wider than a half-turn
    offsets = np.array([[0, 0], [0, 1], [1, 0], [1, 1]]) * size
    wide = half > np.pi / 2
    sectors = np.argsort(R, kind="stable")
    inside_cell = np.zeros(len(cells), bool)
    inside = np.zeros(len(X), bool)
    for g in np.array_split(sectors, max(1, len(sectors) // 512)):
        pairs = cKDTree(centre[g]).sparse_distance_matrix(
            cell_tree, max_distance=float(R[g].max()) + size, output_type="ndarray")
        k, j = g[pairs["i"]], pairs["j"]
        near = pairs["v"] <= R[k] + size * 0.7072
        k, j = k[near], j[near]
        keep = ~inside_cell[j]
        k, j = k[keep], j[keep]
        full = np.ones(len(k), bool)
        full_a, full_b = np.ones(len(k), bool), np.ones(len(k), bool)
        for off in offsets:
            corner = cell_lo[j] + off
            v = corner - O[k]
            dist = np.hypot(v[:, 0], v[:, 1])
            along = v[:, 0] * u[k, 0] + v[:, 1] * u[k, 1]
            within = dist <= r[k]
            full &= within & (along >= cos_half[k] * dist)
            # halves of a wide sector: axes at +-half/2, half-angle half/2 each (convex)
            q = half[k] / 2
            cq, sq = np.cos(q), np.sin(q)
            for sign, acc in ((1, full_a), (-1, full_b)):
                ax = np.column_stack([u[k, 0] * cq - sign * u[k, 1] * sq, sign * u[k, 0] * sq + u[k, 1] * cq])
                acc &= within & (v[:, 0] * ax[:, 0] + v[:, 1] * ax[:, 1] >= cq * dist)
        full = np.where(wide[k], full_a | full_b, full)
        inside_cell[j[full]] = True
        part = ~full & ~inside_cell[j]
        _test_cells(X, O, u, cos_half, rmax, k[part], j[part], order, starts, counts, inside, chunk)
    return inside | inside_cell[cell_of]


def _test_cells(X, O, u, cos_half, rmax, k, j, order, starts, counts, inside, chunk):
    """Test the points of cells j against sectors k (pairs), `chunk` points at a time."""
    n = counts[j]
    bounds = np.cumsum(n)
    first = 0
    while first < len(k):
        last = int(np.searchsorted(bounds, bounds[first] - n[first] + chunk, side="right"))
        last = max(last, first + 1)
        kk, jj, nn = k[first:last], j[first:last], n[first:last]
        rep = np.repeat(np.arange(len(kk)), nn)
        local = np.arange(int(nn.sum())) - np.repeat(np.cumsum(nn) - nn, nn)
        pts = order[starts[jj][rep] + local]
        sec = kk[rep]
        todo = ~inside[pts]
        pts, sec = pts[todo], sec[todo]
        ok = _sector_test(X[pts], O[sec], u[sec], cos_half[sec], rmax[sec])
        inside[pts[ok]] = True
        first = last


@dataclass(frozen=True, eq=False)
class View:
    """The sectors a sensor looked through: apexes (K, 2), axes (K,) rad, half-angles and
    radii (scalars or (K,)). Angular sectors when `max_range` is infinite.

    See Also
    --------
    sonar_view, fov_view : the views of a sonar's firings and of a laser's scans.

    Examples
    --------
    >>> view = View(np.zeros((1, 2)), np.zeros(1), half_angle=0.5, max_range=2.0)
    >>> view.contains([(1.0, 0.0), (3.0, 0.0), (1.0, 1.0)]).tolist()
    [True, False, False]
    """

    origins: np.ndarray
    headings: np.ndarray
    half_angle: float | np.ndarray
    max_range: float | np.ndarray = np.inf

    def contains(self, points) -> np.ndarray:
        """Mask of the points inside at least one sector."""
        return in_sectors(points, self.origins, self.headings, self.half_angle, self.max_range)


#: How far past an echo's own surface a beam counts as viewed, m: the range error of a
#: sonar reading (timing noise, the late threshold crossing of weak echoes: about 1 cm) and
#: the reference's pixel, with room to spare, so that the surface that returned the echo is
#: never cut off by the crop.
ECHO_MARGIN = 0.05


def sonar_view(readings, max_range: float, margin: float = ECHO_MARGIN) -> View:
    """The region a sonar viewed: each firing's beam (+-theta0 about its line of sight, the
    readings' own theta0), out to how far that firing could see.

    A firing that heard its first echo at range r viewed the space in front of the reflector:
    the beam reports the nearest reflector, and sound from farther away arrives after the
    first echo and is never reported. A plane tilted by up to theta0 that returns r crosses
    the beam out to r / cos(theta0), so the beam counts as viewed to r / cos(theta0) + `margin`.
    A firing that heard nothing viewed the whole beam out to the sonar's maximum range: it
    looked there and no surface answered (a gap the map is rightly penalised for).

    Parameters
    ----------
    readings : Readings
        Every firing, echo or not (no-echo firings are the ones with ``echo == False``).
    max_range : float
        The sonar's maximum range, m (the end of its listening window).
    margin : float
        Past an echo, m; default `ECHO_MARGIN`.

    See Also
    --------
    crop_to_common_view : crops the reference to it.

    Examples
    --------
    An echo at 1 m: viewed to 1 / cos(15 deg) + 5 cm; no echo: viewed to the maximum range.

    >>> from tofmap import Readings
    >>> r = Readings([[0.0, 0.0], [0.0, 0.0]], [np.pi / 2, 0.0], [1.0, 5.0], echo=[True, False],
    ...              theta0=np.radians(15))  # an echo at 1 m straight up; nothing along +x
    >>> view = sonar_view(r, max_range=5.0)
    >>> np.round(view.max_range, 4).tolist()
    [1.0853, 5.0]
    >>> view.contains([(0.0, 1.0), (0.0, 1.06), (0.0, 1.1), (4.9, 0.0), (0.3, 1.0)]).tolist()
    [True, True, False, True, False]
    """
    theta0 = beam_of(readings)
    reach = np.where(readings.echo, readings.range / np.cos(theta0) + float(margin), float(max_range))
    return View(readings.sensor_xy, readings.los, theta0, np.minimum(reach, float(max_range)))


def fov_view(poses, angle_min, angle_max, max_range=np.inf) -> View:
    """The field of view of a scanning sensor (a laser) from each of its poses: the sector
    from heading + angle_min to heading + angle_max about its position, unbounded in range
    by default. The rule of the paper's crop (`tofmap.paper.evaluation.laser_view`): points
    behind a surface the laser saw stay in its view, since they lie in its sectoral scan.

    Parameters
    ----------
    poses : array_like (S, 3)
        The sensor's (x, y, heading) at each scan, m and rad.
    angle_min, angle_max : float or array_like (S,)
        The scan's first and last beam angles relative to the heading, rad.
    max_range : float or array_like (S,)
        Radii of the sectors (default: unbounded).

    See Also
    --------
    io.laserscan.read_view : the laser's poses and fields of view, from the file beside a
        reference written by ``tofmap bag2laser``.

    Examples
    --------
    A laser at the origin facing +y, its scan from -45 to +45 deg about its heading:

    >>> view = fov_view([(0.0, 0.0, np.pi / 2)], -np.pi / 4, np.pi / 4)
    >>> view.contains([(0.0, 10.0), (5.0, 5.1), (5.0, 4.9), (0.0, -1.0)]).tolist()
    [True, True, False, False]
    """
    poses = np.asarray(poses, dtype=float)
    if poses.ndim != 2 or poses.shape[1] != 3:
        raise ValueError(f"poses must have shape (S, 3) = (x, y, heading), got {poses.shape}")
    amin = np.broadcast_to(np.asarray(angle_min, float), (len(poses),))
    amax = np.broadcast_to(np.asarray(angle_max, float), (len(poses),))
    if not (amax > amin).all():
        raise ValueError("angle_max must exceed angle_min")
    half = np.minimum((amax - amin) / 2, np.pi)
    return View(poses[:, :2], poses[:, 2] + (amin + amax) / 2, half, max_range)


def crop_to_common_view(P, Q, p_view: View | None = None, q_view: View | None = None,
                        names: tuple[str, str] = ("P", "Q")):
    """Keep the points of P that the reference sensor viewed (`q_view`) and the points of Q
    that the mapping sensor viewed (`p_view`). Returns (P_kept, Q_kept, dropped_p, dropped_q);
    `names` (e.g. the file names) are what the error messages call P and Q.

    See Also
    --------
    sonar_view, fov_view : the two views.
    tofmap.paper.evaluation : the crop of the paper's tables.

    Examples
    --------
    The sonar of `sonar_view`'s example and a laser facing up (+-45 deg): the sonar map keeps
    its point ahead of the laser; the laser map keeps its points inside a sonar beam:

    >>> from tofmap import Readings
    >>> r = Readings([[0.0, 0.0], [0.0, 0.0]], [np.pi / 2, 0.0], [1.0, 5.0], echo=[True, False],
    ...              theta0=np.radians(15))  # an echo at 1 m straight up; nothing along +x
    >>> laser = fov_view([(0.0, 0.0, np.pi / 2)], -np.pi / 4, np.pi / 4)
    >>> P = [(0.0, 1.0), (2.0, 1.0), (0.0, -3.0)]
    >>> Q = [(0.0, 1.0), (0.2, 1.0), (-3.0, 0.0)]
    >>> P_kept, Q_kept, dropped_p, dropped_q = crop_to_common_view(P, Q, sonar_view(r, 5.0), laser)
    >>> P_kept.tolist(), Q_kept.tolist(), dropped_p, dropped_q
    ([[0.0, 1.0]], [[0.0, 1.0], [0.2, 1.0]], 2, 1)
    """
    P, Q = as_points(P, names[0]), as_points(Q, names[1])
    keep_p = q_view.contains(P) if q_view is not None else np.ones(len(P), bool)
    keep_q = p_view.contains(Q) if p_view is not None else np.ones(len(Q), bool)
    if not keep_p.any():
        raise EmptyMapError(f"no point of {names[0]} lies inside the reference sensor's view")
    if not keep_q.any():
        raise EmptyMapError(f"no point of {names[1]} lies inside the mapping sensor's view")
    return P[keep_p], Q[keep_q], int((~keep_p).sum()), int((~keep_q).sum())
