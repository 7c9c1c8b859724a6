"""Hostile inputs, part 2: what a file holds. Crafted headers (.npy, PLY, PGM, PNG, a
manifest), messages that must name the file (non-UTF-8 bytes, ragged rows, a random-bytes bag,
escape bytes), values that are surely mistakes (degrees, millimetres, overflowing echoes,
fractional ids, "maybe"), and a missing optional package. Every case runs through the API and
the command line (`hostile.check_api`, `check_cli`).
"""
import subprocess
import sys

import numpy as np
import pytest

from tests.helpers import DEADLINE
from tofmap import io
from tofmap.io import robots, sonarlog
from tofmap.io.readings_csv import read_readings
from tofmap.validation import FormatError, LimitError, MissingExtraError, UnitError

from .hostile import (  # noqa: F401
    READINGS,
    Cases,
    check_api,
    check_cli,
    folder,
    good_map,
    npy_with_header,
    ply,
    png_header,
    ros_map,
    small_log,
)

CASES = Cases()
case = CASES.case


# -- 5. crafted headers ------------------------------------------------------------------
@case(LimitError, "big.npy: the map's points (100,000,000,000)")
def npy_header_claims_1e11_points(folder, mp):
    npy_with_header(folder / "big.npy", (100000000000, 2))
    good_map(folder)
    return lambda: io.read_map("big.npy"), ["compare", "big.npy", "b.csv"]


@case(FormatError, "big.npy: the header claims shape (100000000000, 2)")
def npy_header_claims_1e11_points_with_the_limit_raised(folder, mp):
    npy_with_header(folder / "big.npy", (100000000000, 2))
    good_map(folder)

    def api():
        with io.limits(points=10**12):
            io.read_map("big.npy")
    return api, ["compare", "big.npy", "b.csv", "--max-points", "1e12"]


@case(FormatError, "obj.npy: the .npy array holds object")
def npy_of_objects(folder, mp):
    np.save(folder / "obj.npy", np.array([[None, 1]], dtype=object), allow_pickle=True)
    good_map(folder)
    return lambda: io.read_map("obj.npy"), ["compare", "obj.npy", "b.csv"]


@case(FormatError, "v.npy: expected an array of shape (N, 2) or (N, 3)")
def npy_of_the_wrong_shape(folder, mp):
    np.save(folder / "v.npy", np.zeros((4, 5)))
    good_map(folder)
    return lambda: io.read_map("v.npy"), ["compare", "v.npy", "b.csv"]


@case(LimitError, "big.ply: the PLY file's vertices (1,000,000,000,000)")
def ascii_ply_claims_1e12_vertices(folder, mp):
    ply(folder / "big.ply", 10**12)
    good_map(folder)
    return lambda: io.read_map("big.ply"), ["compare", "big.ply", "b.csv"]


@case(FormatError, "big.ply: the PLY header claims 1,000,000,000,000 vertex elements")
def ascii_ply_claims_1e12_vertices_with_the_limit_raised(folder, mp):
    ply(folder / "big.ply", 10**12)
    good_map(folder)

    def api():
        with io.limits(points=10**13):
            io.read_map("big.ply")
    return api, ["compare", "big.ply", "b.csv", "--max-points", "1e13"]


@case(FormatError, "bin.ply: the PLY header claims 1,000,000 vertex elements")
def binary_ply_claims_more_than_it_holds(folder, mp):
    ply(folder / "bin.ply", 10**6, body="\0" * 80, fmt="binary_little_endian")
    good_map(folder)
    return lambda: io.read_map("bin.ply"), ["compare", "bin.ply", "b.csv"]


@case(FormatError, "uc.ply: not a readable PLY file")
def ply_uchar_of_300(folder, mp):
    pytest.importorskip("plyfile")
    ply(folder / "uc.ply", 2, body="300 2\n1 2\n", prop="uchar")
    good_map(folder)
    return lambda: io.read_map("uc.ply"), ["compare", "uc.ply", "b.csv"]


@case(FormatError, "nc.ply: the PLY element vertex has the count")
def ply_count_not_a_number(folder, mp):
    ply(folder / "nc.ply", "many")
    good_map(folder)
    return lambda: io.read_map("nc.ply"), ["compare", "nc.ply", "b.csv"]


@case(FormatError, "p2.pgm: the ASCII PGM holds the pixel value '12345678901234567890'")
def pgm_with_a_20_digit_pixel(folder, mp):
    ros_map(folder, "p2.pgm", b"P2\n2 1\n255\n12345678901234567890 0\n")
    return lambda: io.read_map("m.yaml"), ["compare", "m.yaml", "b.csv"]


@case(FormatError, "p2.pgm: the ASCII PGM holds the pixel value 300, outside 0..255")
def pgm_pixel_above_maxval(folder, mp):
    ros_map(folder, "p2.pgm", b"P2\n2 1\n255\n300 0\n")
    return lambda: io.read_map("m.yaml"), ["compare", "m.yaml", "b.csv"]


@case(FormatError, "w.pgm: the PGM header's width is '12345678901234567890'")
def pgm_with_a_20_digit_width(folder, mp):
    ros_map(folder, "w.pgm", b"P5\n12345678901234567890 1\n255\n\0")
    return lambda: io.read_map("m.yaml"), ["compare", "m.yaml", "b.csv"]


@case(LimitError, "huge.pgm: the image's 100000 x 100000 pixels")
def pgm_header_claims_1e10_pixels(folder, mp):
    ros_map(folder, "huge.pgm", b"P5\n100000 100000\n255\n\0\0\0")
    return lambda: io.read_map("m.yaml"), ["compare", "m.yaml", "b.csv"]


@case(FormatError, "t.pgm: the PGM image is truncated")
def pgm_truncated(folder, mp):
    ros_map(folder, "t.pgm", b"P5\n40 40\n255\n\0\0\0")
    return lambda: io.read_map("m.yaml"), ["compare", "m.yaml", "b.csv"]


@case(LimitError, "bomb.png: the image's 100000 x 100000 pixels")
def png_header_claims_1e10_pixels(folder, mp):
    ros_map(folder, "bomb.png", png_header(100000, 100000))
    return lambda: io.read_map("m.yaml"), ["compare", "m.yaml", "b.csv"]


@case(FormatError, "trunc.png: not a readable image")
def png_over_pillows_warning_size_and_truncated(folder, mp):
    # 96 M pixels: past Pillow's DecompressionBombWarning, inside our limit; no warning line
    ros_map(folder, "trunc.png", png_header(12000, 8000))
    return lambda: io.read_map("m.yaml"), ["compare", "m.yaml", "b.csv"]


@case(FormatError, "junk.png: not a readable image")
def png_of_junk(folder, mp):
    ros_map(folder, "junk.png", b"\x89PNG\r\n\x1a\n" + b"junk" * 20)
    return lambda: io.read_map("m.yaml"), ["compare", "m.yaml", "b.csv"]


@case(FormatError, "run.yaml: version must be an integer, got [1]")
def manifest_version_a_list(folder, mp):
    small_log(folder, version="[1]")
    return lambda: sonarlog.read_log("run.yaml"), ["map", "run.yaml", "--method", "atm"]


# -- 7. the text reader's header rule (exact answers, see also below) ---------------------
# -- 8. messages that name the file ------------------------------------------------------
@case(FormatError, "run.yaml: version must be an integer, got 'abc'")
def manifest_version_abc(folder, mp):
    small_log(folder, version="abc")
    return lambda: sonarlog.read_log("run.yaml"), ["map", "run.yaml", "--method", "atm"]


@case(FormatError, "run.yaml: interpolation must be one of")
def manifest_unknown_interpolation(folder, mp):
    small_log(folder, interpolation="cubic")
    return lambda: sonarlog.read_log("run.yaml"), ["map", "run.yaml", "--method", "atm"]


@case(FormatError, "run.yaml: poses: times must increase strictly")
def poses_not_increasing(folder, mp):
    small_log(folder)
    (folder / "run_poses.csv").write_text("t,x,y,theta\n0,0,0,0\n1,0,0,0\n1,0,0,0\n")
    return (lambda: sonarlog.read_log("run.yaml").to_readings(),
            ["map", "run.yaml", "--method", "atm"])


@case(FormatError, "nonutf.csv: line 4 is not UTF-8 text")
def readings_with_non_utf8_bytes(folder, mp):
    (folder / "nonutf.csv").write_bytes(READINGS.encode() + b"0,0,0,\xff\n")
    return lambda: read_readings("nonutf.csv"), ["map", "nonutf.csv", "--method", "atm"]


@case(FormatError, "rag.csv: line 3 has 2 columns, expected 4")
def readings_with_a_short_row(folder, mp):
    (folder / "rag.csv").write_text(READINGS.replace("0,0,0.1,1", "0,0"))
    return lambda: read_readings("rag.csv"), ["map", "rag.csv", "--method", "atm"]


@case(FormatError, "long.csv: line 3 has 5 columns, expected 4")
def readings_with_a_long_row(folder, mp):
    (folder / "long.csv").write_text(READINGS.replace("0,0,0.1,1", "0,0,0.1,1,9"))
    return lambda: read_readings("long.csv"), ["map", "long.csv", "--method", "atm"]


@case(FormatError, "bad.csv: line 3, column 2 holds the non-numeric value 'n/a'")
def map_with_a_non_numeric_cell(folder, mp):
    (folder / "bad.csv").write_text("x,y\n0.1,1.0\n0.2,n/a\n")
    good_map(folder)
    return lambda: io.read_map("bad.csv"), ["compare", "bad.csv", "b.csv"]


@case(FormatError, "nonutf_map.csv: line 2 is not UTF-8 text")
def map_with_non_utf8_bytes(folder, mp):
    (folder / "nonutf_map.csv").write_bytes(b"1,2\n3,\xff\n")
    good_map(folder)
    return lambda: io.read_map("nonutf_map.csv"), ["compare", "nonutf_map.csv", "b.csv"]


@case(FormatError, "rnd.bag: not a readable ROS bag")
def bag_of_random_bytes(folder, mp):
    pytest.importorskip("rosbags")
    (folder / "rnd.bag").write_bytes(np.random.default_rng(0).bytes(3000))
    from tofmap.io import rosbag

    return (lambda: rosbag.read_sonar_bag("rnd.bag", robot=robots.robot("pioneer3dx")),
            ["bag2log", "rnd.bag", "--robot", "pioneer3dx", "--out", "x.yaml"])


@case(ValueError, "a.csv: 2 point(s) cannot fix a 2-D rigid motion")
def align_errors_name_the_file(folder, mp):
    (folder / "a.csv").write_text("x,y\n0,0\n1,0\n")
    good_map(folder)
    from tofmap.scoring.align import align_maps

    return (lambda: align_maps(io.read_map("a.csv"), io.read_map("b.csv"), names=("a.csv", "b.csv")),
            ["compare", "a.csv", "b.csv", "--align"])


@case(FileNotFoundError, r"m.yaml: its image \x1b[31mred.pgm: no such file")
def escape_bytes_in_the_image_name_are_printed_escaped(folder, mp):
    (folder / "m.yaml").write_text('image: "\\x1b[31mred.pgm"\nresolution: 0.05\norigin: [0, 0, 0]\n')
    good_map(folder)
    return lambda: io.read_map("m.yaml"), ["compare", "m.yaml", "b.csv"]


@case(FileNotFoundError, r"\x1b[2Jgone.csv: no such file")
def escape_bytes_in_a_file_name_are_printed_escaped(folder, mp):
    good_map(folder)
    return lambda: io.read_map("\x1b[2Jgone.csv"), ["compare", "\x1b[2Jgone.csv", "b.csv"]


# -- 9. values that are surely mistakes ----------------------------------------------------
@case(UnitError, "deg.csv: column 'los_rad' holds angles up to 180")
def readings_angles_in_degrees(folder, mp):
    (folder / "deg.csv").write_text("sensor_x,sensor_y,los_rad,range_m\n0,0,90,1\n0,0,180,2\n")
    return lambda: read_readings("deg.csv"), ["map", "deg.csv", "--method", "atm"]


@case(UnitError, "mm.csv: column 'range_m': the median range is 1500")
def readings_ranges_in_millimetres(folder, mp):
    (folder / "mm.csv").write_text("sensor_x,sensor_y,los_rad,range_m\n0,0,0.1,1000\n0,0,0.2,2000\n")
    return lambda: read_readings("mm.csv"), ["map", "mm.csv", "--method", "atm"]


@case(UnitError, "mountings: column 'angle' holds angles up to 17")
def log_mountings_in_degrees_under_a_rad_manifest(folder, mp):
    small_log(folder)
    (folder / "run_mountings.csv").write_text("sensor_id,x,y,angle\n0,0.1,0.05,17\n1,0.1,-0.05,-17\n")
    return (lambda: sonarlog.read_log("run.yaml").to_readings(),
            ["map", "run.yaml", "--method", "atm"])


@case(UnitError, "poses: column 'theta' jumps by")
def log_headings_in_degrees_under_a_rad_manifest(folder, mp):
    small_log(folder)
    (folder / "run_poses.csv").write_text("t,x,y,theta\n0,0,0,0\n1,0,0,90\n2,0,0,180\n3,0,0,-90\n4,0,0,0\n")
    return (lambda: sonarlog.read_log("run.yaml").to_readings(),
            ["map", "run.yaml", "--method", "atm"])


@case(UnitError, "ranges: the median range is 1200")
def log_ranges_in_millimetres_under_a_metre_manifest(folder, mp):
    small_log(folder)
    (folder / "run_ranges.csv").write_text("t,sensor_id,range\n0.5,0,1000\n1,1,1200\n1.5,0,1400\n")
    return (lambda: sonarlog.read_log("run.yaml").to_readings(),
            ["map", "run.yaml", "--method", "atm"])


@case(UnitError, "inf.csv: column 'range_m': the median range is 1.7e+308")
def readings_at_1e308(folder, mp):
    (folder / "inf.csv").write_text("sensor_x,sensor_y,los_rad,range_m\n1.7e308,0,0,1.7e308\n")
    from tofmap.mapping import point_marking

    return (lambda: point_marking(read_readings("inf.csv")),
            ["map", "inf.csv", "--method", "point_marking"])


@case(ValueError, "the echo of row 0 lies at infinity")
def readings_whose_echo_overflows(folder, mp):
    (folder / "ovf.csv").write_text("sensor_x,sensor_y,los_rad,range_m\n1.7e308,0,0,1.7e308\n"
                                    "0,0,0,1\n0,0,0,1\n")
    from tofmap.mapping import atm

    return lambda: atm(read_readings("ovf.csv")), ["map", "ovf.csv", "--method", "atm"]


@case(FormatError, "sid.csv: column 'sensor_id' must hold integers, got 0.7")
def readings_sensor_id_not_an_integer(folder, mp):
    (folder / "sid.csv").write_text("sensor_x,sensor_y,los_rad,range_m,sensor_id\n0,0,0,1,0.7\n")
    return lambda: read_readings("sid.csv"), ["map", "sid.csv", "--method", "point_marking"]


@case(FormatError, "column 'sensor_id' must hold integers, got 0.7")
def log_sensor_id_not_an_integer(folder, mp):
    small_log(folder)
    (folder / "run_ranges.csv").write_text("t,sensor_id,range\n0.5,0.7,1.0\n1,1,1.2\n")
    return (lambda: sonarlog.read_log("run.yaml").to_readings(),
            ["map", "run.yaml", "--method", "atm"])


@case(FormatError, "run.yaml: drop_repeats must be true or false, got 'maybe'")
def manifest_drop_repeats_maybe(folder, mp):
    small_log(folder, drop_repeats="maybe")
    return lambda: sonarlog.read_log("run.yaml"), ["map", "run.yaml", "--method", "atm"]


@case(FormatError, "ranges: negative range -1.0")
def log_with_a_negative_range(folder, mp):
    small_log(folder)
    (folder / "run_ranges.csv").write_text("t,sensor_id,range\n0.5,0,1.0\n1,1,-1.0\n")
    return (lambda: sonarlog.read_log("run.yaml").to_readings(),
            ["map", "run.yaml", "--method", "atm"])


@case(FormatError, "m.yaml: occupied_thresh must lie in [0, 1], got -5.0")
def ros_map_occupied_thresh_negative(folder, mp):
    ros_map(folder, "m.pgm", b"P5\n1 1\n255\n\0", extra="occupied_thresh: -5\n")
    return lambda: io.read_map("m.yaml"), ["compare", "m.yaml", "b.csv"]


@case(FormatError, "m.yaml: negate must be true or false, got 'maybe'")
def ros_map_negate_maybe(folder, mp):
    ros_map(folder, "m.pgm", b"P5\n1 1\n255\n\0", extra="negate: maybe\n")
    return lambda: io.read_map("m.yaml"), ["compare", "m.yaml", "b.csv"]


@case(UnitError, "--mount: mounting angles up to 90")
def mount_flags_in_degrees(folder, mp):
    (folder / "x.bag").write_bytes(b"never read")
    from tofmap.cli.bag import parse_mounts

    return (lambda: parse_mounts(["0=0.069,0.136,90"], "rad"),
            ["bag2log", "x.bag", "--mount", "0=0.069,0.136,90", "--out", "x.yaml"])


@case(UnitError, "--mount: a transducer 136 from the robot's centre")
def mount_flags_in_millimetres(folder, mp):
    (folder / "x.bag").write_bytes(b"never read")
    from tofmap.cli.bag import parse_mounts

    return (lambda: parse_mounts(["0=69,136,1.5708"], "rad"),
            ["bag2log", "x.bag", "--mount", "0=69,136,1.5708", "--out", "x.yaml"])


@case(UnitError, "ring.csv: mounting angles up to 90")
def mountings_file_in_degrees_read_as_radians(folder, mp):
    (folder / "x.bag").write_bytes(b"never read")
    (folder / "ring.csv").write_text("sensor_id,x_m,y_m,angle\n0,0.069,0.136,90\n1,0.114,0.119,50\n")
    return (lambda: robots.read_mountings("ring.csv"),
            ["bag2log", "x.bag", "--mountings", "ring.csv", "--out", "x.yaml"])


# -- a missing optional reader --------------------------------------------------
@case(MissingExtraError, "a.ply: reading or writing PLY needs the 'files' extra: pip install 'tofmap[files]'")
def ply_without_plyfile(folder, mp):
    mp.setitem(sys.modules, "plyfile", None)
    ply(folder / "a.ply", 1)
    good_map(folder)
    return lambda: io.read_map("a.ply"), ["compare", "a.ply", "b.csv"]


@case(MissingExtraError, "m.yaml: reading or writing YAML needs the 'files' extra")
def ros_map_without_pyyaml(folder, mp):
    mp.setitem(sys.modules, "yaml", None)
    (folder / "m.yaml").write_text("image: m.pgm\nresolution: 0.05\norigin: [0, 0, 0]\n")
    good_map(folder)
    return lambda: io.read_map("m.yaml"), ["compare", "m.yaml", "b.csv"]


@case(MissingExtraError, "x.bag: reading or writing ROS bags needs the 'files' extra")
def bag_without_rosbags(folder, mp):
    mp.setitem(sys.modules, "rosbags", None)
    (folder / "x.bag").write_bytes(b"never read")
    from tofmap.io import rosbag

    return (lambda: rosbag.read_sonar_bag("x.bag", robot=robots.robot("pioneer3dx")),
            ["bag2log", "x.bag", "--robot", "pioneer3dx", "--out", "x.yaml"])


@case(MissingExtraError, "m.yaml: reading or writing YAML needs the 'files' extra")
def writing_a_ros_map_without_pyyaml(folder, mp):
    (folder / "r.csv").write_text(READINGS)
    mp.setitem(sys.modules, "yaml", None)
    return (lambda: io.write_map("m.yaml", [[0.0, 0.0]]),
            ["map", "r.csv", "--method", "point_marking", "--out", "m.yaml"])


def test_there_are_at_least_sixty_cases():
    from . import test_hostile_inputs

    assert len(CASES) + len(test_hostile_inputs.CASES) >= 60


def test_png_map_is_read_in_its_own_dtype_without_widening(folder):
    """16 M pixels (4000 x 4000) cost under 3 bytes each at peak: the image itself (1), the
    mask (1), the occupied cells' indices; widened to int64 then float64 it would be 16."""
    import tracemalloc

    from PIL import Image

    img = np.full((4000, 4000), 254, np.uint8)
    img[::97, ::89] = 0
    Image.fromarray(img).save(folder / "big.png")
    (folder / "m.yaml").write_text("image: big.png\nresolution: 0.05\norigin: [0, 0, 0]\n")
    tracemalloc.start()
    points = io.read_map("m.yaml")
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert len(points) == int((img == 0).sum())
    assert peak < 3 * img.size


def test_a_missing_extra_in_a_real_process(folder):
    ply(folder / "a.ply", 1)
    good_map(folder)
    code = ("import sys; sys.modules['plyfile'] = None; from tofmap.cli import main; "
            "sys.exit(main(['compare', 'a.ply', 'b.csv']))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=DEADLINE)
    assert out.returncode == 2 and out.stdout == ""
    assert out.stderr == ("tofmap: error: a.ply: reading or writing PLY needs the 'files' extra: "
                          "pip install 'tofmap[files]'\n")


# -- the two runs of every case (after the cases are registered) -------------------------
@pytest.mark.parametrize("name", CASES.params())
def test_api_raises_one_line_naming_the_file_and_keeps_every_file(name, folder, monkeypatch):
    check_api(CASES, name, folder, monkeypatch)


@pytest.mark.parametrize("name", CASES.params())
def test_cli_exits_2_with_one_line_and_keeps_every_file(name, folder, monkeypatch, capsys):
    check_cli(CASES, name, folder, monkeypatch, capsys)
