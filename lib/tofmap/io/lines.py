"""The lines of a text file, read with bounds: what the careful text parsers iterate over.

Every line ending counts, as pandas' C parser counts them: ``\\n``, ``\\r\\n`` and the old
Mac ``\\r`` (a file of ``\\r`` endings is many lines, not one). A line is held in memory only
up to `MAX_LINE` bytes: a longer data line is a `FormatError` naming it, before it is split
into fields; a longer comment line (``#`` first) is skipped without being held. Bytes that
are not UTF-8 are a `FormatError` naming the line and the byte.
"""
from __future__ import annotations

import re

from ..validation import FormatError
from .files import BOM, shown

#: Longest line (bytes, without its ending) a text table may hold, 1 MiB: a row of a map or
#: a readings table takes under 200 bytes; a megabyte is a file that is not a table.
MAX_LINE = 1 << 20
#: Most columns a table may have (readings and log tables have under 20).
MAX_COLUMNS = 1000
_EOL = re.compile(rb"\r\n|\r|\n")
_CHUNK = 1 << 20


def raw_lines(path, limit: int = MAX_LINE):
    """(line number, bytes without the line ending) of every line of `path`.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = Path(tmp) / "mac.csv"
    ...     _ = path.write_bytes(b"x,y\\r1,2\\r\\n# note\\n3,4")
    ...     list(raw_lines(path))
    [(1, b'x,y'), (2, b'1,2'), (3, b'# note'), (4, b'3,4')]
    """
    no, buf, skipping = 0, b"", False
    with open(path, "rb") as fh:
        while True:
            data = fh.read(_CHUNK)
            final = not data
            buf += data
            start = 0
            for m in _EOL.finditer(buf):
                if not final and m.end() == len(buf) and m.group() == b"\r":
                    break  # a "\r\n" may be split between two reads
                no += 1
                line, start = buf[start:m.start()], m.end()
                if skipping:  # the end of an over-long comment line
                    skipping = False
                    continue
                yield no, line
            buf = buf[start:]
            if final:
                if buf and not skipping:
                    yield no + 1, buf
                return
            if len(buf) > limit:
                if not skipping and buf.lstrip()[:1] != b"#":
                    raise FormatError(f"{shown(path)}: line {no + 1} is longer than {limit:,} "
                                      "bytes; not a table")
                skipping, buf = True, b""


def lines(path, limit: int = MAX_LINE):
    """(line number, text) of every line, decoded as UTF-8 (a byte-order mark on the first
    line dropped); undecodable bytes are a FormatError naming the line.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> tmp = tempfile.TemporaryDirectory()
    >>> path = Path(tmp.name) / "t.csv"
    >>> _ = path.write_bytes(b"\\xef\\xbb\\xbfx,y\\n1,\\xff\\n")
    >>> rows = lines(path)
    >>> next(rows)
    (1, 'x,y')
    >>> next(rows)
    Traceback (most recent call last):
        ...
    tofmap.errors.FormatError: .../t.csv: line 2 is not UTF-8 text (byte 0xff)
    >>> tmp.cleanup()
    """
    for no, raw in raw_lines(path, limit):
        if no == 1:
            raw = raw.removeprefix(BOM)
        try:
            text = raw.decode("utf-8")
        except UnicodeDecodeError as exc:
            raise FormatError(f"{shown(path)}: line {no} is not UTF-8 text (byte "
                              f"0x{raw[exc.start]:02x})") from None
        yield no, text


def content(path, limit: int = MAX_LINE):
    """(line number, text) of the lines that hold data: not blank, not a ``#`` comment.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = Path(tmp) / "t.csv"
    ...     _ = path.write_text("# a map\\n\\nx,y\\n1,2\\n")
    ...     list(content(path)), first_content(path)
    ([(3, 'x,y'), (4, '1,2')], (3, 'x,y'))
    """
    for no, text in lines(path, limit):
        if text.strip() and not text.lstrip().startswith("#"):
            yield no, text


def first_content(path):
    """(line number, text) of the first data line, or (None, None) for a file without one;
    only the head of the file is read.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     _ = (Path(tmp) / "t.csv").write_text("# a map\\n\\n0,1\\n2,3\\n")
    ...     _ = (Path(tmp) / "notes.csv").write_text("# only a comment\\n")
    ...     first_content(Path(tmp) / "t.csv"), first_content(Path(tmp) / "notes.csv")
    ((3, '0,1'), (None, None))
    """
    return next(content(path), (None, None))


def line_count(path) -> int:
    """Lines in the file (every kind of ending), counted 16 MB at a time in C.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = Path(tmp) / "t.csv"
    ...     _ = path.write_bytes(b"a\\r\\nb\\rc\\nd\\n")
    ...     line_count(path)
    4
    """
    count, carry = 0, False
    with open(path, "rb") as fh:
        while chunk := fh.read(16 * 1024**2):
            count += chunk.count(b"\n") + chunk.count(b"\r") - chunk.count(b"\r\n")
            if carry and chunk[:1] == b"\n":
                count -= 1  # a "\r\n" split between two reads was counted twice
            carry = chunk[-1:] == b"\r"
    return count


__all__ = ["MAX_LINE", "MAX_COLUMNS", "raw_lines", "lines", "content", "first_content",
           "line_count"]
