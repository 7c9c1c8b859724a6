"""A map converted once to a tiled Zarr store, for scoring it again and again.

`write_store(map, "ref.zarr")` (`convert`) runs the scan and partition stages of the tiled comparison once
and keeps their result: a Zarr group with one array per tile's core points (``core/KEY``) and
one per tile's halo points (``halo/KEY``), and attributes naming the format
(``tofmap-tiles``, version 1), the grid (cell, tile, halo, dims), the cell step (pixel or
voxel size, or none), each tile's count and bounding box, and the point count.
`compare_tiled(map, "ref.zarr")` then tiles only the other map, on the store's grid, and reads
the reference's tiles directly.

Why Zarr rather than Parquet: the points are an (N, 3) numeric array, which Zarr stores as it
is (one chunked float64 array per tile, read back as numpy or `dask.array.from_zarr` without
conversion), with the grid in its attributes; Parquet would store a table of three columns
and bring pyarrow (over 100 MB) for no gain here.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..io.files import need, shown
from ..validation import FormatError
from .grid import TileGrid
from .tiles import StoreTiles

FORMAT, VERSION = "tofmap-tiles", 1


def open_store(path):
    """(StoreTiles, (grid, step)) for a tiled store, or None when `path` is not one.

    Examples
    --------
    Four points 1 m apart, at most 2 to a tile: three tiles of 1.5 m; a folder that is not a
    store gives None:

    >>> import tempfile
    >>> from tofmap.tiled import write_store
    >>> P = np.array([(0.0, 0.0), (1.0, 0.0), (2.0, 0.0), (3.0, 0.0)])
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     ref = write_store(P, Path(tmp) / "ref.zarr", target=2, scheduler="synchronous")
    ...     store, (grid, step) = open_store(ref)
    ...     empty = open_store(tmp)
    >>> store.keys, store.points, grid.side, step, empty
    (((0, 0), (1, 0), (2, 0)), 4, 1.5, None, None)
    """
    path = Path(path)
    if not (path.is_dir() and (path / "zarr.json").is_file()):
        return None
    try:
        meta = json.loads((path / "zarr.json").read_text())["attributes"]
    except (OSError, ValueError, KeyError, TypeError):
        raise FormatError(f"{shown(path)}: not a readable Zarr group") from None
    if meta.get("format") != FORMAT:
        raise FormatError(f"{shown(path)}: a Zarr group, but not a tofmap tiled store")
    if meta.get("version") != VERSION:
        raise FormatError(f"{shown(path)}: tiled store version {meta.get('version')!r}, expected "
                          f"{VERSION}")
    need("zarr", path)
    try:
        g = meta["grid"]
        grid = TileGrid(float(g["cell"]), int(g["tile"]), int(g["halo"]), int(g["dims"]))
        boxes = {tuple(int(v) for v in k.split("_")): (int(n), np.array(lo, float), np.array(hi, float))
                 for k, (n, lo, hi) in meta["tiles"].items()}
        step = tuple(meta["step"]) if meta.get("step") else None
        points = int(meta["points"])
    except (KeyError, TypeError, ValueError) as exc:
        raise FormatError(f"{shown(path)}: the tiled store's attributes are damaged ({exc})") from None
    store = StoreTiles(path, grid.dims, tuple(sorted(boxes)), boxes, points)
    return store, (grid, step)


__all__ = ["FORMAT", "VERSION", "open_store"]
