"""Map files: read the point maps users have, write them back.

The criteria of Barshan (2008) compare any two finite point sets "acquired with different
mapping techniques and sensing modalities" (Section 6), so a map is just an (N, 2) or (N, 3)
array of coordinates. This module turns the usual files into that array:

- text (``.csv``, ``.tsv``, ``.txt``, ``.xyz``, ``.dat``): 2 or 3 numeric columns, separated
  by commas, semicolons, tabs or white space, with an optional header line and ``#`` comments;
- NumPy ``.npy``: one (N, 2) or (N, 3) array;
- PLY (ASCII or binary, via `plyfile`): the ``x, y[, z]`` properties of the ``vertex`` element;
- ROS map_server occupancy maps (``.yaml`` with its ``.pgm`` image, or the ``.pgm`` next to a
  ``.yaml`` of the same name): the centres of the occupied cells, in metres.

The format is chosen by the extension (`format_for`) and can be forced (`format=`). Every
problem raises a ValueError of the kind it is (`tofmap.validation`: FormatError, LimitError,
NotAFileError, MissingExtraError) or FileNotFoundError, with a message that starts with the
file name, so a command-line user knows which file to fix. Headers are checked against the
file's size before data is read (a .npy or PLY header may claim any size). All points go
through `tofmap.validation.as_points`, the same check the metrics apply.

Writers (`write_map`, `write_ros_map`) check every file they will write first and write
atomically (`tofmap.io.files.OutputPlan`), so a failed write never leaves a half-written or
clobbered file.
"""
from __future__ import annotations

from pathlib import Path
from tokenize import TokenError

import numpy as np

from ..validation import FormatError, as_points, clip
from .files import OutputPlan, atomic_path, check_limit, existing, shown
from .e57 import read_e57, write_e57
from .las import read_las, write_las
from .pcd import read_pcd, write_pcd
from .ply import read_ply, write_ply
from .rosmap import map_outputs as _ros_outputs
from .rosmap import read_ros_map, write_ros_map
from .text import read_points, write_points

#: Map formats by name, and the extensions that select them.
FORMATS = ("text", "npy", "ply", "rosmap", "pcd", "las", "e57")
EXTENSIONS = {
    ".csv": "text", ".tsv": "text", ".txt": "text", ".xyz": "text", ".dat": "text",
    ".npy": "npy", ".ply": "ply", ".yaml": "rosmap", ".yml": "rosmap", ".pgm": "rosmap",
    # LiDAR clouds (the 'lidar' extra): tofmap.io.pcd, las, e57
    ".pcd": "pcd", ".las": "las", ".laz": "las", ".e57": "e57",
}


# -- format choice ---------------------------------------------------------------------
def format_for(path, format: str | None = None) -> str:
    """The map format of `path`: `format` if given, else the one its extension selects.

    See Also
    --------
    read_map, write_map : read and write by this choice.

    Examples
    --------
    >>> format_for("scan.PLY"), format_for("office.yaml"), format_for("cloud.bin", "npy")
    ('ply', 'rosmap', 'npy')
    >>> format_for("survey.laz"), format_for("slam.pcd")
    ('las', 'pcd')
    >>> format_for("map.las3")
    Traceback (most recent call last):
        ...
    ValueError: map.las3: cannot tell the map format from the extension '.las3'; use one of ...
    """
    if format is not None:
        if format not in FORMATS:
            raise ValueError(f"{shown(path)}: unknown map format {shown(repr(format))}; use one of "
                             f"{', '.join(FORMATS)}")
        return format
    ext = Path(path).suffix.lower()
    if ext not in EXTENSIONS:
        raise ValueError(
            f"{shown(path)}: cannot tell the map format from the extension "
            f"{shown(repr(ext or '(none)'))}; "
            f"use one of {', '.join(sorted(EXTENSIONS))} or name the format"
        )
    return EXTENSIONS[ext]


def read_map(path, format: str | None = None, dims: int | None = None) -> np.ndarray:
    """Read a point map file, Section 2 of Barshan (2008): the point set P or Q.

    Parameters
    ----------
    path : str or Path
        The file; see the module docstring for the formats.
    format : {"text", "npy", "ply", "rosmap", "pcd", "las", "e57"}, optional
        Overrides the choice by extension.
    dims : {2, 3}, optional
        2 keeps only x and y of a 3-D map (its projection on the floor plane, e.g. a PLY
        cloud to compare with a 2-D map); 3 requires 3-D points. Default: as in the file.

    Returns
    -------
    ndarray, shape (N, 2) or (N, 3), float
        Finite coordinates, N >= 1, in the file's units (metres for ROS maps).

    See Also
    --------
    write_map : the other way.
    read_text, read_npy, read_ply, rosmap.read_ros_map : one format each.
    metrics.compare : the criteria between two maps read this way.

    Examples
    --------
    A text map with a comment, a header and semicolons, read in 3-D and as its floor plan:

    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = Path(tmp) / "map.csv"
    ...     _ = path.write_text("# a 3-D scan\\nx;y;z\\n0.5;1.0;0.2\\n1.5;2.0;0.2\\n")
    ...     read_map(path).tolist(), read_map(path, dims=2).tolist()
    ([[0.5, 1.0, 0.2], [1.5, 2.0, 0.2]], [[0.5, 1.0], [1.5, 2.0]])
    """
    readers = {"text": read_text, "npy": read_npy, "ply": read_ply, "rosmap": read_ros_map,
               "pcd": read_pcd, "las": read_las, "e57": read_e57}
    fmt = format_for(path, format)
    points = readers[fmt](path)
    if dims is not None:
        if dims not in (2, 3):
            raise ValueError(f"{shown(path)}: dims must be 2 or 3, got {dims!r}")
        if points.shape[1] < dims:
            raise ValueError(f"{shown(path)}: the map is {points.shape[1]}-D, cannot read it as {dims}-D")
        points = np.ascontiguousarray(points[:, :dims])
    return points


# -- text ------------------------------------------------------------------------------
def read_text(path) -> np.ndarray:
    """Points from a text table: 2 or 3 numeric columns, optional header, ``#`` comments.

    The separator (comma, semicolon, tab or white space) is taken from the first data line;
    a first line with a field that is not a number (after a byte-order mark and quotes are
    stripped) is a header and is skipped. Parsed by pandas' C parser; a failure is explained
    with its line and column (`tofmap.io.text`).

    See Also
    --------
    write_text : the other way.

    Examples
    --------
    White space as separator, no header; then a bad cell, named by its line and column:

    >>> import tempfile
    >>> tmp = tempfile.TemporaryDirectory()
    >>> path = Path(tmp.name) / "walls.txt"
    >>> _ = path.write_text("0.0 1.0\\n0.5  1.0\\n")
    >>> read_text(path).tolist()
    [[0.0, 1.0], [0.5, 1.0]]
    >>> _ = path.write_text("x,y\\n0.0,1.0\\n0.5,n/a\\n")
    >>> read_text(path)
    Traceback (most recent call last):
        ...
    tofmap.errors.FormatError: .../walls.txt: line 3, column 2 holds the non-numeric value 'n/a'
    >>> tmp.cleanup()
    """
    return read_points(path)


def write_text(path, points, sep: str = ",") -> Path:
    """Write points as a text table with a header ``x,y[,z]`` (shortest lossless floats).

    See Also
    --------
    read_text : reads it back, exactly.
    write_map : chooses the format (and the separator of ``.tsv``) by extension.

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = write_text(Path(tmp) / "map.csv", [(0.1, 0.2), (1.0, 2.0)])
    ...     print(path.read_text(), end="")
    ...     read_text(path).tolist() == [[0.1, 0.2], [1.0, 2.0]]
    x,y
    0.1,0.2
    1.0,2.0
    True
    """
    P = as_points(points, name=shown(path))
    with atomic_path(path) as tmp:
        write_points(tmp, P, sep)
    return Path(path)


# -- npy -------------------------------------------------------------------------------
def _npy_header(path):
    """(shape, dtype, data offset) from a .npy header, checked against the file's size before
    a byte of data is read: a header may claim any shape."""
    size = path.stat().st_size
    with open(path, "rb") as fh:
        try:
            version = np.lib.format.read_magic(fh)
            if version == (1, 0):
                shape, _, dtype = np.lib.format.read_array_header_1_0(fh)
            elif version == (2, 0):
                shape, _, dtype = np.lib.format.read_array_header_2_0(fh)
            else:
                raise ValueError(f"unsupported .npy version {version}")
        except (ValueError, OSError, EOFError, SyntaxError, TypeError, TokenError, RecursionError,
                MemoryError) as exc:  # numpy parses the header as a Python literal
            text = " ".join(str(exc).split()) or type(exc).__name__
            raise FormatError(f"{shown(path)}: not a readable .npy array ({shown(clip(text))})") from None
        offset = fh.tell()
    if dtype.hasobject or not (np.issubdtype(dtype, np.number) or dtype == bool):
        raise FormatError(f"{shown(path)}: the .npy array holds {dtype}, not numbers")
    if len(shape) != 2 or shape[1] not in (2, 3):
        raise FormatError(f"{shown(path)}: expected an array of shape (N, 2) or (N, 3), the header"
                          f" says {len(shape)}-D shape {tuple(shape)}")
    check_limit("points", int(shape[0]), path, "the map's points")
    need = int(shape[0]) * int(shape[1]) * dtype.itemsize
    if offset + need > size:
        raise FormatError(f"{shown(path)}: the header claims shape {tuple(shape)} ({need:,} bytes of"
                          f" data) but the file holds {max(size - offset, 0):,}: truncated or crafted")
    return shape, dtype, offset


def read_npy(path) -> np.ndarray:
    """Points from a NumPy ``.npy`` file holding one (N, 2) or (N, 3) numeric array (never a
    pickle; the header is checked against the file size first).

    See Also
    --------
    write_npy : the other way.

    Examples
    --------
    Integers (pixel indices, say) are read as floats:

    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     np.save(Path(tmp) / "px.npy", np.array([[3, 4], [5, 6]]))
    ...     read_npy(Path(tmp) / "px.npy").tolist()
    [[3.0, 4.0], [5.0, 6.0]]
    """
    path = existing(path)
    if path.stat().st_size == 0:
        raise FormatError(f"{shown(path)}: the file is empty")
    with open(path, "rb") as fh:
        if fh.read(4) == b"PK\x03\x04":  # a .npz renamed .npy
            raise FormatError(f"{shown(path)}: is an .npz archive, expected one .npy array")
    _npy_header(path)
    try:
        arr = np.load(path, allow_pickle=False)
    except (ValueError, OSError, EOFError, SyntaxError, TypeError, TokenError) as exc:
        raise FormatError(f"{shown(path)}: not a readable .npy array ({shown(exc)})") from None
    return as_points(arr, name=shown(path))


def write_npy(path, points) -> Path:
    """Write points as a ``.npy`` array (float64, lossless).

    See Also
    --------
    read_npy : reads it back.

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = write_npy(Path(tmp) / "map.npy", [(0.1, 0.2, 0.3)])
    ...     np.load(path).dtype, read_npy(path).tolist()
    (dtype('float64'), [[0.1, 0.2, 0.3]])
    """
    P = as_points(points, name=shown(path))
    with atomic_path(path) as tmp, open(tmp, "wb") as fh:
        np.save(fh, P, allow_pickle=False)
    return Path(path)


# -- dispatch --------------------------------------------------------------------------
def output_plan(path, format: str | None = None, inputs=()) -> OutputPlan:
    """The files `write_map(path)` writes (a ROS map: NAME.yaml and its NAME.pgm), checked
    (`OutputPlan.check`) against `inputs` and what already exists, before any work is done.

    See Also
    --------
    write_map : writes them.
    files.OutputPlan : the checks.

    Examples
    --------
    >>> import tempfile
    >>> tmp = tempfile.TemporaryDirectory()
    >>> [target.name for target, *_ in output_plan(Path(tmp.name) / "room.yaml").targets]
    ['room.yaml', 'room.pgm']
    >>> mine = write_text(Path(tmp.name) / "in.csv", [(0.0, 0.0)])
    >>> output_plan(mine, inputs=[mine])
    Traceback (most recent call last):
        ...
    tofmap.errors.OutputError: .../in.csv: is also an input of this command; write the ...
    >>> tmp.cleanup()
    """
    fmt = format_for(path, format)
    if fmt == "rosmap":
        return _ros_outputs(path, inputs).check()
    plan = OutputPlan(tuple(inputs))
    plan.add(path)
    return plan.check()


def write_map(path, points, format: str | None = None) -> Path:
    """Write points in the format chosen by the extension of `path` (or `format`).

    Text files get a header ``x,y[,z]`` (tab-separated for ``.tsv``); ROS maps use a 5 cm grid
    (call `write_ros_map` for another resolution).

    See Also
    --------
    read_map : reads every one of them back.
    output_plan : the files it will write, checked before the work.

    Examples
    --------
    One map in every format; each reads back (the ROS map as its occupied cells' centres):

    >>> import tempfile
    >>> points = [(0.025, 0.025), (0.075, 0.025)]  # the centres of two 5 cm cells
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     for name in ("map.csv", "map.tsv", "map.npy", "map.ply", "map.yaml"):
    ...         _ = write_map(Path(tmp) / name, points)
    ...     print(sorted(p.name for p in Path(tmp).iterdir()))
    ...     print({p.name: np.allclose(read_map(p), points) for p in sorted(Path(tmp).iterdir())
    ...            if p.suffix != ".pgm"})
    ['map.csv', 'map.npy', 'map.pgm', 'map.ply', 'map.tsv', 'map.yaml']
    {'map.csv': True, 'map.npy': True, 'map.ply': True, 'map.tsv': True, 'map.yaml': True}
    """
    fmt = format_for(path, format)
    if fmt == "text":
        return write_text(path, points, sep="\t" if Path(path).suffix.lower() == ".tsv" else ",")
    if fmt == "npy":
        return write_npy(path, points)
    if fmt == "ply":
        return write_ply(path, points)
    lidar = {"pcd": write_pcd, "las": write_las, "e57": write_e57}
    if fmt in lidar:
        return lidar[fmt](path, points)
    return write_ros_map(path, points)


__all__ = ["FORMATS", "EXTENSIONS", "format_for", "read_map", "write_map", "output_plan",
           "read_text", "write_text", "read_npy", "write_npy", "read_ply", "write_ply",
           "read_pcd", "write_pcd", "read_las", "write_las", "read_e57", "write_e57"]
