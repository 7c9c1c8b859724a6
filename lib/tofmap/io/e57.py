"""E57 point clouds (ASTM E2807; the format of terrestrial laser scanners), read and written
with the optional `pye57` (libE57Format; the ``lidar`` extra).

An E57 file holds one or more scans, each with its own pose; the map is every scan's points
moved by its pose into the file's frame (pye57's ``transform=True``), Cartesian or, for scans
stored in spherical coordinates, converted from range, azimuth and elevation. Coordinates only;
points a scan marks invalid (``cartesianInvalidState`` or ``sphericalInvalidState`` non-zero:
no return) are dropped, as the scanner software does. libE57Format checks every page's CRC
and the XML section, so a damaged or crafted file fails there; each scan's point count (from
the XML) is checked against the points limit before its points are read.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from ..validation import FormatError, InputError, as_points
from .files import atomic_path, check_limit, existing, need, shown


def _fail(path, exc) -> FormatError:
    text = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
    return FormatError(f"{shown(path)}: not a readable E57 file ({shown(text)})")


def _open(path):
    pye57 = need("pye57", path)
    with open(path, "rb") as fh:
        if fh.read(8) != b"ASTM-E57":
            raise FormatError(f"{shown(path)}: not an E57 file (no 'ASTM-E57' signature)")
    try:
        return pye57.E57(str(path))
    except Exception as exc:  # libE57Format raises its own exception types, not ValueErrors
        raise _fail(path, exc) from None


def scan_counts(path) -> list[int]:
    """The point count of each scan of an E57 file, from its XML section.

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     scan_counts(write_e57(Path(tmp) / "tls.e57", [(0.0, 0.0, 1.0), (1.0, 0.0, 1.0)]))
    [2]
    """
    path = existing(path, sized=False)
    e57 = _open(path)
    try:
        return [int(e57.get_header(i).point_count) for i in range(e57.scan_count)]
    except Exception as exc:
        raise _fail(path, exc) from None
    finally:
        e57.close()


def read_scan(path, index: int) -> np.ndarray:
    """The valid points of scan `index` of an E57 file, in the file's frame, (n, 3) float64.

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     read_scan(write_e57(Path(tmp) / "tls.e57", [(0.5, 1.0, 0.25), (1.5, 2.0, 0.25)]), 0).tolist()
    [[0.5, 1.0, 0.25], [1.5, 2.0, 0.25]]
    """
    path = existing(path, sized=False)
    e57 = _open(path)
    try:
        if not 0 <= int(index) < e57.scan_count:
            raise InputError(f"{shown(path)}: has {e57.scan_count} scan(s); there is no scan {index}")
        check_limit("points", int(e57.get_header(index).point_count), path,
                    f"the E57 scan {index}'s points")
        data = e57.read_scan(index, transform=True, ignore_missing_fields=True)
        return np.column_stack([np.asarray(data[k], dtype=np.float64)
                                for k in ("cartesianX", "cartesianY", "cartesianZ")])
    except InputError:
        raise
    except Exception as exc:  # libE57Format and pye57 raise RuntimeError, KeyError, their own
        raise _fail(path, exc) from None
    finally:
        e57.close()


def read_e57(path) -> np.ndarray:
    """Points from an E57 file: every scan's valid points, moved by its pose.

    Needs the ``lidar`` extra (pye57).

    See Also
    --------
    write_e57 : the other way.

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     read_e57(write_e57(Path(tmp) / "tls.e57", [(0.5, 1.0, 0.25), (1.5, 2.0, 0.25)])).tolist()
    [[0.5, 1.0, 0.25], [1.5, 2.0, 0.25]]
    """
    counts = scan_counts(path)
    check_limit("points", sum(counts), path, "the E57 file's points")
    if not counts:
        raise FormatError(f"{shown(path)}: the E57 file holds no scans")
    P = np.concatenate([read_scan(path, i) for i in range(len(counts))])
    return as_points(P, name=shown(path))


def write_e57(path, points) -> Path:
    """Write points as one scan (identity pose) of an E57 file (``cartesianX/Y/Z``; a 2-D map
    gets z = 0).

    pye57 stores the coordinates in single precision: each is rounded to the nearest float32
    (7 significant digits; 0.1 mm at 1 km), and reads back as exactly that value.

    See Also
    --------
    read_e57 : reads it back.

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     read_e57(write_e57(Path(tmp) / "plan.e57", [(0.1, 0.2), (1 / 3, 2.0)]))[:, 2].tolist()
    [0.0, 0.0]
    """
    pye57 = need("pye57", path)
    P = as_points(points, name=shown(path))
    if P.shape[1] == 2:
        P = np.column_stack([P, np.zeros(len(P))])
    with atomic_path(path, suffix=".e57") as tmp:
        tmp.unlink()  # libE57Format creates the file itself
        try:
            with pye57.E57(str(tmp), mode="w") as e57:
                e57.write_scan_raw({k: np.ascontiguousarray(P[:, i]) for i, k in
                                    enumerate(("cartesianX", "cartesianY", "cartesianZ"))})
        except Exception as exc:
            raise FormatError(f"{shown(path)}: cannot write the E57 file ({shown(exc)})") from None
    return Path(path)


__all__ = ["scan_counts", "read_scan", "read_e57", "write_e57"]
