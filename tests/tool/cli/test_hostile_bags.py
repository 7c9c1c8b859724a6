"""Hostile ROS bags (the second sweep): compression bombs in every form rosbags reads
(bz2 and lz4 chunks of ROS 1, zstd files and messages of ROS 2, zstd MCAP chunks), size
claims (a PointCloud2 of 4e9 points), a storage file that is a FIFO, a corrupt chunk, NaN
poses, mountings and scan angles, and names with escape bytes. Each bag is kilobytes, made
by the test (`hostile_bags`); every case runs through the API and the command line.
"""
import os
import tempfile

import numpy as np
import pytest

pytest.importorskip("rosbags")
from . import hostile_bags as hb  # noqa: E402
from .hostile import Cases, folder, two_runs  # noqa: E402,F401
from tofmap import cli, io  # noqa: E402
from tofmap.io import laserscan, rosbag  # noqa: E402
from tofmap.validation import FormatError, LimitError, NotAFileError  # noqa: E402

CASES = Cases()
case = CASES.case
MOUNT = {0: (0.2, 0.1, 0.5)}


def sonar_api(path, **limits):
    def api():
        with io.limits(**limits):
            rosbag.read_sonar_bag(path, mountings=MOUNT)
    return api


# -- 2. compression bombs and size claims ------------------------------------------------
@case(LimitError, "bz.bag: a bz2 chunk inflates to more than 8 MB, the limit (a compression bomb?)"
                  "; raise it with --max-chunk-mb")
def ros1_bz2_chunk_of_4_gb(folder, mp):
    hb.write1(hb.robot(), folder / "bz.bag", "bz2", lambda chunk: hb.bz2_bomb())
    return (sonar_api("bz.bag", chunk_bytes=8 << 20),
            ["bag2log", "bz.bag", *hb.MOUNTS, "--out", "o.yaml", "--max-chunk-mb", "8"])


@case(LimitError, "lz.bag: an lz4 chunk inflates to more than 8 MB")
def ros1_lz4_chunk_of_64_mb(folder, mp):
    hb.write1(hb.robot(), folder / "lz.bag", "lz4", lambda chunk: hb.lz4_bomb())
    return (sonar_api("lz.bag", chunk_bytes=8 << 20),
            ["bag2laser", "lz.bag", "--out", "ref.csv", "--max-chunk-mb", "8"])


@case(LimitError, "zf: a compressed storage file inflates to more than 8 MB, the limit (a "
                  "compression bomb?); raise it with --max-file-mb")
def ros2_storage_file_of_1_gb(folder, mp):
    hb.bomb_ros2_file(folder / "zf")
    (folder / "tmp").mkdir()
    mp.setattr(tempfile, "tempdir", str(folder / "tmp"))  # and it must stay empty
    return (sonar_api("zf", file_bytes=8 << 20),
            ["bag2log", "zf", *hb.MOUNTS, "--out", "o.yaml", "--max-file-mb", "8"])


@case(LimitError, "zm: a compressed message inflates to more than 8 MB")
def ros2_message_of_1_gb(folder, mp):
    hb.bomb_ros2_message(folder / "zm")
    return (sonar_api("zm", chunk_bytes=8 << 20),
            ["bag2log", "zm", *hb.MOUNTS, "--out", "o.yaml", "--max-chunk-mb", "8"])


@case(FormatError, "mc: a zstd MCAP chunk inflates past the")
def mcap_chunk_of_1_gb(folder, mp):
    hb.write2(hb.robot(True), folder / "mc", "mcap", lambda chunk: hb.zstd_bomb())
    return sonar_api("mc"), ["bag2log", "mc", *hb.MOUNTS, "--out", "o.yaml"]


@case(FormatError, "cl.bag: a message could not be read (a PointCloud2 claims 4,000,000,000 points"
                   " of 12 bytes, but holds 48 bytes)")
def point_cloud2_claiming_4e9_points(folder, mp):
    hb.cloud_bag(folder / "cl.bag")
    return (lambda: rosbag.read_sonar_bag("cl.bag", sonar_topic="/sonar", mountings=MOUNT),
            ["bag2log", "cl.bag", "--sonar", "/sonar", "--robot", "pioneer3dx", "--out", "o.yaml"])


# -- 3. a storage file that is a FIFO: no hang ---------------------------------------------
def fifo_bag(folder):
    path = hb.write2(hb.robot(True), folder / "ff")
    meta = path / "metadata.yaml"
    meta.write_text(meta.read_text().replace("ff.db3", "data_0"))
    (path / "ff.db3").unlink()
    os.mkfifo(path / "data_0")
    return path


@case(NotAFileError, "ff/data_0: is a FIFO (named pipe), not a file")
def ros2_storage_file_a_fifo_bag2log(folder, mp):
    fifo_bag(folder)
    return sonar_api("ff"), ["bag2log", "ff", *hb.MOUNTS, "--out", "o.yaml"]


@case(NotAFileError, "ff/data_0: is a FIFO (named pipe), not a file")
def ros2_storage_file_a_fifo_list(folder, mp):
    fifo_bag(folder)
    return (lambda: laserscan.read_laser_bag("ff"), ["bag2log", "ff", "--list"])


@case(NotAFileError, "ff/data_0: is a FIFO (named pipe), not a file")
def ros2_storage_file_a_fifo_bag2laser(folder, mp):
    fifo_bag(folder)
    return (lambda: laserscan.read_laser_bag("ff"), ["bag2laser", "ff", "--out", "ref.csv"])


# -- 9. errors that name the bag, not the output --------------------------------------------
@case(FormatError, "bad.bag: a message could not be read (Invalid data stream)")
def corrupt_bz2_chunk(folder, mp):
    hb.write1(hb.robot(), folder / "bad.bag", "bz2", lambda chunk: b"BZh91AY&SY" + b"junk" * 8)
    return sonar_api("bad.bag"), ["bag2log", "bad.bag", *hb.MOUNTS, "--out", "o.yaml"]


@case(FormatError, "rnd.bag: not a readable ROS bag")
def list_of_random_bytes_names_the_bag(folder, mp):
    (folder / "rnd.bag").write_bytes(np.random.default_rng(1).bytes(3000))
    return sonar_api("rnd.bag"), ["bag2log", "rnd.bag", "--list"]


@case(FormatError, "nan.bag: the pose topic /odom holds NaN or infinite values (1 pose(s)")
def nan_pose_in_a_laser_bag(folder, mp):
    hb.write1(hb.robot(pose=(np.nan, 1.0, 0.0)), folder / "nan.bag")
    return lambda: laserscan.read_laser_bag("nan.bag"), ["bag2laser", "nan.bag", "--out", "ref.csv"]


@case(FormatError, "nan.bag: poses: column 'x' has NaN or infinite values")
def nan_pose_in_a_sonar_bag(folder, mp):
    hb.write1(hb.robot(pose=(np.nan, 1.0, 0.0)), folder / "nan.bag")
    from tofmap.io import sonarlog

    def api():
        log = rosbag.read_rosbag("nan.bag", mountings=MOUNT)
        sonarlog.check_tables(log.poses, log.mountings, log.ranges, "nan.bag")
    return api, ["bag2log", "nan.bag", *hb.MOUNTS, "--out", "o.yaml"]


@case(FormatError, "tf.bag: the laser's mounting (nan, nan, 0) holds NaN or infinite values")
def nan_laser_mounting_on_tf(folder, mp):
    hb.write1(hb.robot(mount=(np.nan, 0.0, 0.0)), folder / "tf.bag")
    return lambda: laserscan.read_laser_bag("tf.bag"), ["bag2laser", "tf.bag", "--out", "ref.csv"]


@case(FormatError, "scan.bag: a scan on /scan (t = 1000.0) has a NaN or infinite angle_min")
def nan_scan_angle(folder, mp):
    hb.write1(hb.robot(scan={"angle_min": np.nan}), folder / "scan.bag")
    return (lambda: laserscan.read_laser_bag("scan.bag"),
            ["bag2laser", "scan.bag", "--out", "ref.csv"])


# -- 11. a scan whose beams have no directions ------------------------------------------------
@case(FormatError, "inc0.bag: a scan on /scan (t = 1000.0) has angle_increment 0 for its 3 beams")
def scans_with_angle_increment_0(folder, mp):
    hb.write1(hb.robot(scan={"angle_increment": 0.0}), folder / "inc0.bag")
    return (lambda: laserscan.read_laser_bag("inc0.bag"),
            ["bag2laser", "inc0.bag", "--out", "ref.csv"])


# -- the two runs of every case (and no decompressed data left in the temporary folder) ------
def no_temporary_data(folder):
    assert not (folder / "tmp").exists() or not list((folder / "tmp").iterdir())


(test_api_raises_one_line_naming_the_bag_and_keeps_every_file,
 test_cli_exits_2_with_one_line_and_keeps_every_file) = two_runs(CASES, no_temporary_data)


# -- what must succeed, exactly ----------------------------------------------------------------
@pytest.mark.parametrize("form", ["ros1-bz2", "ros1-lz4", "ros2-file", "ros2-message", "mcap"])
def test_bounded_decompression_reads_valid_bags_exactly(tmp_path, form):
    plain = rosbag.read_rosbag(hb.write1(hb.robot(), tmp_path / "plain.bag"), mountings=MOUNT)
    if form.startswith("ros1"):
        path = hb.write1(hb.robot(), tmp_path / "c.bag", form[5:])
    else:
        path = hb.write2(hb.robot(True), tmp_path / "c", form.removeprefix("ros2-"))
    log = rosbag.read_rosbag(path, mountings=MOUNT)
    assert log.ranges.equals(plain.ranges) and log.poses.equals(plain.poses)


def test_names_read_from_a_bag_reach_stdout_escaped(folder, capsys):
    esc_topic, esc_frame, esc_base = "/sonar_0\x1b[31m", "laser\x1b[2J", "base\x1b]0;x\x07"
    hb.write1(hb.robot(topic=esc_topic, frame=esc_frame, base=esc_base), folder / "esc.bag")
    runs = [["bag2log", "esc.bag", "--list"],
            ["bag2log", "esc.bag", "--range", f"{esc_topic}=0", *hb.MOUNTS, "--out", "o.yaml"],
            ["bag2laser", "esc.bag", "--out", "ref.csv"]]
    for args in runs:
        assert cli.main(args) == 0
        out, err = capsys.readouterr()
        assert out and "\x1b" not in out + err and "\x07" not in out + err, (args, out)
    assert cli.main(runs[0]) == 0
    assert "/sonar_0\\x1b[31m" in capsys.readouterr().out
    assert str(rosbag.BagTopic(esc_topic, "x", 1, "range")).startswith("/sonar_0\\x1b[31m")


def test_a_bag_folder_file_named_like_a_storage_file_is_never_opened_first(folder):
    """Only the storage files the metadata names are checked and opened: a FIFO lying beside
    them (data.db3.lock, say) is never touched."""
    path = hb.write2(hb.robot(True), folder / "ok")
    os.mkfifo(path / "stray.db3")
    assert len(rosbag.read_rosbag(path, mountings=MOUNT).ranges) == 2
    assert cli.main(["bag2log", str(path), "--list"]) == 0


def test_the_chunk_limit_is_256_mib_and_the_option_moves_it(folder, capsys):
    hb.bomb_ros2_message(folder / "zm", count=8)  # one message of 64 MiB
    args = ["bag2log", "zm", *hb.MOUNTS, "--out", "o.yaml", "--max-chunk-mb"]
    assert cli.main(args + ["16"]) == 2
    assert "zm: a compressed message inflates to more than 17 MB" in capsys.readouterr().err
    assert cli.main(args + ["128"]) in (0, 2)  # decompressed; what the zeros hold is another matter
    assert "inflates" not in capsys.readouterr().err
    assert io.LIMITS.chunk_bytes == 256 * 1024**2
