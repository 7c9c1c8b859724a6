"""Reading and writing files safely: what every reader and writer of the package shares.

Reading. Only regular files are read (`existing`): a folder, a FIFO or a device
(``/dev/zero``) is a `NotAFileError` before anything is opened, so nothing hangs or grows
without bound, and a file larger than ``LIMITS.file_bytes`` is a `LimitError`. The limits
(`Limits` in `tofmap.io.input_limits`: file size, points, image pixels, readings) bound what one input may cost; raise
them for a run with `limits(...)` or the command line's ``--max-*`` options. YAML is always
read safely (`read_yaml`); an optional package a format needs is asked for by name
(`need`: `MissingExtraError`, "reading PLY needs the 'files' extra ...").

Writing. Every file a writer produces, named or sidecar (the ``.pgm`` of a ROS map, the
tables of a sonar log), is checked before anything is written (`OutputPlan.check`): not a
folder, not read-only, not one of the command's inputs, and no file that was never named is
replaced unless it belongs to the named one. Then all are written to temporary files beside
their targets and moved into place together (`OutputPlan.write`, `atomic_path`): a failed
write, or a failure while moving, leaves every pre-existing file as it was, with its
permissions. Every problem names the target, never the temporary file.
"""
from __future__ import annotations

import contextlib
import dataclasses
import os
import shutil
import stat
import tempfile
from contextlib import contextmanager
from pathlib import Path

from ..validation import MissingExtraError, NotAFileError, OutputError, shown
from .input_limits import LIMIT_OPTIONS, LIMITS, Limits, check_limit, limits  # noqa: F401


# -- reading ---------------------------------------------------------------------------
def _kind(mode: int) -> str:
    for test, name in ((stat.S_ISDIR, "a folder"), (stat.S_ISFIFO, "a FIFO (named pipe)"),
                       (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
                       (stat.S_ISSOCK, "a socket")):
        if test(mode):
            return name
    return "not a regular file"


def existing(path, what: str = "file", sized: bool = True) -> Path:
    """`path` as a Path if it is an existing regular file within ``LIMITS.file_bytes``.

    Symbolic links are followed (a link to ``/dev/zero`` is a device). Raises
    FileNotFoundError, `NotAFileError` (folder, FIFO, device) or `LimitError`. `sized=False`
    skips the size limit, for files read as a stream (a ROS bag of many gigabytes).

    >>> existing(tempfile.gettempdir())
    Traceback (most recent call last):
    tofmap.errors.NotAFileError: ...: is a folder, not a file; only regular files are read
    """
    path = Path(path)
    try:
        st = path.stat()
    except FileNotFoundError:
        raise FileNotFoundError(f"{shown(path)}: no such {what}") from None
    except OSError as exc:  # a loop of links, a name too long, no permission
        raise NotAFileError(f"{shown(path)}: cannot be read ({exc.strerror or exc})") from None
    except ValueError:  # a NUL byte in a name read from a file
        raise NotAFileError(f"{shown(path)}: cannot be read (a NUL byte in the name)") from None
    if not stat.S_ISREG(st.st_mode):
        kind = _kind(st.st_mode)
        raise NotAFileError(f"{shown(path)}: is {kind}, not a file; only regular files are read")
    if sized:
        check_limit("file_bytes", st.st_size, path, "the file's size")
    return path


def read_bytes(path, what: str = "file") -> bytes:
    """The bytes of a regular file (`existing`), read without blocking on a FIFO swapped in.

    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     _ = (Path(tmp) / "a.csv").write_bytes(b"1,2\\n"); read_bytes(Path(tmp) / "a.csv")
    b'1,2\\n'
    """
    path = existing(path, what)
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    except OSError as exc:
        raise NotAFileError(f"{shown(path)}: cannot be read ({exc.strerror or exc})") from None
    with os.fdopen(fd, "rb") as fh:
        st = os.fstat(fh.fileno())
        if not stat.S_ISREG(st.st_mode):
            raise NotAFileError(f"{shown(path)}: is {_kind(st.st_mode)}, not a file")
        # never ask for more than the file holds: read(n) allocates n bytes up front
        data = fh.read(min(LIMITS.file_bytes, st.st_size) + 1)
    check_limit("file_bytes", len(data), path, "the file's size")
    return data


BOM = b"\xef\xbb\xbf"  #: the UTF-8 byte-order mark, dropped from the start of a text file


def decode_text(data: bytes, path) -> str:
    """UTF-8 text (a leading byte-order mark dropped); undecodable bytes are a FormatError
    naming the line.

    >>> decode_text(b"\\xef\\xbb\\xbfx,y\\n1,\\xff\\n", "a.csv")      # after a byte-order mark too
    Traceback (most recent call last):
    tofmap.errors.FormatError: a.csv: not UTF-8 text (byte 0xff on line 2)
    """
    from ..validation import FormatError

    body = data.removeprefix(BOM)  # the mark dropped first, so error positions are body's
    try:
        return body.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = body.count(b"\n", 0, exc.start) + 1
        raise FormatError(f"{shown(path)}: not UTF-8 text (byte 0x{body[exc.start]:02x} on line "
                          f"{line})") from None


def read_text_file(path, what: str = "file") -> str:
    """The text of a regular UTF-8 file (`read_bytes`, `decode_text`).

    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     _ = (Path(tmp) / "m.yaml").write_bytes(b"\\xef\\xbb\\xbfimage: m.pgm\\n")
    ...     read_text_file(Path(tmp) / "m.yaml")  # the byte-order mark dropped
    'image: m.pgm\\n'
    """
    path = Path(path)
    return decode_text(read_bytes(path, what), path)


#: Which optional package each format needs, and the extra of the package that brings it.
EXTRAS = {"plyfile": ("PLY", "files"), "yaml": ("YAML", "files"), "rosbags": ("ROS bags", "files"),
          # LiDAR maps and maps larger than memory (tofmap.io.pcd, las, e57; tofmap.tiled)
          "pypcd4": ("PCD", "lidar"), "laspy": ("LAS/LAZ", "lidar"), "lazrs": ("LAZ", "lidar"),
          "pye57": ("E57", "lidar"), "dask": ("maps larger than memory", "dask"),
          "distributed": ("maps larger than memory", "dask"),
          "zarr": ("a tiled store", "dask"), "tqdm": ("progress bars", "lidar")}


def need(module: str, path=None):
    """Import an optional package, or raise `MissingExtraError` naming the extra to install:
    "a.ply: reading PLY needs the 'files' extra: pip install 'tofmap[files]'".

    >>> need("no_such_module", "a.map")
    Traceback (most recent call last):
    tofmap.errors.MissingExtraError: a.map: reading or writing no_such_module needs the 'files' extra: ...
    """
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError:
        fmt, extra = EXTRAS.get(module.split(".")[0], (module, "files"))
        where = f"{shown(path)}: " if path is not None else ""
        raise MissingExtraError(f"{where}reading or writing {fmt} needs the '{extra}' extra: "
                                f"pip install 'tofmap[{extra}]'") from None


# -- writing ---------------------------------------------------------------------------
def _same_file(a: Path, b: Path) -> bool:
    try:
        return os.path.samefile(a, b)
    except OSError:
        return os.path.abspath(a) == os.path.abspath(b)


def _read_only(path: Path, st) -> bool:
    # the mode bits, not os.access: a superuser may write anything, a read-only file still
    # says its owner wants it kept
    return not (st.st_mode & 0o222) or not os.access(path, os.W_OK)


@contextmanager
def deferred_signals():
    """Inside the block, the signals that stop a command (SIGINT, SIGTERM, SIGHUP, SIGQUIT)
    wait: they are recorded, and delivered again (to the handlers of before) when it ends. For
    the few steps that must not be cut in two (a temporary file made and recorded; a set of
    files moved into place). The handlers are swapped rather than the signals masked: a mask
    holds only for the calling thread, and a signal delivered to another one (the KD-tree's
    or a plotting library's) would still interrupt the main thread's Python code.

    Examples
    --------
    >>> with deferred_signals(): pass  # a Ctrl-C here would be raised after the block
    """
    import signal
    import threading

    names = ("SIGINT", "SIGTERM", "SIGHUP", "SIGQUIT")
    sigs = [getattr(signal, n) for n in names if hasattr(signal, n)]
    if threading.current_thread() is not threading.main_thread():  # handlers: main thread only
        yield
        return
    pending, old = [], {}
    for sig in sigs:
        old[sig] = signal.signal(sig, lambda number, frame: pending.append(number))
    try:
        yield
    finally:
        for sig, handler in old.items():
            signal.signal(sig, signal.SIG_DFL if handler is None else handler)
        for number in dict.fromkeys(pending):  # each once, in the order they came
            signal.raise_signal(number)


@dataclasses.dataclass
class OutputPlan:
    """The files one operation will write, checked together before any is written.

    `add` a named target (``--out``, ``--plot``) or a sidecar (written beside a named file,
    never named itself); `check` every target; `write` yields temporary paths and moves them
    all into place on success. A sidecar that already exists is replaced only when
    `belongs(sidecar)` says it is part of the named file (e.g. the YAML of a ROS map names that
    image); else `check` refuses, so no file the user never named is lost.

    >>> with tempfile.TemporaryDirectory() as tmp:  # a map and its image, written together
    ...     plan = OutputPlan(); yaml, pgm = plan.add(f"{tmp}/m.yaml"), plan.add(f"{tmp}/m.pgm", False)
    ...     with plan.write() as t: _ = t[yaml].write_text("image: m.pgm\\n"), t[pgm].write_bytes(b"P5")
    ...     OutputPlan(targets=[(pgm, False, None, "m2.yaml")]).check()  # a plan not naming m.pgm
    Traceback (most recent call last):
    tofmap.errors.OutputError: .../m.pgm: exists and would be replaced by m2.yaml, which ...
    """

    inputs: tuple = ()
    targets: list = dataclasses.field(default_factory=list)

    def add(self, path, named: bool = True, belongs=None, label: str | None = None) -> Path:
        path = Path(path)
        self.targets.append((path, named, belongs, label))
        return path

    def check(self) -> OutputPlan:
        seen = []
        for path, named, belongs, label in self.targets:
            name = shown(path)
            if any(_same_file(path, p) for p in seen):
                raise OutputError(f"{name}: named twice as an output")
            seen.append(path)
            for source in self.inputs:
                if source is not None and Path(source).exists() and _same_file(path, Path(source)):
                    raise OutputError(f"{name}: is also an input of this command; write the output "
                                      "to another file")
            try:
                st = path.lstat()
            except (FileNotFoundError, NotADirectoryError):
                st = None
            if st is not None:
                if stat.S_ISLNK(st.st_mode):
                    try:
                        st = path.stat()
                    except OSError:
                        raise OutputError(f"{name}: is a broken symbolic link; not replaced") from None
                if stat.S_ISDIR(st.st_mode):
                    raise OutputError(f"{name}: is a folder, cannot write a file there")
                if not stat.S_ISREG(st.st_mode):
                    raise OutputError(f"{name}: is {_kind(st.st_mode)}, not a file; not replaced")
                if _read_only(path, st):
                    raise OutputError(f"{name}: is read-only; it is kept (make it writable or choose"
                                      " another name)")
                if not named and not (belongs is not None and belongs(path)):
                    raise OutputError(f"{name}: exists and would be replaced by {label or 'the output'}"
                                      ", which does not name it; remove it or choose another name")
            folder = path.parent
            while not folder.exists():
                if folder.parent == folder:
                    break
                folder = folder.parent
            if not folder.is_dir():
                raise OutputError(f"{name}: {shown(folder)} is a file, not a folder")
            if not os.access(folder, os.W_OK | os.X_OK):
                raise OutputError(f"{name}: the folder {shown(folder)} is not writable")
        return self

    @contextmanager
    def write(self, suffixes=None):
        """Yield {target: temporary path}; on success move every one onto its target.

        `suffixes` ({target: suffix}) ends a temporary name (writers that choose the format
        by extension). Any error leaves every target as it was and removes the temporaries.
        """
        self.check()
        suffixes = suffixes or {}
        temps = {}
        try:
            for path, *_ in self.targets:
                path.parent.mkdir(parents=True, exist_ok=True)
                with deferred_signals():  # a temporary file is made and recorded, or neither
                    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.",
                                               suffix=suffixes.get(path, ".tmp"), dir=path.parent)
                    temps[path] = Path(tmp)
                os.close(fd)
            try:
                yield dict(temps)
            except OSError as exc:
                target = next((p for p, t in temps.items() if exc.filename in (str(t), t)), None)
                target = target or self.targets[0][0]
                raise OutputError(f"{shown(target)}: cannot write ({exc.strerror or exc})") from None
            with deferred_signals():  # every target moved, or none: never half a set
                self._commit(temps)
        except OSError as exc:
            raise OutputError(f"{shown(self.targets[0][0])}: cannot write "
                              f"({exc.strerror or exc})") from None
        finally:
            for tmp in temps.values():
                with contextlib.suppress(FileNotFoundError):
                    tmp.unlink()

    @staticmethod
    def _commit(temps):
        umask = os.umask(0)
        os.umask(umask)
        backups, done, path = {}, [], None
        try:
            for path, tmp in temps.items():
                # keep an existing file's permissions; new files get the usual ones
                mode = path.stat().st_mode & 0o7777 if path.exists() else 0o666 & ~umask
                os.chmod(tmp, mode)
            for path, tmp in temps.items():
                if path.exists():
                    backup = Path(tempfile.mktemp(prefix=f".{path.name}.", suffix=".old",
                                                  dir=path.parent))
                    try:
                        os.link(path, backup)
                    except OSError:  # no hard links on this file system: a copy will do
                        shutil.copy2(path, backup)
                    backups[path] = backup
                os.replace(tmp, path)
                done.append(path)
        except OSError as exc:
            for old in reversed(done):  # put back what was there before
                if old in backups:
                    os.replace(backups.pop(old), old)
                else:
                    with contextlib.suppress(FileNotFoundError):
                        old.unlink()
            raise OutputError(f"{shown(path)}: cannot write ({exc.strerror or exc}); every file is "
                              "left as it was") from None
        finally:
            for backup in backups.values():
                with contextlib.suppress(FileNotFoundError):
                    backup.unlink()


def writable_target(path) -> Path:
    """`path` as a Path if a file can be written there (`OutputPlan.check` of one target).

    >>> writable_target(tempfile.gettempdir())
    Traceback (most recent call last):
    tofmap.errors.OutputError: ...: is a folder, cannot write a file there
    """
    OutputPlan([], [(Path(path), True, None, None)]).check()
    return Path(path)


@contextmanager
def atomic_path(path, suffix: str = ".tmp", inputs=()):
    """Yield a temporary path beside `path`; on success move it onto `path` (os.replace).

    On any error the temporary file is removed and `path` is left as it was. `suffix` ends
    the temporary name (for writers that choose the format by extension).

    >>> with tempfile.TemporaryDirectory() as tmp:  # a write cut short: no trace of it
    ...     path = Path(tmp) / "map.csv"; _ = path.write_text("old\\n")
    ...     with contextlib.suppress(KeyboardInterrupt), atomic_path(path) as part:
    ...         _ = part.write_text("half a ma"); raise KeyboardInterrupt
    ...     path.read_text(), [p.name for p in Path(tmp).iterdir()]
    ('old\\n', ['map.csv'])
    """
    plan = OutputPlan(tuple(inputs))
    target = plan.add(path)
    with plan.write({target: suffix}) as temps:
        yield temps[target]


__all__ = ["BOM", "shown", "Limits", "LIMITS", "LIMIT_OPTIONS", "limits", "check_limit", "existing",
           "read_bytes", "decode_text", "read_text_file", "need", "OutputPlan",
           "writable_target", "atomic_path", "deferred_signals"]
