"""Input checks shared by every public function that takes point maps.

One place decides what a valid map is, so that `metrics`, `grid` and `io` give the same
clear message for the same problem.
"""
from __future__ import annotations

import numpy as np


def as_points(points, name: str = "points", min_points: int = 1) -> np.ndarray:
    """Return `points` as a float array of shape (N, 2) or (N, 3), or raise ValueError.

    The message names the argument and the problem: non-numeric values, wrong number of
    dimensions, wrong number of columns, too few points, NaN or infinite coordinates.
    """
    try:
        arr = np.asarray(points)
    except (TypeError, ValueError) as exc:  # ragged nested lists
        raise ValueError(f"{name}: cannot be read as an array of coordinates ({exc})") from None
    if arr.dtype == object or not (np.issubdtype(arr.dtype, np.number) or arr.dtype == bool):
        raise ValueError(f"{name}: coordinates must be numeric, got dtype {arr.dtype}")
    if np.issubdtype(arr.dtype, np.complexfloating):
        raise ValueError(f"{name}: coordinates must be real numbers, got complex values")
    if arr.ndim != 2:
        raise ValueError(
            f"{name}: expected an array of shape (N, 2) or (N, 3), got {arr.ndim}-D shape {arr.shape}"
        )
    if arr.shape[1] not in (2, 3):
        raise ValueError(
            f"{name}: expected 2 or 3 coordinates per point, got {arr.shape[1]} (shape {arr.shape})"
        )
    if arr.shape[0] < min_points:
        what = "is empty" if arr.shape[0] == 0 else f"has {arr.shape[0]} point(s)"
        raise ValueError(f"{name}: {what}; at least {min_points} point(s) needed")
    arr = arr.astype(np.float64, copy=False)
    bad = ~np.isfinite(arr).all(axis=1)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise ValueError(
            f"{name}: {int(bad.sum())} point(s) have NaN or infinite coordinates (first at row {i})"
        )
    return arr


def as_point_pair(P, Q, names=("P", "Q")) -> tuple[np.ndarray, np.ndarray]:
    """Check two maps and that they live in the same space (both 2-D or both 3-D)."""
    P = as_points(P, names[0])
    Q = as_points(Q, names[1])
    if P.shape[1] != Q.shape[1]:
        raise ValueError(
            f"{names[0]} is {P.shape[1]}-D but {names[1]} is {Q.shape[1]}-D: "
            "both maps must be 2-D or both 3-D"
        )
    return P, Q


def positive(value, name: str) -> float:
    """Return `value` as a float if it is finite and > 0, else raise ValueError."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    if not np.isfinite(v) or v <= 0:
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
    return v
