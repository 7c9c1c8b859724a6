"""Real robots' logs as a robotics user meets them (tofmap.io.laserdelay, bagrecover, the
presets' laser mountings; tofmap bag2log, bag2laser): a p2os bag without /tf_static, a laser
stamped late, a wrong preset, an unfinished recording, a bag without a laser."""
import re

import numpy as np
import pytest

pytest.importorskip("rosbags")

from tofmap import cli  # noqa: E402
from tofmap.io import bagrecover, laserscan, robots, rosbag  # noqa: E402
from tofmap.paper.sim.synthbag import SCENE, write_pioneer_bag  # noqa: E402
from tofmap.validation import FormatError  # noqa: E402

DELAY = 0.07
P3DX_LASER = robots.robot("pioneer3dx").laser()[0]


def wall_distance(points):
    """Distance of each point to the synthetic room's walls or its cabinet, m."""
    x, y = np.asarray(points).T
    (x0, y0), (x1, y1) = SCENE[0]["points"][0], SCENE[0]["points"][2]
    to_room = np.minimum.reduce([np.abs(x - x0), np.abs(x - x1), np.abs(y - y0), np.abs(y - y1)])
    (cx0, cy0), (cx1, cy1) = SCENE[1]["points"][0], SCENE[1]["points"][2]
    dx = np.maximum(np.maximum(cx0 - x, x - cx1), 0)
    dy = np.maximum(np.maximum(cy0 - y, y - cy1), 0)
    inside = (dx == 0) & (dy == 0)
    to_cab = np.where(inside, np.minimum.reduce([x - cx0, cx1 - x, y - cy0, cy1 - y]), np.hypot(dx, dy))
    return np.minimum(to_room, to_cab)


@pytest.fixture(scope="module")
def bags(tmp_path_factory):
    """A p2os bag without /tf_static, its laser where the preset says, stamped 70 ms late; and
    the same run stamped on time."""
    folder = tmp_path_factory.mktemp("robot_logs")
    late = write_pioneer_bag(folder / "late.bag", seed=3, duration=20.0, laser_delay=DELAY,
                             tf_static=False, laser_mount=P3DX_LASER)
    on_time = write_pioneer_bag(folder / "on_time.bag", seed=3, duration=20.0, tf_static=False,
                                laser_mount=P3DX_LASER)
    return folder, late, on_time


# -- laser timing ---------------------------------------------------------------------
def test_a_70_ms_laser_delay_is_found_within_10_ms_and_sharpens_the_reference(bags):
    _, late, _ = bags
    points, view, report = laserscan.read_laser_bag(late, mount=P3DX_LASER)
    est = report["delay"]
    assert est.accepted and abs(est.delay - DELAY) < 0.010
    assert est.cells_best < est.cells_zero - 3 * est.noise
    uncorrected, _, _ = laserscan.read_laser_bag(late, mount=P3DX_LASER, delay=0.0)
    # the reference's E_mean against the true walls drops (the laser's own noise stays)
    e_fixed, e_raw = wall_distance(points).mean(), wall_distance(uncorrected).mean()
    assert e_fixed < 0.7 * e_raw
    # the view's times are when the scans were taken: the stamps less the delay
    assert np.allclose(np.diff(view["t"].to_numpy()), 0.1, atol=1e-6)


def test_a_laser_on_time_is_left_alone(bags):
    _, _, on_time = bags
    _, _, report = laserscan.read_laser_bag(on_time, mount=P3DX_LASER)
    est = report["delay"]
    assert not est.accepted and est.applied == 0.0 and abs(est.delay) < 0.010


def test_laser_delay_option_sets_it_and_is_checked(bags, tmp_path, capsys):
    _, late, _ = bags
    out = tmp_path / "laser.csv"
    assert cli.main(["bag2laser", str(late), "--laser-mount", "0.018,0,0", "--laser-delay", "0.07",
                     "--out", str(out)]) == 0
    captured = capsys.readouterr()
    assert "laser delay 70.0 ms" in captured.out and "70.0 ms late" in captured.err
    assert cli.main(["bag2laser", str(late), "--laser-delay", "70ms", "--out", str(out)]) == 2
    assert "--laser-delay: expected seconds" in capsys.readouterr().err


# -- presets --------------------------------------------------------------------------
def test_the_preset_mounting_is_used_when_the_bag_has_none_and_said_so(bags, tmp_path, capsys):
    _, late, _ = bags
    out = tmp_path / "laser.csv"
    assert cli.main(["bag2laser", str(late), "--out", str(out)]) == 2
    assert "give --laser-mount X,Y,ANGLE, or --robot NAME" in capsys.readouterr().err
    assert cli.main(["bag2laser", str(late), "--robot", "pioneer3dx", "--out", str(out)]) == 0
    captured = capsys.readouterr()
    assert "no laser mounting in /tf: the pioneer3dx preset's is used, x 0.018 m" in captured.err
    assert "ARIA p3dx.p: LaserX 18" in captured.err
    found = re.search(r"laser's stamps run ([\d.]+) ms late", captured.err)
    assert found and abs(float(found.group(1)) / 1e3 - DELAY) <= 0.010 and ": applied" in captured.err
    assert cli.main(["bag2laser", str(late), "--robot", "nomad200", "--out", str(out)]) == 2
    assert "documents no laser mounting" in capsys.readouterr().err


def test_a_preset_with_another_number_of_transducers_is_one_line(bags, capsys):
    _, late, _ = bags
    with pytest.raises(FormatError, match="hold 8 ranges, but the preset nomad200 has 16"):
        rosbag.read_sonar_bag(late, robot=robots.robot("nomad200"))
    assert cli.main(["bag2log", str(late), "--robot", "pioneer3dx-16", "--out", "never.yaml"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "preset pioneer3dx-16 has 16 transducers" in err


def test_repeat_notes_say_only_what_the_user_did(bags, tmp_path, capsys):
    _, late, _ = bags
    assert cli.main(["bag2log", str(late), "--robot", "pioneer3dx", "--keep-repeats",
                     "--out", str(tmp_path / "k.yaml")]) == 0
    assert "kept (--keep-repeats)" in capsys.readouterr().err
    assert cli.main(["bag2log", str(late), "--robot", "pioneer3dx", "--out", str(tmp_path / "d.yaml")]) == 0
    err = capsys.readouterr().err
    assert "pioneer3dx driver republishes stale values" in err and "(--keep-repeats)" not in err


# -- unfinished recordings and bags without a laser ----------------------------------------
def unindexed(bag, out):
    """`bag` as a killed recording leaves it: no index, index_pos 0 in the header."""
    import struct

    data = bytearray(bag.read_bytes())
    key = b"index_pos="
    at = data.index(key) + len(key)
    (index_pos,) = struct.unpack_from("<Q", data, at)
    data[at:at + 8] = bytes(8)
    out.write_bytes(bytes(data[:index_pos]))
    return out


def test_an_unindexed_bag_is_read_with_a_note(bags, tmp_path, capsys):
    _, late, _ = bags
    active = unindexed(late, tmp_path / "late.bag.active")
    assert bagrecover.needs_recovery(active) and not bagrecover.needs_recovery(late)
    whole = rosbag.read_rosbag(late, robot=robots.robot("pioneer3dx"))
    with pytest.warns(UserWarning, match="not indexed .* read up to its last whole record"):
        recovered = rosbag.read_rosbag(active, robot=robots.robot("pioneer3dx"))
    assert recovered.ranges.equals(whole.ranges) and recovered.poses.equals(whole.poses)
    assert cli.main(["bag2log", str(active), "--robot", "pioneer3dx", "--out", str(tmp_path / "r.yaml")]) == 0
    assert "late.bag.active: not indexed (an unfinished recording?)" in capsys.readouterr().err


def test_a_truncated_bag_is_read_up_to_its_last_whole_record(bags, tmp_path):
    _, late, _ = bags
    data = late.read_bytes()
    cut = tmp_path / "cut.bag"
    cut.write_bytes(data[:len(data) // 2])
    with pytest.warns(UserWarning, match="ends inside a record"):
        log = rosbag.read_rosbag(cut, robot=robots.robot("pioneer3dx"))
    whole = rosbag.read_rosbag(late, robot=robots.robot("pioneer3dx"))
    assert 0 < len(log.ranges) < len(whole.ranges)
    assert log.ranges.equals(whole.ranges.iloc[:len(log.ranges)])


def test_a_bag_without_a_laser_says_so(bags, tmp_path, capsys):
    from tests.tool.io.test_bags import Bag, poses_of

    bag = Bag(False)
    poses_of(bag)
    path = bag.write(tmp_path / "nolaser.bag")
    assert cli.main(["bag2laser", str(path), "--laser-mount", "0,0,0", "--out", str(tmp_path / "l.csv")]) == 2
    err = capsys.readouterr().err
    assert "has no sensor_msgs/LaserScan topic" in err and "--scan" not in err


# -- honest output ---------------------------------------------------------------------
def test_map_says_readings_in_dropped_by_each_rule_and_mapped(bags, tmp_path, capsys):
    import re

    _, late, _ = bags
    log = tmp_path / "run.yaml"
    assert cli.main(["bag2log", str(late), "--robot", "pioneer3dx", "--out", str(log)]) == 0
    capsys.readouterr()
    assert cli.main(["map", str(log), "--method", "point_marking", "--out", str(tmp_path / "pm.csv")]) == 0
    out, err = capsys.readouterr()
    m = re.search(r"(\d+) readings in; dropped: (\d+) repeats of their transducer's previous value "
                  r"\(drop_repeats\), (\d+) no echo \(range >= 5 m\); (\d+) readings mapped", err)
    assert m, err
    total, repeats, no_echo, mapped = map(int, m.groups())
    assert total == len(rosbag.read_rosbag(late, robot=robots.robot("pioneer3dx")).ranges)
    assert total - repeats - no_echo == mapped and f"from {mapped} readings" in out and "(x, y in m)" in out


def test_readme_commands_on_a_p2os_bag_without_tf_static_name_counts_units_and_align(
        bags, tmp_path, capsys, monkeypatch):
    import json

    _, late, _ = bags
    monkeypatch.chdir(tmp_path)
    assert cli.main(["bag2log", str(late), "--robot", "pioneer3dx", "--out", "run.yaml"]) == 0
    assert cli.main(["bag2laser", str(late), "--robot", "pioneer3dx", "--out", "laser.csv"]) == 0
    capsys.readouterr()
    assert cli.main(["compare", "run.yaml", "laser.csv", "--method", "directional", "--crop",
                     "--align", "--pixel", "0.01", "--format", "json"]) == 0
    rec = json.loads(capsys.readouterr().out)
    assert rec["crop"]["laser_view"] and rec["n_p"] > 50
    assert set(rec["alignment"]["criteria_before"]) >= {"e_mean", "e_median", "h_pq", "h_qp"}
    assert cli.main(["compare", "run.yaml", "laser.csv", "--method", "directional", "--crop", "--align",
                     "--pixel", "0.01", "--tau", "5"]) == 0
    table = capsys.readouterr().out
    a, b = table.split("\n")[:2]
    assert "map points, mapped by directional from" in a and "outside the laser's view" in a
    assert "points read;" in b and "outside the sonar's view" in b and "distinct pixels of 0.01 compared" in b
    assert "ICP's criterion" in table
    assert "motion rejected" in table or ("improved:" in table and "worsened:" in table)
    assert all(line.split()[-3] == "px" or "eq." not in line for line in table.split("\n")
               if line.startswith(("E_mean", "E_median", "H ")))
