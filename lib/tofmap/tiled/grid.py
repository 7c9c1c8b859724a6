"""The tile grid: cells, tiles of cells, and the halo band around each tile.

Every point gets an integer cell key, floor(x / cell) (`tofmap.grid.pixel_index`, the
project's one cell rule), and its tile is the cell key floor-divided by `tile` (cells per tile
side); so tiles, the halo band (`halo` cells outside each face) and voxels or pixels of the
cell size all nest exactly, in integer arithmetic, whatever the rounding of the coordinates.
A point is in the halo of tile t when its cell lies within `halo` cells outside t's faces.

`margin` is the exactness test: a nearest neighbour found at distance d among a tile's core
and halo points is the nearest of the whole map when d is below the point's distance to the
faces of the tile box grown by the halo (no point outside that box can be nearer), less a
safety that covers the rounding of the box and of the cell rule.
"""
from __future__ import annotations

import dataclasses
import itertools

import numpy as np

from ..grid import pixel_index

#: Cells per tile side of a grid chosen for raw coordinates, and the default halo in cells.
CELLS, HALO_CELLS = 64, 4


@dataclasses.dataclass(frozen=True)
class TileGrid:
    """Cells of side `cell`, tiles of `tile` x `tile` (x `tile`) cells, a halo of `halo`
    cells (1 <= halo <= tile), in `dims` dimensions.

    Examples
    --------
    >>> g = TileGrid(cell=0.5, tile=4, halo=1, dims=2)
    >>> g.side, g.width, g.tile_keys(g.cell_keys(np.array([[0.1, 0.1], [2.1, -0.1]]))).tolist()
    (2.0, 0.5, [[0, 0], [1, -1]])

    Tiles of 2 x 2 m with a halo of 0.5 m: (1.9, 1.0) is in tile (0, 0) and in the halo of
    tile (1, 0) to its right; (2.1, 0.1) is in tile (1, 0) and in the halos of the tiles to its
    left and below, across its tile's lower-left corner:

    >>> X = np.array([(0.1, 0.1), (1.9, 1.0), (2.1, 0.1)])
    >>> core, halo = g.split(X)
    >>> {k: v.tolist() for k, v in core.items()}, halo[(1, 0)].tolist(), halo[(0, 0)].tolist()
    ({(0, 0): [0, 1], (1, 0): [2]}, [1], [2])
    >>> [corner.tolist() for corner in g.box((1, 0))]
    [[2.0, 0.0], [4.0, 2.0]]

    (2.1, 0.1) is 0.6 from the nearest face of tile (1, 0)'s box grown by the halo,
    [1.5, 4.5) x [-0.5, 2.5): a neighbour found nearer than that is the nearest of all:

    >>> g.margin(X[2:], (1, 0)).round(6).tolist()
    [0.6]
    """

    cell: float
    tile: int
    halo: int
    dims: int

    def __post_init__(self):
        if not (np.isfinite(self.cell) and self.cell > 0):
            raise ValueError(f"tile grid: the cell must be a finite number > 0, got {self.cell!r}")
        if not 1 <= self.halo <= self.tile:
            raise ValueError(f"tile grid: the halo ({self.halo} cells) must lie in [1, the tile's "
                             f"{self.tile} cells]")

    @property
    def side(self) -> float:
        """A tile's side, in the map's units."""
        return self.cell * self.tile

    @property
    def width(self) -> float:
        """The halo's width, in the map's units."""
        return self.cell * self.halo

    def cell_keys(self, points) -> np.ndarray:
        return pixel_index(points, self.cell)

    def tile_keys(self, cells) -> np.ndarray:
        return np.floor_divide(cells, self.tile)

    def split(self, points):
        """{tile key: rows of its core points} and {tile key: rows of its halo points}, each
        list of rows in the points' order (so a tile's points keep the map's order)."""
        if not len(points):
            return {}, {}
        cells = self.cell_keys(points)
        tiles = self.tile_keys(cells)
        core = _groups(tiles, np.ones(len(points), dtype=bool), np.zeros(self.dims, dtype=np.int64))
        r = cells - tiles * self.tile
        low, high = r < self.halo, r >= self.tile - self.halo
        halo = {}
        for offset in itertools.product((-1, 0, 1), repeat=self.dims):
            if not any(offset):
                continue
            mask = np.ones(len(points), dtype=bool)
            for i, o in enumerate(offset):
                if o:
                    mask &= low[:, i] if o < 0 else high[:, i]
            if mask.any():
                for key, rows in _groups(tiles, mask, np.array(offset)).items():
                    halo.setdefault(key, []).append(rows)
        return core, {k: np.sort(np.concatenate(v)) for k, v in halo.items()}

    def box(self, key) -> tuple[np.ndarray, np.ndarray]:
        """The tile's box [lo, hi) in the map's units."""
        k = np.asarray(key, dtype=np.float64)
        return k * self.side, (k + 1) * self.side

    def margin(self, points, key) -> np.ndarray:
        """Each point's distance to the faces of tile `key`'s box grown by the halo, less the
        safety: a neighbour found nearer than this among the core and halo is the nearest."""
        lo, hi = self.box(key)
        lo, hi = lo - self.width, hi + self.width
        m = np.minimum(points - lo, hi - points).min(axis=1)
        big = float(max(np.abs(lo).max(), np.abs(hi).max()))
        return m - (1e-9 * self.cell + 1e-12 * big)


def _groups(tiles, mask, offset) -> dict:
    """{tile key (tuple) + offset: rows of `mask` in that tile}, rows in ascending order."""
    rows = np.flatnonzero(mask)
    t = tiles[rows]
    lo = t.min(axis=0)
    span = t.max(axis=0) - lo + 1
    packed = np.zeros(len(rows), dtype=np.int64)
    for i in range(t.shape[1]):
        packed = packed * span[i] + (t[:, i] - lo[i])
    order = np.argsort(packed, kind="stable")
    packed, rows, t = packed[order], rows[order], t[order]
    starts = np.flatnonzero(np.r_[True, packed[1:] != packed[:-1]])
    ends = np.r_[starts[1:], len(packed)]
    return {tuple(int(v) for v in t[s] + offset): rows[s:e] for s, e in zip(starts, ends)}


def key_name(key) -> str:
    """A tile key as a file name.

    Examples
    --------
    >>> key_name((3, -1, 0))
    '3_-1_0'
    """
    return "_".join(str(int(k)) for k in key)


def choose_grid(lo, hi, sample, n_points: int, target: int, dims: int, cell: float | None = None,
                halo: float | None = None) -> TileGrid:
    """The coarsest tiles whose fullest tile, estimated from a `sample` of the points, holds
    at most `target` points (a hot spot finer than the finest candidate is accepted as it is).

    `cell` fixes the cell (a voxel size; 1 for pixel indices); `halo` the halo's width in the
    map's units (default: a sixteenth of the tile's side, at least one cell).

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> P = rng.uniform(0, 100, (40_000, 2))
    >>> g = choose_grid(P.min(0), P.max(0), P, len(P), target=5_000, dims=2)
    >>> round(g.side, 3), g.tile, g.halo
    (25.0, 64, 4)
    """
    extent = float(np.max(np.asarray(hi) - np.asarray(lo)))
    extent = extent if extent > 0 else 1.0
    scale = n_points / max(len(sample), 1)
    side = extent
    for j in range(16):
        s = extent / 2**j
        if cell is not None and s < cell:
            break
        keys = np.floor(sample / s).astype(np.int64)
        _, counts = np.unique(keys, axis=0, return_counts=True)
        side = s
        if counts.max() * scale <= target:
            break
    if cell is None:
        cell, m = side / CELLS, CELLS
    else:
        m = max(1, int(side // cell))
    h = HALO_CELLS * m // CELLS if halo is None else int(np.ceil(halo / cell))
    return TileGrid(float(cell), int(m), int(min(max(h, 1), m)), dims)


__all__ = ["CELLS", "HALO_CELLS", "TileGrid", "key_name", "choose_grid"]
