"""Z-order (Morton) ordering of a point map, and its repeated points: for `neighbours`.

A KD-tree query walks down to the leaves near its point. Points asked in random order (the
order scanners and maps write them in) touch unrelated parts of the tree one after another
and miss the cache; asked along a Z-order curve (Morton 1966: the bits of the quantised
coordinates interleaved), consecutive queries are neighbours in space and find the same
nodes still in cache. The order changes only the speed: every query's answer is the same
whenever it is asked.

`order` sorts the points once: each point's Morton key (its coordinates quantised on the
map's bounding box, as many bits as fit beside its index in 64) is packed above its index in
one uint64, so one in-place sort of those integers gives the permutation. While sorted, the
points that share a key are compared exactly, which finds every repeated point at no extra
pass over the map.

Memory: one uint64 per point while sorting (8 bytes a point, sorted in place), then the
permutation, 4 bytes a point (8 from 2^31 points on); the points are never copied. Work is
done in chunks of `CHUNK` points, so no temporary grows with the map.
"""
from __future__ import annotations

from functools import cache
from typing import NamedTuple

import numpy as np

#: Points processed at a time (the temporaries of one chunk stay in the cache).
CHUNK = 1 << 16
#: A point repeated more than this many times makes a KD-tree leaf that cannot be split
#: (pykdtree's leaves hold up to 16 points): every query that reaches it scans all copies.
REPEATS = 16


class Order(NamedTuple):
    """A map's points in Z-order, and its distinct points when some point is repeated.

    perm : (n,) int array or None
        perm[i] is the index (in the map as given) of the i-th point along the curve; None:
        the map is best asked as given (already sorted).
    distinct : (m,) int array or None
        Ascending indices of the first copy of every distinct point, when some point has
        more than `REPEATS` copies (else None: the map is fine as it is).

    Examples
    --------
    >>> Order(np.array([1, 0])).perm.tolist(), Order(None).distinct is None
    ([1, 0], True)
    """

    perm: np.ndarray | None
    distinct: np.ndarray | None = None


def index_dtype(n: int):
    """The narrowest signed integer type that holds the indices 0 .. n (n: "no neighbour").

    Examples
    --------
    >>> index_dtype(10).__name__, index_dtype(2 ** 31).__name__
    ('int32', 'int64')
    """
    return np.int32 if n < 2 ** 31 - 1 else np.int64


@cache
def _spread(d: int, width: int) -> np.ndarray:
    """For every `width`-bit integer, its bits moved d places apart (bit b to bit d b)."""
    v = np.arange(1 << width, dtype=np.uint64)
    out = np.zeros_like(v)
    for b in range(width):
        out |= ((v >> np.uint64(b)) & np.uint64(1)) << np.uint64(d * b)
    return out


def _keys(points, shift: int) -> np.ndarray:
    """Each point's key: its Z-order cell in the high bits, its index in the low `shift`.

    The coordinates are quantised to `bits` bits each on the bounding box, in cubic cells
    (one scale for every axis: a long thin map is cut along its length, so that a run of
    keys stays a compact piece of it); the top `width` bits of every axis are interleaved by one table look-up (a Z-order of up to 2^(d width)
    cells), the rest follow axis by axis inside the cell (a cell holds few points, so their
    order there matters little, and the key keeps every bit for the exact repeat check).
    """
    n, d = points.shape
    bits = min((64 - shift) // d, 32)
    width = min(bits, 8 if d < 3 else 7)
    low = bits - width
    table = _spread(d, width)
    # column by column: numpy reduces a (n, d) array along axis 0 many times slower
    lo = np.array([points[:, a].min() for a in range(d)])
    hi = np.array([points[:, a].max() for a in range(d)])
    top = float(2 ** bits - 1)
    halve = not np.isfinite(hi - lo).all()  # a span beyond the float range: work in halves
    base = lo * 0.5 if halve else lo
    with np.errstate(divide="ignore", over="ignore"):
        ext = (hi * 0.5 - lo * 0.5) if halve else (hi - lo)
        scale = np.full(d, top / ext.max() if ext.max() > 0 else 0.0)
    scale[~np.isfinite(scale)] = 0.0
    keys = np.empty(n, dtype=np.uint64)
    low_mask, u = np.uint64((1 << low) - 1), np.uint64
    for s in range(0, n, CHUNK):
        c = points[s:s + CHUNK]
        acc = np.arange(s, s + len(c), dtype=np.uint64)
        for a in range(d):
            q = (c[:, a] * 0.5 if halve else c[:, a]) - base[a]
            q *= scale[a]
            np.minimum(q, top, out=q)
            qi = q.astype(np.uint64)
            cell = np.take(table, (qi >> u(low)).view(np.int64), mode="clip")
            acc |= cell << u(d * low + a + shift)
            if low:
                acc |= (qi & low_mask) << u((d - 1 - a) * low + shift)
        keys[s:s + len(c)] = acc
    return keys


def order(points, repeats: bool = True) -> Order:
    """The points' Z-order and, with `repeats`, their distinct points if some point has more
    than `REPEATS` copies. `points`: a finite (n, d) float64 array.

    A map already in lexicographic order (by x, then y, then z: as `grid.pixelize` and
    ``np.unique(axis=0)`` give it) keeps its order (`Order.perm` None): it already sweeps the
    plane, and its copies of a point are neighbours. So does a map with NaN or inf (with no
    repeat check), or of fewer than two points.

    Examples
    --------
    Four points of a 2 x 2 grid, given row by row the wrong way round, come back along the
    curve (the "Z"); a point given 17 times is repeated, 16 times is not:

    >>> pts = np.array([[1.0, 1.0], [0.0, 1.0], [1.0, 0.0], [0.0, 0.0]])
    >>> order(pts).perm.tolist()
    [3, 2, 1, 0]
    >>> order(np.r_[[[5.0, 5.0]] * 17, pts]).distinct.tolist()
    [0, 17, 18, 19, 20]
    >>> print(order(np.r_[[[5.0, 5.0]] * 16, pts]).distinct)
    None

    Sorted, the same points keep their order, and their copies are still found:

    >>> o = order(np.r_[np.unique(pts, axis=0), [[5.0, 5.0]] * 17])
    >>> o.perm is None, o.distinct.tolist()
    (True, [0, 1, 2, 3, 4])
    """
    points = np.asarray(points)
    n = len(points)
    if n < 2 or points.ndim != 2 or not np.isfinite(points.min()) or not np.isfinite(points.max()):
        return Order(None)
    starts = _sorted_runs(points)
    if starts is not None:
        most = np.diff(np.r_[starts, n]).max()
        return Order(None, starts.astype(index_dtype(n)) if repeats and most > REPEATS else None)
    shift = max(int(n - 1).bit_length(), 1)
    keys = _keys(points, shift)
    keys.sort()
    low = np.uint64((1 << shift) - 1)
    perm = np.empty(n, dtype=index_dtype(n))
    ties = []
    for s in range(0, n, CHUNK):
        k = keys[s:s + CHUNK + 1] >> np.uint64(shift)
        ties.append(s + np.flatnonzero(k[1:] == k[:-1]))
        perm[s:s + CHUNK] = keys[s:s + CHUNK] & low
    del keys
    tied = np.concatenate(ties)
    if not repeats or len(tied) < REPEATS:
        return Order(perm)
    return Order(perm, _distinct(points, perm, tied))


def _sorted_runs(points) -> np.ndarray | None:
    """If the rows are in lexicographic order (x, then y, then z), where each run of equal
    rows starts; else None (found at the first chunk out of order, so a map in random order
    costs one chunk)."""
    n, d = points.shape
    starts = [np.zeros(1, dtype=np.int64)]
    for s in range(0, n - 1, CHUNK):
        b = points[s + 1:s + 1 + CHUNK]
        a = points[s:s + len(b)]
        ge, eq = b[:, d - 1] >= a[:, d - 1], b[:, d - 1] == a[:, d - 1]
        for ax in range(d - 2, -1, -1):  # (b > a) or (b == a and the rest in order)
            same = b[:, ax] == a[:, ax]
            ge = (b[:, ax] > a[:, ax]) | (same & ge)
            eq &= same
        if not ge.all():
            return None
        starts.append(s + 1 + np.flatnonzero(~eq))
    return np.concatenate(starts)


def _distinct(points, perm, tied) -> np.ndarray | None:
    """Among the runs of equal keys (positions `tied` and the next), the exact copies: the
    first copy of every distinct point, if some point has more than `REPEATS` copies."""
    pos = np.union1d(tied, tied + 1)
    run = np.cumsum(np.r_[True, np.diff(pos) > 1])  # runs of equal keys are contiguous
    idx = perm[pos].astype(np.int64)
    rows = points[idx]
    by = np.lexsort((idx, *rows.T[::-1], run))  # by run, then coordinates, then index
    rows, idx, run = rows[by], idx[by], run[by]
    same = np.all(rows[1:] == rows[:-1], axis=1) & (run[1:] == run[:-1])
    start = np.flatnonzero(np.r_[True, ~same])
    if np.diff(np.r_[start, len(idx)]).max() <= REPEATS:
        return None
    keep = np.ones(len(points), dtype=bool)
    keep[idx[1:][same]] = False  # every copy after the first (the lowest index)
    return np.flatnonzero(keep).astype(perm.dtype)


__all__ = ["CHUNK", "REPEATS", "Order", "index_dtype", "order"]
