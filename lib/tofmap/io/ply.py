"""PLY point clouds (ASCII or binary, via the optional `plyfile`): the ``x, y[, z]`` of the
``vertex`` element, the form 3-D scanners and point-cloud tools export maps in.

The header's element counts are checked against the file's size before `plyfile` reads it
(a crafted header may claim 1e12 vertices); every problem is a `FormatError` naming the file.
Read and written through `tofmap.io.maps.read_map` and `write_map` by the ``.ply`` extension.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from ..validation import FormatError, as_points
from .files import atomic_path, check_limit, existing, need, shown

#: Longest PLY header read (its comments included), bytes: 16 MiB.
MAX_HEADER = 16 * 1024**2
_PLY_SIZES = {"char": 1, "uchar": 1, "int8": 1, "uint8": 1, "short": 2, "ushort": 2, "int16": 2,
              "uint16": 2, "int": 4, "uint": 4, "int32": 4, "uint32": 4, "float": 4,
              "float32": 4, "double": 8, "float64": 8}


def _ply_header(path):
    """Check a PLY header's element counts against the file's size, before plyfile reads it:
    a header may claim 1e12 vertices."""
    size = path.stat().st_size
    with open(path, "rb") as fh:
        head = fh.read(65536)
        # comments may fill a header: read on, up to MAX_HEADER, to its end_header line
        while (end := head.find(b"end_header")) < 0 and head.startswith(b"ply") \
                and len(head) < MAX_HEADER and (more := fh.read(min(len(head), MAX_HEADER))):
            head += more
    if not head.startswith(b"ply") or end < 0:
        raise FormatError(f"{shown(path)}: not a readable PLY file (no 'ply ... end_header' header"
                          f" in its first {min(len(head), MAX_HEADER):,} bytes)")
    body = size - (head.index(b"\n", end) + 1 if b"\n" in head[end:] else end + 10)
    lines = head[:end].decode("ascii", errors="replace").splitlines()
    fmt = next((ln.split()[1] for ln in lines if ln.startswith("format") and len(ln.split()) > 1), "")
    elements, current = [], None
    for ln in lines:
        words = ln.split()
        if words[:1] == ["element"] and len(words) == 3:
            try:
                count = int(words[2])
            except ValueError:
                raise FormatError(f"{shown(path)}: the PLY element {shown(words[1])!s} has the count"
                                  f" {shown(words[2])!r}, not an integer") from None
            current = [words[1], count, 0, False]
            elements.append(current)
        elif words[:1] == ["property"] and current is not None:
            if len(words) >= 2 and words[1] == "list":
                current[3] = True
            elif len(words) >= 3:
                current[2] += _PLY_SIZES.get(words[1], 1)
    for name, count, row, has_list in elements:
        if count < 0:
            raise FormatError(f"{shown(path)}: the PLY element {shown(name)} has a negative count")
        if name == "vertex":
            check_limit("points", count, path, "the PLY file's vertices")
        least = count * (row if fmt.startswith("binary") and not has_list else 2)
        if count and least > body:
            raise FormatError(f"{shown(path)}: the PLY header claims {count:,} {shown(name)} elements"
                              f" but the file holds only {max(body, 0):,} bytes after it")


def read_ply(path) -> np.ndarray:
    """Points from a PLY file (ASCII or binary): the ``x, y[, z]`` of its ``vertex`` element.

    Needs the ``files`` extra (plyfile). Other vertex properties (colour, normals) are ignored.

    See Also
    --------
    write_ply : the other way.

    Examples
    --------
    An ASCII cloud as a scanner exports it, with colours:

    >>> import tempfile
    >>> head = "ply\\nformat ascii 1.0\\nelement vertex 2\\n" + "".join(
    ...     f"property {t} {n}\\n" for t, n in [("float", "x"), ("float", "y"), ("float", "z"),
    ...                                      ("uchar", "red")]) + "end_header\\n"
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     _ = (Path(tmp) / "scan.ply").write_text(head + "0.5 1 0.25 255\\n1.5 2 0.25 0\\n")
    ...     read_ply(Path(tmp) / "scan.ply").tolist()
    [[0.5, 1.0, 0.25], [1.5, 2.0, 0.25]]
    """
    path = existing(path)
    plyfile = need("plyfile", path)
    if path.stat().st_size == 0:
        raise FormatError(f"{shown(path)}: the file is empty")
    _ply_header(path)
    try:
        ply = plyfile.PlyData.read(str(path))
        names = [e.name for e in ply.elements]
        if "vertex" not in names:
            raise FormatError(f"{shown(path)}: the PLY file has no 'vertex' element (elements: "
                              f"{shown(names)})")
        vertex = ply["vertex"]
        props = [p.name for p in vertex.properties]
        if "x" not in props or "y" not in props:
            raise FormatError(f"{shown(path)}: the PLY vertices have no x and y properties (found "
                              f"{shown(props)})")
        cols = ["x", "y"] + (["z"] if "z" in props else [])
        P = np.column_stack([np.asarray(vertex.data[c], dtype=np.float64) for c in cols])
    except FormatError:
        raise
    except (plyfile.PlyParseError, ValueError, EOFError, UnicodeDecodeError, IndexError, KeyError,
            TypeError, OverflowError, MemoryError, AttributeError) as exc:
        # plyfile reports a bad value, a short row or an out-of-range uchar in its own ways
        text = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise FormatError(f"{shown(path)}: not a readable PLY file ({shown(text)})") from None
    return as_points(P.reshape(-1, len(cols)), name=shown(path))


def write_ply(path, points, binary: bool = True) -> Path:
    """Write points as the ``vertex`` element of a PLY file (float64 ``x, y[, z]``).

    Binary by default (compact, lossless); ``binary=False`` writes ASCII.

    See Also
    --------
    read_ply : reads it back.

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = write_ply(Path(tmp) / "map.ply", [(0.5, 1.0), (1.5, 2.0)], binary=False)
    ...     print(path.read_text().split("end_header")[0], end="")
    ...     read_ply(path).tolist()
    ply
    format ascii 1.0
    element vertex 2
    property double x
    property double y
    [[0.5, 1.0], [1.5, 2.0]]
    """
    plyfile = need("plyfile", path)
    P = as_points(points, name=shown(path))
    cols = ["x", "y", "z"][: P.shape[1]]
    rec = np.empty(len(P), dtype=[(c, "f8") for c in cols])
    for i, c in enumerate(cols):
        rec[c] = P[:, i]
    ply = plyfile.PlyData([plyfile.PlyElement.describe(rec, "vertex")], text=not binary)
    with atomic_path(path) as tmp:
        ply.write(str(tmp))
    return Path(path)


__all__ = ["read_ply", "write_ply"]
