"""What one input may cost: the limits (file size, points, image pixels, readings, a bag's
chunk) every reader checks before it spends the memory, the context manager that raises them
for a run, and the check that names the command-line option in its message.
"""
from __future__ import annotations

import dataclasses
from contextlib import contextmanager

from ..validation import LimitError, shown


@dataclasses.dataclass
class Limits:
    """What one input may cost. Each limit is checked before the memory is spent.

    file_bytes : 2 GiB
        Size of any input file (text, YAML, image, bag table).
    points : 50 million
        Points of one map (800 MB of 2-D float64 coordinates, before the KD-tree).
    pixels : 250 million
        Cells of one occupancy-map image (250 MB as 8-bit grey, the same again as a mask);
        Pillow's own "decompression bomb" check is replaced by this one.
    readings : 10 million
        Sonar readings of one log or readings file.
    chunk_bytes : 256 MiB
        One chunk or message of a ROS bag once decompressed (a 20 KB bz2 chunk may inflate
        to 13 GB), checked while it is decompressed, before the memory is spent. A ROS 2
        storage file compressed as a whole is decompressed to a temporary file within
        `file_bytes`.

    >>> Limits().points, Limits(points=10).points
    (50000000, 10)
    """

    file_bytes: int = 2 * 1024**3
    points: int = 50_000_000
    pixels: int = 250_000_000
    readings: int = 10_000_000
    chunk_bytes: int = 256 * 1024**2


#: The limits in force (module-wide); change them with `limits`.
LIMITS = Limits()
#: The command-line option that raises each limit, for the messages.
LIMIT_OPTIONS = {"file_bytes": "--max-file-mb", "points": "--max-points",
                 "pixels": "--max-pixels", "readings": "--max-readings",
                 "chunk_bytes": "--max-chunk-mb"}


@contextmanager
def limits(**values):
    """Raise (or lower) limits of `LIMITS` for the duration of a ``with`` block, e.g.
    ``with io.limits(file_bytes=8 * 1024**3): io.read_map(path)``.

    >>> with limits(points=1_000): inside = LIMITS.points
    >>> inside, LIMITS.points  # and after the block
    (1000, 50000000)
    """
    old = dataclasses.asdict(LIMITS)
    unknown = sorted(set(values) - set(old))
    if unknown:
        raise ValueError(f"limits: unknown limit(s) {unknown}; use {sorted(old)}")
    for name, value in values.items():
        if not isinstance(value, int) or isinstance(value, bool) or value < 1:
            raise ValueError(f"limits: {name} must be a whole number from 1 up, got {value!r}")
    try:
        for name, value in values.items():
            setattr(LIMITS, name, value)
        yield LIMITS
    finally:
        for name, value in old.items():
            setattr(LIMITS, name, value)


def check_limit(name: str, value: int, source, what: str) -> None:
    """LimitError when `value` exceeds ``LIMITS.<name>``; the message names the option.

    >>> with limits(points=5): check_limit("points", 10, "map.csv", "the map's points")
    Traceback (most recent call last):
    tofmap.errors.LimitError: map.csv: the map's points (10) exceed the limit of 5; raise it with ...
    """
    limit = getattr(LIMITS, name)
    if value > limit:
        sized = name.endswith("_bytes")
        shown_value = f"{value / 1e6:.1f} MB" if sized else f"{value:,}"
        shown_limit = f"{limit / 1e6:.0f} MB" if sized else f"{limit:,}"
        raise LimitError(f"{shown(source)}: {what} ({shown_value}) exceed the limit of {shown_limit}"
                         f"; raise it with {LIMIT_OPTIONS[name]} (tofmap.io.limits({name}=...))")


__all__ = ["Limits", "LIMITS", "LIMIT_OPTIONS", "limits", "check_limit"]
