"""The crossings of every arc with the others, streamed in blocks, and their medians along it.

What ATM (method 2 of Barshan 2008, Section 3; `atm`) needs from the arc-arc intersections is,
per arc, how many there are and the median of their angles along the arc. The candidate pairs
(`pairs.pair_grid`) are enumerated in blocks and each block's crossings computed at once
(`intersections.crossing_angles`), so no step holds all the pairs. What is kept, and so the memory, is:

- exact medians (`exact_angles`): every crossing's angle and arc (12 bytes; about 30 at the
  peak of the final sort), refused up front beyond `MAX_EXACT` crossings;
- binned medians (`binned_angles`): one count per pixel of arc length of every arc (the arc
  map's number of samples), whatever the number of crossings.

Both refuse up front a run of more than `MAX_PAIRS` raw candidate pairs (its time). Arcs with
the same centre are never paired: they are concentric and never meet, and a robot standing
still repeats its transducers' positions, so this removes most of its pairs at no cost in
exactness.

The examples use five transducers 10 cm apart, 1 m below a wall and looking up at it, with a
beam of +-15 deg: each arc crosses the four others, at the mid-points between transducers.
"""
from __future__ import annotations

import numpy as np

from ..progress import track
from ..readings import Readings
from .intersections import arc_bounding_boxes, check_pairs, crossing_angles
from .pairs import pair_grid

#: Most raw candidate pairs a run may test (`pairs.PairGrid.n_raw`): under a minute of work
#: (measured, benchmarks/README.md: about 80 ns per raw pair on a busy 2-core machine, e.g. a
#: robot standing still with odometry jitter, 40,000 readings: 2.25e8 raw pairs in 18 s). Far
#: more arises only when very many arcs overlap in one place (a robot standing still, or
#: passing the same place many times).
MAX_PAIRS = 5e8
#: Most crossings (each counted for both its arcs) held for the exact medians: ~30 bytes each
#: at the peak (angle, arc, sort key and order), i.e. ~1.5 GB.
MAX_EXACT = 5e7
#: Most bins of the binned medians (one per pixel of arc length; 8 bytes each, twice).
MAX_BINS = 5e7
#: Raw pairs per block: small enough to stay in cache, large enough to amortise numpy's calls.
BLOCK = 1 << 16
#: Raw pairs drawn (seeded) to estimate the number of crossings before a large exact run.
SAMPLE = 200_000
#: Widest angle from the line of sight that a valid crossing can have (the extent test of
#: `intersections.intersect_arcs`, rtol = 1e-9), rad, as a multiple of theta0 plus this slack.
_SLACK = (1e-9, 1e-12)


class Crossings:
    """The arcs of `readings` (used as given), their candidate pairs and crossings.

    Building it registers the arcs' boxes and refuses (ValueError) a run of more than
    `max_pairs` raw candidate pairs; the crossings are computed only when asked for.

    Examples
    --------
    >>> x = np.arange(5) * 0.1  # five transducers 10 cm apart, 1 m below a wall, looking up
    >>> r = Readings(np.column_stack([x, 0 * x]), np.full(5, np.pi / 2), np.ones(5))
    >>> x = Crossings(r, np.radians(15))
    >>> len(x), x.grid.n_raw, x.estimate()  # at most 4 crossings per raw pair
    (5, 14, 56.0)
    >>> arc, alpha = x.of(np.array([[0, 1]]))  # arcs 0 and 1 cross above x = 0.05 m
    >>> arc.tolist(), alpha.round(4).tolist()
    ([0, 1], [-0.05, 0.05])
    >>> sum(len(arc) for arc, _ in x.blocks())  # 10 crossings, each for both its arcs
    20
    >>> still = Readings(np.zeros((4, 2)), [0.0, 0.1, 0.2, 0.3], np.ones(4))
    >>> Crossings(still, np.radians(15)).grid.n_raw  # one centre: concentric, never paired
    0
    >>> print(x.too_many(6e7, 5e7))  # the error `exact_angles` raises beyond its limit
    atm: 5 readings: about 6e+07 arc intersections to hold for the exact medians (~1.8 GB), ...
    """

    def __init__(self, readings: Readings, theta0: float, gamma_min: float = 0.0,
                 who: str = "atm", max_pairs: float | None = None):
        self.readings, self.theta0, self.gamma_min = readings, float(theta0), float(gamma_min)
        self.what = f"{who}: {len(readings)} readings"
        s, r, phi = readings.sensor_xy, readings.range, readings.los
        self.u = np.column_stack([np.cos(phi), np.sin(phi)])
        box = arc_bounding_boxes(s, r, phi, self.theta0)
        centre = np.unique(s, axis=0, return_inverse=True)[1].ravel() if len(s) else None
        self.grid = pair_grid(box, group=centre)
        check_pairs(self.grid, self.what, MAX_PAIRS if max_pairs is None else float(max_pairs))

    def __len__(self) -> int:
        return len(self.readings)

    def of(self, pairs):
        """(arc, alpha) of every valid crossing of the given (m, 2) pairs, for both arcs."""
        r = self.readings
        return crossing_angles(r.sensor_xy, r.range, r.los, self.u, pairs[:, 0], pairs[:, 1],
                               self.theta0, self.gamma_min)

    def blocks(self):
        """(arc, alpha) of the crossings, block by block: each crossing once per arc."""
        for pairs in track(self.grid.blocks(BLOCK), -(-self.grid.n_raw // BLOCK), "ATM crossings",
                           "block"):
            yield self.of(pairs)

    def estimate(self) -> float:
        """The number of crossings (for both arcs): an upper bound (4 per raw pair) for at
        most `SAMPLE` raw pairs, else an estimate from `SAMPLE` raw pairs drawn at random (relative
        error about 1 / sqrt(crossings in the sample))."""
        bound = 4.0 * self.grid.n_raw
        if self.grid.n_raw <= SAMPLE:
            return bound
        pairs, drawn = self.grid.sample(SAMPLE)
        return len(self.of(pairs)[0]) / drawn * self.grid.n_raw

    def too_many(self, count: float, limit: float) -> ValueError:
        return ValueError(
            f"{self.what}: about {count:.3g} arc intersections to hold for the exact medians "
            f"(~{count * 30 / 1e9:.2g} GB), more than the limit {limit:.3g}: use the binned "
            "medians, within half a pixel of the exact ones (median='binned'; on the command "
            "line --param median=binned), raise max_exact if the memory is there (--param "
            "max_exact=N), or thin the readings")


def exact_angles(x: Crossings, max_exact: float | None = None):
    """All crossings as (arc, alpha), sorted by arc then angle (`atm.intersection_angles`).

    Refused (ValueError) before any crossing is kept when `Crossings.estimate` exceeds
    `max_exact` (default `MAX_EXACT`), and while streaming if the count passes 1.5 times it
    (a far-off estimate): never a MemoryError.

    Examples
    --------
    >>> x = np.arange(5) * 0.1  # five transducers 10 cm apart, 1 m below a wall, looking up
    >>> r = Readings(np.column_stack([x, 0 * x]), np.full(5, np.pi / 2), np.ones(5))
    >>> arc, alpha = exact_angles(Crossings(r, np.radians(15)))
    >>> arc.tolist()
    [0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2, 2, 3, 3, 3, 3, 4, 4, 4, 4]
    >>> np.degrees(alpha[:4]).round(2).tolist()  # arc 0: its four crossings, sorted
    [-11.54, -8.63, -5.74, -2.87]
    >>> exact_angles(Crossings(r, np.radians(15)), max_exact=10)
    Traceback (most recent call last):
        ...
    ValueError: atm: 5 readings: about 56 arc intersections to hold for the exact medians ...
    """
    limit = MAX_EXACT if max_exact is None else float(max_exact)
    estimate = x.estimate() if limit < 4.0 * x.grid.n_raw else 0.0
    if estimate > limit:
        raise x.too_many(estimate, limit)
    arcs, alphas, held = [], [], 0
    small = np.int32 if len(x) < 2 ** 31 else np.int64
    for arc, alpha in x.blocks():
        held += len(arc)
        if held > 1.5 * limit:
            raise x.too_many(held, limit)
        arcs.append(arc.astype(small))
        alphas.append(alpha)
    # one array at a time, each list freed once joined: the peak stays near 30 bytes a crossing
    arc = np.concatenate(arcs) if arcs else np.zeros(0, small)
    del arcs
    alpha = np.concatenate(alphas) if alphas else np.zeros(0)
    del alphas
    order = sort_by_arc(len(x), arc, alpha)
    alpha = alpha[order]
    arc = arc[order]
    del order
    return arc.astype(np.int64), alpha


def sort_by_arc(n: int, arc, alpha) -> np.ndarray:
    """The order that sorts crossings by arc, then by angle: that of `np.lexsort((alpha, arc))`
    up to the order of equal values, about three times faster.

    One 64-bit key per crossing, the arc in the high bits, the angle quantised monotonically
    (floor of an increasing affine map) in the middle and the crossing's own index in the low
    bits, sorted in place (no index array beside it); keys that share arc and quantum are then
    sorted by the exact angle. Built in chunks, so the memory is the key, 8 bytes a crossing.

    Examples
    --------
    >>> arc, alpha = np.array([2, 0, 1, 0]), np.array([0.1, 0.3, 0.0, -0.2])
    >>> order = sort_by_arc(3, arc, alpha)
    >>> order.tolist(), arc[order].tolist(), alpha[order].tolist()
    ([3, 1, 2, 0], [0, 0, 1, 2], [-0.2, 0.3, 0.0, 0.1])
    """
    arc, alpha = np.asarray(arc), np.asarray(alpha, dtype=float)
    m = len(arc)
    if m == 0:
        return np.zeros(0, dtype=np.int64)
    lo, hi = float(alpha.min()), float(alpha.max())
    arc_bits, idx_bits = max(int(n - 1).bit_length(), 1), max(int(m - 1).bit_length(), 1)
    # at most 52 bits, so that the largest quantum is exact in a float and cannot carry
    bits = min(63 - arc_bits - idx_bits, 52)
    if bits < 8:  # too many arcs and crossings to pack: an index array beside the keys
        return _sort_by_arc_indexed(n, arc, alpha, lo, hi)
    top = float(2 ** bits - 1)
    scale = top / (hi - lo) if hi > lo else 0.0
    key = np.empty(m, dtype=np.int64)
    for s in range(0, m, 1 << 20):
        a, q = arc[s:s + (1 << 20)].astype(np.int64), alpha[s:s + (1 << 20)] - lo
        q *= scale
        np.floor(q, out=q)
        np.clip(q, 0, top, out=q)
        key[s:s + len(a)] = ((a << bits | q.astype(np.int64)) << idx_bits) | np.arange(s, s + len(a))
    key.sort()
    order = key & ((1 << idx_bits) - 1)
    key >>= idx_bits
    return _exact_ties(key, order, alpha)


def _sort_by_arc_indexed(n, arc, alpha, lo, hi) -> np.ndarray:
    bits = min(62 - max(int(n - 1).bit_length(), 1), 52)
    top = float(2 ** bits - 1)
    scale = top / (hi - lo) if hi > lo else 0.0
    q = np.clip(np.floor((alpha - lo) * scale), 0, top).astype(np.int64)
    key = (arc.astype(np.int64) << bits) | q
    order = np.argsort(key)
    return _exact_ties(key[order], order, alpha)


def _exact_ties(k, order, alpha) -> np.ndarray:
    """`order` (by the sorted keys `k`) with every run of equal keys sorted by the exact angle."""
    tied = k[1:] == k[:-1]
    if tied.any():
        inrun = np.zeros(len(k), bool)
        inrun[1:] |= tied
        inrun[:-1] |= tied
        pos = np.flatnonzero(inrun)
        run = np.cumsum(np.r_[True, ~tied][pos])  # a new run wherever the key changes
        sub = order[pos]
        order[pos] = sub[np.lexsort((alpha[sub], run))]
    return order


def binned_angles(x: Crossings, pixel_size: float):
    """Per arc, the number of crossings and the binned median of their angles.

    Each arc's extent is cut into bins one pixel of arc length wide (pixel_size / r rad) and
    the crossings are counted per bin, block by block. The counts are exact, so the counting
    rule of `atm` picks the same arcs; the median (or each of the two middle values) is taken
    as the centre of the bin that holds it, so it is within half a bin of the exact one: the
    map point moves along the arc by at most pixel_size / 2 (plus round-off).

    Returns
    -------
    count : (n,) int array, angle : (n,) array (0 where count = 0)

    Examples
    --------
    The same counts as `exact_angles` gives; each median within half a bin (pixel_size / r
    rad, here 1 cm / 1 m) of the exact one, -7.18, -4.30, 0, 4.30, 7.18 deg:

    >>> x = np.arange(5) * 0.1  # five transducers 10 cm apart, 1 m below a wall, looking up
    >>> r = Readings(np.column_stack([x, 0 * x]), np.full(5, np.pi / 2), np.ones(5))
    >>> count, angle = binned_angles(Crossings(r, np.radians(15)), pixel_size=0.01)
    >>> count.tolist(), np.degrees(angle).round(2).tolist()
    ([4, 4, 4, 4, 4], [-6.98, -4.11, 0.18, 4.48, 7.35])
    """
    n, r = len(x), x.readings.range
    extent = x.theta0 * (1 + _SLACK[0]) + _SLACK[1]
    width = pixel_size / np.maximum(r, 1e-300)
    nbin = np.maximum(np.ceil(np.minimum(2 * extent / width, MAX_BINS + 1)), 1).astype(np.int64)
    total = int(nbin.sum())
    if total > MAX_BINS:
        raise ValueError(
            f"{x.what}: the binned medians need {total:.3g} bins (one per pixel of arc length, "
            f"ranges up to {r.max():.3g} m at pixel_size {pixel_size} m), more than "
            f"{MAX_BINS:.0e}: check the range unit, or use larger pixels")
    first = np.cumsum(nbin) - nbin
    hist = np.zeros(total, dtype=np.int64)
    pending, held = [], 0
    for arc, alpha in x.blocks():
        b = np.floor((alpha + extent) / width[arc]).astype(np.int64)
        pending.append(first[arc] + np.clip(b, 0, nbin[arc] - 1))
        held += len(arc)
        if held >= max(total, 1 << 22):  # one bincount per ~total crossings: linear overall
            hist += np.bincount(np.concatenate(pending), minlength=total)
            pending, held = [], 0
    if pending:
        hist += np.bincount(np.concatenate(pending), minlength=total)
    count = np.add.reduceat(hist, first) if n else np.zeros(0, np.int64)
    cum = np.cumsum(hist)
    before = cum[first] - hist[first]
    angle = np.zeros(n)
    has = count > 0
    mid = []
    for rank in ((count[has] - 1) // 2, count[has] // 2):
        b = np.searchsorted(cum, before[has] + rank, side="right")  # the bin holding that rank
        mid.append(-extent + (b - first[has] + 0.5) * width[has])
    angle[has] = 0.5 * (mid[0] + mid[1])
    return count, angle


__all__ = ["MAX_PAIRS", "MAX_EXACT", "MAX_BINS", "BLOCK", "SAMPLE", "Crossings", "exact_angles",
           "sort_by_arc", "binned_angles"]
