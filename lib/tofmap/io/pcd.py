"""PCD point clouds (PCL's format, written by Open3D and every LiDAR SLAM package): ASCII,
binary and binary_compressed, read and written through the optional `pypcd4` (the ``lidar``
extra).

The header is parsed here first and checked against the file before `pypcd4` reads a byte of
data: FIELDS, SIZE, TYPE and COUNT must agree, WIDTH x HEIGHT must be POINTS, POINTS must fit
the points limit, and the data it claims must be in the file (binary: POINTS x the row size;
binary_compressed: the compressed block's size, and an uncompressed size that is exactly
POINTS x the row size, so a crafted size cannot make LZF allocate more). Coordinates only:
``x, y[, z]`` of each point, other fields (intensity, rgb, ring, time) ignored. PCL marks a
point of an organised cloud that had no return with NaN coordinates; those points are
dropped, with a note (`InputWarning`); an infinite coordinate is an error.
"""
from __future__ import annotations

import dataclasses
import struct
import warnings
from pathlib import Path

import numpy as np

from ..validation import FormatError, InputWarning, as_points
from .files import atomic_path, check_limit, existing, need, shown

ENCODINGS = ("ascii", "binary", "binary_compressed")
_TYPES = {("F", 4): "f4", ("F", 8): "f8", ("U", 1): "u1", ("U", 2): "u2", ("U", 4): "u4",
          ("U", 8): "u8", ("I", 1): "i1", ("I", 2): "i2", ("I", 4): "i4", ("I", 8): "i8"}
_KEYS = ("VERSION", "FIELDS", "SIZE", "TYPE", "COUNT", "WIDTH", "HEIGHT", "VIEWPOINT", "POINTS",
         "DATA")


@dataclasses.dataclass(frozen=True)
class PcdHeader:
    """A PCD header, checked against its file (`pcd_header`).

    points : the POINTS count; data : its encoding; offset : the byte where the data start;
    dtype : one row's structured dtype (fields of COUNT > 1 are split, as pypcd4 does);
    columns : the coordinate fields read (``x, y`` and ``z`` when present).

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     h = pcd_header(write_pcd(Path(tmp) / "a.pcd", [(0.1, 0.2, 0.3), (1.0, 2.0, 3.0)]))
    >>> h.points, h.data, h.columns, h.dtype.itemsize  # three float64 fields a row
    (2, 'binary', ('x', 'y', 'z'), 24)
    """

    path: Path
    points: int
    data: str
    offset: int
    dtype: np.dtype
    columns: tuple


def _ints(path, key, words):
    try:
        values = [int(w) for w in words]
    except ValueError:
        raise FormatError(f"{shown(path)}: the PCD header's {key} {shown(' '.join(words))!r} is not "
                          "made of integers") from None
    if any(v < 0 for v in values):
        raise FormatError(f"{shown(path)}: the PCD header's {key} is negative")
    return values


def pcd_header(path) -> PcdHeader:
    """The header of a PCD file, checked against the file's size and the points limit.

    Examples
    --------
    A header that claims a million points in a file of a few bytes:

    >>> import tempfile
    >>> tmp = tempfile.TemporaryDirectory()
    >>> path = Path(tmp.name) / "crafted.pcd"
    >>> _ = path.write_bytes(b"VERSION 0.7\\nFIELDS x y z\\nSIZE 4 4 4\\nTYPE F F F\\nCOUNT 1 1 1\\n"
    ...                      b"WIDTH 1000000\\nHEIGHT 1\\nPOINTS 1000000\\nDATA binary\\n" + bytes(12))
    >>> pcd_header(path)
    Traceback (most recent call last):
        ...
    tofmap.errors.FormatError: .../crafted.pcd: the PCD header claims 1,000,000 points (12,000,000 bytes) but the file holds 12 bytes of data: truncated or crafted
    >>> tmp.cleanup()
    """
    path = existing(path, sized=False)
    size = path.stat().st_size
    with open(path, "rb") as fh:
        head = fh.read(65536)
    meta, offset = {}, None
    pos = 0
    while pos < len(head):
        end = head.find(b"\n", pos)
        if end < 0:
            break
        line = head[pos:end].decode("ascii", errors="replace").strip()
        pos = end + 1
        if not line or line.startswith("#"):
            continue
        words = line.split()
        key = words[0].upper()
        if key not in _KEYS:
            raise FormatError(f"{shown(path)}: not a PCD file (header line {shown(line[:40])!r})")
        meta[key] = words[1:]
        if key == "DATA":
            offset = pos
            break
    if offset is None:
        raise FormatError(f"{shown(path)}: not a readable PCD file (no DATA line in its first 64 KB)")
    missing = [k for k in ("FIELDS", "SIZE", "TYPE", "POINTS", "DATA") if k not in meta]
    if missing:
        raise FormatError(f"{shown(path)}: the PCD header has no {', '.join(missing)}")
    fields = meta["FIELDS"]
    sizes = _ints(path, "SIZE", meta["SIZE"])
    types = [t.upper() for t in meta["TYPE"]]
    counts = _ints(path, "COUNT", meta.get("COUNT", ["1"] * len(fields)))
    if not len(fields) == len(sizes) == len(types) == len(counts):
        raise FormatError(f"{shown(path)}: the PCD header has {len(fields)} FIELDS but "
                          f"{len(sizes)} SIZE, {len(types)} TYPE and {len(counts)} COUNT values")
    names, formats = [], []
    for name, s, t, c in zip(fields, sizes, types, counts):
        if (t, s) not in _TYPES or c < 1:
            raise FormatError(f"{shown(path)}: the PCD field {shown(name)} has TYPE {shown(t)} "
                              f"SIZE {s} COUNT {c}, not a PCD type")
        names += [name] if c == 1 else [f"{name}__{i:04d}" for i in range(c)]
        formats += [_TYPES[t, s]] * c
    if "x" not in names or "y" not in names or len(set(names)) != len(names):
        raise FormatError(f"{shown(path)}: the PCD fields {shown(fields)} have no single x and y")
    (points,) = _ints(path, "POINTS", meta["POINTS"][:1] or ["x"])
    width = _ints(path, "WIDTH", meta.get("WIDTH", [str(points)])[:1])[0]
    height = _ints(path, "HEIGHT", meta.get("HEIGHT", ["1"])[:1])[0]
    if width * height != points:
        raise FormatError(f"{shown(path)}: the PCD header's WIDTH x HEIGHT ({width} x {height}) is "
                          f"not its POINTS ({points})")
    data = (meta["DATA"] or [""])[0].lower()
    if data not in ENCODINGS:
        raise FormatError(f"{shown(path)}: unknown PCD DATA {shown(data)!r}; expected one of "
                          f"{', '.join(ENCODINGS)}")
    check_limit("points", points, path, "the PCD file's points")
    dtype = np.dtype({"names": names, "formats": formats})
    need_bytes, body = points * dtype.itemsize, size - offset
    if data == "binary_compressed":
        with open(path, "rb") as fh:
            fh.seek(offset)
            sizes8 = fh.read(8)
        if len(sizes8) < 8:
            raise FormatError(f"{shown(path)}: the compressed PCD data have no size header")
        packed, unpacked = struct.unpack("<II", sizes8)
        if unpacked != need_bytes or packed > body - 8:
            raise FormatError(f"{shown(path)}: the compressed PCD block claims {packed:,} bytes "
                              f"unpacking to {unpacked:,}, but {points:,} points need {need_bytes:,}"
                              f" and the file holds {max(body - 8, 0):,}: truncated or crafted")
    elif data == "binary" and need_bytes > body:
        raise FormatError(f"{shown(path)}: the PCD header claims {points:,} points ({need_bytes:,} "
                          f"bytes) but the file holds {max(body, 0):,} bytes of data: truncated or "
                          "crafted")
    elif data == "ascii" and points * 2 * len(names) > body:
        raise FormatError(f"{shown(path)}: the PCD header claims {points:,} points but the file "
                          f"holds only {max(body, 0):,} bytes of text after it")
    cols = ("x", "y", "z") if "z" in names else ("x", "y")
    return PcdHeader(path, points, data, offset, dtype, cols)


def coordinates(rows, header: PcdHeader) -> np.ndarray:
    """The (N, 2|3) float64 coordinates of PCD rows, without the no-return (NaN) points.

    Examples
    --------
    Two rows of x, y and an intensity; the second had no return, and is dropped with a note:

    >>> rows = np.array([(0.5, 1.0, 7), (np.nan, np.nan, 0)], [("x", "f4"), ("y", "f4"), ("i", "u1")])
    >>> header = PcdHeader(Path("scan.pcd"), 2, "binary", 0, rows.dtype, ("x", "y"))
    >>> with warnings.catch_warnings(record=True) as caught:
    ...     warnings.simplefilter("always")
    ...     coordinates(rows, header).tolist(), str(caught[0].message)
    ([[0.5, 1.0]], 'scan.pcd: 1 of 2 points have NaN coordinates (no return) and are dropped')
    """
    P = np.column_stack([np.asarray(rows[c], dtype=np.float64) for c in header.columns])
    nan = np.isnan(P).any(axis=1)
    if nan.any():
        warnings.warn(f"{shown(header.path)}: {int(nan.sum()):,} of {len(P):,} points have NaN "
                      "coordinates (no return) and are dropped", InputWarning, stacklevel=3)
        P = P[~nan]
    return P


def read_pcd(path) -> np.ndarray:
    """Points from a PCD file (ASCII, binary or binary_compressed): its ``x, y[, z]`` fields.

    Needs the ``lidar`` extra (pypcd4). NaN points (PCL's "no return") are dropped with a
    note; the header is checked first (`pcd_header`).

    See Also
    --------
    write_pcd : the other way.

    Examples
    --------
    >>> import tempfile
    >>> text = ("# .PCD v0.7\\nVERSION 0.7\\nFIELDS x y z intensity\\nSIZE 4 4 4 4\\nTYPE F F F F\\n"
    ...         "COUNT 1 1 1 1\\nWIDTH 2\\nHEIGHT 1\\nVIEWPOINT 0 0 0 1 0 0 0\\nPOINTS 2\\nDATA ascii\\n"
    ...         "0.5 1 0.25 7\\n1.5 2 0.25 9\\n")
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     _ = (Path(tmp) / "scan.pcd").write_text(text)
    ...     read_pcd(Path(tmp) / "scan.pcd").tolist()
    [[0.5, 1.0, 0.25], [1.5, 2.0, 0.25]]
    """
    path = existing(path, sized=False)
    if path.stat().st_size == 0:
        raise FormatError(f"{shown(path)}: the file is empty")
    header = pcd_header(path)
    pypcd4 = need("pypcd4", path)
    try:
        cloud = pypcd4.PointCloud.from_path(path)
        rows = cloud.pc_data
    except (ValueError, RuntimeError, EOFError, struct.error, UnicodeDecodeError, KeyError,
            TypeError, OverflowError, IndexError) as exc:  # pydantic's errors are ValueErrors
        text = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise FormatError(f"{shown(path)}: not a readable PCD file ({shown(text)})") from None
    if len(rows) != header.points:
        raise FormatError(f"{shown(path)}: the PCD header claims {header.points:,} points but the "
                          f"file holds {len(rows):,}")
    return as_points(coordinates(rows, header), name=shown(path))


def write_pcd(path, points, encoding: str = "binary") -> Path:
    """Write points as a PCD file of float64 fields ``x y[ z]`` (lossless in every encoding).

    `encoding` is "binary" (default), "binary_compressed" (LZF) or "ascii" (shortest
    round-trip decimals, not pypcd4's 10 fixed decimals, so it reads back exactly).

    See Also
    --------
    read_pcd : reads it back.

    Examples
    --------
    >>> import tempfile
    >>> pts = [(0.1, 0.2, 0.3), (1 / 3, 2.0, -1.5)]
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     [read_pcd(write_pcd(Path(tmp) / f"{e}.pcd", pts, e)).tolist() == [list(p) for p in pts]
    ...      for e in ENCODINGS]
    [True, True, True]
    """
    if encoding not in ENCODINGS:
        raise ValueError(f"{shown(path)}: unknown PCD encoding {encoding!r}; use one of "
                         f"{', '.join(ENCODINGS)}")
    pypcd4 = need("pypcd4", path)
    P = as_points(points, name=shown(path))
    fields = ("x", "y", "z")[: P.shape[1]]
    cloud = pypcd4.PointCloud.from_points(P, fields, (np.float64,) * len(fields))
    with atomic_path(path) as tmp:
        if encoding == "ascii":
            with open(tmp, "wb") as fh:
                fh.write(cloud.metadata.compose_header(data=pypcd4.Encoding.ASCII).encode())
                import pandas as pd  # shortest round-trip floats, in C

                pd.DataFrame(P).to_csv(fh, sep=" ", header=False, index=False, lineterminator="\n")
        else:
            cloud.save(tmp, encoding=pypcd4.Encoding(encoding))
    return Path(path)


__all__ = ["ENCODINGS", "PcdHeader", "pcd_header", "read_pcd", "write_pcd", "coordinates"]
