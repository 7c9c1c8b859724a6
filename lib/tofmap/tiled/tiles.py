"""A map's points by tile, on disk: written by one task per chunk, read by one task per tile.

`partition(source, i, grid, root, pixel)` cuts chunk i of a map (`tofmap.io.chunks.MapChunks`,
`ArrayChunks`, or a `StoreTiles` read as chunks) into its tiles' core points and the halo
points of the tiles around (`TileGrid.split`) and saves each piece as ``root/core/KEY/i.npy``
and ``root/halo/KEY/i.npy``; `ScratchTiles(root).load("core", key)` concatenates a tile's
pieces in chunk order, so a tile's points keep the map's order (voxel centroids are then the
same as the in-memory ones, bit for bit). `prepare` applies the map's cell step: pixel indices
(``pixel``, as `tofmap.grid.pixelize`: the distinct pixels of each tile) or voxel centroids
(``voxel``, `tofmap.voxel`), both exact per tile because pixels and voxels are the grid's
cells and never straddle a tile or the halo's edge.
"""
from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from ..grid import pixel_index
from .grid import key_name


@dataclasses.dataclass(frozen=True)
class ArrayChunks:
    """An in-memory map cut into chunks of `size` points (as `MapChunks` does a file).

    Examples
    --------
    >>> c = ArrayChunks(np.arange(10.0).reshape(5, 2), 2)
    >>> len(c), c.read(2).tolist(), c.n_points, c.dims
    (3, [[8.0, 9.0]], 5, 2)
    """

    points: np.ndarray
    size: int
    path: str = "points"

    def __len__(self) -> int:
        return -(-len(self.points) // self.size)

    @property
    def n_points(self) -> int:
        return len(self.points)

    @property
    def dims(self) -> int:
        return self.points.shape[1]

    def read(self, i: int) -> np.ndarray:
        return self.points[i * self.size:(i + 1) * self.size]


def prepare(points, step) -> np.ndarray:
    """A chunk's points as the comparison uses them: `step` ("pixel", s) gives each point's
    pixel index (as float), anything else leaves them as they are.

    Examples
    --------
    >>> X = np.array([(0.1, 0.1), (1.9, 1.0)])
    >>> prepare(X, ("pixel", 0.5)).tolist(), prepare(X, ("voxel", 0.5)) is X
    ([[0.0, 0.0], [3.0, 2.0]], True)
    """
    if step and step[0] == "pixel":
        return pixel_index(points, step[1]).astype(np.float64)
    return points


def reduce_tile(points, step) -> np.ndarray:
    """A tile's points after the cell step: its distinct pixels, or its voxel centroids.

    Examples
    --------
    A pixel met twice counts once; two points in one voxel of 0.5 become their centroid:

    >>> reduce_tile(np.array([(0.0, 0.0), (0.0, 0.0), (1.0, 2.0)]), ("pixel", 0.5)).tolist()
    [[0.0, 0.0], [1.0, 2.0]]
    >>> reduce_tile(np.array([(0.1, 0.1), (0.3, 0.3), (1.0, 2.0)]), ("voxel", 0.5)).tolist()
    [[0.2, 0.2], [1.0, 2.0]]
    """
    if not step or not len(points):
        return points
    if step[0] == "pixel":
        return np.unique(points, axis=0)
    from ..voxel import voxel_centroids

    return voxel_centroids(points, step[1])


def scan(source, i: int, step, stride: int):
    """(count, lower corner, upper corner, every `stride`-th point) of chunk i, for the grid.

    Examples
    --------
    >>> src = ArrayChunks(np.array([(0.0, 0.0), (1.0, 1.0), (2.0, 2.0), (3.0, 3.0), (4.0, 4.0)]), 3)
    >>> n, lo, hi, sample = scan(src, 0, None, 2)
    >>> n, lo.tolist(), hi.tolist(), sample.tolist()
    (3, [0.0, 0.0], [2.0, 2.0], [[0.0, 0.0], [2.0, 2.0]])
    """
    P = prepare(source.read(i), step)
    if not len(P):
        return 0, None, None, P
    return len(P), P.min(axis=0), P.max(axis=0), P[::stride].copy()


def partition(source, i: int, grid, root, step) -> dict:
    """Save chunk i's pieces by tile under `root`; return {tile key: (core points, lower
    corner, upper corner)} of its core pieces.

    Examples
    --------
    Five points on the diagonal in chunks of 3, on tiles of 2 m with a 0.5 m halo: (2, 2) sits
    at the corner of tile (1, 1), so it is also in the halo of tile (0, 0):

    >>> import tempfile
    >>> from tofmap.tiled.grid import TileGrid
    >>> g = TileGrid(cell=0.5, tile=4, halo=1, dims=2)
    >>> src = ArrayChunks(np.array([(0.0, 0.0), (1.0, 1.0), (2.0, 2.0), (3.0, 3.0), (4.0, 4.0)]), 3)
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     parts = [partition(src, i, g, tmp, None) for i in range(len(src))]
    ...     tiles = ScratchTiles(Path(tmp), 2)
    ...     tiles.load("core", (0, 0)).tolist(), tiles.load("halo", (0, 0)).tolist()
    ([[0.0, 0.0], [1.0, 1.0]], [[2.0, 2.0]])
    >>> [{k: n for k, (n, lo, hi) in part.items()} for part in parts]  # points by tile, per chunk
    [{(0, 0): 2, (1, 1): 1}, {(1, 1): 1, (2, 2): 1}]
    """
    P = prepare(source.read(i), step)
    core, halo = grid.split(P)
    out = {}
    for kind, groups in (("core", core), ("halo", halo)):
        for key, rows in groups.items():
            folder = Path(root) / kind / key_name(key)
            folder.mkdir(parents=True, exist_ok=True)
            piece = P[rows]
            np.save(folder / f"{i:07d}.npy", piece)
            if kind == "core":
                out[key] = (len(piece), piece.min(axis=0), piece.max(axis=0))
    return out


def merge_boxes(results) -> dict:
    """{tile key: (points, lower corner, upper corner)} of a map from `partition`'s results.

    Examples
    --------
    Tile (1, 1) had a point in each of two chunks: 2 points, and the box of both:

    >>> parts = [{(0, 0): (2, np.zeros(2), np.ones(2)), (1, 1): (1, np.full(2, 2.0), np.full(2, 2.0))},
    ...          {(1, 1): (1, np.full(2, 3.0), np.full(2, 3.0))}]
    >>> n, lo, hi = merge_boxes(parts)[(1, 1)]
    >>> n, lo.tolist(), hi.tolist()
    (2, [2.0, 2.0], [3.0, 3.0])
    """
    boxes = {}
    for part in results:
        for key, (n, lo, hi) in part.items():
            if key in boxes:
                m, a, b = boxes[key]
                boxes[key] = (m + n, np.minimum(a, lo), np.maximum(b, hi))
            else:
                boxes[key] = (n, lo, hi)
    return boxes


@dataclasses.dataclass(frozen=True)
class ScratchTiles:
    """The pieces `partition` wrote under `root`, by tile.

    Examples
    --------
    A tile's pieces, in chunk order; a tile with none is empty (`partition` has more):

    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     for i, piece in enumerate(([(0.0, 1.0)], [(2.0, 3.0)])):
    ...         (Path(tmp) / "core" / "0_0").mkdir(parents=True, exist_ok=True)
    ...         np.save(Path(tmp) / "core" / "0_0" / f"{i:07d}.npy", np.array(piece))
    ...     tiles = ScratchTiles(Path(tmp), 2)
    ...     tiles.load("core", (0, 0)).tolist(), tiles.load("halo", (0, 0)).shape
    ([[0.0, 1.0], [2.0, 3.0]], (0, 2))
    """

    root: Path
    dims: int

    def load(self, kind: str, key) -> np.ndarray:
        folder = Path(self.root) / kind / key_name(key)
        if not folder.is_dir():
            return np.empty((0, self.dims))
        pieces = [np.load(p) for p in sorted(folder.iterdir())]
        return np.concatenate(pieces) if pieces else np.empty((0, self.dims))


@dataclasses.dataclass(frozen=True)
class StoreTiles:
    """The tiles of a Zarr store written by `tofmap.tiled.store.write_store`; also readable as
    chunks (one per tile's core points), to be tiled again on another grid.

    Examples
    --------
    Four points 1 m apart, at most 2 to a tile: three tiles, (0, 0) holding two points:

    >>> import tempfile
    >>> from tofmap.tiled import open_store, write_store
    >>> P = np.array([(0.0, 0.0), (1.0, 0.0), (2.0, 0.0), (3.0, 0.0)])
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     store, _ = open_store(write_store(P, Path(tmp) / "ref.zarr", target=2,
    ...                                       scheduler="synchronous"))
    ...     len(store), store.read(0).tolist(), store.load("halo", (0, 0)).shape
    (3, [[0.0, 0.0], [1.0, 0.0]], (0, 2))
    """

    path: Path
    dims: int
    keys: tuple
    boxes: dict = dataclasses.field(default_factory=dict, repr=False)
    points: int = 0

    def load(self, kind: str, key) -> np.ndarray:
        import zarr

        group = zarr.open_group(str(self.path), mode="r")
        name = f"{kind}/{key_name(key)}"
        try:
            return np.asarray(group[name][:], dtype=np.float64)
        except KeyError:
            return np.empty((0, self.dims))

    def __len__(self) -> int:
        return len(self.keys)

    def read(self, i: int) -> np.ndarray:
        return self.load("core", self.keys[i])


__all__ = ["ArrayChunks", "ScratchTiles", "StoreTiles", "prepare", "reduce_tile", "scan",
           "partition", "merge_boxes"]
