"""The kinds of input problem, one exception type each.

Each kind of problem a user can fix has one exception
type, raised alike by the library and reported alike by the command line (one line naming
the file, exit status 2). All are ValueErrors, so ``except ValueError`` catches them all:

=====================  ==============================================================
`FormatError`          a file's content is not what its format says (bad header, a
                       non-numeric cell, a ragged row, a truncated image ...)
`NotAFileError`        the path is a folder, a FIFO, a device: only regular files are read
`LimitError`           an input exceeds a size limit (file size, points, pixels, readings;
                       `tofmap.io.input_limits.LIMITS`), with the option that raises it
`UnitError`            values that are surely in another unit (degrees given as radians,
                       millimetres as metres)
`OutputError`          an output cannot be written safely (a folder, read-only, an input,
                       an unnamed file it would replace, a failed write)
`MissingExtraError`    an optional package for a file format is not installed
`EmptyMapError`        nothing to score or map: too few points, none inside the other
                       sensor's view, no reading with an echo
=====================  ==============================================================

A missing file stays FileNotFoundError. Values that are suspicious but could be meant give
an `InputWarning` instead (the command line prints it as one ``tofmap: warning:`` line).
"""
from __future__ import annotations


class InputError(ValueError):
    """An input problem the user can fix; the message starts with the file or option."""


class FormatError(InputError):
    """A file's content does not follow its format."""


class NotAFileError(InputError):
    """A path that is not a regular file (folder, FIFO, device, socket)."""


class LimitError(InputError):
    """An input larger than a limit of `tofmap.io.input_limits.LIMITS`; the message says how to
    raise it."""


class UnitError(InputError):
    """Values that are surely in another unit than the one expected."""


class OutputError(InputError):
    """An output file that cannot be written without losing or changing a user's file."""


class MissingExtraError(InputError, ImportError):
    """An optional package needed for a file format is not installed."""


class EmptyMapError(ValueError):
    """Nothing to score: a map with fewer points than needed, no point of a map inside the
    other sensor's view, or readings without an echo to map. Callers that record such a run
    as empty (the seed ensemble) catch this class, not a message's wording."""


class InputWarning(UserWarning):
    """A value that looks like a mistake but could be meant."""


__all__ = ["InputError", "FormatError", "NotAFileError", "LimitError", "UnitError", "OutputError",
           "MissingExtraError", "EmptyMapError", "InputWarning"]
