"""Hostile inputs, part 1: what a file is and where an output goes. Reads that would hang
or grow without bound (FIFOs, devices, folders, files over a limit), outputs that would lose or
change a file (folders, unnamed sidecars, read-only files, inputs, a full disk, a failure while
moving), and the cases whose fix lives in the methods and the criteria (ATM, DM, exact distances). Every
case runs through the API and the command line (`hostile.check_api`, `check_cli`).
"""
import os
import stat
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from tests.helpers import DEADLINE
from tofmap import cli, io, metrics
from tofmap.io import laserscan, robots, sonarlog
from tofmap.io.readings_csv import read_readings
from tofmap.validation import LimitError, NotAFileError, OutputError

from .hostile import READINGS, Cases, check_api, check_cli, folder, good_map, small_log  # noqa: F401

CASES = Cases()
case = CASES.case


# -- 1. unbounded reads and hangs ------------------------------------------------------
@case(NotAFileError, "z.csv: is a character device")
def dev_zero_as_a_map(folder, mp):
    os.symlink("/dev/zero", folder / "z.csv")
    good_map(folder)
    return lambda: io.read_map("z.csv"), ["compare", "z.csv", "b.csv"]


@case(NotAFileError, "z.npy: is a character device")
def dev_zero_as_npy(folder, mp):
    os.symlink("/dev/zero", folder / "z.npy")
    good_map(folder)
    return lambda: io.read_map("z.npy"), ["compare", "b.csv", "z.npy"]


@case(NotAFileError, "f.yaml: is a FIFO")
def fifo_as_a_ros_map(folder, mp):
    os.mkfifo(folder / "f.yaml")
    return lambda: io.read_map("f.yaml"), ["compare", "f.yaml", "f.yaml"]


@case(NotAFileError, "f.ply: is a FIFO")
def fifo_as_ply(folder, mp):
    os.mkfifo(folder / "f.ply")
    good_map(folder)
    return lambda: io.read_map("f.ply"), ["compare", "f.ply", "b.csv"]


@case(NotAFileError, "f.csv: is a FIFO")
def fifo_as_readings(folder, mp):
    os.mkfifo(folder / "f.csv")
    return lambda: read_readings("f.csv"), ["map", "f.csv", "--method", "point_marking"]


@case(NotAFileError, "f.yaml: is a FIFO")
def fifo_as_a_log_manifest(folder, mp):
    os.mkfifo(folder / "f.yaml")
    return lambda: sonarlog.read_log("f.yaml"), ["map", "f.yaml", "--method", "atm"]


@case(NotAFileError, "img.pgm: is a FIFO")
def fifo_as_the_image_of_a_ros_map(folder, mp):
    os.mkfifo(folder / "img.pgm")
    (folder / "m.yaml").write_text("image: img.pgm\nresolution: 0.05\norigin: [0, 0, 0]\n")
    good_map(folder)
    return lambda: io.read_map("m.yaml"), ["compare", "m.yaml", "b.csv"]


@case(NotAFileError, "run.bag: is a FIFO")
def fifo_as_a_bag(folder, mp):
    pytest.importorskip("rosbags")
    os.mkfifo(folder / "run.bag")
    from tofmap.io import rosbag

    return (lambda: rosbag.read_sonar_bag("run.bag", robot=robots.robot("pioneer3dx")),
            ["bag2log", "run.bag", "--robot", "pioneer3dx", "--out", "log.yaml"])


@case(NotAFileError, "maps: is a folder")
def folder_given_to_map(folder, mp):
    (folder / "maps").mkdir()
    return lambda: sonarlog.load_readings("maps"), ["map", "maps", "--method", "atm"]


@case(LimitError, "--max-file-mb")
def file_over_the_size_limit(folder, mp):
    rows = "\n".join(f"{i},{i}" for i in range(200_000))
    (folder / "big.csv").write_text("x,y\n" + rows + "\n")
    good_map(folder)

    def api():
        with io.limits(file_bytes=1024**2):
            io.read_map("big.csv")
    return api, ["compare", "big.csv", "b.csv", "--max-file-mb", "1"]


@case(LimitError, "--max-readings")
def readings_over_the_limit(folder, mp):
    (folder / "r.csv").write_text(READINGS)

    def api():
        with io.limits(readings=1):
            read_readings("r.csv")
    return api, ["map", "r.csv", "--method", "point_marking", "--max-readings", "1"]


# -- 3. distances beyond sqrt(DBL_MAX) ---------------------------------------------------
def test_huge_coordinates_give_the_exact_distance_or_an_error(folder, capsys):
    (folder / "a.csv").write_text("x,y\n1e200,0\n")
    (folder / "b.csv").write_text("x,y\n0,0\n")
    try:
        h = metrics.compare(io.read_map("a.csv"), io.read_map("b.csv")).hausdorff
    except ValueError as exc:
        assert "a.csv" in str(exc) or "P" in str(exc)
    else:
        assert h == 1e200
    status = cli.main(["compare", "a.csv", "b.csv", "--format", "json"])
    out, err = capsys.readouterr()
    assert (status == 0 and '"hausdorff": 1e+200' in out) or (status == 2 and err.count("\n") == 1)


def test_tiny_coordinates_are_not_reported_zero_apart():
    P, Q = np.array([[1e-160, 0.0]]), np.array([[0.0, 0.0]])
    assert metrics.compare(P, Q).hausdorff == 1e-160


# -- 4. files lost or changed ------------------------------------------------------------
@case(OutputError, "o.yaml: is a folder")
def out_is_a_folder_and_its_sidecar_exists(folder, mp):
    (folder / "r.csv").write_text(READINGS)
    (folder / "o.yaml").mkdir()
    (folder / "o.pgm").write_text("KEEP\n")
    return (lambda: io.write_map("o.yaml", [[0.0, 0.0], [1.0, 1.0]]),
            ["map", "r.csv", "--method", "point_marking", "--out", "o.yaml"])


@case(OutputError, "m.pgm: exists and would be replaced")
def unnamed_sidecar_of_a_ros_map(folder, mp):
    (folder / "r.csv").write_text(READINGS)
    (folder / "m.pgm").write_text("KEEP\n")
    return (lambda: io.write_ros_map("m.yaml", [[0.0, 0.0], [1.0, 1.0]]),
            ["map", "r.csv", "--method", "point_marking", "--out", "m.yaml"])


@case(OutputError, "d_poses.csv: exists and would be replaced")
def unnamed_table_of_a_log(folder, mp):
    (folder / "d_poses.csv").write_text("KEEP\n")
    poses = pd.DataFrame({"t": [0.0, 1.0], "x": 0.0, "y": 0.0, "theta": 0.0})
    mounts = pd.DataFrame({"sensor_id": [0], "x": [0.1], "y": [0.0], "angle": [0.0]})
    ranges = pd.DataFrame({"t": [0.5], "sensor_id": [0], "range": [1.0]})
    (folder / "x.bag").write_bytes(b"never read")
    return (lambda: sonarlog.write_log("d.yaml", poses, mounts, ranges),
            ["bag2log", "x.bag", "--robot", "pioneer3dx", "--out", "d.yaml"])


@case(OutputError, "d.yaml: is a folder")
def bag2log_out_is_a_folder(folder, mp):
    (folder / "d.yaml").mkdir()
    (folder / "x.bag").write_bytes(b"never read")
    poses = pd.DataFrame({"t": [0.0, 1.0], "x": 0.0, "y": 0.0, "theta": 0.0})
    mounts = pd.DataFrame({"sensor_id": [0], "x": [0.1], "y": [0.0], "angle": [0.0]})
    ranges = pd.DataFrame({"t": [0.5], "sensor_id": [0], "range": [1.0]})
    return (lambda: sonarlog.write_log("d.yaml", poses, mounts, ranges),
            ["bag2log", "x.bag", "--robot", "pioneer3dx", "--out", "d.yaml"])


@case(OutputError, "ro.csv: is read-only")
def read_only_output(folder, mp):
    (folder / "r.csv").write_text(READINGS)
    (folder / "ro.csv").write_text("x,y\n5,5\n")
    os.chmod(folder / "ro.csv", 0o444)
    return (lambda: io.write_map("ro.csv", [[0.0, 0.0]]),
            ["map", "r.csv", "--method", "point_marking", "--out", "ro.csv"])


@case(OutputError, "r.csv: is also an input")
def out_is_the_input(folder, mp):
    (folder / "r.csv").write_text(READINGS)
    return (lambda: io.output_plan("r.csv", inputs=["r.csv"]),
            ["map", "r.csv", "--method", "point_marking", "--out", "r.csv"])


@case(OutputError, "run_ranges.csv: is also an input")
def out_is_a_table_of_the_input_log(folder, mp):
    log = small_log(folder)
    return (lambda: io.output_plan("run_ranges.csv", inputs=cli.common.input_files(log)),
            ["map", "run.yaml", "--method", "point_marking", "--out", "run_ranges.csv"])


@case(OutputError, "ref_view.csv: exists and would be replaced")
def laser_view_sidecar_that_is_not_a_view(folder, mp):
    (folder / "ref_view.csv").write_text("my own notes\n")
    (folder / "x.bag").write_bytes(b"never read")
    view = pd.DataFrame({c: [0.0] for c in laserscan.VIEW_COLUMNS}).assign(angle_max=1.0)
    return (lambda: laserscan.write_reference("ref.csv", [[0.0, 0.0]], view),
            ["bag2laser", "x.bag", "--out", "ref.csv"])


@case(OutputError, "b.csv is a file, not a folder")
def out_inside_a_file(folder, mp):
    (folder / "r.csv").write_text(READINGS)
    good_map(folder)
    return (lambda: io.write_map("b.csv/m.csv", [[0.0, 0.0]]),
            ["map", "r.csv", "--method", "point_marking", "--out", "b.csv/m.csv"])


@case(OutputError, "m.csv: cannot write (No space left on device)")
def full_disk_names_the_target(folder, mp):
    (folder / "r.csv").write_text(READINGS)
    (folder / "m.csv").write_text("x,y\n5,5\n")

    def full(self, target, *a, **kw):
        with open(target, "w") as fh:
            fh.write("x,y\n1,")
        raise OSError(28, "No space left on device", str(target))
    mp.setattr(pd.DataFrame, "to_csv", full)
    return (lambda: io.write_map("m.csv", [[0.0, 0.0]]),
            ["map", "r.csv", "--method", "point_marking", "--out", "m.csv"])


@case(OutputError, "m.pgm: cannot write (Input/output error); every file is left as it was")
def failure_while_moving_the_second_file_rolls_back(folder, mp):
    (folder / "r.csv").write_text(READINGS)
    io.write_ros_map(folder / "m.yaml", [[0.0, 0.0], [1.0, 1.0]])
    real = os.replace

    def fail_on_the_image(src, dst):   # the YAML is moved first, then the image fails
        if str(dst).endswith("m.pgm"):
            raise OSError(5, "Input/output error")
        return real(src, dst)
    mp.setattr(os, "replace", fail_on_the_image)
    return (lambda: io.write_ros_map("m.yaml", [[0.0, 0.0], [2.0, 2.0]]),
            ["map", "r.csv", "--method", "point_marking", "--out", "m.yaml"])


def test_a_fifo_and_dev_zero_fail_fast_in_a_real_process(folder):
    os.mkfifo(folder / "f.yaml")
    os.symlink("/dev/zero", folder / "z.csv")
    for args in (["compare", "f.yaml", "f.yaml"], ["compare", "z.csv", "z.csv"]):
        out = subprocess.run([sys.executable, "-m", "tofmap", *args], capture_output=True, text=True,
                             timeout=DEADLINE)
        assert out.returncode == 2 and out.stderr.count("\n") == 1 and "Traceback" not in out.stderr


def test_read_only_output_stays_read_only(folder):
    (folder / "ro.csv").write_text("x,y\n5,5\n")
    os.chmod(folder / "ro.csv", 0o444)
    with pytest.raises(OutputError):
        io.write_map("ro.csv", [[0.0, 0.0]])
    assert stat.S_IMODE((folder / "ro.csv").stat().st_mode) == 0o444


def test_replacing_a_file_keeps_its_permissions(folder):
    (folder / "m.csv").write_text("x,y\n5,5\n")
    os.chmod(folder / "m.csv", 0o640)
    io.write_map("m.csv", [[0.0, 0.0]])
    assert stat.S_IMODE((folder / "m.csv").stat().st_mode) == 0o640
    assert io.read_map("m.csv").tolist() == [[0.0, 0.0]]


def test_a_ros_map_written_twice_replaces_its_own_image(folder):
    io.write_ros_map("m.yaml", [[0.0, 0.0], [1.0, 1.0]])
    io.write_ros_map("m.yaml", [[0.0, 0.0], [2.0, 2.0]])
    assert len(io.read_map("m.yaml")) == 2


# -- the memory-hungry cases, each in a capped process ------------------------------------
def _capped(code: str, folder, seconds=60, gib=4):
    prelude = (f"import resource; resource.setrlimit(resource.RLIMIT_AS, ({gib} * 1024**3, "
               f"resource.RLIM_INFINITY)); ")
    return subprocess.run([sys.executable, "-c", prelude + code], capture_output=True, text=True,
                          timeout=seconds, cwd=folder)


def _standing_still(folder):
    n = 40000
    a = np.tile(np.linspace(-np.pi, np.pi, 16, endpoint=False), n // 16)
    r = 2 + np.random.default_rng(0).normal(0, 0.005, n)
    pd.DataFrame({"sensor_x": np.zeros(n), "sensor_y": np.zeros(n), "los_rad": a,
                  "range_m": r}).to_csv(folder / "still.csv", index=False)


def test_atm_on_40000_still_readings_finishes_or_is_refused_in_60_s_and_4_gb(folder):
    _standing_still(folder)
    code = ("import sys; from tofmap.cli import main; sys.exit(main(['map', 'still.csv', "
            "'--method', 'atm', '--out', 'atm.csv']))")
    out = _capped(code, folder)
    assert out.returncode in (0, 2) and "Traceback" not in out.stderr
    assert "out of memory" not in out.stderr      # refused up front, not after the fact
    if out.returncode == 2:
        assert out.stderr.count("\n") == 1


def test_atm_api_on_40000_still_readings_finishes_or_raises_value_error(folder):
    _standing_still(folder)
    code = ("from tofmap.io.readings_csv import read_readings; from tofmap.mapping import atm\n"
            "try:\n    atm(read_readings('still.csv'))\nexcept ValueError as e:\n    print(e)\n")
    out = _capped(code, folder)
    assert out.returncode == 0 and "MemoryError" not in out.stderr


def test_dm_api_with_delta_1e6_raises_value_error_in_a_capped_process(folder):
    (folder / "r.csv").write_text(READINGS)
    code = ("from tofmap.io.readings_csv import read_readings; from tofmap.mapping import directional\n"
            "try:\n    directional(read_readings('r.csv'), delta=1e6)\n"
            "except ValueError as e:\n    print('refused', e)\n")
    out = _capped(code, folder, gib=2)
    assert out.returncode == 0 and out.stdout.startswith("refused") and "delta" in out.stdout


def test_dm_with_delta_1e6_is_refused_in_a_capped_process(folder):
    (folder / "r.csv").write_text(READINGS)
    code = ("import sys; from tofmap.cli import main; sys.exit(main(['map', 'r.csv', "
            "'--method', 'directional', '--param', 'delta=1e6']))")
    out = _capped(code, folder, gib=2)
    assert out.returncode == 2 and out.stderr.count("\n") == 1
    assert "delta" in out.stderr and "out of memory" not in out.stderr


# -- the two runs of every case (after the cases are registered) -------------------------
@pytest.mark.parametrize("name", CASES.params())
def test_api_raises_one_line_naming_the_file_and_keeps_every_file(name, folder, monkeypatch):
    check_api(CASES, name, folder, monkeypatch)


@pytest.mark.parametrize("name", CASES.params())
def test_cli_exits_2_with_one_line_and_keeps_every_file(name, folder, monkeypatch, capsys):
    check_cli(CASES, name, folder, monkeypatch, capsys)
