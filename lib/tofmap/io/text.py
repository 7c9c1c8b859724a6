"""Text tables, read fast and explained carefully.

Every text input (a point map, a readings CSV, the tables of a sonar log) is parsed by
pandas' C parser straight into float64 (a million rows in well under a second). Only when
that fails is the file read again, line by line, by a careful parser whose one job is to say
what is wrong and where: "line 3, column 2 holds the non-numeric value 'abc'". Both accept
the same numbers (`NUMBER`), so the careful parser never finds fault with a file the fast one
took, and never misses one it refused.

A point-map table (`read_points`) has 2 or 3 numeric columns separated by commas,
semicolons, tabs or white space (taken from the first data line), ``#`` comments and blank
lines, and an optional header: the first data line is a header when one of its fields, after
a byte-order mark and quotes are stripped, is not a number. So ``"1","2"`` is data and a
BOM-prefixed ``1,2`` is data, never a header silently skipped.
"""
from __future__ import annotations

import math
import os
import re
import warnings

import numpy as np
import pandas as pd

from ..validation import FormatError, as_points, brief, clip, exact_float64
from .files import LIMITS, check_limit, existing, shown
from .lines import MAX_COLUMNS, content, first_content, line_count

#: A number as the C parser reads it (and the careful parser checks it): decimal, optional
#: exponent, or inf/infinity/nan in any case, with an optional sign.
NUMBER = re.compile(r"[+-]?(?:(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?|inf(?:inity)?|nan)", re.I)
_NAN = ["nan", "NaN", "NAN", "-nan", "+nan", "-NaN", "+NaN"]
#: An integer written without a point or an exponent, of 16 digits or more: the only tokens
#: whose value float64 may not hold exactly although the writer meant it exactly (from
#: 2^53 = 9007199254740992 on, not every integer is a float64).
_LONG_INTEGER = re.compile(rb"(?<![\w.+-])[+-]?\d{16,}(?![\w.])")
_INTEGER = re.compile(r"[+-]?\d+")


def is_number(token: str) -> bool:
    """Whether `token` is a number as both parsers read it (`NUMBER`): no thousands
    separators, no decimal comma.

    Examples
    --------
    >>> [is_number(t) for t in ("1e-3", "+inf", "NaN", ".5", "1,5", "abc", "")]
    [True, True, True, True, False, False, False]
    """
    return NUMBER.fullmatch(token) is not None


def _strip(token: str) -> str:
    token = token.strip()
    if len(token) >= 2 and token[0] == token[-1] and token[0] in "\"'":
        token = token[1:-1].strip()
    return token


def _delimiter(line: str) -> str:
    for sep in (",", ";", "\t"):
        if sep in line:
            return sep
    return r"\s+"


def _split(line: str, sep: str) -> list[str]:
    line = line.split("#", 1)[0]
    parts = line.split() if sep == r"\s+" else line.split(sep)
    return [_strip(t) for t in parts]


def _explain(path, sep: str, header: bool, columns_hint=None, fallback: str = "") -> FormatError:
    """Read the file line by line and describe its first problem (the careful parser)."""
    data = content(path)
    if header:
        next(data, None)
    width = None
    for no, text in data:
        tokens = _split(text, sep)
        if width is None:
            width = len(tokens)
            if columns_hint is not None and width not in columns_hint:
                return FormatError(f"{shown(path)}: expected 2 or 3 columns (x, y[, z]), got {width}")
        elif len(tokens) != width:
            return FormatError(f"{shown(path)}: line {no} has {len(tokens)} columns, expected "
                               f"{width} like the first data line")
        for col, token in enumerate(tokens, 1):
            if not is_number(token):
                what = "an empty cell" if token == "" else f"the non-numeric value {brief(token)}"
                return FormatError(f"{shown(path)}: line {no}, column {col} holds {what}")
    return FormatError(f"{shown(path)}: cannot parse the table ({shown(clip(fallback))})")


def _data_line(path, header: bool, row: int) -> int:
    """The line number of data row `row` (0-based, after the header)."""
    for i, (no, _) in enumerate(content(path)):
        if i == row + int(header):
            return no
    return row + 1


def _exact_integers(path, header: bool, rows, split) -> None:
    """FormatError at the first integer token of the data rows `rows` (0-based, after the
    header) that float64 cannot hold exactly (beyond 2^53, 2^53 + 1 is no float64): it would
    be rounded without a word. Called only when a parsed value reaches 2^53, and the file is
    first searched in C for any integer of 16 digits or more."""
    with open(path, "rb") as fh:
        tail = b""
        while chunk := fh.read(16 * 1024**2):
            if _LONG_INTEGER.search(tail + chunk):  # (tail: a token split between two reads)
                break
            tail = chunk[-32:]
        else:
            return
    rows = set(int(r) for r in rows)
    for i, (no, text) in enumerate(content(path)):
        if i - int(header) not in rows:
            continue
        for col, token in enumerate(split(text), 1):
            if _INTEGER.fullmatch(token) and len(token.lstrip("+-")) >= 16:
                value = float(token)
                if math.isfinite(value) and int(token) != int(value):
                    raise FormatError(f"{shown(path)}: line {no}, column {col} holds the integer "
                                      f"{brief(token)[1:-1]}, which float64 cannot hold exactly (it "
                                      f"would be read as {value!r}); write it as a float if "
                                      "rounding is meant")


def read_points(path) -> np.ndarray:
    """Points from a text table: 2 or 3 numeric columns, optional header, ``#`` comments.

    Raises FormatError naming the line and column of the first bad cell, or the line of the
    first row of another length; `LimitError` beyond ``LIMITS.points`` rows. Every line
    ending is read (``\\n``, ``\\r\\n``, ``\\r``); an integer beyond 2^53 that float64 cannot
    hold exactly is an error, never rounded.

    See Also
    --------
    maps.read_text : the same, as the map reader of ``.csv`` and the other text extensions.
    write_points : the other way.

    Examples
    --------
    Quoted numbers after a byte-order mark are data, not a header; a row of another length is
    named by its line:

    >>> import tempfile
    >>> from pathlib import Path
    >>> tmp = tempfile.TemporaryDirectory()
    >>> path = Path(tmp.name) / "map.csv"
    >>> _ = path.write_text('\\ufeff"1","2"\\n3,4\\n', encoding="utf-8")
    >>> read_points(path).tolist()
    [[1.0, 2.0], [3.0, 4.0]]
    >>> _ = path.write_text("x,y\\n1,2\\n3,4,5\\n")
    >>> read_points(path)
    Traceback (most recent call last):
        ...
    tofmap.errors.FormatError: .../map.csv: line 3 has 3 columns, expected 2 like the first data line
    >>> _ = path.write_text("x,y\\n9007199254740993,0\\n")
    >>> read_points(path)
    Traceback (most recent call last):
        ...
    tofmap.errors.FormatError: .../map.csv: line 2, column 1 holds the integer 9007199254740993, which float64 cannot hold exactly ...
    >>> tmp.cleanup()
    """
    path = existing(path)
    size = os.path.getsize(path)
    if size > 64 * 1024**2:  # count rows before spending memory on them
        check_limit("points", line_count(path) - 1, path, "the table's rows")
    first_no, first = first_content(path)
    if first is None:
        raise FormatError(f"{shown(path)}: the file is empty (no data lines)")
    sep = _delimiter(first)
    tokens = _split(first, sep)
    if len(tokens) not in (2, 3):  # known before any parsing: a line may hold a million fields
        raise FormatError(f"{shown(path)}: expected 2 or 3 columns (x, y[, z]), got {len(tokens)} "
                          f"on line {first_no}")
    header = not all(is_number(t) for t in tokens)
    skip = first_no if header else first_no - 1
    try:
        df = pd.read_csv(path, sep=sep, header=None, skiprows=skip, comment="#", dtype=np.float64,
                         engine="c", skip_blank_lines=True, skipinitialspace=True, na_filter=True,
                         keep_default_na=False, na_values=_NAN, encoding="utf-8")
    except pd.errors.EmptyDataError:
        raise FormatError(f"{shown(path)}: the file has a header line but no data lines") from None
    except (ValueError, UnicodeDecodeError, pd.errors.ParserError, OverflowError) as exc:
        # ParserError is a ValueError: every failure of the fast parser comes here
        raise _explain(path, sep, header, (2, 3), str(exc).splitlines()[0] if str(exc) else "") from None
    if len(df) == 0:
        raise FormatError(f"{shown(path)}: the file has a header line but no data lines")
    if df.shape[1] not in (2, 3):
        raise FormatError(f"{shown(path)}: expected 2 or 3 columns (x, y[, z]), got {df.shape[1]}")
    check_limit("points", len(df), path, "the map's points")
    values = df.to_numpy(dtype=np.float64)
    bad = ~np.isfinite(values).all(axis=1)
    if bad.any():
        line = _data_line(path, header, int(np.flatnonzero(bad)[0]))
        raise FormatError(f"{shown(path)}: {int(bad.sum())} point(s) have NaN or infinite coordinates"
                          f" (first on line {line})")
    big = (np.abs(values) >= 2.0**53).any(axis=1)
    if big.any():
        _exact_integers(path, header, np.flatnonzero(big), lambda text: _split(text, sep))
    return as_points(values, name=shown(path))


def _csv_fields(text: str) -> list[str]:
    import csv

    line = text.split("#", 1)[0] if "#" in text else text
    return [f.strip() for f in next(csv.reader([line], skipinitialspace=True), [])]


def _header(path, what: str) -> list[str]:
    """The column names of a table's header line, checked before pandas reads the table:
    at most `MAX_COLUMNS`, no two alike once surrounding spaces are stripped (pandas would
    rename one "range_m.1" and a reader would take the wrong one)."""
    no, text = first_content(path)
    if text is None:
        raise FormatError(f"{shown(path)}: the file is empty")
    names = _csv_fields(text)
    if len(names) > MAX_COLUMNS:
        raise FormatError(f"{shown(path)}: the {what}'s header (line {no}) has {len(names):,} "
                          f"columns, more than {MAX_COLUMNS:,}")
    seen = {}
    for i, name in enumerate(names, 1):
        if name in seen:
            raise FormatError(f"{shown(path)}: columns {seen[name]} and {i} of the header (line {no}) "
                              f"are both named {brief(name)}")
        seen[name] = i
    return names


def read_table(path, what: str = "table") -> pd.DataFrame:
    """A CSV table with a header line of column names (readings, sonar-log tables).

    Numbers become float or int columns, anything else stays text (for the caller to check);
    ragged rows (shorter or longer than the header: never shifted into an index) and
    undecodable bytes are a FormatError naming the line, and so are two columns of one name
    and integers that float64 cannot hold exactly in a column that is not an ``..._id``;
    `LimitError` beyond ``LIMITS.readings`` rows. A header line alone gives a table of no rows
    with float columns. Every line ending is read (``\\n``, ``\\r\\n``, ``\\r``).

    See Also
    --------
    readings_csv.read_readings, sonarlog.read_log, robots.read_mountings : read theirs by it.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> tmp = tempfile.TemporaryDirectory()
    >>> path = Path(tmp.name) / "ranges.csv"
    >>> _ = path.write_text("t, sensor_id, range\\n0.0, 1, 0.80\\n0.1, 2, 6.50\\n")
    >>> table = read_table(path, "ranges table")
    >>> list(table.columns), table["sensor_id"].tolist(), table["range"].tolist()
    (['t', 'sensor_id', 'range'], [1, 2], [0.8, 6.5])
    >>> _ = path.write_text("t,sensor_id,range\\n0.0,1\\n")
    >>> read_table(path)
    Traceback (most recent call last):
        ...
    tofmap.errors.FormatError: .../ranges.csv: line 2 has 2 columns, expected 3 like the header
    >>> _ = path.write_text("t,sensor_id,range\\n0.0,1,0.8,9\\n0.1,2,6.5,9\\n")
    >>> read_table(path)
    Traceback (most recent call last):
        ...
    tofmap.errors.FormatError: .../ranges.csv: line 2 has 4 columns, expected 3 like the header
    >>> tmp.cleanup()
    """
    path = existing(path)
    size = os.path.getsize(path)
    if size > 64 * 1024**2:
        check_limit("readings", line_count(path) - 1, path, f"the {what}'s rows")
    names = _header(path, what)
    try:
        with warnings.catch_warnings():
            # with index_col=False, a row longer than the header is cut with a warning
            warnings.simplefilter("error", pd.errors.ParserWarning)
            df = pd.read_csv(path, comment="#", skipinitialspace=True, engine="c", encoding="utf-8",
                             skip_blank_lines=True, index_col=False)
    except pd.errors.EmptyDataError:
        raise FormatError(f"{shown(path)}: the file is empty") from None
    except UnicodeDecodeError:
        for _ in content(path):  # raises naming the line
            pass
        raise FormatError(f"{shown(path)}: not UTF-8 text") from None
    except pd.errors.ParserWarning:
        _ragged_rows(path, len(names))
        raise FormatError(f"{shown(path)}: a row is longer than the header") from None
    except (pd.errors.ParserError, ValueError, OverflowError) as exc:
        m = re.search(r"Expected (\d+) fields in line (\d+), saw (\d+)", str(exc))
        if m:
            n, line, saw = (int(g) for g in m.groups())
            raise FormatError(f"{shown(path)}: line {line} has {saw} columns, expected {n} like "
                              "the header") from None
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise FormatError(f"{shown(path)}: cannot parse the {what} ({shown(clip(first))})") from None
    check_limit("readings", len(df), path, f"the {what}'s rows")
    if len(df.columns) != len(names):  # the careful reading and pandas' disagree: say where
        _ragged_rows(path, len(names))
        raise FormatError(f"{shown(path)}: the header has {len(names)} columns, pandas read "
                          f"{len(df.columns)}")
    if len(df) == 0:  # a header line alone: numeric (empty) columns, for the caller to check
        df = df.astype(np.float64)
    if df.isna().to_numpy().any():
        _ragged_rows(path, len(names))  # the C parser fills a short row with NaN
    df.columns = [shown(name) for name in names]
    _exact_columns(path, df)
    return df


def _exact_columns(path, df) -> None:
    """Integers of a table that float64 cannot hold exactly, in the columns that become
    floats (not the ``..._id`` columns, which stay integers): a FormatError naming the line."""
    rows = set()
    for c in df.columns:
        col = df[c]
        if c.endswith("_id") or not pd.api.types.is_numeric_dtype(col) or col.dtype == bool:
            continue
        values = col.to_numpy()
        if values.dtype.kind in "iu":
            try:
                exact_float64(values, c)
            except ValueError:
                rows.update(np.flatnonzero(np.abs(values.astype(np.float64)) >= 2.0**53).tolist())
        elif values.dtype.kind == "f":
            rows.update(np.flatnonzero(np.abs(values) >= 2.0**53).tolist())
    if rows:
        _exact_integers(path, True, rows, _csv_fields)


def _ragged_rows(path, width: int) -> None:
    """FormatError at the first data line with another number of fields than the header
    (the careful parser, run only when the fast one left empty cells or cut a row)."""
    rows = content(path)
    next(rows, None)  # the header
    for no, text in rows:
        fields = _csv_fields(text)
        if len(fields) != width:
            raise FormatError(f"{shown(path)}: line {no} has {len(fields)} columns, expected "
                              f"{width} like the header")


def write_points(tmp, points, sep: str = ",") -> None:
    """Write points with a header ``x,y[,z]`` and shortest round-trip floats (lossless).

    `tmp` is written as it is (callers pass the temporary file of an atomic write:
    `maps.write_text`).

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     write_points(Path(tmp) / "m.csv", np.array([[0.1, 0.2, 1 / 3]]))
    ...     print((Path(tmp) / "m.csv").read_text(), end="")
    x,y,z
    0.1,0.2,0.3333333333333333
    """
    cols = ["x", "y", "z"][: points.shape[1]]
    pd.DataFrame(points, columns=cols).to_csv(tmp, sep=sep, index=False, lineterminator="\n")


__all__ = ["NUMBER", "is_number", "read_points", "read_table", "write_points", "LIMITS"]
