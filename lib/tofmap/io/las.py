"""LAS and LAZ point clouds (ASPRS; the format of airborne and mobile survey), read and written
with the optional `laspy`, LAZ through `lazrs` (the ``lidar`` extra).

A LAS file stores each coordinate as a 32-bit integer X with a scale and an offset,
x = X scale + offset, so its coordinates are exact on that grid and nothing finer. Reading
gives those scaled coordinates as float64, ``x, y, z`` only (LAZ decompresses only the
coordinate layers); the points are read in chunks of `CHUNK` into one preallocated array, so a
large file never holds its other fields (intensity, classification, GPS time) in memory.

The header is checked against the file first: its point count against the points limit, and,
for an uncompressed LAS, offset + count x record length against the file's size (a crafted
header claiming 1e12 points is an error, not an allocation). A LAZ file's count cannot be
checked that way (its data are compressed): a count larger than the data is found while
decompressing, and is a `FormatError` all the same.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from ..validation import FormatError, as_points
from .files import atomic_path, check_limit, existing, need, shown

#: Points read at a time.
CHUNK = 2_000_000
#: Default grid of `write_las`: 0.1 mm in the file's units (metres), finer than any LiDAR.
SCALE = 1e-4
_ERRORS = (ValueError, OSError, EOFError, KeyError, IndexError, TypeError, RuntimeError,
           OverflowError)


def _fail(path, exc) -> FormatError:
    text = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
    return FormatError(f"{shown(path)}: not a readable LAS/LAZ file ({shown(text)})")


def open_las(path):
    """A laspy reader of `path`, its header checked against the file (see the module's notes);
    only the coordinate layers of a LAZ file are decompressed.

    Examples
    --------
    Three points of 20 bytes (point format 0), then the same file cut short by 10 bytes:

    >>> import tempfile
    >>> tmp = tempfile.TemporaryDirectory()
    >>> path = write_las(Path(tmp.name) / "s.las", [(0.5, 1.0, 0.25), (1.5, 2.0, 0.25), (2.5, 3.0, 0.5)])
    >>> with open_las(path) as reader:
    ...     int(reader.header.point_count), reader.header.offsets.tolist()
    (3, [0.5, 1.0, 0.25])
    >>> _ = path.write_bytes(path.read_bytes()[:-10])
    >>> open_las(path)
    Traceback (most recent call last):
    tofmap.errors.FormatError: .../s.las: the LAS header claims 3 points (60 bytes) but the file holds 50 bytes of point data: truncated or crafted
    >>> tmp.cleanup()
    """
    path = existing(path, sized=False)
    laspy = need("laspy", path)
    size = path.stat().st_size
    with open(path, "rb") as fh:
        if fh.read(4) != b"LASF":
            raise FormatError(f"{shown(path)}: not a LAS/LAZ file (no 'LASF' signature)")
    try:
        reader = laspy.open(str(path), decompression_selection=laspy.DecompressionSelection.base())
    except (laspy.errors.LaspyException, *_ERRORS) as exc:
        raise _fail(path, exc) from None
    h = reader.header
    count = int(h.point_count)
    if h.are_points_compressed:
        need("lazrs", path)
    else:
        record = int(h.point_format.size)
        end = int(h.offset_to_point_data) + count * record
        if end > size:
            reader.close()
            raise FormatError(f"{shown(path)}: the LAS header claims {count:,} points ({count * record:,}"
                              f" bytes) but the file holds {max(size - int(h.offset_to_point_data), 0):,}"
                              " bytes of point data: truncated or crafted")
    return reader


def read_chunk(reader, path, start: int, count: int) -> np.ndarray:
    """`count` points from index `start` of an open reader, as (n, 3) float64 coordinates.

    Examples
    --------
    Points 1 and 2 of three; asking for one past the end is an error, not a short chunk:

    >>> import tempfile
    >>> tmp = tempfile.TemporaryDirectory()
    >>> path = write_las(Path(tmp.name) / "s.las", [(0.5, 1.0, 0.25), (1.5, 2.0, 0.25), (2.5, 3.0, 0.5)])
    >>> reader = open_las(path)
    >>> read_chunk(reader, path, 1, 2).tolist()
    [[1.5, 2.0, 0.25], [2.5, 3.0, 0.5]]
    >>> read_chunk(reader, path, 2, 2)
    Traceback (most recent call last):
    tofmap.errors.FormatError: .../s.las: the LAS header claims 4 points or more but the file holds 3
    >>> reader.close(); tmp.cleanup()
    """
    laspy = need("laspy", path)
    try:
        reader.seek(start)
        pts = reader.read_points(count)
        if len(pts) != count:
            raise FormatError(f"{shown(path)}: the LAS header claims {start + count:,} points or more"
                              f" but the file holds {start + len(pts):,}")
        return np.column_stack([np.asarray(pts.x, dtype=np.float64), np.asarray(pts.y, np.float64),
                                np.asarray(pts.z, dtype=np.float64)])
    except FormatError:
        raise
    except (laspy.errors.LaspyException, *_ERRORS) as exc:
        raise _fail(path, exc) from None


def read_las(path) -> np.ndarray:
    """Points from a LAS or LAZ file: the scaled ``x, y, z`` of every point record.

    Needs the ``lidar`` extra (laspy, and lazrs for LAZ). Read `CHUNK` points at a time.

    See Also
    --------
    write_las : the other way.
    tofmap.io.chunks.map_chunks : the same file as chunks, for maps larger than memory.

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = write_las(Path(tmp) / "survey.laz", [(0.5, 1.0, 0.25), (1.5, 2.0, 0.25)])
    ...     read_las(path).tolist()
    [[0.5, 1.0, 0.25], [1.5, 2.0, 0.25]]
    """
    with open_las(path) as reader:
        count = int(reader.header.point_count)
        check_limit("points", count, path, "the LAS file's points")
        if count == 0:
            raise FormatError(f"{shown(path)}: the LAS file holds no points")
        P = np.empty((count, 3))
        for start in range(0, count, CHUNK):
            n = min(CHUNK, count - start)
            P[start:start + n] = read_chunk(reader, path, start, n)
    return as_points(P, name=shown(path))


def write_las(path, points, scale: float = SCALE) -> Path:
    """Write points as a LAS file, or LAZ when `path` ends in ``.laz`` (point format 0, LAS 1.2).

    The coordinates are stored on a grid of `scale` (default `SCALE`, 0.1 mm in metres) from an
    offset at the points' lower corner: each is rounded to the nearest grid value, so a point
    off the grid moves by at most scale / 2. A 2-D map is written with z = 0 (LAS is 3-D). A
    map whose extent exceeds 2^31 grid steps is refused (the integers would overflow): give a
    coarser scale.

    See Also
    --------
    read_las : reads it back.

    Examples
    --------
    Points on the grid read back exactly; others are rounded to it:

    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     a = read_las(write_las(Path(tmp) / "a.las", [(1.25, 2.5, 3.0), (0.0, 0.0, 0.0)]))
    ...     b = read_las(write_las(Path(tmp) / "b.las", [(0.123456, 0.0, 0.0), (0.0, 1.0, 0.0)]))
    ...     a.tolist(), b[0].round(6).tolist()
    ([[1.25, 2.5, 3.0], [0.0, 0.0, 0.0]], [0.1235, 0.0, 0.0])
    """
    laspy = need("laspy", path)
    P = as_points(points, name=shown(path))
    if P.shape[1] == 2:
        P = np.column_stack([P, np.zeros(len(P))])
    if not (np.isfinite(scale) and scale > 0):
        raise ValueError(f"{shown(path)}: the LAS scale must be a finite number > 0, got {scale!r}")
    offset = np.floor(P.min(axis=0) / scale) * scale
    steps = np.round((P - offset) / scale)
    if steps.max() >= 2**31 - 1:
        raise ValueError(f"{shown(path)}: the map spans {float(steps.max()):.3g} steps of the LAS "
                         f"scale {scale:g}, more than its 32-bit integers hold; give a coarser scale")
    compressed = Path(path).suffix.lower() == ".laz"
    if compressed:
        need("lazrs", path)
    header = laspy.LasHeader(point_format=0, version="1.2")
    header.scales, header.offsets = np.full(3, float(scale)), offset
    las = laspy.LasData(header)
    las.X, las.Y, las.Z = (steps[:, i].astype(np.int32) for i in range(3))
    with atomic_path(path, suffix=".laz" if compressed else ".las") as tmp:
        las.write(str(tmp), do_compress=compressed)
    return Path(path)


__all__ = ["CHUNK", "SCALE", "open_las", "read_chunk", "read_las", "write_las"]
