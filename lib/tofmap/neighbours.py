"""Nearest-neighbour queries: the one engine behind every criterion and every alignment.

Every criterion of Barshan (2008), Section 2, follows from the nearest-neighbour distances
of each point of one map to the other (`metrics`), and ICP (`scoring.align`) matches points
the same way, so both use the trees built here: one KD-tree per map, never an all-pairs
distance matrix.

Exact at every scale. KD-trees compare squared distances, which overflow for coordinates of
about 1e154 and more (pykdtree then clamps every distance to 1.34e154 and returns index
4294967295; cKDTree returns inf) and underflow below about 1e-154 (distinct points 0 apart).
Coordinates outside a safe range are therefore multiplied by a power of two 2^k first and the
distances by 2^-k after: scaling by a power of two is exact in floating point, so the answer
is the one the same operations give at a moderate scale. Maps whose coordinates alone span
more than about 2^959 in magnitude (from 1e-150 to 1e150, say) have no such scale; they are
refused (ValueError), as is a nearest distance beyond the largest float64 (1.8e308). Inputs
in the safe range (every nonzero |x| within [2^-459, 2^500)) take the unscaled path.

Fast on random-order maps. The queries are asked along a Z-order curve (`zorder`, in blocks
of `BLOCK` points), so that consecutive queries find the same tree nodes in cache. Each
query's answer does not depend on when it is asked. The tree of one map (`tree`, used by ICP
and `nearest`) is built on the points as given, so its distances and indices are exactly
those of the same queries asked in input order. The two trees of `nearest_both` (`compare`)
are built on each map's copy in Z-order when it takes at most `COPY_BYTES`: a KD-tree's
splits depend on the points, not on their order, so the tree and every distance are the same;
only which of several tied nearest points an index names may change. Maps already sorted
(as `grid.pixelize` returns them) keep their order, and their trees are those of before.
The cost, measured against the points' own size (8 d bytes a point): one sort of each map
(8 bytes a point while sorting, then 4 bytes a point of permutation), one gathered block of
queries, and for `nearest_both` the Z-ordered copies, at most `COPY_BYTES` each: bounded
whatever the size of the maps (at 1e7 points, 4 bytes a point beyond the trees).

Repeated points. A point given more than `zorder.REPEATS` (16) times would make a tree leaf
that cannot be split, and every query reaching it would scan all the copies (1e5 copies of
one point: minutes). Such a map's tree holds each distinct point once, found exactly while
sorting; an index then names the first copy of its point. The distances are unchanged (the
copies are at the same place), and so is every criterion. Queries for k > 1 neighbours count
the copies, as the map has them, through a tree of all the points (built when first asked).

Memory. The trees and queries live in C code that does not check its allocations, so each
tree's memory is reserved before it is built (its estimate, plus room for the query threads):
what is not available is a MemoryError that names it, never a crash. Under an address-space
limit (``ulimit -v``), and for maps of more than `_PARALLEL_MAX` points, the two trees of
`nearest_both` are built one after the other, each freed after its queries, so that at most
one tree is held beside the results.

Implementation notes (speed only). With the optional `pykdtree` installed and workers=-1,
trees are pykdtree's (OpenMP queries on every core; float64 distances bit-identical to
cKDTree's: both sum the squared coordinate differences in axis order, then take one square
root); otherwise scipy's cKDTree, built unbalanced (faster to build, same answers). When
several points tie as nearest, the index returned may differ between the two tree libraries;
the distance does not. A missing neighbour (k larger than the tree) is index len(tree) and
distance inf with either library. Indices are int32 below 2^31 - 1 points (else int64).
"""
from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor

import numpy as np
from scipy.spatial import cKDTree

from . import zorder
from .zorder import Order, index_dtype

try:  # optional speed-up: an OpenMP KD-tree whose distances are bit-identical to cKDTree's
    from pykdtree.kdtree import KDTree as _PyKDTree
except ImportError:  # pragma: no cover - depends on the environment
    _PyKDTree = None

#: Largest |coordinate| (exclusive) at scale 1: d (2 x 2^500)^2 < 1.8e308 for any d < 2^20.
_HUGE = 2.0 ** 500
#: Smallest nonzero |coordinate| that cannot underflow: distinct coordinates of at least
#: 2^-459 differ by at least one of their ulps, 2^-511, whose square 2^-1022 is a normal float.
_TINY = 2.0 ** -459
#: A nearest distance (at the tree's scale) from which underflowed squares cannot change the
#: result: their error (< 2^-1074 each) is below 2^-113 of its square.
_TRUST = 2.0 ** -480
#: Radius (at the tree's scale) holding every point that may be nearer than `_TRUST`.
_BALL = 2.0 ** -478
#: Points in a leaf of a pykdtree tree.
LEAF = 16
#: Fewer query points than this are asked as given (they fit in cache anyway).
ORDER_MIN = 4096
#: Query points asked at a time along the Z-order curve (one gathered block, 6 MB in 3-D).
BLOCK = 1 << 18
#: Largest map `nearest_both` copies in Z-order for its tree (64 MiB: 2.8e6 3-D points).
COPY_BYTES = 1 << 26
#: Both trees of `nearest_both` are built at once, on two threads, for maps of this size.
_PARALLEL_MIN, _PARALLEL_MAX = 20_000, 1 << 21
#: Bytes per point of a pykdtree tree beyond its permutation (its nodes: 7-10 measured on
#: uniform, clustered, gridded, repeated and exponentially spaced maps; room for less even
#: ones), and room for the query threads' stacks.
_NODE_BYTES, _THREAD_BYTES = 24, 1 << 25


def _use_pykdtree(workers) -> bool:
    return _PyKDTree is not None and workers == -1


class _Span:
    """The magnitudes of an array of coordinates: the largest |x| (`hi`) and whether some
    nonzero |x| is below 2^-459 (`tiny`: squared differences could underflow). One pass, in
    chunks (no temporary the size of the map)."""

    def __init__(self, points):
        self.hi, self.tiny = 0.0, False
        flat = points.reshape(-1)
        if not flat.size:
            return
        self.hi = float(max(abs(flat.min()), abs(flat.max())))
        if np.isnan(self.hi) or self.hi < _TINY:  # (NaN: checked by the callers)
            self.tiny = bool(np.any((flat != 0) & (np.abs(flat) < _TINY)))
            return
        step = 1 << 18
        for s in range(0, flat.size, step):
            a = np.abs(flat[s:s + step])
            if a.min() < _TINY and bool(np.any((a > 0) & (a < _TINY))):
                self.tiny = True
                return


def _exponent(*spans: _Span) -> int:
    """0 when every coordinate is safe at scale 1 (the fast path); else the power of two k
    that puts the largest |x| in [2^499, 2^500): no square overflows, as few as possible
    underflow."""
    hi = max(s.hi for s in spans)
    if hi < _HUGE and not any(s.tiny for s in spans):
        return 0
    return 500 - int(np.frexp(hi)[1]) if hi > 0 else 0


def _address_limited() -> bool:
    """Whether the process runs under an address-space or data limit (``ulimit -v``, -d)."""
    try:
        import resource
    except ImportError:  # pragma: no cover - not POSIX
        return False
    for name in ("RLIMIT_AS", "RLIMIT_DATA"):
        which = getattr(resource, name, None)
        if which is not None and resource.getrlimit(which)[0] != resource.RLIM_INFINITY:
            return True
    return False


def _reserve(nbytes: float, what: str) -> None:
    """MemoryError naming `what` unless `nbytes` can be had now (mapped and released at once,
    never touched): the C code that follows does not check its allocations."""
    try:
        np.empty(int(nbytes), dtype=np.uint8)
    except MemoryError:
        raise MemoryError(f"nearest neighbours: {what} needs about {nbytes / 1e6:.0f} MB of "
                          "memory, which is not available") from None


class Tree:
    """A KD-tree of `points` built at the power-of-two scale 2^`exponent` (`query` rebuilds it
    at a common scale when query points would overflow at this one). `order`: the points'
    `zorder.Order`, if known. `along`: build the tree on a copy of the points in that order
    (faster to build and to query; see `nearest_both`), for maps of `ORDER_MIN` points up to
    `COPY_BYTES`.

    Examples
    --------
    Three points, one of them repeated 20 times: the tree holds each distinct point once for
    k = 1, all 22 for k > 1; coordinates of 1e200 would overflow, so they are rescaled:

    >>> t = Tree(np.array([(0.0, 0.0)] * 20 + [(1.0, 0.0), (0.0, 2.0)]))
    >>> len(t), len(t.for_k(1)[1]), t.for_k(2)[1], t.exponent, bool(t.fits(_Span(np.array([1e200]))))
    (22, 3, None, 0, False)
    >>> t.rescale(_Span(np.array([1e200]))); t.exponent, t.ball().n
    (-165, 22)
    """

    def __init__(self, points, workers: int = -1, exponent: int | None = None, span=None,
                 order: Order | None = None, along: bool = False):
        self.points = np.ascontiguousarray(points, dtype=np.float64)
        self.workers = workers
        self.span = _Span(self.points) if span is None else span
        if order is None and len(self.points) > LEAF:
            order = zorder.order(self.points)
        #: The caller's indices of the points the tree holds, in the tree's order (None: all
        #: the points, as given): the distinct points, or all of them along the Z-order.
        self.held = None if order is None else order.distinct
        if (along and order is not None and self.held is None and order.perm is not None
                and len(self.points) >= ORDER_MIN and self.points.nbytes <= COPY_BYTES):
            self.held = order.perm
        self._build(_exponent(self.span) if exponent is None else int(exponent))

    def _build(self, exponent: int) -> None:
        self.exponent = exponent
        self.scaled = _scaled(self.points, exponent)
        self.kdtree = _build(self.scaled if self.held is None else self.scaled[self.held],
                             self.workers)
        self._ball = self._full = None

    def __len__(self) -> int:
        return len(self.points)

    def fits(self, span: _Span) -> bool:
        return span.hi == 0 or np.ldexp(span.hi, self.exponent) < _HUGE

    def rescale(self, span: _Span) -> None:
        """Rebuild at the scale that suits both the tree's points and `span`."""
        self._build(_exponent(self.span, span))

    def ball(self) -> cKDTree:
        """A cKDTree of the scaled points, for the rare exact look-ups (built once)."""
        if self._ball is None:
            self._ball = cKDTree(self.scaled)
        return self._ball

    def for_k(self, k: int):
        """The tree that answers k neighbours, and the map from its indices to the points'
        (None: the same): the distinct points for k = 1, all of them for k > 1."""
        if k == 1 or self.held is None or len(self.held) == len(self.points):
            return self.kdtree, self.held
        if self._full is None:
            self._full = _build(self.scaled, self.workers)
        return self._full, None


def _scaled(points, k: int):
    return points if k == 0 else np.ldexp(points, k)


def _build(points, workers):
    if _use_pykdtree(workers):
        n, d = points.shape
        _reserve(n * (4 if n * d < 2 ** 32 else 8) + n * _NODE_BYTES + _THREAD_BYTES,
                 f"a KD-tree of {n} points")
        return _PyKDTree(points, leafsize=LEAF)
    return cKDTree(points, balanced_tree=False, compact_nodes=False)


def tree(points, workers: int = -1) -> Tree:
    """A KD-tree of `points` ((n, d) float array), for `query`.

    Examples
    --------
    >>> t = tree([(0.0, 0.0), (3.0, 0.0), (0.0, 4.0)])
    >>> len(t), query(t, [(2.0, 0.0)])[0].tolist()
    (3, [1.0])
    """
    return Tree(points, workers)


def order(points) -> Order:
    """The Z-order of `points` (`zorder.order`), to pass to `query` when the same points, or
    points moved together (ICP: a rigid motion keeps neighbours neighbours), are asked again
    and again: the sort is then done once (not at all for fewer than `ORDER_MIN` points).

    Examples
    --------
    A few points need no order; a large map gets a permutation of its points:

    >>> order([(0.0, 0.0), (1.0, 1.0)]).perm is None
    True
    >>> P = np.random.default_rng(0).uniform(0, 1, (ORDER_MIN, 2))
    >>> sorted(order(P).perm.tolist()) == list(range(ORDER_MIN))
    True
    """
    points = np.ascontiguousarray(points, dtype=np.float64)
    return zorder.order(points, repeats=False) if len(points) >= ORDER_MIN else Order(None)


def query(kdtree: Tree, points, workers: int = -1, k: int = 1, span=None,
          order: Order | None = None):
    """Distances and indices of the `k` nearest tree points of each of `points`: arrays of
    shape (n,) for k = 1, (n, k) otherwise. Exact at any scale (see the module's notes).
    `order`: the points' Z-order (`neighbours.order`), if known; it changes only the speed.

    Examples
    --------
    The corners of a 3 x 4 rectangle: from (1, 1), the nearest is the origin (sqrt 2 away),
    then (3, 0) (sqrt 5) and (0, 4) (sqrt 10); asking for 4 of 3 gives index 3, distance inf:

    >>> t = tree([(0.0, 0.0), (3.0, 0.0), (0.0, 4.0)])
    >>> d, i = query(t, [(1.0, 1.0)], k=4)
    >>> (d**2).round(12).tolist(), i.tolist()
    ([[2.0, 5.0, 10.0, inf]], [[0, 1, 2, 3]])
    >>> d, i = query(t, [(1e200, 1e200)])  # exact at any scale: no overflow to inf
    >>> (d / 1e200).round(12).tolist(), i.tolist()
    ([1.414213562373], [0])
    """
    points = np.ascontiguousarray(points, dtype=np.float64)
    span = _Span(points) if span is None else span
    if not kdtree.fits(span):
        kdtree.rescale(span)
    e = kdtree.exponent
    x = _scaled(points, e)
    d, idx = _ask(kdtree, x, workers, k, order)
    if e == 0 and not (span.tiny or kdtree.span.tiny):
        return d, idx  # the fast path: nothing can overflow or underflow
    missing = idx >= len(kdtree)
    with np.errstate(over="ignore"):
        out = np.ldexp(d, -e)
    rows = _suspects(kdtree, points, d, idx)
    if len(rows):
        out[rows], idx[rows] = _exact_nearest(kdtree, points[rows], x[rows], idx[rows], k)
    over = np.isinf(out) & ~missing
    if over.any():
        raise ValueError(f"nearest neighbours: {int(over.sum())} nearest distance(s) exceed "
                         "the largest float64 (1.8e308): the maps are too far apart to measure")
    return out, idx


def _ask(kdtree: Tree, x, workers, k: int, order: Order | None):
    """The tree's answers for the query points `x` (at its scale): asked along their Z-order
    in blocks when there are many, indices into the tree's points, missing ones len(tree)."""
    tree_k, index = kdtree.for_k(k)
    m, n = len(x), len(kdtree)
    if m < ORDER_MIN:
        return _answers(tree_k, x, workers, k, index, n)
    perm = (order if order is not None else zorder.order(x, repeats=False)).perm
    if perm is not None and len(perm) != m:
        raise ValueError(f"query: the order is of {len(perm)} points, the query of {m}")
    shape = (m,) if k == 1 else (m, k)
    d, idx = np.empty(shape), np.empty(shape, dtype=index_dtype(n))
    for s in range(0, m, BLOCK):  # blocks: also lets Ctrl-C in between
        sel = slice(s, s + BLOCK) if perm is None else perm[s:s + BLOCK]
        xb = x[sel] if perm is None else x.take(sel, axis=0)
        d[sel], idx[sel] = _answers(tree_k, xb, workers, k, index, n)
    return d, idx


def _answers(tree_k, x, workers, k: int, index, n: int):
    """One query of the library's tree, its indices mapped to the points' (`index`), a
    missing neighbour as index n and distance inf."""
    if isinstance(tree_k, cKDTree):
        d, raw = tree_k.query(x, k=k, workers=workers)
    else:
        d, raw = tree_k.query(x, k=k)
    d = np.asarray(d, dtype=np.float64)
    held = n if index is None else len(index)
    dtype = index_dtype(n)
    if k == 1 and index is None:  # every query has a neighbour
        return d, raw.astype(dtype, copy=False)
    found = raw < held
    idx = np.where(found, raw, 0).astype(dtype)
    if index is not None:
        idx = index[idx]
    if not found.all():  # k > n: cKDTree's convention for both libraries
        idx[~found], d[~found] = n, np.inf
    return d, idx


def _suspects(kdtree: Tree, points, d, idx) -> np.ndarray:
    """Rows whose reported distances may have lost squares to underflow (or, scaled down,
    coordinates): below `_TRUST`, except an exact 0 to an identical point."""
    low = d < _TRUST
    if not low.any():
        return np.zeros(0, dtype=np.int64)
    d2, i2 = d.reshape(len(d), -1), idx.reshape(len(idx), -1)
    low = low.reshape(d2.shape)
    same = np.zeros(d2.shape, dtype=bool)
    r, c = np.nonzero(low & (d2 == 0))
    same[r, c] = np.all(kdtree.points[i2[r, c]] == points[r], axis=1)
    return np.flatnonzero((low & ~same).any(axis=1))


def _exact_nearest(kdtree: Tree, points, x, reported, k: int):
    """Exact nearest distances and indices for query `points` (`x` at the tree's scale) whose
    neighbours lie within `_BALL` there: each difference vector of the original coordinates
    is rescaled by its own power of two before it is squared, so no square under- or
    overflows."""
    near = kdtree.ball().query_ball_point(x, r=_BALL)
    rep = reported.reshape(len(x), -1)
    cand = [np.union1d(np.asarray(c, dtype=np.int64), r[r < len(kdtree)]) for c, r in zip(near, rep)]
    row = np.repeat(np.arange(len(x)), [len(c) for c in cand])
    j = np.concatenate(cand)
    delta = kdtree.points[j] - points[row]
    m = np.abs(delta).max(axis=1)
    K = np.where(m > 0, 500 - np.frexp(m)[1], 0)
    dist = np.ldexp(np.sqrt(np.sum(np.ldexp(delta, K[:, None]) ** 2, axis=1)), -K)
    by = np.lexsort((dist, row))
    row, j, dist = row[by], j[by], dist[by]
    first = np.searchsorted(row, np.arange(len(x)))
    out_d = np.full((len(x), k), np.inf)
    out_i = np.full((len(x), k), len(kdtree), dtype=np.int64)
    for q in range(k):  # the q-th nearest of each row, where it has one
        pos = first + q
        has = (pos < len(row)) & (row[np.minimum(pos, len(row) - 1)] == np.arange(len(x)))
        out_d[has, q], out_i[has, q] = dist[pos[has]], j[pos[has]]
    return (out_d[:, 0], out_i[:, 0]) if reported.ndim == 1 else (out_d, out_i)


def nearest(P, Q, workers: int = -1) -> tuple[np.ndarray, np.ndarray]:
    """Distance and index of each point of P's nearest neighbour in Q: one tree on Q, one
    query of P (`workers=-1`: every core).

    Examples
    --------
    >>> d, i = nearest([(0.0, 1.0), (5.0, 0.0)], [(0.0, 0.0), (4.0, 0.0)])
    >>> d.tolist(), i.tolist()
    ([1.0, 1.0], [0, 1])
    """
    return query(tree(Q, workers), P, workers)


def _order_of(points) -> Order | None:
    return zorder.order(points) if len(points) > LEAF else None


def nearest_both(P, Q, workers: int = -1):
    """(d_p, nn_p), (d_q, nn_q): both directions at one common scale, each map sorted once
    (its Z-order serves its queries, its tree's repeat check and, for maps of up to
    `COPY_BYTES`, its tree, built on a copy in that order: then the tree's structure is the
    same, so are the distances, and an index may name another of several tied points).

    Examples
    --------
    P's second point lies 3 m beyond Q's end; both of Q's points are nearest to P's first:

    >>> (dp, ip), (dq, iq) = nearest_both([(0.0, 0.0), (4.0, 0.0)], [(0.0, 0.5), (1.0, 0.0)])
    >>> dp.tolist(), ip.tolist(), dq.tolist(), iq.tolist()
    ([0.5, 3.0], [0, 1], [0.5, 1.0], [0, 0])
    """
    P = np.ascontiguousarray(P, dtype=np.float64)
    Q = np.ascontiguousarray(Q, dtype=np.float64)
    sp, sq = _Span(P), _Span(Q)
    e = _exponent(sp, sq)
    op, oq = _order_of(P), _order_of(Q)
    if (min(len(P), len(Q)) >= _PARALLEL_MIN and max(len(P), len(Q)) <= _PARALLEL_MAX
            and workers != 1 and (os.cpu_count() or 1) > 1 and not _address_limited()):
        with ThreadPoolExecutor(2) as pool:  # both builders release the GIL
            tree_q, tree_p = pool.map(lambda a: Tree(a[0], workers, e, a[1], a[2], along=True),
                                      ((Q, sq, oq), (P, sp, op)))
        return (query(tree_q, P, workers, span=sp, order=op),
                query(tree_p, Q, workers, span=sq, order=oq))
    # one tree at a time, each freed after its queries (large maps, or a memory limit)
    near_p = query(Tree(Q, workers, e, sq, oq, along=True), P, workers, span=sp, order=op)
    if op is not None and P.nbytes > COPY_BYTES:  # its tree will not be sorted: free the order
        op = op._replace(perm=None)
    return near_p, query(Tree(P, workers, e, sp, op, along=True), Q, workers, span=sq, order=oq)


__all__ = ["LEAF", "ORDER_MIN", "BLOCK", "Tree", "tree", "order", "query", "nearest",
           "nearest_both"]
