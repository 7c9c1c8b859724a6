"""Any map file as chunks of points, for maps larger than memory (`tofmap.tiled`).

`map_chunks(path)` reads only a header (and, for text, finds line boundaries) and returns a
`MapChunks`: a small picklable description of the file's chunks, whose `read(i)` any Dask
worker can call, and whose `to_dask()` is a dask array of the coordinates. How each format is
cut:

=====================  ==========================================================
``.npy``               rows of a memory map (the header checked against the size)
text                   blocks of whole lines (about `CHUNK_BYTES` each), each parsed
                       by pandas' C parser; a bad cell is explained with its line
PCD binary / ASCII     rows of a memory map / blocks of whole lines after the header
PCD binary_compressed  one chunk: the format is one LZF block, read whole
LAS / LAZ              `chunk_points` point records each (laspy seeks in LAZ too)
E57                    one chunk per scan
PLY, ROS maps          one chunk (read whole by `read_map`)
=====================  ==========================================================

Only one chunk is held at a time, so the points limit does not apply here; every header is
still checked against its file (a crafted count is an error before any chunk is read), and
every chunk is checked like a map (finite coordinates; the message names the file and the
row or line).
"""
from __future__ import annotations

import dataclasses
import io as _io
from pathlib import Path

import numpy as np

from ..validation import FormatError
from . import text as _text
from .lines import first_content
from .files import existing, limits, shown

#: Points per chunk of the formats cut by rows.
CHUNK_POINTS = 4_000_000
#: Bytes per chunk of the formats cut by lines (text, ASCII PCD).
CHUNK_BYTES = 64 * 1024**2
_NO_LIMIT = 2**62


@dataclasses.dataclass(frozen=True)
class MapChunks:
    """A map file cut into chunks; `read(i)` gives chunk i as (n, dims) float64.

    kind : how chunks are read ("rows" of a memory map, "lines" of text, "las", "e57",
    "whole"); spans : one (start, stop) per chunk (rows, bytes or points; the scan index for
    E57); dims : columns of each chunk (after a ``dims=2`` projection); n_points : the total
    when the header says it (None for text, known after a pass).

    Examples
    --------
    Five rows of a ``.npy`` file, two at a time: three chunks of a memory map, each read only
    when asked for:

    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     np.save(Path(tmp) / "m.npy", np.arange(10.0).reshape(5, 2))
    ...     c = map_chunks(Path(tmp) / "m.npy", chunk_points=2)
    ...     c.kind, c.spans, c.dims, c.n_points, len(c), c.read(2).tolist()
    ('rows', ((0, 2), (2, 4), (4, 5)), 2, 5, 3, [[8.0, 9.0]])
    """

    path: Path
    kind: str
    spans: tuple
    dims: int
    n_points: int | None
    columns: int
    options: tuple = ()

    def __len__(self) -> int:
        return len(self.spans)

    def read(self, i: int) -> np.ndarray:
        """Chunk `i` as a (n, dims) float64 array, its coordinates checked finite."""
        start, stop = self.spans[i]
        opt = dict(self.options)
        if self.kind == "rows":
            arr = np.memmap(self.path, dtype=opt["dtype"], mode="r", offset=opt["offset"],
                            shape=opt["shape"])
            rows = arr[start:stop]
            if opt.get("fields"):
                P = np.column_stack([np.asarray(rows[c], dtype=np.float64) for c in opt["fields"]])
            else:
                P = np.asarray(rows, dtype=np.float64)
            where = f"row {start + 1}"
        elif self.kind == "lines":
            P, where = _parse_lines(self.path, start, stop, opt), f"the block at byte {start}"
        elif self.kind == "las":
            from .las import open_las, read_chunk

            with open_las(self.path) as reader:
                P = read_chunk(reader, self.path, start, stop - start)
            where = f"point {start + 1}"
        elif self.kind == "e57":
            from .e57 import read_scan

            P, where = read_scan(self.path, start), f"scan {start}"
        else:
            from .maps import read_map

            with limits(points=_NO_LIMIT):
                P, where = read_map(self.path, opt.get("format")), "the map"
        if self.kind == "rows" and opt.get("fields"):  # PCD: NaN is "no return", dropped
            P = P[~np.isnan(P).any(axis=1)]
        P = np.ascontiguousarray(P[:, : self.dims or P.shape[1]], dtype=np.float64)
        bad = ~np.isfinite(P).all(axis=1)
        if bad.any():
            raise FormatError(f"{shown(self.path)}: {int(bad.sum())} point(s) have NaN or infinite "
                              f"coordinates (in {where} and after)")
        return P

    def to_dask(self):
        """The coordinates as a dask array of shape (n_points, dims), one block per chunk
        (block lengths unknown, NaN, for text until computed).

        Examples
        --------
        >>> import tempfile
        >>> with tempfile.TemporaryDirectory() as tmp:
        ...     np.save(Path(tmp) / "m.npy", np.arange(10.0).reshape(5, 2))
        ...     a = map_chunks(Path(tmp) / "m.npy", chunk_points=2).to_dask()
        ...     a.numblocks, float(a.sum().compute())
        ((3, 1), 45.0)
        """
        import dask
        import dask.array as da

        blocks = []
        for i, (start, stop) in enumerate(self.spans):
            n = stop - start if self.kind in ("rows", "las") else np.nan
            blocks.append(da.from_delayed(dask.delayed(self.read, pure=True)(i), shape=(n, self.dims),
                                          dtype=np.float64))
        return da.concatenate(blocks, axis=0)


def _parse_lines(path, start, stop, opt) -> np.ndarray:
    import pandas as pd

    with open(path, "rb") as fh:
        fh.seek(start)
        data = fh.read(stop - start)
    if not data.strip():
        return np.empty((0, opt["width"]))
    try:
        df = pd.read_csv(_io.BytesIO(data), sep=opt["sep"], header=None, comment="#",
                         dtype=np.float64, engine="c", skip_blank_lines=True,
                         skipinitialspace=True, keep_default_na=False, na_values=_text._NAN,
                         skiprows=opt.get("skip", 0) if start == opt["first"] else 0)
    except pd.errors.EmptyDataError:
        return np.empty((0, opt["width"]))
    except (ValueError, UnicodeDecodeError, pd.errors.ParserError, OverflowError) as exc:
        raise _text._explain(path, opt["sep"], opt.get("header", False), None,
                             str(exc).splitlines()[0] if str(exc) else "") from None
    if df.shape[1] < opt["width"] or (opt.get("strict") and df.shape[1] != opt["width"]):
        raise _text._explain(path, opt["sep"], opt.get("header", False), None,
                             f"{df.shape[1]} columns in the block at byte {start}")
    return df.to_numpy(dtype=np.float64)


def _line_spans(path, first: int, chunk_bytes: int) -> tuple:
    """(start, stop) byte ranges from `first` to the end, each ending after a newline."""
    size = path.stat().st_size
    spans, start = [], first
    with open(path, "rb") as fh:
        while start < size:
            stop = min(start + chunk_bytes, size)
            if stop < size:
                fh.seek(stop)
                tail = fh.read(1 << 20)
                nl = tail.find(b"\n")
                stop = size if nl < 0 else stop + nl + 1
            spans.append((start, stop))
            start = stop
    return tuple(spans) or ((first, first),)


def _text_chunks(path, chunk_bytes) -> MapChunks:
    first_no, first = first_content(path)
    if first is None:
        raise FormatError(f"{shown(path)}: the file is empty (no data lines)")
    sep = _text._delimiter(first)
    tokens = _text._split(first, sep)
    width = len(tokens)
    if width not in (2, 3):
        raise FormatError(f"{shown(path)}: expected 2 or 3 columns (x, y[, z]), got {width}")
    header = not all(_text.is_number(t) for t in tokens)
    skip = first_no if header else first_no - 1
    opt = {"sep": sep, "width": width, "skip": skip, "header": header, "first": 0, "strict": True}
    return MapChunks(path, "lines", _line_spans(path, 0, chunk_bytes), width, None, width,
                     tuple(opt.items()))


def _pcd_chunks(path, chunk_points, chunk_bytes) -> MapChunks:
    from .pcd import pcd_header

    with limits(points=_NO_LIMIT):
        h = pcd_header(path)
    dims = len(h.columns)
    if h.data == "binary":
        opt = {"dtype": h.dtype, "offset": h.offset, "shape": (h.points,), "fields": h.columns}
        spans = tuple((s, min(s + chunk_points, h.points)) for s in range(0, h.points, chunk_points))
        return MapChunks(path, "rows", spans, dims, h.points, dims, tuple(opt.items()))
    if h.data == "ascii":
        names = list(h.dtype.names)
        if names[:dims] != list(h.columns):
            return MapChunks(path, "whole", ((0, h.points),), dims, h.points, dims,
                             (("format", "pcd"),))
        opt = {"sep": r"\s+", "width": dims, "skip": 0, "first": h.offset, "header": False}
        return MapChunks(path, "lines", _line_spans(path, h.offset, chunk_bytes), dims, h.points,
                         dims, tuple(opt.items()))
    return MapChunks(path, "whole", ((0, h.points),), dims, h.points, dims, (("format", "pcd"),))


def map_chunks(path, format: str | None = None, dims: int | None = None,
               chunk_points: int = CHUNK_POINTS, chunk_bytes: int = CHUNK_BYTES) -> MapChunks:
    """The chunks of a map file (see the module's table); nothing but headers is read yet.

    `format` overrides the choice by extension; ``dims=2`` keeps x and y of a 3-D map, 3
    requires 3-D.

    See Also
    --------
    MapChunks.read, MapChunks.to_dask : the chunks' points.
    tofmap.tiled.compare_tiled : the exact criteria from chunks, on Dask.

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     _ = (Path(tmp) / "m.csv").write_text("x,y\\n" + "".join(f"{i},{2 * i}\\n" for i in range(6)))
    ...     c = map_chunks(Path(tmp) / "m.csv", chunk_bytes=12)
    ...     len(c), np.concatenate([c.read(i) for i in range(len(c))])[:, 1].tolist()
    (2, [0.0, 2.0, 4.0, 6.0, 8.0, 10.0])
    """
    from .maps import _npy_header, format_for

    path = existing(path, sized=False)
    fmt = format_for(path, format)
    if path.stat().st_size == 0:
        raise FormatError(f"{shown(path)}: the file is empty")
    if fmt == "npy":
        with limits(points=_NO_LIMIT):
            shape, dtype, offset = _npy_header(path)
        n, cols = int(shape[0]), int(shape[1])
        opt = {"dtype": dtype, "offset": offset, "shape": (n, cols)}
        spans = tuple((s, min(s + chunk_points, n)) for s in range(0, n, chunk_points))
        out = MapChunks(path, "rows", spans, cols, n, cols, tuple(opt.items()))
    elif fmt == "text":
        out = _text_chunks(path, chunk_bytes)
    elif fmt == "pcd":
        out = _pcd_chunks(path, chunk_points, chunk_bytes)
    elif fmt == "las":
        from .las import open_las

        with open_las(path) as reader:
            n = int(reader.header.point_count)
        spans = tuple((s, min(s + chunk_points, n)) for s in range(0, n, chunk_points))
        out = MapChunks(path, "las", spans, 3, n, 3)
    elif fmt == "e57":
        from .e57 import scan_counts

        counts = scan_counts(path)
        out = MapChunks(path, "e57", tuple((i, i + 1) for i in range(len(counts))), 3,
                        sum(counts), 3)
    else:
        out = MapChunks(path, "whole", ((0, 0),), 0, None, 0, (("format", fmt),))
        probe = out.read(0)  # the small formats: read once to know the dimension
        out = dataclasses.replace(out, dims=probe.shape[1], columns=probe.shape[1],
                                  n_points=len(probe))
    if not out.spans or out.n_points == 0:
        raise FormatError(f"{shown(path)}: the map holds no points")
    if dims is not None:
        if dims not in (2, 3):
            raise ValueError(f"{shown(path)}: dims must be 2 or 3, got {dims!r}")
        if out.columns < dims:
            raise ValueError(f"{shown(path)}: the map is {out.columns}-D, cannot read it as {dims}-D")
        out = dataclasses.replace(out, dims=dims)
    return out


__all__ = ["CHUNK_POINTS", "CHUNK_BYTES", "MapChunks", "map_chunks"]
