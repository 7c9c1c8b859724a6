"""Input checks shared by every public function that takes point maps.

One place decides what a valid map is, so that `metrics`, `grid` and `io` give the same
clear message for the same problem; the kinds of problem, one exception type each, are in
`tofmap.errors` (imported here too, where the library has always had them).
"""
from __future__ import annotations

import reprlib

import numpy as np

from .errors import (EmptyMapError, FormatError, InputError, InputWarning, LimitError,  # noqa: F401
                     MissingExtraError, NotAFileError, OutputError, UnitError)


#: How a value read from a file is shown in a message: a few elements of a list, the start
#: of a long string (a YAML value may alias a hundred million strings; its repr() would be
#: gigabytes).
_BRIEF = reprlib.Repr()  # (Python 3.11's takes no keywords)
for _key, _value in dict(maxlevel=2, maxtuple=4, maxlist=4, maxarray=4, maxdict=4, maxset=4,
                         maxfrozenset=4, maxdeque=4, maxstring=60, maxlong=40, maxother=60).items():
    setattr(_BRIEF, _key, _value)


def shown(text) -> str:
    """`text` with every non-printable character escaped (``\\x1b``, ``\\n``), so that names
    read from a file or given by a user never reach the terminal raw (re-exported by
    `tofmap.io.files`; here, below everything, so that an error can be shown even when the
    heavier modules could not be loaded).

    Examples
    --------
    >>> print(shown("a\\x1bb.csv"))
    a\\x1bb.csv
    """
    text = str(text)
    if text.isprintable():
        return text
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)



def brief(value) -> str:
    """A short repr of `value` for a message, never longer than about 200 characters, with
    non-printable characters escaped (as repr escapes them).

    Examples
    --------
    >>> brief(["m"] * 10**8), len(brief("a" * 10**6))
    ("['m', 'm', 'm', 'm', ...]", 60)
    >>> print(brief("\\x1b[31mred"))
    '\\x1b[31mred'
    """
    text = _BRIEF.repr(value)
    return text if len(text) <= 200 else text[:197] + "..."


def clip(text: str, limit: int = 300) -> str:
    """`text` cut to `limit` characters, saying how long it was: for the text of another
    library's exception inside one of our messages.

    Examples
    --------
    >>> clip("x" * 30, 10)
    'xxxxxxxxxx ... (30 characters)'
    """
    text = str(text)
    return text if len(text) <= limit else f"{text[:limit]} ... ({len(text):,} characters)"


def exact_float64(arr: np.ndarray, name: str) -> None:
    """ValueError when some value of an integer or extended-precision array has no exact
    float64: integers beyond 2^53 (2^53 + 1 is no float64) and long doubles would be
    rounded without a word, so that points 512 apart near 2^62 became 0 apart.

    Examples
    --------
    >>> exact_float64(np.array([2**53, 2**62 + 512]), "P")
    Traceback (most recent call last):
        ...
    ValueError: P: 1 value(s) that float64 cannot hold exactly (first 4611686018427388416 at flat index 1, ...
    >>> exact_float64(np.array([2**62, -3]), "P")  # powers of two and small integers are exact
    """
    if arr.dtype.kind in "iu" and arr.dtype.itemsize > 4 and arr.size:
        f = arr.astype(np.float64)
        limit = 2.0 ** (63 if arr.dtype.kind == "i" else 64)
        big = np.abs(f) >= limit  # rounded up past the integer type: surely not exact
        back = np.where(big, 0, f).astype(arr.dtype)
        bad = big | (back != arr)
    elif arr.dtype.kind in "fc" and np.finfo(arr.dtype).nmant > 52 and arr.size:
        with np.errstate(over="ignore", invalid="ignore"):
            f = arr.astype(np.float64)
            bad = (f.astype(arr.dtype) != arr) & ~np.isnan(arr)
    else:
        return
    if bad.any():
        i = int(np.flatnonzero(bad.reshape(-1))[0])
        value = arr.reshape(-1)[i]
        raise ValueError(f"{name}: {int(bad.sum())} value(s) that float64 cannot hold exactly "
                         f"(first {value} at flat index {i}, would be {float(value)!r}); "
                         "convert them to float64 first if rounding is meant")


def as_points(points, name: str = "points", min_points: int = 1) -> np.ndarray:
    """Return `points` as a float array of shape (N, 2) or (N, 3), or raise ValueError.

    The message names the argument and the problem: non-numeric values, wrong number of
    dimensions, wrong number of columns, too few points, NaN or infinite coordinates.

    Examples
    --------
    A list of pairs becomes an (N, 2) float array; a NaN is named by its row:

    >>> as_points([(0, 1), (2, 3)]).tolist()
    [[0.0, 1.0], [2.0, 3.0]]
    >>> as_points([(0, 1), (2, float("nan"))], "map.csv")
    Traceback (most recent call last):
    ValueError: map.csv: 1 point(s) have NaN or infinite coordinates (first at row 1)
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
        raise EmptyMapError(f"{name}: {what}; at least {min_points} point(s) needed")
    exact_float64(arr, name)
    arr = arr.astype(np.float64, copy=False)
    bad = ~np.isfinite(arr).all(axis=1)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise ValueError(
            f"{name}: {int(bad.sum())} point(s) have NaN or infinite coordinates (first at row {i})"
        )
    return arr


def as_point_pair(P, Q, names=("P", "Q")) -> tuple[np.ndarray, np.ndarray]:
    """Check two maps and that they live in the same space (both 2-D or both 3-D).

    Examples
    --------
    >>> P, Q = as_point_pair([(0, 0)], [(1, 1)])
    >>> P.shape, Q.shape
    ((1, 2), (1, 2))
    >>> as_point_pair([(0, 0)], [(1, 1, 1)], names=("map.csv", "laser.ply"))
    Traceback (most recent call last):
    ValueError: map.csv is 2-D but laser.ply is 3-D: both maps must be 2-D or both 3-D
    """
    P = as_points(P, names[0])
    Q = as_points(Q, names[1])
    if P.shape[1] != Q.shape[1]:
        raise ValueError(
            f"{names[0]} is {P.shape[1]}-D but {names[1]} is {Q.shape[1]}-D: "
            "both maps must be 2-D or both 3-D"
        )
    return P, Q


def positive(value, name: str) -> float:
    """Return `value` as a float if it is finite and > 0, else raise ValueError.

    Examples
    --------
    >>> positive("0.01", "pixel_size")
    0.01
    >>> positive(0, "pixel_size")
    Traceback (most recent call last):
    ValueError: pixel_size must be a finite number > 0, got 0
    """
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {brief(value)}") from None
    if not np.isfinite(v) or v <= 0:
        raise ValueError(f"{name} must be a finite number > 0, got {brief(value)}")
    return v


def flag(value, name: str) -> bool:
    """A yes/no setting: True/False, 1/0 or the words true/false, yes/no, on/off (any case);
    anything else ("maybe", 2, a list) is a FormatError rather than a guess.

    Examples
    --------
    >>> flag("Yes", "negate"), flag(0, "negate"), flag(" off ", "negate")  # any case, spaces
    (True, False, False)
    >>> flag("maybe", "negate")
    Traceback (most recent call last):
    tofmap.errors.FormatError: negate must be true or false, got 'maybe'
    """
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)) and value in (0, 1):
        return bool(value)
    if isinstance(value, str):
        word = value.strip().lower()
        if word in ("true", "yes", "on", "1"):
            return True
        if word in ("false", "no", "off", "0"):
            return False
    raise FormatError(f"{name} must be true or false, got {brief(value)}")


def whole_number(value, name: str) -> int:
    """An integer setting (``version: 1``); 1.0 is accepted, 1.5, "abc", [1] and True are not.

    Examples
    --------
    >>> whole_number(1.0, "version"), whole_number(" 2 ", "version")
    (1, 2)
    >>> whole_number(1.5, "version")  # never rounded
    Traceback (most recent call last):
    tofmap.errors.FormatError: version must be an integer, got 1.5
    """
    if isinstance(value, (bool, np.bool_)):
        raise FormatError(f"{name} must be an integer, got {brief(value)}")
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)) and np.isfinite(value) and float(value).is_integer():
        return int(value)
    if isinstance(value, str):
        try:
            return int(value.strip())
        except ValueError:
            pass
    raise FormatError(f"{name} must be an integer, got {brief(value)}")


def integer_ids(values, name: str) -> np.ndarray:
    """Integer identifiers (sensor ids) as int64; 0.7 or NaN is a FormatError, never truncated.

    Examples
    --------
    >>> integer_ids([3, 4.0, "5"], "sensor").tolist()
    [3, 4, 5]
    >>> integer_ids([1, 0.7], "sensor")  # never truncated to 0
    Traceback (most recent call last):
    tofmap.errors.FormatError: sensor must hold integers, got 0.7 (row 2)
    """
    arr = np.asarray(values)
    if np.iscomplexobj(arr):
        raise FormatError(f"{name} must hold integers, got complex values")
    if arr.size and not np.issubdtype(arr.dtype, np.integer):
        try:
            f = arr.astype(np.float64)
        except (TypeError, ValueError):
            raise FormatError(f"{name} must hold integers, got non-numeric values") from None
        bad = ~np.isfinite(f) | (f != np.round(f)) | (np.abs(f) > 2**53)
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            value = arr.flat[i].item() if hasattr(arr.flat[i], "item") else arr.flat[i]
            raise FormatError(f"{name} must hold integers, got {brief(value)} (row {i + 1})")
        arr = f
    return arr.astype(np.int64)


def real_array(values, name: str) -> np.ndarray:
    """`values` as a float64 array of real numbers, or ValueError naming `name`: complex
    numbers (whose imaginary part float64 would drop), strings, objects that are not numbers,
    and integers or long doubles that float64 cannot hold exactly are refused, never
    converted silently. Booleans are 1.0 and 0.0.

    Examples
    --------
    >>> real_array([1, 2.5], "los").tolist()
    [1.0, 2.5]
    >>> real_array([1 + 1j], "los")
    Traceback (most recent call last):
        ...
    ValueError: los: must hold real numbers, got complex values
    >>> real_array(["0.1"], "los")
    Traceback (most recent call last):
        ...
    ValueError: los: must hold real numbers, got dtype <U3
    """
    try:
        arr = np.asarray(values)
        if arr.dtype == object:  # numbers held as objects: look at what they are
            arr = np.asarray(arr.tolist())
    except (TypeError, ValueError) as exc:  # ragged nested lists
        raise ValueError(f"{name}: cannot be read as an array of numbers ({brief(str(exc))})") from None
    if np.iscomplexobj(arr):
        raise ValueError(f"{name}: must hold real numbers, got complex values")
    if not (np.issubdtype(arr.dtype, np.number) or arr.dtype == bool):
        raise ValueError(f"{name}: must hold real numbers, got dtype {arr.dtype}")
    exact_float64(arr, name)
    return arr.astype(np.float64)


_TRUE, _FALSE = ("true", "yes", "on", "1", "1.0"), ("false", "no", "off", "0", "0.0")


def flags(values, name: str) -> np.ndarray:
    """Yes/no values as a bool array: True/False, 1/0 or the words of `flag` (true/false,
    yes/no, on/off, any case). Anything else ("maybe", 2, NaN) is a ValueError, never read
    as True the way ``bool("no")`` is.

    Examples
    --------
    >>> flags(["no", "Yes", 1, False], "echo").tolist()
    [False, True, True, False]
    >>> flags(["nope"], "echo")
    Traceback (most recent call last):
        ...
    ValueError: echo: must hold true/false or 1/0, got 'nope' (row 0)
    """
    arr = np.asarray(values)
    if arr.dtype == bool:
        return arr.copy()
    if np.issubdtype(arr.dtype, np.number) and not np.iscomplexobj(arr):
        bad = (arr != 0) & (arr != 1)
        true = arr == 1
    else:
        text = np.char.lower(np.char.strip(arr.astype(str)))
        true = np.isin(text, _TRUE)
        bad = ~(true | np.isin(text, _FALSE))
    if bad.any():
        i = int(np.flatnonzero(bad.reshape(-1))[0])
        raise ValueError(f"{name}: must hold true/false or 1/0, got {brief(arr.reshape(-1)[i].item())}"
                         f" (row {i})")
    return np.asarray(true, dtype=bool)


#: Largest |angle| a radian column may hold (a full turn); beyond it the values are degrees.
TWO_PI = 2 * np.pi
#: Median range above which sonar ranges are surely not metres, m: the longest sonars in
#: use reach about 10 m (the Polaroid 6500 about 10.7 m), so a median of 50 m is 5 times any
#: sonar's reach and is the millimetre or centimetre values of a log in another unit.
SONAR_MEDIAN_LIMIT = 50.0


def radians(values, name: str, hint: str = "", unwrapped: bool = False) -> np.ndarray:
    """Angles that must be radians: UnitError when they are surely degrees.

    A mounting angle beyond 2 pi is degrees, surely. Headings and lines of sight of a run may
    be unwrapped (a robot that turned twice has headings up to 4 pi, as the simulated room
    run has up to 3 pi), so for them (`unwrapped`) it takes most values beyond 2 pi (the
    median |angle|): a run does not spend most of its time past a full turn, while angles in
    degrees mostly exceed 6.28.

    Examples
    --------
    Mounting angles of 0 and 1.57 rad pass; 0 and 90 are degrees:

    >>> radians([0.0, 1.57], "mount").tolist()
    [0.0, 1.57]
    >>> radians([0.0, 90.0], "mount")
    Traceback (most recent call last):
    tofmap.errors.UnitError: mount holds angles up to 90, beyond 2 pi: degrees, not radians?
    """
    a = np.asarray(values, dtype=float)
    finite = np.abs(a[np.isfinite(a)])
    if not finite.size or finite.max() <= TWO_PI + 1e-9:
        return a
    if unwrapped and float(np.median(finite)) <= TWO_PI:
        return a
    raise UnitError(f"{name} holds angles up to {float(finite.max()):g}, beyond 2 pi: degrees, not "
                    "radians?" + (f" {hint}" if hint else ""))


def sonar_metres(values, name: str, hint: str = "") -> np.ndarray:
    """Sonar ranges that must be metres: a median above `SONAR_MEDIAN_LIMIT` is a UnitError.

    Examples
    --------
    >>> sonar_metres([0.5, 2.0, 9.5], "range").tolist()
    [0.5, 2.0, 9.5]
    >>> sonar_metres([500, 2000, 9500], "range")  # millimetres
    Traceback (most recent call last):
    tofmap.errors.UnitError: range: the median range is 2000, more than 50 m, beyond any sonar's reach: ...metres?
    """
    r = np.asarray(values, dtype=float)
    finite = r[np.isfinite(r)]
    if finite.size and float(np.median(finite)) > SONAR_MEDIAN_LIMIT:
        raise UnitError(f"{name}: the median range is {float(np.median(finite)):g}, more than "
                        f"{SONAR_MEDIAN_LIMIT:g} m, beyond any sonar's reach: millimetres or "
                        "centimetres, not metres?" + (f" {hint}" if hint else ""))
    return r


__all__ = ["shown", "InputError", "FormatError", "NotAFileError", "LimitError", "UnitError", "OutputError",
           "MissingExtraError", "EmptyMapError", "InputWarning", "as_points", "as_point_pair", "positive", "flag",
           "whole_number", "integer_ids", "real_array", "flags", "brief", "clip", "exact_float64",
           "radians", "sonar_metres", "TWO_PI", "SONAR_MEDIAN_LIMIT"]
