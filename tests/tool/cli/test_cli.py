"""The `tofmap` command (tofmap.cli): a few real subprocess runs, the many bad inputs in-process."""
import json

import numpy as np
import pandas as pd
import pytest

from tests.helpers import run_tofmap
from tofmap import cli, io, metrics
from tofmap.grid import pixelize
from tofmap.io import sonarlog
from tofmap.io.readings_csv import write_readings


@pytest.fixture
def maps(tmp_path):
    rng = np.random.default_rng(3)
    A = rng.uniform(0, 1, (120, 3))
    B = A + rng.normal(0, 0.01, A.shape)
    io.write_ply(tmp_path / "a.ply", A)
    io.write_ply(tmp_path / "b.ply", B[:90], binary=False)
    return tmp_path, A, B[:90]


def small_log(tmp_path):
    """Five transducers facing a wall at y = 1 while the robot drives along x."""
    t = np.arange(12.0)
    poses = pd.DataFrame({"t": t, "x": -0.3 + 0.05 * t, "y": 0 * t, "theta": np.full_like(t, np.pi / 2)})
    ang = np.deg2rad([-45, -22.5, 0, 22.5, 45])
    mountings = pd.DataFrame({"sensor_id": range(5), "x": 0.2 * np.cos(ang), "y": 0.2 * np.sin(ang),
                              "angle": ang})
    rows = [(ti + 0.01 * k, k, 1 - 0.2 * np.cos(a) if k == 2 else 6.5) for ti in t for k, a in enumerate(ang)]
    ranges = pd.DataFrame(rows, columns=["t", "sensor_id", "range"])
    return sonarlog.write_log(tmp_path / "run.yaml", poses, mountings, ranges, max_range=6.5)


# -- subprocess runs on good files -----------------------------------------------------
def test_compare_json_equals_metrics_compare(maps):
    folder, A, B = maps
    out = run_tofmap("compare", "a.ply", "b.ply", "--tau", "0.01", "0.02", "--format", "json", cwd=folder)
    assert out.returncode == 0 and out.stderr == ""
    rec = json.loads(out.stdout)
    e = metrics.compare(A, B)
    for key, value in e.as_dict().items():
        assert rec[key] == value, key
    assert rec["modified_hausdorff"] == metrics.modified_hausdorff(A, B)
    assert [fs["tau"] for fs in rec["f_score"]] == [0.01, 0.02]
    assert rec["f_score"][1]["f"] == metrics.f_score(A, B, 0.02).f
    assert (rec["points_a"], rec["points_b"]) == (120, 90)


def test_compare_in_pixels_of_two_ros_maps(tmp_path):
    rng = np.random.default_rng(4)
    A, B = rng.uniform(0, 2, (60, 2)), rng.uniform(0, 2, (50, 2))
    io.write_ros_map(tmp_path / "a.yaml", A, resolution=0.05)
    io.write_ros_map(tmp_path / "b.yaml", B, resolution=0.05)
    out = run_tofmap("compare", tmp_path / "a.yaml", tmp_path / "b.yaml", "--pixel", "0.05", "--format", "json")
    assert out.returncode == 0, out.stderr
    rec = json.loads(out.stdout)
    PA, PB = pixelize(io.read_map(tmp_path / "a.yaml"), 0.05), pixelize(io.read_map(tmp_path / "b.yaml"), 0.05)
    e = metrics.compare(PA, PB)
    assert rec["units"] == "pixels" and rec["e_mean"] == e.e_mean and rec["hausdorff"] == e.hausdorff
    assert rec["n_p"] == len(PA)


def test_map_command_writes_the_method_map(tmp_path):
    log = small_log(tmp_path)
    out = run_tofmap("map", log, "--method", "point_marking", "--out", tmp_path / "pm.csv")
    assert out.returncode == 0, out.stderr
    from tofmap.mapping import point_marking

    expected = point_marking(sonarlog.load_readings(log))
    assert np.array_equal(io.read_map(tmp_path / "pm.csv"), expected)
    np.testing.assert_allclose(expected[:, 1], 1.0, atol=1e-12)   # the wall


@pytest.mark.parametrize("args, needle", [
    (["compare", "a.ply", "missing.csv"], "missing.csv: no such file"),
    (["compare", "a.ply", "b.ply", "--pixel", "-1"], "--pixel"),
])
def test_bad_input_subprocess_exits_2_with_one_stderr_line(maps, args, needle):
    folder = maps[0]
    out = run_tofmap(*args, cwd=folder)
    assert out.returncode == 2 and out.stdout == ""
    assert out.stderr.count("\n") == 1 and out.stderr.startswith("tofmap: error: ")
    assert needle in out.stderr and "Traceback" not in out.stderr


# -- in-process: formats and options -------------------------------------------------
def test_table_and_csv_outputs_hold_every_criterion(maps, capsys):
    folder, A, B = maps
    e = metrics.compare(A, B)
    assert cli.main(["compare", str(folder / "a.ply"), str(folder / "b.ply"), "--tau", "0.02"]) == 0
    table = capsys.readouterr().out
    for name in ("minimin D", "E_mean", "E_median", "h(A,B)", "h(B,A)", "H ", "modified Hausdorff",
                 "F-score (tau 0.02)"):
        assert name in table
    assert f"{e.e_mean:.6g}" in table
    assert cli.main(["compare", str(folder / "a.ply"), str(folder / "b.ply"), "--format", "csv"]) == 0
    header, row = capsys.readouterr().out.strip().split("\n")
    rec = dict(zip(header.split(","), row.split(",")))
    assert float(rec["e_mean"]) == e.e_mean and float(rec["h_qp"]) == e.h_qp


def test_plot_writes_a_png(maps, capsys):
    folder = maps[0]
    assert cli.main(["compare", str(folder / "a.ply"), str(folder / "b.ply"), "--dims", "2",
                     "--plot", str(folder / "cmp.png")]) == 0
    assert (folder / "cmp.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert sorted(p.name for p in folder.iterdir()) == ["a.ply", "b.ply", "cmp.png"]


def test_map_to_stdout_and_param_reach_the_method(tmp_path, capsys):
    log = small_log(tmp_path)
    assert cli.main(["map", str(log), "--method", "directional", "--param", "tau=1"]) == 0
    got = pd.read_csv(__import__("io").StringIO(capsys.readouterr().out)).to_numpy()
    from tofmap.mapping import directional

    assert np.array_equal(got, directional(sonarlog.load_readings(log), tau=1))


def test_align_recovers_a_shifted_copy(tmp_path, capsys):
    A = np.random.default_rng(5).uniform(0, 1, (200, 2))
    io.write_map(tmp_path / "a.csv", A + [0.02, -0.01])
    io.write_map(tmp_path / "b.csv", A)
    assert cli.main(["compare", str(tmp_path / "a.csv"), str(tmp_path / "b.csv"), "--align",
                     "--format", "json"]) == 0
    assert json.loads(capsys.readouterr().out)["e_mean"] < 1e-3


def test_reproduce_is_the_reproductions_plugin_and_calls_write_all(tmp_path, monkeypatch):
    from tofmap.paper import reproduce

    calls = []
    monkeypatch.setattr(reproduce, "write_all", lambda directory, **kw: calls.append((directory, kw)) or [])
    assert cli.main(["reproduce", "--out", str(tmp_path / "data"), "--seeds", "3", "--fresh"]) == 0
    assert calls == [(tmp_path / "data", {"n_seeds": 3, "fresh": True})] and (tmp_path / "data").is_dir()


def test_help_of_every_command_has_an_example(capsys):
    for cmd in ("compare", "map", "bag2log", "bag2laser", "rank", "reproduce"):
        assert cli.main([cmd, "--help"]) == 0
        assert "example" in capsys.readouterr().out


# -- in-process: every bad input -------------------------------------------------------
BAD_FILES = {
    "empty.csv": "",
    "one.csv": "1\n2\n3\n",
    "four.csv": "1,2,3,4\n5,6,7,8\n",
    "text.csv": "x,y\n1,2\n3,four\n",
    "nan.csv": "1,2\nnan,2\n",
    "inf.csv": "1,2\n3,-inf\n",
    "three.csv": "1,2,3\n4,5,6\n",
}


@pytest.fixture
def bad_folder(tmp_path):
    io.write_map(tmp_path / "good.csv", np.array([[0.0, 0.0], [1.0, 1.0]]))
    for name, text in BAD_FILES.items():
        (tmp_path / name).write_text(text)
    return tmp_path


@pytest.mark.parametrize("args, needle", [
    (["compare", "missing.csv", "good.csv"], "missing.csv: no such file"),
    (["compare", "empty.csv", "good.csv"], "empty.csv: the file is empty"),
    (["compare", "one.csv", "good.csv"], "one.csv: expected 2 or 3 columns (x, y[, z]), got 1"),
    (["compare", "good.csv", "four.csv"], "four.csv: expected 2 or 3 columns (x, y[, z]), got 4"),
    (["compare", "text.csv", "good.csv"], "text.csv: line 3, column 2 holds the non-numeric value 'four'"),
    (["compare", "nan.csv", "good.csv"], "nan.csv: 1 point(s) have NaN or infinite"),
    (["compare", "inf.csv", "good.csv"], "inf.csv: 1 point(s) have NaN or infinite"),
    (["compare", "good.csv", "three.csv"], "good.csv is 2-D but three.csv is 3-D"),
    (["compare", "good.csv", "good.las3"], "good.las3: cannot tell the map format"),
    (["compare", "good.csv", "good.csv", "--read-as", "lasx"], "unknown map format 'lasx'"),
    (["compare", "good.csv", "good.csv", "--format", "xml"], "invalid choice: 'xml'"),
    (["compare", "good.csv", "good.csv", "--pixel", "0"], "--pixel must be a finite number > 0"),
    (["compare", "good.csv", "good.csv", "--pixel", "nan"], "--pixel must be a finite number > 0"),
    (["compare", "good.csv", "good.csv", "--pixel", "big"], "--pixel must be a number, got 'big'"),
    (["compare", "good.csv", "good.csv", "--tau", "0.1", "-2"], "--tau must be a finite number > 0"),
    (["compare", "good.csv", "good.csv", "--plot", "fig.svg"], "--plot: fig.svg: the figure is written as PNG"),
    (["compare", "good.csv", "good.csv", "--plot", "good.csv/fig.png"], "good.csv is a file, not a folder"),
    (["map", "good.csv", "--method", "kalman"], "invalid choice: 'kalman'"),
    (["map", "missing.csv", "--method", "atm"], "missing.csv: no such file"),
    (["map", "good.csv", "--method", "atm"], "good.csv: missing column(s)"),
    (["compare"], "the following arguments are required"),
])
def test_bad_input_gives_one_error_line_and_exit_2(bad_folder, monkeypatch, capsys, args, needle):
    monkeypatch.chdir(bad_folder)
    before = sorted(p.name for p in bad_folder.iterdir())
    assert cli.main(args) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    assert captured.err.startswith("tofmap: error: ") and captured.err.count("\n") == 1
    assert needle in captured.err
    assert sorted(p.name for p in bad_folder.iterdir()) == before     # nothing written


def test_failed_map_run_leaves_an_existing_out_file(tmp_path, capsys):
    log = small_log(tmp_path)
    (tmp_path / "keep.csv").write_text("x,y\n0,0\n")
    assert cli.main(["map", str(log), "--method", "atm", "--param", "bogus=1",
                     "--out", str(tmp_path / "keep.csv")]) == 2
    assert "atm has no parameter bogus" in capsys.readouterr().err
    assert (tmp_path / "keep.csv").read_text() == "x,y\n0,0\n"
    assert cli.main(["map", str(log), "--method", "atm", "--param", "theta0=-1",
                     "--out", str(tmp_path / "keep.csv")]) == 2
    assert capsys.readouterr().err.startswith(f"tofmap: error: {log}: atm: ")
    assert (tmp_path / "keep.csv").read_text() == "x,y\n0,0\n"


def test_map_that_keeps_no_point_is_one_error_line_with_or_without_out(tmp_path, capsys):
    path = tmp_path / "one.csv"
    tofmap_readings = __import__("tofmap").Readings([[0.0, 0.0]], [0.0], [1.0])
    write_readings(tofmap_readings, path)
    for extra in ([], ["--out", str(tmp_path / "m.csv")]):
        assert cli.main(["map", str(path), "--method", "directional", *extra]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "kept no map point" in err
    assert not (tmp_path / "m.csv").exists()


# -- --align, --trim, --crop, --max-range -------------------------------------------------
def aligned_pair(tmp_path):
    rng = np.random.default_rng(8)
    t = np.linspace(0, 1, 400)
    Q = np.vstack([np.column_stack([4 * t, 0 * t]), np.column_stack([0 * t, 3 * t]),
                   np.column_stack([4 + 0.5 * np.sin(3 * t), 2.5 * t])])
    io.write_map(tmp_path / "q.csv", Q)
    io.write_map(tmp_path / "p.csv", Q[::3] + [0.03, -0.02] + rng.normal(0, 0.002, Q[::3].shape))
    return tmp_path / "p.csv", tmp_path / "q.csv"


def test_align_reports_rotation_translation_fitness_and_trim_in_every_format(tmp_path, capsys):
    p, q = aligned_pair(tmp_path)
    assert cli.main(["compare", str(p), str(q), "--align", "--format", "json"]) == 0
    al = json.loads(capsys.readouterr().out)["alignment"]
    assert al["trim"] == 0.4 and al["accepted"] and al["fitness"] > 0.9
    # point-to-point ICP stops within about a sample spacing of the reference (1 cm here)
    np.testing.assert_allclose(al["translation"], [-0.03, 0.02], atol=0.012)
    assert cli.main(["compare", str(p), str(q), "--align", "--trim", "0.1", "--format", "csv"]) == 0
    header, row = capsys.readouterr().out.strip().split("\n")
    rec = dict(zip(header.split(","), row.split(",")))
    assert {"rotation_deg", "translation_x", "translation_y", "fitness", "trim"} <= set(rec)
    assert float(rec["trim"]) == 0.1
    assert cli.main(["compare", str(p), str(q), "--align"]) == 0
    table = capsys.readouterr().out
    assert "trimmed ICP (trim 0.4): rotation" in table and "fitness" in table


def test_align_lines_sort_the_criteria_into_improved_worsened_and_unchanged_by_full_label():
    from tofmap.cli.compare import alignment_lines
    from tofmap.facts import CRITERIA

    after = {c.key: 1.0 for c in CRITERIA}
    before = dict(after, e_mean=2.0, hausdorff=0.5)  # E_mean improved, H worsened, the rest equal
    rec = {"pixel_size": None, **after,
           "alignment": {"translation": [0.1, 0.0], "trim": 0.4, "rotation_deg": 1.0, "fitness": 0.9,
                         "accepted": True, "trimmed_error_before": 0.2, "trimmed_error_after": 0.1,
                         "criteria_before": before}}
    lines = alignment_lines(rec)
    assert lines[2] == "  improved: E_mean 2 -> 1 file units"
    assert lines[3] == "  worsened: H 0.5 -> 1 file units"
    same = lines[4].removeprefix("  unchanged: ").split("; ")
    assert "minimin D" in same and "modified Hausdorff" in same and len(same) == len(CRITERIA) - 2


def test_align_is_the_library_s_alignment_with_the_same_default_trim(tmp_path, capsys):
    from tofmap.scoring.align import TRIM

    p, q = aligned_pair(tmp_path)
    A, B = io.read_map(p), io.read_map(q)
    for extra, trim in (([], TRIM), (["--trim", "0.1"], 0.1)):
        assert cli.main(["compare", str(p), str(q), "--align", *extra, "--format", "json"]) == 0
        rec = json.loads(capsys.readouterr().out)
        lib = metrics.compare(A, B, align={"trim": trim})
        assert rec["alignment"]["trim"] == lib.alignment.trim == trim
        assert rec["alignment"]["translation"] == lib.alignment.translation.tolist()
        assert {k: rec[k] for k in lib.aligned.as_dict()} == lib.aligned.as_dict()


@pytest.mark.parametrize("args, needle", [
    (["--align", "--trim", "1"], "--trim must lie in [0, 1)"),
    (["--align", "--trim", "most"], "--trim must be a number"),
    (["--trim", "0.2"], "--trim: applies with --align"),
    (["--crop"], "--crop: needs the sonar readings"),
])
def test_bad_align_and_crop_options(tmp_path, capsys, args, needle):
    p, q = aligned_pair(tmp_path)
    assert cli.main(["compare", str(p), str(q), *args]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and needle in err


def test_align_warns_on_stderr_when_icp_is_not_to_be_trusted(tmp_path, capsys):
    # an aligned map, and a shifted copy of it making up 45 % of its points: more than the trim
    t = np.linspace(0, 1, 400)
    Q = np.vstack([np.column_stack([4 * t, 0 * t]), np.column_stack([0 * t, 3 * t])])
    P = np.vstack([Q[::2], Q[::2][:160] + [0.3, 0.2]])
    io.write_map(tmp_path / "a.csv", P)
    io.write_map(tmp_path / "b.csv", Q)
    assert cli.main(["compare", str(tmp_path / "a.csv"), str(tmp_path / "b.csv"), "--align"]) == 0
    out, err = capsys.readouterr()
    assert err.startswith("tofmap: note: ") and "aligned to" in err
    assert ("kept in place" in err) == ("motion rejected" in out)


def test_crop_with_a_log_and_a_laser_view_is_the_paper_s_rule(tmp_path, capsys):
    from tofmap.io import laserscan
    from tofmap.scoring.views import crop_to_common_view, fov_view, sonar_view

    log = small_log(tmp_path)
    readings = sonarlog.read_log(log).to_readings(no_echo="mark")
    wall = np.column_stack([np.linspace(-2, 2, 401), np.full(401, 1.0)])
    view = pd.DataFrame({"t": [0.0], "x": [0.0], "y": [0.0], "theta": [np.pi / 2],
                         "angle_min": [-0.3], "angle_max": [0.3], "range_max": [4.0]})
    laserscan.write_reference(tmp_path / "ref.csv", wall, view)
    assert cli.main(["compare", str(log), str(tmp_path / "ref.csv"), "--method", "point_marking",
                     "--crop", "--format", "json"]) == 0
    rec = json.loads(capsys.readouterr().out)
    from tofmap.mapping import point_marking

    P, Q, dp, dq = crop_to_common_view(point_marking(readings), wall, sonar_view(readings, 6.5),
                                       fov_view([[0, 0, np.pi / 2]], -0.3, 0.3))
    e = metrics.compare(P, Q)
    assert rec["crop"] == {"dropped_a": dp, "dropped_b": dq, "laser_view": True}
    assert rec["e_mean"] == e.e_mean and rec["points_b"] == len(Q)


def test_map_max_range_keeps_the_no_echo_value_out_of_the_map(tmp_path, capsys):
    path = tmp_path / "r.csv"
    rows = [(0.0, 0.0, 0.0, 1.0)] * 3 + [(0.0, 0.0, 0.5, 6.5)] * 12
    pd.DataFrame(rows, columns=["sensor_x", "sensor_y", "los_rad", "range_m"]).to_csv(path, index=False)
    assert cli.main(["map", str(path), "--method", "point_marking"]) == 0
    out, err = capsys.readouterr()
    assert len(out.strip().split("\n")) == 1 + 15 and "give --max-range 6.5" in err
    assert cli.main(["map", str(path), "--method", "point_marking", "--max-range", "6.5"]) == 0
    out, err = capsys.readouterr()
    assert out.strip().split("\n")[1:] == ["1.0,0.0"] * 3
    assert err == (f"tofmap: note: {path}: 15 readings in; dropped: 12 no echo (range >= 6.5 m); "
                   "3 readings mapped\n")


def test_warnings_and_notes_are_one_line_each_on_stderr_never_on_stdout(tmp_path, capsys):
    p, q = aligned_pair(tmp_path)
    assert cli.main(["compare", str(p), str(p), "--align"]) == 0
    out, err = capsys.readouterr()
    assert "tofmap:" not in out
    assert all(line.startswith("tofmap: note: ") for line in err.strip().split("\n"))


def test_a_sonar_log_given_as_a_map_says_to_map_it_first(tmp_path, capsys):
    log = small_log(tmp_path)
    io.write_map(tmp_path / "ref.csv", np.array([[0.0, 1.0], [1.0, 1.0]]))
    assert cli.main(["compare", str(log), str(tmp_path / "ref.csv")]) == 2
    assert "is a sonar log, not a map: give --method" in capsys.readouterr().err
