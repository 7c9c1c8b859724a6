"""What a ROS bag may cost: its files checked before `rosbags` opens them, and every
decompression bounded while it runs.

A bag is read as a stream, so it has no size limit of its own; but what it holds may claim
far more than it is. A 20 KB ROS 1 bag may hold a bz2 chunk that inflates to 13 GB, a ROS 2
bag a 68 KB zstd storage file that inflates to 2 GB in the temporary folder, a YAML
``metadata.yaml`` an alias bomb, or name a storage file that is a FIFO (which blocks any
reader forever). So, here:

- `bag_files`: the files of a ROS 2 bag folder, from its ``metadata.yaml`` read safely
  (`yamlsafe.read_yaml`: no alias bombs); every storage file it names must be a regular file,
  checked before anything opens it;
- `bounded_decompression`: while a bag is read, rosbags' decompressors (bz2 and lz4 chunks
  of ROS 1 bags, zstd messages and files of ROS 2 bags, lz4 and zstd chunks of MCAP files)
  are replaced by ones that stop, with a `LimitError`, as soon as one chunk or message
  inflates past ``LIMITS.chunk_bytes`` (``--max-chunk-mb``) or one storage file past
  ``LIMITS.file_bytes`` (``--max-file-mb``): the memory (or disk) is never spent. The output
  of a valid bag is byte for byte what rosbags' own decompressors give.
"""
from __future__ import annotations

import bz2
from contextlib import contextmanager
from pathlib import Path, PurePath

from ..validation import FormatError, LimitError
from .files import LIMITS, existing, shown
from .yamlsafe import read_yaml

_STEP = 1 << 20  # bytes handed out at a time by a bounded decompressing file


def bag_files(path) -> list[Path]:
    """The files of a ROS 2 bag folder `path`: its ``metadata.yaml`` and every storage file
    the metadata names, each checked to be a regular file (`files.existing`, never opened
    first: a FIFO named ``data_0`` would block any reader); the metadata is read safely.

    Examples
    --------
    >>> import os, tempfile
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     _ = (Path(tmp) / "metadata.yaml").write_text(
    ...         "rosbag2_bagfile_information:\\n  relative_file_paths: [data_0]\\n")
    ...     os.mkfifo(Path(tmp) / "data_0")
    ...     bag_files(tmp)
    Traceback (most recent call last):
        ...
    tofmap.errors.NotAFileError: .../data_0: is a FIFO (named pipe), not a file; only regular files are read
    """
    path = Path(path)
    meta_path = existing(path / "metadata.yaml")
    meta = read_yaml(meta_path, "ROS 2 bag metadata file")
    info = meta.get("rosbag2_bagfile_information")
    names = info.get("relative_file_paths") if isinstance(info, dict) else None
    if not isinstance(names, list) or not all(isinstance(n, str) for n in names):
        raise FormatError(f"{shown(meta_path)}: no relative_file_paths list of file names under "
                          "rosbag2_bagfile_information")
    files = [meta_path]
    for name in names:
        # rosbags opens the name's last part inside the folder, whatever the folders before it
        files.append(existing(path / PurePath(name).name, "storage file of the bag", sized=False))
    return files


def _too_big(bag, what: str, limit: int, option: str, name: str) -> LimitError:
    return LimitError(f"{shown(bag)}: {what} inflates to more than {limit / 1e6:.0f} MB, the "
                      f"limit (a compression bomb?); raise it with {option} "
                      f"(tofmap.io.limits({name}=...))")


def _inflate(make, data: bytes, limit: int, too_big) -> bytes:
    """All the streams (frames) of `data` decompressed by decompressors from `make`, but
    never more than `limit` bytes: `too_big()` is raised as soon as output passes it."""
    out, total = [], 0
    d = make()
    while True:
        chunk = d.decompress(data, max_length=limit + 1 - total)
        total += len(chunk)
        out.append(chunk)
        if total > limit:
            raise too_big()
        if d.eof:
            data = d.unused_data
            if not data:
                return b"".join(out)
            d = make()  # another stream follows, as bz2.decompress and zstd.decompress read it
        elif d.needs_input:
            raise EOFError("compressed data ended before the end of the stream")
        else:
            data = b""


class _BoundedFile:
    """A decompressing reader (rosbags' ``zstd.open``) that raises once its output passes
    `limit` bytes, and hands out data `_STEP` bytes at a time whatever is asked."""

    def __init__(self, raw, limit: int, too_big):
        self.raw, self.limit, self.too_big, self.total = raw, limit, too_big, 0

    def read(self, size: int = -1) -> bytes:
        data = self.raw.read(_STEP if size is None or size < 0 else min(size, _STEP))
        self.total += len(data)
        if self.total > self.limit:
            raise self.too_big()
        return data

    def readinto(self, buffer) -> int:
        data = self.read(len(buffer))
        buffer[:len(data)] = data
        return len(data)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.raw.close()


class _Zstd:
    """Stands in for the ``zstd`` module inside rosbags' ROS 2 reader: `decompress` (one
    message) and `open` (a storage file compressed whole), both bounded."""

    def __init__(self, real, bag):
        self.real, self.bag = real, bag

    def decompress(self, data) -> bytes:
        limit = LIMITS.chunk_bytes
        return _inflate(self.real.ZstdDecompressor, data, limit, lambda: _too_big(
            self.bag, "a compressed message", limit, "--max-chunk-mb", "chunk_bytes"))

    def open(self, file, mode="rb"):
        limit = LIMITS.file_bytes
        return _BoundedFile(self.real.open(file, mode), limit, lambda: _too_big(
            self.bag, "a compressed storage file", limit, "--max-file-mb", "file_bytes"))

    def __getattr__(self, name):
        return getattr(self.real, name)


@contextmanager
def bounded_decompression(bag):
    """Inside the block, every decompression of rosbags is bounded (module docstring), and
    its errors name `bag`. The replaced functions are put back when the block ends (one bag
    is read at a time: this is not for threads).

    Examples
    --------
    >>> from rosbags.rosbag1 import reader
    >>> from tofmap.io import limits
    >>> with bounded_decompression("run.bag"), limits(chunk_bytes=1000):
    ...     reader.decompressors["bz2"](bz2.compress(b"\\0" * 10**6))
    Traceback (most recent call last):
        ...
    tofmap.errors.LimitError: run.bag: a bz2 chunk inflates to more than 0 MB, the limit ...
    >>> reader.decompressors["bz2"] is bz2.decompress
    True
    """
    import lz4.frame
    from rosbags.rosbag1 import reader as reader1
    from rosbags.rosbag2 import reader as reader2, storage_mcap

    def limited(what):
        limit = LIMITS.chunk_bytes
        return limit, lambda: _too_big(bag, what, limit, "--max-chunk-mb", "chunk_bytes")

    def bz2_chunk(data):
        return _inflate(bz2.BZ2Decompressor, data, *limited("a bz2 chunk"))

    def lz4_chunk(data):
        return _inflate(lz4.frame.LZ4FrameDecompressor, data, *limited("an lz4 chunk"))

    def mcap_chunk(make, what):
        def run(data, size):  # an MCAP chunk declares its size: no more is decompressed
            limit, too_big = limited(what)
            if size > limit:
                raise too_big()
            return _inflate(make, data, size, lambda: FormatError(
                f"{shown(bag)}: {what} inflates past the {size:,} bytes it declares: corrupt or "
                "crafted"))
        return run

    saved = (dict(reader1.decompressors), reader2.zstd, dict(storage_mcap.DECOMPRESSORS))
    reader1.decompressors.update({"bz2": bz2_chunk, "lz4": lz4_chunk})
    reader2.zstd = _Zstd(saved[1], bag)
    storage_mcap.DECOMPRESSORS.update({
        "lz4": mcap_chunk(lz4.frame.LZ4FrameDecompressor, "an lz4 MCAP chunk"),
        "zstd": mcap_chunk(saved[1].ZstdDecompressor, "a zstd MCAP chunk")})
    try:
        yield
    finally:
        reader1.decompressors.clear()
        reader1.decompressors.update(saved[0])
        reader2.zstd = saved[1]
        storage_mcap.DECOMPRESSORS.clear()
        storage_mcap.DECOMPRESSORS.update(saved[2])


def check_chunks(reader, bag) -> None:
    """The chunks of the open ROS 1 bags of an AnyReader checked against their file: a chunk
    that claims more bytes than the file holds is a FormatError (rosbags would allocate what
    it claims), an uncompressed one over ``LIMITS.chunk_bytes`` a LimitError. `rosbag.open_bag`
    runs it on every bag it opens (tests/tool/cli/test_hostile_bags.py has bags to try it on).

    Examples
    --------
    >>> import tempfile
    >>> from rosbags.highlevel import AnyReader
    >>> from tofmap.io import limits
    >>> from tofmap.io.bagexample import write_example_bag
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     bag = write_example_bag(Path(tmp) / "tiny.bag")
    ...     with AnyReader([bag]) as reader:
    ...         check_chunks(reader, bag)  # a whole bag: nothing to say
    ...     with AnyReader([bag]) as reader, limits(chunk_bytes=100):  # its chunk holds more
    ...         check_chunks(reader, bag)
    Traceback (most recent call last):
        ...
    tofmap.errors.LimitError: .../tiny.bag: an uncompressed chunk inflates to more than 0 MB, the limit ...
    """
    from rosbags.rosbag1 import reader as reader1

    plain = reader1.decompressors.get("none")
    for sub in getattr(reader, "readers", []):
        chunks = getattr(sub, "chunks", None)
        if not isinstance(chunks, dict):
            continue
        size = Path(sub.path).stat().st_size
        for chunk in chunks.values():
            if chunk.datapos + chunk.datasize > size:
                raise FormatError(f"{shown(bag)}: a chunk claims {chunk.datasize:,} bytes but the "
                                  f"file holds {max(size - chunk.datapos, 0):,} after it: truncated"
                                  " or crafted")
            if chunk.decompressor is plain and chunk.datasize > LIMITS.chunk_bytes:
                raise _too_big(bag, "an uncompressed chunk", LIMITS.chunk_bytes, "--max-chunk-mb",
                               "chunk_bytes")


__all__ = ["bag_files", "bounded_decompression", "check_chunks"]
