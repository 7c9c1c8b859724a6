"""Map file readers and writers (tofmap.io): round trips, map_server semantics, errors."""
import numpy as np
import pandas as pd
import pytest
from plyfile import PlyData, PlyElement

from tofmap import io
from tofmap.validation import OutputError


@pytest.fixture
def pts2():
    return np.random.default_rng(7).uniform(-3, 3, (40, 2))


@pytest.fixture
def pts3():
    return np.random.default_rng(8).uniform(-3, 3, (30, 3))


# -- round trips -----------------------------------------------------------------------
@pytest.mark.parametrize("name", ["m.csv", "m.tsv", "m.txt", "m.npy", "m.ply"])
@pytest.mark.parametrize("which", ["pts2", "pts3"])
def test_write_map_read_map_round_trip_is_lossless(tmp_path, name, which, request):
    P = request.getfixturevalue(which)
    io.write_map(tmp_path / name, P)
    assert np.array_equal(io.read_map(tmp_path / name), P)


def test_text_written_by_numpy_without_header_reads_back(tmp_path, pts3):
    np.savetxt(tmp_path / "a.xyz", pts3, fmt="%.17g")            # white space
    np.savetxt(tmp_path / "b.csv", pts3, fmt="%.17g", delimiter=",", header="x,y,z", comments="")
    np.savetxt(tmp_path / "c.dat", pts3, fmt="%.17g", delimiter="\t")
    for name in ("a.xyz", "b.csv", "c.dat"):
        assert np.array_equal(io.read_map(tmp_path / name), pts3), name


def test_text_with_comments_blank_lines_semicolons_and_header(tmp_path):
    (tmp_path / "m.txt").write_text("# exported by a tool\nX;Y\n1.5;2\n\n# mid comment\n-3;4e-2\n")
    assert io.read_map(tmp_path / "m.txt").tolist() == [[1.5, 2.0], [-3.0, 0.04]]


def test_npy_written_by_numpy_reads_back(tmp_path, pts2):
    np.save(tmp_path / "m.npy", pts2.astype(np.float32))
    assert np.array_equal(io.read_map(tmp_path / "m.npy"), pts2.astype(np.float32).astype(float))


@pytest.mark.parametrize("text", [True, False])
def test_ply_written_by_plyfile_ascii_and_binary_reads_back(tmp_path, pts3, text):
    rec = np.array([tuple(p) for p in pts3], dtype=[("x", "f4"), ("y", "f4"), ("z", "f4")])
    face = np.array([([0, 1, 2],)], dtype=[("vertex_indices", "i4", (3,))])
    PlyData([PlyElement.describe(rec, "vertex"), PlyElement.describe(face, "face")],
            text=text).write(str(tmp_path / "m.ply"))
    assert np.array_equal(io.read_map(tmp_path / "m.ply"), pts3.astype(np.float32).astype(float))


def test_write_ply_ascii_round_trip(tmp_path, pts3):
    io.write_ply(tmp_path / "m.ply", pts3, binary=False)
    assert (tmp_path / "m.ply").read_bytes().startswith(b"ply\nformat ascii")
    assert np.array_equal(io.read_map(tmp_path / "m.ply"), pts3)


def test_dims_2_projects_a_3d_map_on_the_floor_plane(tmp_path, pts3):
    io.write_map(tmp_path / "m.ply", pts3)
    assert np.array_equal(io.read_map(tmp_path / "m.ply", dims=2), pts3[:, :2])
    io.write_map(tmp_path / "m.csv", pts3[:, :2])
    with pytest.raises(ValueError, match="2-D, cannot read it as 3-D"):
        io.read_map(tmp_path / "m.csv", dims=3)


def test_format_flag_overrides_the_extension(tmp_path, pts2):
    np.save(tmp_path / "m.npy", pts2)
    (tmp_path / "m.npy").rename(tmp_path / "m.bin")
    with pytest.raises(ValueError, match="cannot tell the map format"):
        io.read_map(tmp_path / "m.bin")
    assert np.array_equal(io.read_map(tmp_path / "m.bin", format="npy"), pts2)
    with pytest.raises(ValueError, match="unknown map format 'lasx'"):
        io.read_map(tmp_path / "m.bin", format="lasx")
    with pytest.raises(ValueError, match="not a LAS/LAZ file"):   # a format named wrongly
        io.read_map(tmp_path / "m.bin", format="las")


# -- ROS map_server maps ---------------------------------------------------------------
def _ros_map(tmp_path, image, header=b"P5", origin=(0.0, 0.0, 0.0), **meta):
    h, w = image.shape
    if header == b"P5":
        body = image.astype(np.uint8).tobytes()
    else:
        body = "\n".join(" ".join(str(v) for v in row) for row in image).encode()
    (tmp_path / "map.pgm").write_bytes(header + f"\n# a comment\n{w} {h}\n255\n".encode() + body)
    lines = ["image: map.pgm", "resolution: 0.1", f"origin: [{origin[0]}, {origin[1]}, {origin[2]}]"]
    lines += [f"{k}: {v}" for k, v in meta.items()]
    (tmp_path / "map.yaml").write_text("\n".join(lines) + "\n")
    return tmp_path / "map.yaml"


@pytest.mark.parametrize("header", [b"P5", b"P2"])
def test_ros_map_occupied_cells_are_cell_centres_with_row_0_at_the_top(tmp_path, header):
    img = np.full((3, 4), 254)
    img[0, 0] = 0      # top-left cell: x in [1.0, 1.1], y in [2.2, 2.3] for origin (1, 2)
    img[2, 3] = 10     # bottom-right: x in [1.3, 1.4], y in [2.0, 2.1]
    img[1, 1] = 205    # unknown grey (p = 0.196): not occupied
    path = _ros_map(tmp_path, img, header, origin=(1.0, 2.0, 0.0))
    pts = io.read_map(path)
    np.testing.assert_allclose(pts, [[1.05, 2.25], [1.35, 2.05]], atol=1e-12)
    np.testing.assert_allclose(io.read_map(tmp_path / "map.pgm"), pts)  # the .pgm finds its .yaml


def test_ros_map_negate_and_occupied_thresh(tmp_path):
    img = np.array([[0, 100, 200, 255]])
    # p = (255 - v) / 255 = 1, 0.61, 0.22, 0: thresh 0.5 -> first two occupied
    path = _ros_map(tmp_path, img, occupied_thresh=0.5)
    np.testing.assert_allclose(io.read_map(path), [[0.05, 0.05], [0.15, 0.05]], atol=1e-12)
    # negate: p = v / 255 = 0, 0.39, 0.78, 1 -> last two occupied
    path = _ros_map(tmp_path, img, occupied_thresh=0.5, negate=1)
    np.testing.assert_allclose(io.read_map(path), [[0.25, 0.05], [0.35, 0.05]], atol=1e-12)


def test_ros_map_yaw_rotates_the_grid_about_the_origin(tmp_path):
    img = np.array([[254, 0]])   # cell centre (0.15, 0.05) in the map frame
    path = _ros_map(tmp_path, img, origin=(1.0, 0.0, np.pi / 2))
    np.testing.assert_allclose(io.read_map(path), [[1.0 - 0.05, 0.15]], atol=1e-12)


def test_write_ros_map_round_trip_of_cell_centres(tmp_path):
    res = 0.05
    cells = np.array([[0, 0], [3, 1], [5, 7], [-2, 4]])
    P = (cells + 0.5) * res + [1.0, -2.0]
    io.write_ros_map(tmp_path / "m.yaml", P, resolution=res)
    back = io.read_map(tmp_path / "m.yaml")
    np.testing.assert_allclose(back[np.lexsort(back.T[::-1])], P[np.lexsort(P.T[::-1])], atol=1e-9)


def test_ros_map_errors_name_the_file(tmp_path):
    (tmp_path / "lone.pgm").write_bytes(b"P5\n1 1\n255\n\x00")
    with pytest.raises(ValueError, match=r"lone.pgm: a ROS map image needs its YAML"):
        io.read_map(tmp_path / "lone.pgm")
    (tmp_path / "m.yaml").write_text("image: m.pgm\nresolution: 0.05\n")
    with pytest.raises(ValueError, match=r"m.yaml: the map YAML lacks origin"):
        io.read_map(tmp_path / "m.yaml")
    path = _ros_map(tmp_path, np.full((2, 2), 254))
    with pytest.raises(ValueError, match="no occupied cells"):
        io.read_map(path)
    (tmp_path / "map.pgm").write_bytes(b"P5\n4 4\n255\n\x00\x00")
    with pytest.raises(ValueError, match="truncated"):
        io.read_map(path)
    with pytest.raises(ValueError, match="2-D"):
        io.write_ros_map(tmp_path / "w.yaml", np.zeros((2, 3)))


# -- errors ----------------------------------------------------------------------------
@pytest.mark.parametrize("content, message", [
    ("", "the file is empty"),
    ("x,y\n", "header line but no data"),
    ("1\n2\n", "expected 2 or 3 columns .*got 1"),
    ("1,2,3,4\n", "expected 2 or 3 columns .*got 4"),
    ("x,y\n1,2\n3,abc\n", "line 3, column 2 holds the non-numeric value 'abc'"),
    ("1,2\n3,\n", "line 2, column 2 holds an empty cell"),
    ("1,2\nnan,3\n", "NaN or infinite coordinates \\(first on line 2\\)"),
    ("1 2\n3 inf\n", "NaN or infinite coordinates \\(first on line 2\\)"),
    ("1,2\n3,4,5\n", "line 2 has 3 columns, expected 2"),
])
def test_bad_text_maps_raise_value_error_naming_file_and_problem(tmp_path, content, message):
    path = tmp_path / "bad.csv"
    path.write_text(content)
    with pytest.raises(ValueError, match=f"bad.csv: .*{message}"):
        io.read_map(path)


def test_missing_file_raises_file_not_found_naming_it(tmp_path):
    for name in ("none.csv", "none.npy", "none.ply", "none.yaml"):
        with pytest.raises(FileNotFoundError, match=f"{name}: no such file"):
            io.read_map(tmp_path / name)


def test_bad_binary_files_raise_value_error(tmp_path):
    (tmp_path / "e.npy").write_bytes(b"")
    (tmp_path / "g.npy").write_bytes(b"garbage")
    np.save(tmp_path / "v.npy", np.arange(3.0))
    (tmp_path / "g.ply").write_bytes(b"not a ply")
    rec = np.zeros(2, dtype=[("a", "f4")])
    PlyData([PlyElement.describe(rec, "other")]).write(str(tmp_path / "nv.ply"))
    for name, message in (("e.npy", "empty"), ("g.npy", "not a readable .npy"),
                          ("v.npy", "1-D"), ("g.ply", "not a readable PLY"),
                          ("nv.ply", "no 'vertex' element")):
        with pytest.raises(ValueError, match=f"{name}: .*{message}"):
            io.read_map(tmp_path / name)


def test_failed_write_leaves_the_existing_file_and_no_temporary(tmp_path, pts2):
    path = tmp_path / "m.csv"
    io.write_map(path, pts2)
    before = path.read_bytes()
    bad = pts2.copy()
    bad[3, 1] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        io.write_map(path, bad)
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.csv"]


def test_write_interrupted_mid_file_leaves_the_existing_file(tmp_path, pts2, monkeypatch):
    path = tmp_path / "m.csv"
    io.write_map(path, pts2)
    before = path.read_bytes()

    def half_then_fail(self, target, **kw):
        with open(target, "w") as fh:
            fh.write("x,y\n1,")
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(pd.DataFrame, "to_csv", half_then_fail)
    with pytest.raises(OutputError, match=r"m\.csv: cannot write \(No space left on device\)"):
        io.write_map(path, pts2[:5])
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.csv"]


# -- exact answers where the input is odd but valid ----------------------------------------
@pytest.mark.parametrize("content, expected", [
    (b"\xef\xbb\xbf1,2\n3,4\n", [[1, 2], [3, 4]]),        # a BOM, no header: two points
    (b'"1","2"\n3,4\n', [[1, 2], [3, 4]]),                # quoted numbers are data
    (b'"x","y"\n1,2\n', [[1, 2]]),                        # quoted names are a header
    (b"\xef\xbb\xbfx,y\n1,2\n", [[1, 2]]),                # a BOM before a header
    (b"# comment\n\n1 2\n  3   4  \n", [[1, 2], [3, 4]]),
    (b"1;2\r\n3;4\r\n", [[1, 2], [3, 4]]),
])
def test_text_header_rule_keeps_every_data_line(tmp_path, capsys, content, expected):
    from tofmap import cli

    (tmp_path / "m.csv").write_bytes(content)
    assert io.read_map(tmp_path / "m.csv").tolist() == expected
    assert cli.main(["compare", str(tmp_path / "m.csv"), str(tmp_path / "m.csv"), "--format", "json"]) == 0
    assert f'"points_a": {len(expected)}' in capsys.readouterr().out


@pytest.mark.parametrize("data, where", [(b"\xef\xbb\xbfx,y\n1,\xff\n", "byte 0xff on line 2"),
                                         (b"\xef\xbb\xbf\xff", "byte 0xff on line 1")])
def test_a_bad_byte_after_a_byte_order_mark_is_named_where_it_is(data, where, tmp_path):
    from tofmap.io import files, lines
    from tofmap.validation import FormatError

    with pytest.raises(FormatError, match=where):
        files.decode_text(data, "a.csv")
    path = tmp_path / "a.csv"
    path.write_bytes(data)
    with pytest.raises(FormatError, match="byte 0xff"):
        list(lines.lines(path))
