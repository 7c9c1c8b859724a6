"""PCD (ASCII, binary, binary_compressed), LAS, LAZ and E57: round trips, crafted files, and
the chunked readers (`tofmap.io.chunks`) against the whole-file readers."""
import struct
import subprocess
import sys

import numpy as np
import pytest

from tofmap import io
from tofmap.io.chunks import map_chunks
from tofmap.io.pcd import ENCODINGS
from tofmap.validation import FormatError, LimitError

rng = np.random.default_rng(7)


def _every_double(n, d):
    """Random finite doubles of every magnitude (bit patterns), for lossless round trips."""
    bits = rng.integers(0, 2**63 - 1, (n, d), dtype=np.int64).view(np.float64)
    bits[~np.isfinite(bits)] = 1.5
    return bits


@pytest.mark.parametrize("encoding", ENCODINGS)
@pytest.mark.parametrize("dims", (2, 3))
def test_pcd_round_trip_bit_for_bit(tmp_path, encoding, dims):
    P = _every_double(500, dims)
    path = io.write_pcd(tmp_path / "m.pcd", P, encoding)
    back = io.read_map(path)
    assert back.shape == P.shape and np.array_equal(back.view(np.int64), P.view(np.int64))


def test_las_and_laz_round_trip_on_the_grid(tmp_path):
    steps = rng.integers(-10**6, 10**6, (1000, 3))
    scale, offset = 1e-3, np.floor(steps.min(axis=0) * 1e-3 / 1e-3) * 1e-3
    P = steps * scale + offset  # the values LAS decodes X scale + offset to
    for name in ("m.las", "m.laz"):
        back = io.read_map(io.write_las(tmp_path / name, P, scale=scale))
        assert np.abs(back - P).max() <= scale / 2
        again = io.read_map(io.write_las(tmp_path / f"again_{name}", back, scale=scale))
        assert np.array_equal(again, back)  # on its own grid: exact
    assert (tmp_path / "m.laz").stat().st_size < (tmp_path / "m.las").stat().st_size


def test_e57_round_trip_is_float32_exact(tmp_path):
    # pye57 writes single precision: a map of float32 values reads back bit for bit, any
    # other is rounded to the nearest float32, once
    P = rng.normal(size=(300, 3)) * 10.0 ** rng.integers(-9, 10, (300, 3))
    P32 = P.astype(np.float32).astype(np.float64)
    assert np.array_equal(io.read_map(io.write_e57(tmp_path / "a.e57", P32)), P32)
    assert np.array_equal(io.read_map(io.write_e57(tmp_path / "b.e57", P)), P32)


def _pcd_head(points, data="binary", fields="x y z", size="8 8 8", type_="F F F", count="1 1 1",
              width=None):
    return (f"VERSION 0.7\nFIELDS {fields}\nSIZE {size}\nTYPE {type_}\nCOUNT {count}\nWIDTH "
            f"{points if width is None else width}\nHEIGHT 1\nPOINTS {points}\nDATA {data}\n").encode()


@pytest.mark.parametrize("content, words", [
    (_pcd_head(10**6) + bytes(48), "claims 1,000,000 points"),
    (_pcd_head(2, "binary_compressed") + struct.pack("<II", 10, 10**9) + bytes(10),
     "compressed PCD block claims"),
    (_pcd_head(2, "binary_compressed") + struct.pack("<II", 10**6, 48) + bytes(10),
     "compressed PCD block claims"),
    (_pcd_head(2, width=3), "WIDTH x HEIGHT"),
    (_pcd_head(2, fields="a b c"), "no single x and y"),
    (_pcd_head(2, size="8 8"), "3 FIELDS but 2 SIZE"),
    (_pcd_head(2, type_="F F Q"), "not a PCD type"),
    (_pcd_head(2, "lzma"), "unknown PCD DATA"),
    (_pcd_head(3, "ascii") + b"1 2 3\n4 5 6\n7 8 9\n1 2 3\n", "claims 3 points but the file holds 4"),
    (_pcd_head(2, "ascii") + b"1 2 x\n4 5 6\n", "not a readable PCD file"),
    (b"VERSION 0.7\nFIELDS x y z\n", "no DATA line"),
    (b"ply\nformat ascii 1.0\n", "not a PCD file"),
])
def test_crafted_pcd_files_are_format_errors(tmp_path, content, words):
    path = tmp_path / "bad.pcd"
    path.write_bytes(content)
    with pytest.raises(FormatError, match=words) as info:
        io.read_map(path)
    assert str(info.value).startswith(str(path))


def test_pcd_nan_points_are_dropped_with_a_note_and_the_limit_holds(tmp_path):
    P = np.array([[0.0, 1.0, 2.0], [np.nan, np.nan, np.nan], [3.0, 4.0, 5.0]])
    path = tmp_path / "organised.pcd"
    path.write_bytes(_pcd_head(3) + P.tobytes())
    with pytest.warns(UserWarning, match="1 of 3 points have NaN"):
        assert io.read_map(path).tolist() == [[0.0, 1.0, 2.0], [3.0, 4.0, 5.0]]
    with io.limits(points=2), pytest.raises(LimitError, match="--max-points"):
        io.read_map(path)


def test_crafted_las_and_laz_files(tmp_path):
    good = io.write_las(tmp_path / "m.las", rng.uniform(0, 10, (100, 3)))
    data = bytearray(good.read_bytes())
    data[107:111] = struct.pack("<I", 10**9)  # legacy point count of a LAS 1.2 header
    crafted = tmp_path / "crafted.las"
    crafted.write_bytes(bytes(data))
    with pytest.raises(FormatError, match="claims 1,000,000,000 points") as info:
        io.read_map(crafted)
    assert str(info.value).startswith(str(crafted))
    truncated = tmp_path / "cut.laz"
    truncated.write_bytes(io.write_las(tmp_path / "m.laz", rng.uniform(0, 10, (5000, 3)))
                          .read_bytes()[:2000])
    with pytest.raises(FormatError, match="cut.laz"):
        io.read_map(truncated)
    (tmp_path / "no.las").write_bytes(b"NOTLAS" + bytes(300))
    with pytest.raises(FormatError, match="no 'LASF' signature"):
        io.read_map(tmp_path / "no.las")


def test_crafted_e57_files(tmp_path):
    good = io.write_e57(tmp_path / "m.e57", rng.uniform(0, 10, (2000, 3))).read_bytes()
    for name, content in (("cut.e57", good[: len(good) // 2]), ("flip.e57", good[:3000] +
                          bytes(b ^ 0xFF for b in good[3000:3100]) + good[3100:]),
                          ("not.e57", b"PK" + good[2:])):
        (tmp_path / name).write_bytes(content)
        with pytest.raises(FormatError) as info:
            io.read_map(tmp_path / name)
        assert str(info.value).startswith(str(tmp_path / name))


def test_command_line_error_is_one_line(tmp_path):
    (tmp_path / "bad.pcd").write_bytes(_pcd_head(10**6) + bytes(48))
    io.write_pcd(tmp_path / "ok.pcd", rng.uniform(0, 1, (10, 3)))
    run = subprocess.run([sys.executable, "-m", "tofmap", "compare", str(tmp_path / "bad.pcd"),
                          str(tmp_path / "ok.pcd")], capture_output=True, text=True)
    assert run.returncode == 2 and run.stdout == ""
    assert run.stderr.count("\n") == 1 and run.stderr.startswith(f"tofmap: error: {tmp_path}/bad.pcd:")


@pytest.mark.parametrize("name, write", [
    ("m.npy", lambda p, P: io.write_npy(p, P)), ("m.csv", lambda p, P: io.write_text(p, P)),
    ("b.pcd", lambda p, P: io.write_pcd(p, P, "binary")),
    ("a.pcd", lambda p, P: io.write_pcd(p, P, "ascii")),
    ("c.pcd", lambda p, P: io.write_pcd(p, P, "binary_compressed")),
    ("m.laz", lambda p, P: io.write_las(p, P)), ("m.e57", lambda p, P: io.write_e57(p, P)),
    ("m.ply", lambda p, P: io.write_ply(p, P))])
def test_chunks_give_the_whole_map(tmp_path, name, write):
    P = rng.uniform(-50, 50, (5000, 3))
    path = write(tmp_path / name, P)
    chunks = map_chunks(path, chunk_points=1200, chunk_bytes=20_000)
    joined = np.concatenate([chunks.read(i) for i in range(len(chunks))])
    assert np.array_equal(joined, io.read_map(path))
    assert np.array_equal(chunks.to_dask().compute(scheduler="synchronous"), joined)
    if name.endswith((".npy", ".csv", "b.pcd", ".laz")):
        assert len(chunks) > 1
    assert np.array_equal(map_chunks(path, dims=2).read(0), io.read_map(path, dims=2)[: len(
        map_chunks(path, dims=2).read(0))])


def test_text_chunks_explain_a_bad_cell_and_nan(tmp_path):
    path = tmp_path / "m.csv"
    path.write_text("x,y\n" + "".join(f"{i},{i}\n" for i in range(3000)) + "5,abc\n")
    chunks = map_chunks(path, chunk_bytes=4000)
    with pytest.raises(FormatError, match="line 3002, column 2 holds the non-numeric value 'abc'"):
        [chunks.read(i) for i in range(len(chunks))]
    path.write_text("x,y\n1,2\nnan,3\n")
    with pytest.raises(FormatError, match="NaN or infinite"):
        map_chunks(path).read(0)


def test_an_e57_scan_index_past_the_last_scan_is_named(tmp_path):
    pytest.importorskip("pye57")
    from tofmap.io.e57 import read_scan, write_e57
    from tofmap.validation import InputError

    path = write_e57(tmp_path / "one.e57", [(0.0, 0.0, 1.0), (1.0, 0.0, 1.0)])
    with pytest.raises(InputError, match="has 1 scan"):
        read_scan(path, 1)
