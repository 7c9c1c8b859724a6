"""The ultrasonic arc map (UAM): votes of the arcs on the pixel grid.

Section 3 of Barshan (2008): the arc map rasterises every reading's arc into the pixel grid
(1 cm pixels in the paper) and adds one vote to each pixel an arc passes through, at most once
per arc [lit: Choset et al. 2003; Barshan 2007]. Directional processing (method 3) looks for
surfaces where many arcs agree.

Pixels follow the one pixel rule of the package (`grid.pixel_index`): pixel (i, j) is the
square [i h, (i + 1) h) x [j h, (j + 1) h) of side h = `pixel_size`.

The examples use five transducers 10 cm apart, 1 m below a wall and looking up at it (beam
+-15 deg), on 5 cm pixels: their arcs all run through the row of pixels just below the wall,
y in [0.95, 1.0), and overlap most in the middle.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..facts import PIXEL_SIZE
from ..grid import pixel_index
from ..progress import track
from ..readings import Readings
from ..validation import positive
from .. import zorder
from .arcs import arc_samples, as_readings
from .intersections import arc_bounding_boxes

#: Most arc samples `arc_map` builds by default: a time limit (about a minute here; the
#: memory is bounded by the blocks below whatever the number): 1e6 readings of a corridor
#: need 5.5e7. Far more means a unit error (ranges in mm) or absurd ranges; `max_samples`
#: raises it.
MAX_ARC_SAMPLES = 2e8
#: Most arc samples built at once (about 500 MB of working memory, 1.5e5 corridor readings):
#: beyond, the arcs are taken in blocks of `BLOCK_SAMPLES` (about 150 MB) along the Z-order
#: of their mid-points, so that a block covers a compact area, and sampled twice (the votes,
#: then each arc's support: 1.4 x the time at 1e5 readings, measured).
WHOLE_SAMPLES, BLOCK_SAMPLES = 1 << 23, 1 << 21


@dataclass(frozen=True, eq=False)
class ArcMap:
    """An ultrasonic arc map: votes on the pixels that at least one arc passes through.

    Stored sparsely (only voted pixels), so memory follows the arcs, not the area of a
    long run. Pixel (ix, iy) covers [ix h, (ix + 1) h) x [iy h, (iy + 1) h), h = pixel_size.

    Attributes
    ----------
    pixels : (M, 2) int array
        Voted pixel indices, sorted (by ix, then iy), distinct.
    votes : (M,) int array
        Number of arcs through each pixel (>= 1).
    pixel_size : float
        Side of a pixel, m.
    theta0 : float
        Half-angle of the arcs, rad.
    n_arcs : int
        Number of arcs that voted.

    Examples
    --------
    >>> x = np.arange(5) * 0.1  # five transducers 10 cm apart, 1 m below a wall, looking up
    >>> r = Readings(np.column_stack([x, 0 * x]), np.full(5, np.pi / 2), np.ones(5),
    ...              theta0=np.radians(15))
    >>> m = arc_map(r, pixel_size=0.05)
    >>> m.n_arcs, m.shape, m.origin.tolist()
    (5, (20, 1), [-6, 19])
    >>> m.dense()[:, 0].tolist()  # votes along the row, x from -0.30 to 0.70 m
    [1, 1, 2, 2, 3, 3, 4, 4, 5, 5, 5, 5, 4, 4, 3, 3, 2, 2, 1, 1]
    >>> m.votes_at([(0.2, 0.99), (0.2, 0.5), (-0.28, 0.97)]).tolist()
    [5, 0, 1]
    >>> m.votes_at_pixels([[4, 19], [4, 10], [-6, 19]]).tolist()  # the same, by pixel index
    [5, 0, 1]
    >>> m.pixel_of([(0.2, 0.99)]).tolist(), m.centres([[4, 19]]).round(4).tolist()
    ([[4, 19]], [[0.225, 0.975]])
    >>> [round(float(v), 4) for v in m.extent()]  # for imshow(m.dense().T, extent=..., origin="lower")
    [-0.3, 0.7, 0.95, 1.0]
    """

    pixels: np.ndarray
    votes: np.ndarray
    pixel_size: float
    theta0: float
    n_arcs: int

    def __post_init__(self):
        px = self.pixels
        # column by column: numpy reduces an (M, 2) array along axis 0 many times slower
        lo = np.array([px[:, 0].min(), px[:, 1].min()]) if len(px) else np.zeros(2, np.int64)
        hi = np.array([px[:, 0].max(), px[:, 1].max()]) if len(px) else np.zeros(2, np.int64)
        object.__setattr__(self, "_lo", lo)
        object.__setattr__(self, "_hi", hi)
        object.__setattr__(self, "_ny", int(hi[1] - lo[1] + 1))
        object.__setattr__(self, "_keys", self._key(px))
        object.__setattr__(self, "_dense", None)  # votes by key over the whole box, if compact

    @property
    def origin(self) -> np.ndarray:
        """Index (ix, iy) of the lower-left pixel of the map's bounding box."""
        return self._lo.copy()

    @property
    def shape(self) -> tuple[int, int]:
        """(nx, ny): size of the map's bounding box in pixels."""
        if not len(self.pixels):
            return (0, 0)
        return (int(self._hi[0] - self._lo[0] + 1), self._ny)

    def _key(self, idx):
        idx = np.asarray(idx, dtype=np.int64).reshape(-1, 2)
        return (idx[:, 0] - self._lo[0]) * self._ny + (idx[:, 1] - self._lo[1])

    def _votes_of(self, ix, iy) -> np.ndarray:
        """Votes of pixels given as two index columns (0 where no arc passes)."""
        if not len(self.pixels):
            return np.zeros(len(ix), dtype=np.int64)
        inside = (ix >= self._lo[0]) & (ix <= self._hi[0]) & (iy >= self._lo[1]) & (iy <= self._hi[1])
        key = (ix - self._lo[0]) * self._ny + (iy - self._lo[1])
        if self._dense is not None:  # a look-up instead of a binary search
            return np.where(inside, self._dense[np.where(inside, key, 0)], 0).astype(np.int64)
        key = np.where(inside, key, key[inside][0] if inside.any() else 0)
        k0, k1 = int(key.min()), int(key.max())
        a, b = np.searchsorted(self._keys, [k0, k1 + 1])
        if k1 - k0 < 4 * len(key) + (1 << 20):
            # points in a compact area (a block of a run): a table of the votes there
            table = np.zeros(k1 - k0 + 1, dtype=np.int64)
            table[self._keys[a:b] - k0] = self.votes[a:b]
            return np.where(inside, table[key - k0], 0)
        pos = np.searchsorted(self._keys[a:b], key) + a
        np.minimum(pos, len(self._keys) - 1, out=pos)
        return np.where(inside & (self._keys[pos] == key), self.votes[pos], 0)

    def pixel_of(self, points) -> np.ndarray:
        """Pixel indices (N, 2) of points (N, 2) in metres."""
        return pixel_index(np.asarray(points, dtype=float).reshape(-1, 2), self.pixel_size)

    def centres(self, pixels=None) -> np.ndarray:
        """Centres (m) of `pixels` (default: the voted pixels)."""
        idx = self.pixels if pixels is None else np.asarray(pixels, dtype=np.int64).reshape(-1, 2)
        return (idx + 0.5) * self.pixel_size

    def votes_at_pixels(self, pixels) -> np.ndarray:
        """Votes of the given pixel indices (0 where no arc passes)."""
        idx = np.asarray(pixels, dtype=np.int64).reshape(-1, 2)
        return self._votes_of(idx[:, 0], idx[:, 1])

    def votes_at(self, points) -> np.ndarray:
        """Votes of the pixels that points (N, 2) in metres fall in."""
        pts = np.asarray(points, dtype=float).reshape(-1, 2)
        h = self.pixel_size
        return self._votes_of(pixel_index(pts[:, 0], h), pixel_index(pts[:, 1], h))

    def dense(self) -> np.ndarray:
        """The votes as a dense (nx, ny) int array over the bounding box, [ix - ox, iy - oy]."""
        out = np.zeros(self.shape, dtype=np.int64)
        out[self.pixels[:, 0] - self._lo[0], self.pixels[:, 1] - self._lo[1]] = self.votes
        return out

    def extent(self) -> tuple[float, float, float, float]:
        """(xmin, xmax, ymin, ymax) in metres of the bounding box, for `imshow(dense().T)`."""
        nx, ny = self.shape
        h = self.pixel_size
        return (self._lo[0] * h, (self._lo[0] + nx) * h, self._lo[1] * h, (self._lo[1] + ny) * h)


def arc_map(readings: Readings, theta0: float | None = None, pixel_size: float = PIXEL_SIZE,
            with_support: bool = False, max_samples: float = MAX_ARC_SAMPLES):
    """The ultrasonic arc map (UAM) of the readings' echoes [lit; Section 3 of the paper].

    Each arc is sampled at most one pixel apart along its length (both ends included),
    so consecutive samples fall in the same or 8-adjacent pixels: the rasterised arc has no
    gaps. Each (arc, pixel) pair is counted once, however many samples fall in the pixel
    (an arc nearly tangent to a pixel edge can leave a pixel and come back: see the
    comment in the code for why comparing each pixel with the 3 before it is exact).

    Parameters
    ----------
    readings : Readings
        Readings with no echo are skipped (`Readings.echoes`).
    theta0 : float
        Half-angle of the arcs, rad; default the readings' own (`arcs.beam_of`).
    pixel_size : float
        Pixel side, m; default 0.01 (the paper's 1 cm).
    with_support : bool
        Also return each echo's support: the largest vote count along its own arc (what
        `directional.arc_support` measures), from the same samples, at almost no cost.
    max_samples : float
        Refuse (ValueError) arcs that need more samples than this (default `MAX_ARC_SAMPLES`,
        about a minute of work). Memory does not grow with it: beyond `WHOLE_SAMPLES`, the
        arcs are sampled in blocks, and the map holds only the voted pixels.

    Returns
    -------
    ArcMap, or (ArcMap, (n,) int array of supports) with `with_support`

    See Also
    --------
    directional : method 3, which reads it.
    arcs.arc_samples : the samples along each arc.

    Examples
    --------
    An arc counts once in each pixel it passes through, however many samples fall there:

    >>> x = np.arange(5) * 0.1  # five transducers 10 cm apart, 1 m below a wall, looking up
    >>> r = Readings(np.column_stack([x, 0 * x]), np.full(5, np.pi / 2), np.ones(5),
    ...              theta0=np.radians(15))
    >>> m = arc_map(r, pixel_size=0.05)
    >>> int(m.votes.max()), int(m.votes.sum()), len(m.pixels)
    (5, 60, 20)
    >>> arc_map(r[:1], pixel_size=0.05).votes.tolist()  # one arc: 12 pixels, one vote each
    [1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1]
    """
    h = positive(pixel_size, "pixel_size")
    r, theta0 = as_readings(readings, "arc_map", theta0)
    per_arc = np.ceil(2 * theta0 * r.range / h) + 1
    n_samples, limit = float(per_arc.sum()), positive(max_samples, "max_samples")
    if n_samples > limit:
        raise ValueError(
            f"arc_map: the arcs would need {n_samples:.3g} samples (ranges up to "
            f"{r.range.max():.3g} m at pixel_size {h} m), more than max_samples = {limit:.3g} "
            "(about a minute of work). Check the range unit, use larger pixels, or raise "
            "max_samples (on the command line --param max_samples=N)")
    if n_samples <= WHOLE_SAMPLES:
        uam, support = _one_block(r, theta0, h, with_support)
    else:
        uam, support = _in_blocks(r, theta0, h, with_support, per_arc)
    return (uam, support) if with_support else uam


def _arc_pixels(r: Readings, theta0: float, h: float):
    """(arc, ix, iy) of the samples of the arcs of `r`, at most a pixel apart: consecutive
    samples then differ by at most one pixel index in x and in y, i.e. fall in the same or
    8-adjacent pixels (no gaps)."""
    arc_id, _, pts = arc_samples(r.sensor_xy, r.range, r.los, theta0, spacing=h)
    # x and y apart: contiguous 1-D passes are much faster than axis reductions on (m, 2)
    return arc_id, pixel_index(pts[:, 0], h), pixel_index(pts[:, 1], h)


def _once_per_arc(pkey, arc_id):
    """The pixel keys with each (arc, pixel) once.

    An arc can leave a pixel and come back (nearly tangent to a pixel edge), but only
    briefly: the excursion is a sub-arc whose chord joins two points of the pixel's boundary
    (<= sqrt(2) h), so it is at most 2 r asin(h / (sqrt(2) r)) <= 1.58 h long (arcs with
    r < h hold at most two samples) and holds at most two samples. After merging runs of
    equal pixels, a revisit therefore repeats the pixel 2 or 3 places earlier on the same
    arc: comparing with lags 1, 2, 3 is exact, no sort."""
    keep = np.ones(len(pkey), dtype=bool)
    for lag in (1, 2, 3):
        keep[lag:] &= (pkey[lag:] != pkey[:-lag]) | (arc_id[lag:] != arc_id[:-lag])
        if lag == 1:  # later lags compare against the run-merged sequence
            pkey, arc_id = pkey[keep], arc_id[keep]
            keep = np.ones(len(pkey), dtype=bool)
    return pkey[keep], arc_id[keep]


def _counted(pkey, nbins: int, with_votes: bool = False):
    """The distinct keys (sorted), how many times each occurs, with `with_votes` that count
    at every key, and the dense histogram (None if not made): a dense histogram when the keys
    span a compact range (O(n + bins), already in order), else a sort."""
    if nbins <= 4 * len(pkey) + 1_000_000:
        hist = np.bincount(pkey, minlength=nbins)
        keys = np.flatnonzero(hist)
        return keys, hist[keys], (hist[pkey] if with_votes else None), hist
    keys, inverse, votes = np.unique(pkey, return_inverse=True, return_counts=True)
    return keys, votes, (votes[inverse] if with_votes else None), None


def _one_block(r: Readings, theta0: float, h: float, with_support: bool):
    """The arc map from every sample at once, and the supports from the same samples."""
    arc_id, ix, iy = _arc_pixels(r, theta0, h)
    lo = np.array([ix.min(), iy.min()])
    ny = int(iy.max() - lo[1] + 1)
    pkey, arc_id = _once_per_arc((ix - lo[0]) * ny + (iy - lo[1]), arc_id)
    del ix, iy
    upk, votes, sample_votes, hist = _counted(pkey, int(pkey.max() // ny + 1) * ny, with_support)
    uam = ArcMap(_pixels(upk, ny, lo), votes, h, theta0, len(r))
    if hist is not None:  # the same frame as the map's own keys (its box is the samples')
        object.__setattr__(uam, "_dense", hist.astype(np.int32))
    if not with_support:
        return uam, None
    # every arc has a sample, and an arc's samples are contiguous
    start = np.flatnonzero(np.r_[True, arc_id[1:] != arc_id[:-1]])
    return uam, np.maximum.reduceat(sample_votes, start).astype(np.int64)


def _pixels(keys, ny: int, lo) -> np.ndarray:
    """Pixel indices (ix, iy) of keys (ix - lo_x) ny + (iy - lo_y) >= 0."""
    px = np.empty((len(keys), 2), dtype=np.int64)
    if len(keys) and keys[-1] < 2 ** 53:  # floor(k / ny) in floats is exact below 2^53
        px[:, 0] = keys / ny
        px[:, 1] = keys - px[:, 0] * ny
    else:
        px[:, 0], px[:, 1] = np.divmod(keys, ny)
    px += lo
    return px


def _in_blocks(r: Readings, theta0: float, h: float, with_support: bool, per_arc):
    """The same map, the arcs sampled `BLOCK_SAMPLES` at a time along the Z-order of their
    mid-points: each block's distinct pixels and counts, merged by one sort at the end (the
    memory: the blocks' distinct pixels, about the map's own size); the supports in a second
    pass over the same blocks, reading the finished map."""
    box = arc_bounding_boxes(r.sensor_xy, r.range, r.los, theta0)
    # the pixel frame of every sample (exact boxes, one pixel of margin for round-off)
    corner = pixel_index(np.array([[box[:, 0].min(), box[:, 1].min()], [0.0, box[:, 3].max()]]), h)
    lo = corner[0] - 1
    ny = int(corner[1, 1] - lo[1] + 2)
    blocks = _blocks(r, per_arc)
    keys, counts = [], []
    for arcs in track(blocks, desc="arc map", unit="block"):
        arc_id, ix, iy = _arc_pixels(r[arcs], theta0, h)
        pkey, _ = _once_per_arc((ix - lo[0]) * ny + (iy - lo[1]), arc_id)
        del arc_id, ix, iy
        first = int(pkey.min())
        k, c, _, _ = _counted(pkey - first, int(pkey.max()) - first + 1)
        keys.append(k + first)
        counts.append(c.astype(np.int32))
    upk, votes = _merged(np.concatenate(keys), np.concatenate(counts))
    del keys, counts
    uam = ArcMap(_pixels(upk, ny, lo), votes, h, theta0, len(r))
    if not with_support:
        return uam, None
    support = np.zeros(len(r), dtype=np.int64)
    for arcs in track(blocks, desc="arc map: supports", unit="block"):
        arc_id, ix, iy = _arc_pixels(r[arcs], theta0, h)
        start = np.flatnonzero(np.r_[True, arc_id[1:] != arc_id[:-1]])
        support[arcs] = np.maximum.reduceat(uam._votes_of(ix, iy), start)
    return uam, support


def _blocks(r: Readings, per_arc) -> list:
    """Index arrays of the arcs, consecutive along the Z-order of the arcs' mid-points, each
    of at most `BLOCK_SAMPLES` samples (or one arc)."""
    perm = zorder.order(r.los_points, repeats=False).perm
    perm = np.arange(len(r)) if perm is None else perm.astype(np.int64)
    cum = np.cumsum(per_arc[perm])
    cuts = np.searchsorted(cum, np.arange(BLOCK_SAMPLES, cum[-1], BLOCK_SAMPLES), side="right")
    return [b for b in np.split(perm, np.unique(cuts)) if len(b)]


def _merged(keys, counts):
    """The distinct keys, sorted, and the sum of the counts of each."""
    order = np.argsort(keys, kind="stable")
    keys, counts = keys[order], counts[order]
    del order
    start = np.flatnonzero(np.r_[True, keys[1:] != keys[:-1]])
    return keys[start], np.add.reduceat(counts.astype(np.int64), start)


__all__ = ["MAX_ARC_SAMPLES", "WHOLE_SAMPLES", "BLOCK_SAMPLES", "ArcMap", "arc_map"]
