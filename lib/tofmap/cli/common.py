"""What every subcommand of the `tofmap` command shares: exit codes, the usage error, the
limit options, notes on stderr, the files a command reads (so that no output is one of
them), and the guard around the whole command (`guard`: stop signals handled like Ctrl-C,
standard output errors named, a failed import or a memory error reported in one line)."""
from __future__ import annotations

import argparse
import math
import sys
from contextlib import contextmanager
from pathlib import Path

from ..validation import InputWarning, OutputError, brief
from ..validation import clip as _clip

EXIT_OK, EXIT_ERROR = 0, 2
FORMATTER = argparse.RawDescriptionHelpFormatter


class UsageError(ValueError):
    """A bad option value, reported like a file problem (one line, exit 2)."""


class Note(InputWarning):
    """Information for the user of a command (readings dropped, a default assumed)."""


#: Largest value of a --max-* option: 2^62 points, or 2^62 bytes of megabytes.
MOST = 2**62


def whole_number(text: str, most: int = MOST) -> int:
    """An option's value as a whole number from 1 to `most`: "1e7" is 10,000,000; "inf",
    "1e400", "nan", "0.5" and "2.5" are refused with the range named (argparse puts the
    option in front).

    Examples
    --------
    >>> whole_number("1e7"), whole_number("9007199254740993")
    (10000000, 9007199254740993)
    >>> whole_number("inf")
    Traceback (most recent call last):
        ...
    argparse.ArgumentTypeError: expected a whole number from 1 to 4,611,686,018,427,387,904, got 'inf'
    """
    def refuse():
        return argparse.ArgumentTypeError(f"expected a whole number from 1 to {most:,}, got "
                                          f"{brief(text)}")
    try:
        value = int(text)
    except ValueError:
        try:
            number = float(text)
        except ValueError:
            raise refuse() from None
        if not math.isfinite(number) or not number.is_integer():
            raise refuse() from None
        value = int(number)
    if not 1 <= value <= most:
        raise refuse()
    return value


def _megabytes(text: str) -> int:
    return whole_number(text, MOST // 1024**2)


def add_limit_options(parser, bags: bool = False) -> None:
    """--max-file-mb, --max-points, --max-pixels, --max-readings (`tofmap.io.input_limits.Limits`),
    and for the commands that read ROS bags (`bags`) --max-chunk-mb."""
    from ..io.files import Limits

    d = Limits()
    g = parser.add_argument_group("limits (what one input may cost; raise them for big inputs)")
    g.add_argument("--max-file-mb", type=_megabytes, metavar="MB",
                   help=f"largest input file, MB (default {d.file_bytes // 1024**2})"
                        + ("; also a ROS 2 bag's storage file once decompressed" if bags else ""))
    g.add_argument("--max-points", type=whole_number, metavar="N",
                   help=f"most points in one map (default {d.points:,})")
    g.add_argument("--max-pixels", type=whole_number, metavar="N",
                   help=f"most cells in one map image (default {d.pixels:,})")
    g.add_argument("--max-readings", type=whole_number, metavar="N",
                   help=f"most readings in one log (default {d.readings:,})")
    if bags:
        g.add_argument("--max-chunk-mb", type=_megabytes, metavar="MB",
                       help="largest chunk or message of a bag once decompressed, MB (default "
                            f"{d.chunk_bytes // 1024**2})")


def add_quiet_option(parser) -> None:
    """--quiet: no progress bars (`tofmap.progress`; there are none when stderr is not a
    terminal, and never on stdout)."""
    parser.add_argument("--quiet", action="store_true",
                        help="no progress bars (there are none when stderr is not a terminal)")


def add_repeat_options(parser, drop_help: str, keep_help: str) -> None:
    """--drop-repeats / --keep-repeats: whether a transducer's repeated unchanged values
    (a driver republishing its last reading) are dropped."""
    rep = parser.add_mutually_exclusive_group()
    rep.add_argument("--drop-repeats", action="store_true", help=drop_help)
    rep.add_argument("--keep-repeats", action="store_true", help=keep_help)


def limits_of(args) -> dict:
    """The limits the options raise, as keywords of `tofmap.io.limits`."""
    out = {}
    for option, name, scale in (("max_file_mb", "file_bytes", 1024**2), ("max_points", "points", 1),
                                ("max_pixels", "pixels", 1), ("max_readings", "readings", 1),
                                ("max_chunk_mb", "chunk_bytes", 1024**2)):
        value = getattr(args, option, None)
        if value is not None:
            out[name] = int(value) * scale
    return out


def note(text: str) -> None:
    """A note for stderr (what was dropped, what was assumed), printed as one line
    ``tofmap: note: ...`` when the command succeeds, never on stdout."""
    import warnings

    warnings.warn(text, Note, stacklevel=2)


def input_files(*paths) -> list:
    """The files a command reads from its input arguments, so that no output is one of them:
    each path; for a YAML (a ROS map, a sonar log) every file it names (a log's three tables,
    a map's image) and the files it would name by convention; for a ROS 2 bag folder every
    file in it.

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     _ = (Path(tmp) / "m.yaml").write_text("image: floor.png\\nresolution: 0.05\\n")
    ...     sorted(p.name for p in input_files(Path(tmp) / "m.yaml"))
    ['floor.png', 'm.pgm', 'm.yaml', 'm_mountings.csv', 'm_poses.csv', 'm_ranges.csv']
    """
    out = []
    for p in paths:
        if p is None:
            continue
        p = Path(p)
        out.append(p)
        if p.suffix.lower() in (".yaml", ".yml"):
            out += [p.with_suffix(".pgm")] + [p.with_name(f"{p.stem}_{t}.csv")
                                               for t in ("poses", "mountings", "ranges")]
            out += _named_files(p)
        elif p.is_dir():
            out += sorted(p.iterdir())
    return out


def _named_files(manifest: Path) -> list:
    """The files a sonar log or a ROS map's YAML names (its tables, its image); none when it
    cannot be read (reading it for real will say why)."""
    from ..io.yamlsafe import read_yaml

    try:
        meta = read_yaml(manifest)
    except (ValueError, OSError):
        return []
    names = [meta.get(k) for k in ("poses", "mountings", "ranges", "image")]
    return [manifest.parent / n for n in names
            if isinstance(n, str) and n.strip() and "\0" not in n]


# -- the guard around a whole command ----------------------------------------------------
#: Signals that stop a command the way Ctrl-C (SIGINT) does.
STOP_SIGNALS = ("SIGTERM", "SIGHUP", "SIGQUIT")
#: Longest error line printed, characters (a message is never a file's worth of text).
MESSAGE_LIMIT = 2000


class Stopped(KeyboardInterrupt):
    """A stop signal (SIGTERM, SIGHUP, SIGQUIT), raised where the command is, like Ctrl-C's
    KeyboardInterrupt: every ``finally`` runs, so temporary files and folders are removed
    and no output is left half-moved."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum


@contextmanager
def stop_signals():
    """Inside the block, SIGTERM, SIGHUP and SIGQUIT raise `Stopped` (once; a second signal
    during the clean-up is ignored); yields the list of signals received. Outside the main
    thread, nothing changes.

    Examples
    --------
    >>> import os, signal
    >>> try:
    ...     with stop_signals() as received:
    ...         os.kill(os.getpid(), signal.SIGTERM)
    ...         for _ in range(10**6):  # the handler runs between two bytecodes
    ...             pass
    ... except Stopped as exc:
    ...     print(exc.signum == signal.SIGTERM, received == [signal.SIGTERM])
    True True
    """
    import signal
    import threading

    received = []
    if threading.current_thread() is not threading.main_thread():
        yield received
        return

    def stop(signum, frame):
        if not received:
            received.append(signum)
            raise Stopped(signum)

    old = {}
    for name in STOP_SIGNALS:
        if hasattr(signal, name):
            sig = getattr(signal, name)
            old[sig] = signal.signal(sig, stop)
    try:
        yield received
    finally:
        for sig, handler in old.items():
            signal.signal(sig, handler)


class _Stdout:
    """Standard output for a command: a failed write or flush (a full disk, a closed pipe)
    is an OutputError naming standard output, not a bare ``[Errno 32]``."""

    def __init__(self, stream):
        self._stream = stream

    def _failed(self, exc) -> OutputError:
        import os

        if self._stream is sys.__stdout__:  # what is still buffered goes nowhere at exit,
            try:                            # rather than to a second error line
                devnull = os.open(os.devnull, os.O_WRONLY)
                os.dup2(devnull, self._stream.fileno())
                os.close(devnull)
            except (OSError, ValueError):
                pass
        return OutputError(f"standard output: cannot write ({exc.strerror or exc})")

    def write(self, text):
        try:
            return self._stream.write(text)
        except OSError as exc:
            raise self._failed(exc) from None

    def flush(self):
        try:
            return self._stream.flush()
        except OSError as exc:
            raise self._failed(exc) from None

    def __getattr__(self, name):
        return getattr(self._stream, name)


def clip(text: str, limit: int = MESSAGE_LIMIT) -> str:
    """An error line cut to `limit` characters (`tofmap.validation.clip`).

    Examples
    --------
    >>> len(clip("x" * 10**6)) < 2100
    True
    """
    return _clip(text, limit)


def _startup_error(exc) -> str:
    if isinstance(exc, MemoryError):
        return "out of memory (is the memory of this process limited, e.g. by ulimit -v?)"
    what = getattr(exc, "name", None) or "a library"
    first = " ".join(str(exc).split())
    return f"cannot load {what} ({_clip(first, 200)}); is the memory of this process limited, " \
        "e.g. by ulimit -v?"


def guard(main):
    """`main` with the command's guard: stop signals (`stop_signals`) end it like Ctrl-C
    (exit 128 + the signal's number), standard output errors are named (`_Stdout`), and an
    import or memory failure outside the command's own error handling (a low ``ulimit -v``
    while scipy loads) is one line and exit 2, like every other error. Matplotlib's own
    log lines (a read-only HOME, an unwritable MPLCONFIGDIR) are not for the command's user.

    Examples
    --------
    >>> def command(argv):
    ...     import scipy_that_is_not_there  # noqa: F401
    >>> guard(command)([])  # doctest: +SKIP
    tofmap: error: cannot load scipy_that_is_not_there (No module named ...); is the memory ...
    2
    """
    import functools
    import logging

    @functools.wraps(main)
    def guarded(argv=None) -> int:
        from ..validation import shown

        logging.getLogger("matplotlib").addHandler(logging.NullHandler())
        stdout = sys.stdout
        try:
            with stop_signals() as received:
                sys.stdout = _Stdout(stdout)
                try:
                    status = main(argv)
                    sys.stdout.flush()
                except OutputError as exc:  # standard output failed after the command
                    print(f"tofmap: error: {shown(exc)}", file=sys.stderr)
                    return EXIT_ERROR
                except (ImportError, MemoryError) as exc:
                    print(f"tofmap: error: {shown(_startup_error(exc))}", file=sys.stderr)
                    return EXIT_ERROR
                finally:
                    sys.stdout = stdout
        except KeyboardInterrupt as exc:  # Ctrl-C or a signal outside the command's handling
            print("tofmap: interrupted", file=sys.stderr)
            return 128 + getattr(exc, "signum", 2)
        if received and status == 130:
            return 128 + received[0]
        return status

    return guarded


@contextmanager
def naming(*paths):
    """Inside the block, a ValueError whose message does not start with one of the files
    `paths` (raised by the library from inside a criterion or an alignment: "nearest
    neighbours: ...") is raised again, of the same type, with the files named in front,
    ``A and B: problem``; a message that names them already is left as it is, so every error
    line names the files once."""
    from ..io.files import shown

    names = [shown(p) for p in paths if p is not None]
    try:
        yield
    except ValueError as exc:
        text = str(exc)
        if not names or any(text.startswith(n) for n in names):
            raise
        text = f"{' and '.join(names)}: {text}"
        try:
            renamed = type(exc)(text)
        except TypeError:  # an exception type that wants other arguments
            renamed = ValueError(text)
        raise renamed from None
