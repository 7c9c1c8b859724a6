"""ROS 1 bags without an index: an unfinished recording (``.bag.active``) or a cut-off file,
read up to its last whole record.

``rosbag record`` writes a ROS 1 bag (format 2.0) as a stream of records: the bag header,
then chunks, each holding connection records (a topic, its type and its message
definition) and message records (a connection id, a time, the serialized message); the
index (connection and chunk-info records, pointed to by the header's ``index_pos``) is
written only when the recording ends. A recording that was killed has ``index_pos`` 0, a
file cut short has an index past its end; `rosbags` refuses both ("reindex", which needs
ROS 1). Every record starts with its header's length and its data's length, so the records
can be walked from the start: `scan_records` does that, and `recover` writes the connections
and messages it finds into a new, indexed bag that `rosbags` reads. Chunks are decompressed
by rosbags' decompressors (bounded inside `baglimits.bounded_decompression`); an
uncompressed chunk cut short gives its whole messages, a compressed one is left out.
"""
from __future__ import annotations

import struct
from pathlib import Path

from ..validation import FormatError
from .files import shown

MAGIC = b"#ROSBAG V2.0\n"
_OP_MESSAGE, _OP_HEADER, _OP_CHUNK, _OP_CONNECTION = 2, 3, 5, 7


def _fields(raw: bytes) -> dict:
    out, i = {}, 0
    while i + 4 <= len(raw):
        (n,) = struct.unpack_from("<I", raw, i)
        name, _, value = raw[i + 4:i + 4 + n].partition(b"=")
        out[name.decode("latin-1")] = value
        i += 4 + n
    return out


def _records(data, start: int = 0):
    """(header fields, data, None, end) of every whole record of `data` from `start`; the
    first one cut short ends the walk, given last as (fields, None, what it holds, end) when
    its header is whole."""
    i = start
    while i + 4 <= len(data):
        (hlen,) = struct.unpack_from("<I", data, i)
        if i + 8 + hlen > len(data):
            return
        fields = _fields(data[i + 4:i + 4 + hlen])
        (dlen,) = struct.unpack_from("<I", data, i + 4 + hlen)
        body = i + 8 + hlen
        if body + dlen > len(data):
            yield fields, None, data[body:], len(data)
            return
        yield fields, data[body:body + dlen], None, body + dlen
        i = body + dlen


def needs_recovery(path) -> bool:
    """Is `path` a ROS 1 bag that rosbags cannot read for want of its index (``index_pos`` 0,
    or an index beyond the file's end)?

    Examples
    --------
    >>> import tempfile
    >>> header = b"index_pos=" + bytes(8)
    >>> record = struct.pack("<I", len(header) + 4) + struct.pack("<I", len(header)) + header
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     bag = Path(tmp) / "run.bag.active"
    ...     _ = bag.write_bytes(MAGIC + record + struct.pack("<I", 0))
    ...     needs_recovery(bag), needs_recovery(Path(tmp))
    (True, False)
    """
    path = Path(path)
    if not path.is_file():
        return False
    with open(path, "rb") as fh:
        head = fh.read(len(MAGIC) + 4096)
    if not head.startswith(MAGIC):
        return False
    for fields, *_ in _records(head, len(MAGIC)):
        pos = fields.get("index_pos")
        if pos is None or len(pos) != 8:
            return False
        (index_pos,) = struct.unpack("<Q", pos)
        return index_pos == 0 or index_pos >= path.stat().st_size
    return False


def scan_records(path):
    """The connections {id: (topic, type, md5sum, definition)} and messages [(id, time ns,
    raw bytes)] of a ROS 1 bag, walked record by record up to the last whole one; and how
    many bytes follow the last whole top-level record (0: the file ends with one).

    See Also
    --------
    recover : an indexed copy from them (its example writes and cuts a bag).

    Examples
    --------
    >>> import tempfile
    >>> from tofmap.io.bagexample import write_example_bag
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     conns, messages, left = scan_records(write_example_bag(Path(tmp) / "tiny.bag"))
    >>> sorted(topic for topic, *_ in conns.values()), len(messages)
    (['/pose', '/scan', '/sonar', '/tf_static'], 7)
    >>> left  # bytes after the last whole record: none, the file ends with its index
    0
    """
    import mmap

    with open(path, "rb") as fh:
        if not Path(path).stat().st_size:
            return {}, [], 0
        with mmap.mmap(fh.fileno(), 0, access=mmap.ACCESS_READ) as data:  # a bag may be GBs
            return _scan(data, path)


def _scan(data, path):
    from rosbags.rosbag1 import reader as reader1

    conns, messages = {}, []

    def connection(fields, body):
        info = _fields(body)
        conn = struct.unpack("<I", fields["conn"])[0]
        conns[conn] = (fields["topic"].decode(), info.get("type", b"").decode(),
                       info.get("md5sum", b"").decode(), info.get("message_definition", b"").decode())

    def inner(chunk: bytes):
        for fields, body, *_ in _records(chunk):
            if body is None:  # cut short
                return
            op = fields.get("op", b"\0")[0]
            if op == _OP_CONNECTION:
                connection(fields, body)
            elif op == _OP_MESSAGE:
                sec, nsec = struct.unpack("<II", fields["time"])
                messages.append((struct.unpack("<I", fields["conn"])[0], sec * 10**9 + nsec, body))

    end = len(MAGIC)
    for fields, body, partial, stop in _records(data, len(MAGIC)):
        op = fields.get("op", b"\0")[0]
        if body is None:  # the last record, cut short
            if op == _OP_CHUNK and fields.get("compression") == b"none":
                inner(partial)
            break
        end = stop
        if op == _OP_CHUNK:
            compression = fields.get("compression", b"none").decode()
            if compression not in reader1.decompressors:
                raise FormatError(f"{shown(path)}: a chunk compressed with {compression!r}, which "
                                  "rosbags does not read")
            inner(reader1.decompressors[compression](body))
        elif op == _OP_CONNECTION:
            connection(fields, body)
    return conns, messages, len(data) - end


def recover(path, out) -> tuple[Path, str]:
    """Write the whole records of the unindexed or cut-off ROS 1 bag `path` into a new,
    indexed bag `out`; returns (out, a note saying what was read).

    Examples
    --------
    A recording of 2000 messages on one topic, cut off halfway (its index and the second half
    of its one chunk lost):

    >>> import tempfile
    >>> from rosbags.rosbag1 import Writer
    >>> from rosbags.typesys import Stores, get_typestore
    >>> from tofmap.io.rosbag import open_bag
    >>> ts = get_typestore(Stores.ROS1_NOETIC)
    >>> Int32 = ts.types["std_msgs/msg/Int32"]
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     bag, cut = Path(tmp) / "run.bag", Path(tmp) / "run.bag.active"
    ...     with Writer(bag) as writer:
    ...         conn = writer.add_connection("/count", Int32.__msgtype__, typestore=ts)
    ...         for i in range(2000):
    ...             writer.write(conn, (i + 1) * 10**9, ts.serialize_ros1(Int32(data=i), Int32.__msgtype__))
    ...     _ = cut.write_bytes(bag.read_bytes()[:bag.stat().st_size // 2])
    ...     print(needs_recovery(bag), needs_recovery(cut))
    ...     copy, text = recover(cut, Path(tmp) / "copy.bag")
    ...     with open_bag(copy) as reader:
    ...         values = [reader.deserialize(raw, c.msgtype).data for c, _, raw in reader.messages()]
    False True
    >>> print(text)
    not indexed (an unfinished recording?): read up to its last whole record, 1200 messages on 1 topic; the file ends inside a record (cut off)
    >>> values == list(range(1200))
    True
    """
    from rosbags.rosbag1 import Writer
    from rosbags.typesys.msg import normalize_msgtype

    conns, messages, left = scan_records(path)
    if not conns:
        raise FormatError(f"{shown(path)}: a ROS 1 bag without an index, and no whole connection "
                          "record in it: nothing to read")
    out = Path(out)
    made = {}
    with Writer(out) as writer:
        for conn, (topic, msgtype, md5sum, msgdef) in sorted(conns.items()):
            made[conn] = writer.add_connection(topic, normalize_msgtype(msgtype), msgdef=msgdef,
                                               md5sum=md5sum)
        for conn, time, raw in messages:
            if conn in made:
                writer.write(made[conn], time, raw)
    tail = "; the file ends inside a record (cut off)" if left else ""
    return out, (f"not indexed (an unfinished recording?): read up to its last whole record, "
                 f"{len(messages)} messages on {len(conns)} topic{'s' if len(conns) != 1 else ''}"
                 f"{tail}")


__all__ = ["MAGIC", "needs_recovery", "scan_records", "recover"]
