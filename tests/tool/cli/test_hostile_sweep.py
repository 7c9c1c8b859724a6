"""Hostile inputs, part 3 (the second sweep): YAML alias bombs, lines and fields that would
cost minutes, option values that overflow, values that YAML or a table gives in the wrong
type, integers that float64 cannot hold, crafted images and headers, and outputs named inside
an input. Every case runs through the API and the command line (`hostile.check_api`,
`check_cli`: one line naming the file or the option, exit 2, every file byte-identical);
what must now succeed exactly is checked after them.
"""
import math
import os

import numpy as np
import pandas as pd
import pytest

from .hostile import READINGS, Cases, folder, good_map, small_log, two_runs  # noqa: F401
from tofmap import cli, io, metrics
from tofmap.io import laserscan, robots, sonarlog
from tofmap.io.readings_csv import read_readings
from tofmap.readings import Readings
from tofmap.validation import FormatError, NotAFileError, OutputError

CASES = Cases()
case = CASES.case


def yaml_bomb(key, levels=8, width=10):
    """A YAML "billion laughs": `key` aliases width^levels strings, in about 600 bytes."""
    lines = [f"l0: &l0 [{', '.join(['lol'] * width)}]"]
    lines += [f"l{i}: &l{i} [{', '.join([f'*l{i - 1}'] * width)}]" for i in range(1, levels + 1)]
    return "\n".join(lines + [f"{key}: *l{levels}"]) + "\n"


def manifest_with(folder, text):
    small_log(folder)
    path = folder / "run.yaml"
    path.write_text(path.read_text() + text)
    return path


# -- 1. YAML alias bombs, in every YAML reader ---------------------------------------------
@case(FormatError, "run.yaml: its aliases expand it by")
def yaml_bomb_in_a_log_manifest(folder, mp):
    small_log(folder)
    text = (folder / "run.yaml").read_text().replace("version: 1\n", "")
    (folder / "run.yaml").write_text(text + yaml_bomb("version"))
    return lambda: sonarlog.read_log("run.yaml"), ["map", "run.yaml", "--method", "atm"]


@case(FormatError, "m.yaml: its aliases expand it by")
def yaml_bomb_in_a_map_yaml(folder, mp):
    (folder / "m.yaml").write_text("resolution: 0.05\norigin: [0, 0, 0]\n" + yaml_bomb("image"))
    good_map(folder)
    return lambda: io.read_map("m.yaml"), ["compare", "m.yaml", "b.csv", "--plot", "p.png"]


@case(FormatError, "metadata.yaml: its aliases expand it by")
def yaml_bomb_in_a_ros2_bag_metadata(folder, mp):
    pytest.importorskip("rosbags")
    from tofmap.io import rosbag

    (folder / "bag").mkdir()
    (folder / "bag" / "metadata.yaml").write_text(yaml_bomb("rosbag2_bagfile_information"))
    return lambda: rosbag.read_sonar_bag("bag"), ["bag2log", "bag", "--list"]


@case(FormatError, "run.yaml: not a readable YAML manifest (an alias refers to the value")
def yaml_alias_to_itself(folder, mp):
    manifest_with(folder, "strict: &a [*a]\n")
    return lambda: sonarlog.read_log("run.yaml"), ["map", "run.yaml", "--method", "atm"]


@case(FormatError, "run.yaml: drop_repeats must be true or false, got ['x', 'x', 'x', 'x', ...]")
def a_long_list_value_gives_a_short_message(folder, mp):
    manifest_with(folder, "drop_repeats: [" + ", ".join(["x"] * 10_000) + "]\n")
    return lambda: sonarlog.read_log("run.yaml"), ["map", "run.yaml", "--method", "atm"]


@case(FormatError, "m.yaml: 4.6 MB, more than the 4.2 MB a map_server YAML file may hold")
def a_yaml_of_4_mb(folder, mp):
    (folder / "m.yaml").write_text("image: m.pgm\nresolution: 0.05\norigin: [0, 0, 0]\n"
                                   + "# padding\n" * 460_000)
    good_map(folder)
    return lambda: io.read_map("m.yaml"), ["compare", "m.yaml", "b.csv"]


# -- 3. lines that would cost minutes ------------------------------------------------------
@case(FormatError, "wide.csv: line 1 is longer than 1,048,576 bytes")
def one_line_of_three_million_fields(folder, mp):
    (folder / "wide.csv").write_bytes(b"1," * 3_000_000 + b"1\n")
    good_map(folder)
    return lambda: io.read_map("wide.csv"), ["compare", "wide.csv", "b.csv"]


@case(FormatError, "wide.csv: expected 2 or 3 columns (x, y[, z]), got 400001 on line 2")
def a_first_data_line_of_400000_fields(folder, mp):
    (folder / "wide.csv").write_bytes(b"# a comment\n" + b"1," * 400_000 + b"1\n")
    good_map(folder)
    return lambda: io.read_map("wide.csv"), ["compare", "wide.csv", "b.csv"]


@case(FormatError, "r.csv: the readings table's header (line 1) has 200,000 columns")
def a_header_of_200000_columns(folder, mp):
    (folder / "r.csv").write_text(",".join(f"c{i}" for i in range(200_000)) + "\n")
    return lambda: read_readings("r.csv"), ["map", "r.csv", "--method", "atm"]


# -- 5. option values and manifest values of the wrong type: no traceback -------------------
@case(ValueError, "a whole number from 1")
def max_points_inf(folder, mp):
    good_map(folder)

    def api():
        with io.limits(points=math.inf):
            pass
    return api, ["compare", "b.csv", "b.csv", "--max-points", "inf"]


@case(ValueError, "a whole number from 1")
def max_pixels_1e400(folder, mp):
    good_map(folder)

    def api():
        with io.limits(pixels=float("1e400")):
            pass
    return api, ["compare", "b.csv", "b.csv", "--max-pixels", "1e400"]


@case(ValueError, "a whole number from 1")
def max_file_mb_nan_and_max_readings_half(folder, mp):
    (folder / "r.csv").write_text(READINGS)

    def api():
        with io.limits(file_bytes=float("nan")):
            pass
    return api, ["map", "r.csv", "--method", "atm", "--max-file-mb", "nan", "--max-readings", "0.5"]


@case(FormatError, "run.yaml: unknown range_unit ['m']")
def range_unit_a_list(folder, mp):
    manifest_with(folder, "range_unit: [m]\n")
    return lambda: sonarlog.read_log("run.yaml"), ["map", "run.yaml", "--method", "atm"]


@case(FormatError, "run.yaml: unknown angle_unit {'a': 1}")
def angle_unit_a_mapping(folder, mp):
    manifest_with(folder, "angle_unit: {a: 1}\n")
    return lambda: sonarlog.read_log("run.yaml"), ["map", "run.yaml", "--method", "atm"]


@case(FormatError, "run.yaml: poses must name a CSV file, got ''")
def an_empty_table_name(folder, mp):
    small_log(folder, poses="''")
    return lambda: sonarlog.read_log("run.yaml"), ["map", "run.yaml", "--method", "atm"]


@case(NotAFileError, r"a\x00b.csv: cannot be read (a NUL byte in the name)")
def a_table_name_with_a_nul_byte(folder, mp):
    small_log(folder, poses='"a\\0b.csv"')
    return lambda: sonarlog.read_log("run.yaml"), ["map", "run.yaml", "--method", "atm"]


@case(FormatError, "r.csv: columns 4 and 5 of the header (line 1) are both named 'range_m'")
def two_columns_equal_once_stripped(folder, mp):
    (folder / "r.csv").write_text("sensor_x,sensor_y,los_rad,range_m,range_m \n0,0,0,1,2\n")
    return lambda: read_readings("r.csv"), ["map", "r.csv", "--method", "atm"]


@case(FormatError, "ring.csv: the columns x, x_m all give the mounting's x")
def mountings_with_x_and_x_m(folder, mp):
    (folder / "x.bag").write_bytes(b"never read")
    (folder / "ring.csv").write_text("sensor_id,x,x_m,y,angle\n0,0.1,0.2,0.0,0.0\n")
    return (lambda: robots.read_mountings("ring.csv"),
            ["bag2log", "x.bag", "--mountings", "ring.csv", "--out", "x.yaml"])


@case(FormatError, "nb.npy: not a readable .npy array")
def npy_header_without_its_closing_brace(folder, mp):
    hdr = b"{'descr': '<f8', 'fortran_order': False, 'shape': (2, 2), "
    hdr += b" " * (118 - len(hdr)) + b"\n"
    (folder / "nb.npy").write_bytes(b"\x93NUMPY\x01\x00" + len(hdr).to_bytes(2, "little") + hdr
                                    + b"\0" * 32)
    good_map(folder)
    return lambda: io.read_map("nb.npy"), ["compare", "nb.npy", "b.csv"]


@case(FormatError, "img.png: not a readable image")
def map_image_that_is_a_dds_with_one_byte_changed(folder, mp):
    from PIL import Image

    Image.new("RGBA", (4, 4)).save(folder / "img.dds")
    data = bytearray((folder / "img.dds").read_bytes())
    data[84] ^= 0xFF  # the pixel format's four-character code
    (folder / "img.png").write_bytes(bytes(data))
    (folder / "img.dds").unlink()
    (folder / "m.yaml").write_text("image: img.png\nresolution: 0.05\norigin: [0, 0, 0]\n")
    good_map(folder)
    return lambda: io.read_map("m.yaml"), ["compare", "m.yaml", "b.csv"]


# -- 6. values float64 cannot hold, and rows with one field too many ------------------------
@case(FormatError, "big.csv: line 3, column 1 holds the integer 4611686018427388416")
def text_integers_512_apart_near_2_62(folder, mp):
    (folder / "big.csv").write_text("x,y\n4611686018427387904,0\n4611686018427388416,0\n")
    good_map(folder)
    return lambda: io.read_map("big.csv"), ["compare", "big.csv", "b.csv"]


@case(ValueError, "i64.npy: 1 value(s) that float64 cannot hold exactly")
def npy_int64_512_apart_near_2_62(folder, mp):
    np.save(folder / "i64.npy", np.array([[2**62, 0], [2**62 + 512, 0]]))
    good_map(folder)
    return lambda: io.read_map("i64.npy"), ["compare", "i64.npy", "b.csv"]


@case(ValueError, "ld.npy: 1 value(s) that float64 cannot hold exactly")
def npy_of_long_doubles(folder, mp):
    if np.finfo(np.longdouble).nmant <= 52:
        pytest.skip("long double is float64 here")
    np.save(folder / "ld.npy", np.array([[np.longdouble(1) + np.finfo(np.longdouble).eps, 0]]))
    good_map(folder)
    return lambda: io.read_map("ld.npy"), ["compare", "ld.npy", "b.csv"]


@case(FormatError, "r.csv: line 2 has 5 columns, expected 4 like the header")
def readings_rows_one_field_longer_than_the_header(folder, mp):
    (folder / "r.csv").write_text("sensor_x,sensor_y,los_rad,range_m\n9,9,0,1,5\n8,8,0,1,5\n")
    return lambda: read_readings("r.csv"), ["map", "r.csv", "--method", "point_marking"]


@case(FormatError, "run_ranges.csv: line 2 has 4 columns, expected 3 like the header")
def log_table_rows_one_field_longer(folder, mp):
    small_log(folder)
    (folder / "run_ranges.csv").write_text("t,sensor_id,range\n0.5,0,1.0,7\n1,1,1.2,7\n")
    return lambda: sonarlog.read_log("run.yaml"), ["map", "run.yaml", "--method", "atm"]


@case(FormatError, "ring.csv: line 2 has 5 columns, expected 4 like the header")
def mountings_rows_one_field_longer(folder, mp):
    (folder / "x.bag").write_bytes(b"never read")
    (folder / "ring.csv").write_text("sensor_id,x_m,y_m,angle\n0,0.1,0.1,0.5,9\n1,0.1,-0.1,-0.5,9\n")
    return (lambda: robots.read_mountings("ring.csv"),
            ["bag2log", "x.bag", "--mountings", "ring.csv", "--out", "x.yaml"])


@case(FormatError, "ref_view.csv: line 3 has 8 columns, expected 7 like the header")
def laser_view_rows_one_field_longer(folder, mp):
    good_map(folder, "a.csv")
    good_map(folder, "ref.csv")
    view = "t,x,y,theta,angle_min,angle_max,range_max\n0,0,0,0,-1,1,4,9\n"
    (folder / "ref_view.csv").write_text("# tofmap laser view\n" + view)
    (folder / "r.csv").write_text(READINGS)
    return (lambda: laserscan.read_view("ref_view.csv"),
            ["compare", "a.csv", "ref.csv", "--crop", "--sonar", "r.csv", "--max-range", "6.5"])


# -- 7. an output named inside an input ------------------------------------------------------
@case(OutputError, "p.csv: is also an input of this command")
def map_out_is_the_poses_table_the_manifest_names(folder, mp):
    small_log(folder)
    os.rename(folder / "run_poses.csv", folder / "p.csv")
    text = (folder / "run.yaml").read_text().replace("run_poses.csv", "p.csv")
    (folder / "run.yaml").write_text(text)
    return (lambda: io.output_plan("p.csv", inputs=cli.common.input_files("run.yaml")),
            ["map", "run.yaml", "--method", "point_marking", "--out", "p.csv"])


@case(OutputError, "img.png: is also an input of this command")
def plot_is_the_image_of_the_input_map(folder, mp):
    io.write_ros_map(folder / "m.yaml", [[0.0, 0.0], [1.0, 1.0]])
    os.rename(folder / "m.pgm", folder / "img.png")  # a PGM under another name still reads
    text = (folder / "m.yaml").read_text().replace("m.pgm", "img.png")
    (folder / "m.yaml").write_text(text)
    good_map(folder)
    plan = io.OutputPlan(tuple(cli.common.input_files("m.yaml", "b.csv")))
    plan.add("img.png")
    return (plan.check,
            ["compare", "m.yaml", "b.csv", "--plot", "img.png"])


@case(OutputError, "metadata.yaml: is also an input of this command")
def log_written_over_the_metadata_of_the_bag(folder, mp):
    (folder / "bag").mkdir()
    (folder / "bag" / "metadata.yaml").write_text("rosbag2_bagfile_information: {}\n")
    return (lambda: sonarlog.log_outputs("bag/metadata.yaml", cli.common.input_files("bag")).check(),
            ["bag2log", "bag", "--robot", "pioneer3dx", "--out", "bag/metadata.yaml"])


# -- the two runs of every case ------------------------------------------------------------
(test_api_raises_one_line_naming_the_file_and_keeps_every_file,
 test_cli_exits_2_with_one_line_and_keeps_every_file) = two_runs(CASES)


# -- what must succeed, exactly ----------------------------------------------------------------
@pytest.mark.parametrize("ending", [b"\r", b"\r\n", b"\n"])
def test_every_line_ending_reads_every_row(folder, ending, capsys):
    rows = [b"x,y", b"0,0", b"1,1", b"2,0.5"]
    (folder / "m.csv").write_bytes(ending.join(rows) + ending)
    (folder / "n.csv").write_bytes(ending.join(rows[1:]))  # no header, no last line ending
    assert io.read_map("m.csv").tolist() == [[0, 0], [1, 1], [2, 0.5]]
    assert io.read_map("n.csv").tolist() == [[0, 0], [1, 1], [2, 0.5]]
    (folder / "r.csv").write_bytes(ending.join(READINGS.encode().splitlines()))
    assert read_readings("r.csv").range.tolist() == [1.0, 1.0]
    assert cli.main(["compare", "m.csv", "n.csv", "--format", "json"]) == 0
    assert '"hausdorff": 0.0' in capsys.readouterr().out


def test_a_ply_with_more_than_64_kb_of_header_comments_is_read(folder):
    comments = "".join(f"comment {'c' * 90} {i}\n" for i in range(2000))
    (folder / "c.ply").write_text(f"ply\nformat ascii 1.0\n{comments}element vertex 2\n"
                                  "property float x\nproperty float y\nend_header\n1 2\n3 4\n")
    assert io.read_map("c.ply").tolist() == [[1, 2], [3, 4]]


def test_integers_float64_holds_and_floats_beyond_2_53_are_read(folder):
    (folder / "m.csv").write_text("x,y\n4611686018427387904,0\n1e200,9007199254740992\n")
    assert io.read_map("m.csv").tolist() == [[2.0**62, 0], [1e200, 2.0**53]]
    np.save(folder / "i.npy", np.array([[2**62, -(2**53)], [3, 4]]))
    assert io.read_map("i.npy").tolist() == [[2.0**62, -(2.0**53)], [3, 4]]
    (folder / "r.csv").write_text("sensor_x,sensor_y,los_rad,range_m,sensor_id\n0,0,0,1,"
                                  "4611686018427388417\n")  # an id stays an integer
    assert read_readings("r.csv").sensor_id.tolist() == [4611686018427388417]


@pytest.mark.parametrize("scale", [1e154, 1e200])
def test_a_huge_map_aligned_to_itself_is_left_in_place_with_fitness_1(folder, scale, capsys):
    pts = np.random.default_rng(0).random((40, 2)) * scale
    io.write_map("m.csv", pts)
    assert cli.main(["compare", "m.csv", "m.csv", "--align", "--format", "json"]) == 0
    import json

    rec = json.loads(capsys.readouterr().out)
    al = rec["alignment"]
    assert al["fitness"] == 1.0 and al["rotation_deg"] == 0.0 and rec["hausdorff"] == 0.0
    moved = metrics.compare(pts + [scale / 100, 0], pts, align=True)
    assert moved.alignment.accepted and np.isfinite(moved.alignment.rotation).all()
    assert abs(moved.alignment.translation[0] / scale + 0.01) < 1e-9


def test_the_api_refuses_complex_and_string_coordinates_and_reads_words_as_booleans():
    with pytest.raises(ValueError, match="sensor_xy: must hold real numbers, got complex"):
        Readings([[1 + 1j, 0.0]], [0.0], [1.0])
    with pytest.raises(ValueError, match="los: must hold real numbers, got complex"):
        Readings([[0.0, 0.0]], [0.5 + 2j], [1.0])
    with pytest.raises(ValueError, match="range: must hold real numbers, got dtype <U"):
        Readings([[0.0, 0.0]], [0.0], ["1.0"])
    assert Readings([[0.0, 0.0]] * 2, [0.0, 0.1], [1.0, 1.0], echo=["no", "No"]).echo.tolist() \
        == [False, False]
    assert Readings([[0.0, 0.0]], [0.0], [1.0], echo=["yes"]).echo.tolist() == [True]
    with pytest.raises(ValueError, match="echo: must hold true/false or 1/0, got 'maybe'"):
        Readings([[0.0, 0.0]], [0.0], [1.0], echo=["maybe"])
    with pytest.raises(ValueError, match="P: coordinates must be real numbers"):
        metrics.compare(np.array([[1 + 1j, 0]]), [[0.0, 0.0]])
    with pytest.raises(ValueError, match="cannot hold exactly"):
        metrics.compare(np.array([[2**62 + 512, 0], [0, 0]]), [[0.0, 0.0]])
    frame = pd.DataFrame({"sensor_x": [0.0], "sensor_y": [0.0], "los_rad": [0.0], "range_m": [1.0]})
    assert len(Readings.from_frame(frame)) == 1
