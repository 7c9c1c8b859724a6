"""Hostile conditions that need a process of their own (the second sweep): stop signals
during a write, standard output on a full disk or a closed pipe, too little address space,
an unwritable matplotlib folder, and the memory every bomb costs at the default limits.

To keep the suite fast, each test starts one child that runs several commands in turn and
reports them as JSON; the signals are sent by the child to itself at a precise point of the
write (inside the writer), so nothing depends on the machine's speed. The deadlines only
catch hangs.
"""
import json
import os
import resource
import signal
import subprocess
import sys
from pathlib import Path


TESTS = Path(__file__).resolve().parents[3]     # the project: `tests` importable in children
TIMEOUT = 900                                    # only to catch a hang


def child(code: str, cwd, env=None, limit_bytes=None, **kw):
    """Run `code` in a fresh Python with the tests package importable; `limit_bytes` caps its
    address space (RLIMIT_AS)."""
    def cap():
        if limit_bytes:
            resource.setrlimit(resource.RLIMIT_AS, (limit_bytes, resource.RLIM_INFINITY))
    full = {**os.environ, "PYTHONPATH": os.pathsep.join([str(TESTS), os.environ.get("PYTHONPATH", "")]),
            **(env or {})}
    return subprocess.run([sys.executable, "-c", code], cwd=cwd, env=full, preexec_fn=cap,
                          capture_output=True, text=True, timeout=TIMEOUT, **kw)


# -- 8. SIGTERM, SIGHUP, SIGQUIT like Ctrl-C ------------------------------------------------
SIGNALS = r'''
import contextlib, hashlib, io as _io, json, os, signal, sys
from pathlib import Path
import numpy as np
from tofmap import Readings, cli, io

def state(folder):
    return {str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file()}

def run(args, patch=None, sig=None, after=1):
    """cli.main(args); with `patch` (module, name), the child sends itself `sig` on the
    `after`-th call of that function, then lets the call run."""
    restore = None
    if patch:
        owner, name = patch
        real, calls = getattr(owner, name), []
        def wrapper(*a, **k):
            calls.append(1)
            if len(calls) == after:
                os.kill(os.getpid(), sig)
            return real(*a, **k)
        setattr(owner, name, wrapper)
        restore = lambda: setattr(owner, name, real)
    err, out = _io.StringIO(), _io.StringIO()
    before = state(Path("."))
    try:
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out):
            status = cli.main(args)
    finally:
        if restore:
            restore()
    after = state(Path("."))
    return {"args": args, "status": status, "err": err.getvalue(), "same": before == after,
            "changed": sorted(k for k in set(before) | set(after) if before.get(k) != after.get(k)),
            "temps": sorted(p.name for p in Path(".").rglob(".*") if p.is_file()),
            "tmpdir": sorted(n for n in os.listdir(os.environ["TMPDIR"])
                             if not n.startswith("matplotlib-"))}  # (matplotlib's own cache)

import pandas as pd
from tests.tool.cli import hostile_bags as hb
from tofmap.io.readings_csv import write_readings
from tofmap.io import baglimits, laserscan, maps

n = 2000
write_readings(Readings(np.zeros((n, 2)), np.linspace(-3, 3, n), np.full(n, 1.5)), "r.csv")
io.write_map("m.csv", [[5.0, 5.0]])
io.write_ros_map("g.yaml", [[0.0, 0.0], [1.0, 1.0]])
io.write_map("b.csv", [[0.0, 0.0], [1.0, 1.0], [2.0, 0.5]])
hb.write1(hb.robot(), Path("run.bag"))
hb.write2(hb.robot(True), Path("zf"), "file")
cli.main(["bag2laser", "run.bag", "--out", "ref.csv"])
cli.main(["bag2log", "run.bag", *hb.MOUNTS, "--out", "log.yaml"])
T, H, Q = signal.SIGTERM, signal.SIGHUP, signal.SIGQUIT
res = [run(["compare", "b.csv", "b.csv", "--plot", "fine.png"])]  # a bad MPLCONFIGDIR: no line
os.remove("fine.png")
from tofmap import plotting  # (matplotlib: imported by the run above, under its bad MPLCONFIGDIR)
res += [
    run(["map", "r.csv", "--method", "point_marking", "--out", "m.csv"], (maps, "write_points"), T),
    run(["map", "r.csv", "--method", "point_marking", "--out", "g.yaml"], (os, "replace"), H),
    run(["bag2laser", "run.bag", "--out", "ref.csv"], (laserscan, "write_points"), H),
    run(["bag2log", "run.bag", *hb.MOUNTS, "--out", "log.yaml"], (pd.DataFrame, "to_csv"), Q, 2),
    run(["compare", "b.csv", "m.csv", "--plot", "p.png"], (plotting, "write_figure"), Q),
    run(["bag2log", "zf", *hb.MOUNTS, "--out", "z.yaml"], (baglimits._BoundedFile, "read"), T, 2),
    run(["compare", "b.csv", "b.csv"], (cli, "build_parser"), T),  # before the command's own handling
]
print(json.dumps(res))
'''


def test_stop_signals_leave_every_file_and_no_temporary_behind(tmp_path):
    (tmp_path / "tmp").mkdir()
    out = child(SIGNALS, tmp_path, env={"TMPDIR": str(tmp_path / "tmp"),
                                         "MPLCONFIGDIR": "/dev/null/unwritable"})
    assert out.returncode == 0, out.stderr[-3000:]
    plot, *stopped = json.loads(out.stdout.splitlines()[-1])
    assert plot["status"] == 0 and plot["err"] == "", plot
    expected = [signal.SIGTERM, signal.SIGHUP, signal.SIGHUP, signal.SIGQUIT, signal.SIGQUIT,
                signal.SIGTERM, signal.SIGTERM]
    assert len(stopped) == len(expected)
    for run, sig in zip(stopped, expected):
        assert run["status"] == 128 + sig and run["err"] == "tofmap: interrupted\n", run
        assert run["temps"] == [] and run["tmpdir"] == [], run  # no .NAME.XXXX.tmp, no ROS 2 data
        if run["args"][-1] != "g.yaml":
            assert run["same"], run
        else:  # a signal while the outputs are moved waits until all are: never half of each
            assert run["changed"] in ([], ["g.pgm", "g.yaml"]), run


# -- 9. standard output that fails ----------------------------------------------------------
def test_a_full_disk_and_a_closed_pipe_on_stdout_are_named(tmp_path):
    (tmp_path / "r.csv").write_text("sensor_x,sensor_y,los_rad,range_m\n" +
                                    "".join(f"0,0,{a / 1000:.3f},1.5\n" for a in range(3000)))
    args = [sys.executable, "-m", "tofmap", "map", "r.csv", "--method", "point_marking"]
    with open("/dev/full", "w") as full:
        disk = subprocess.Popen(args, cwd=tmp_path, stdout=full, stderr=subprocess.PIPE, text=True)
    pipe = subprocess.Popen(args, cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    pipe.stdout.close()  # the reader went away (| head -0)
    for proc, reason in ((disk, "No space left on device"), (pipe, "Broken pipe")):
        err = proc.communicate(timeout=TIMEOUT)[1]
        assert proc.returncode == 2, err
        assert err == f"tofmap: error: standard output: cannot write ({reason})\n"


# -- 5. too little address space --------------------------------------------------------------
def test_a_failed_import_is_one_line(tmp_path):
    (tmp_path / "a.csv").write_text("x,y\n0,0\n1,1\n")
    gone = child("import sys; sys.modules['scipy.spatial'] = None\n"
                 "from tofmap.cli import main; sys.exit(main(['compare', 'a.csv', 'a.csv']))",
                 tmp_path)
    assert gone.returncode == 2 and gone.stdout == ""
    assert gone.stderr.startswith("tofmap: error: cannot load ") and gone.stderr.count("\n") == 1
    # a real address-space limit fails somewhere in the imports, or not at all (it depends on
    # the libraries' sizes): either way one line or none, never a traceback
    small = child("import sys; from tofmap.cli import main; "
                  "sys.exit(main(['compare', 'a.csv', 'a.csv']))", tmp_path, limit_bytes=250_000 * 1024)
    assert "Traceback" not in small.stderr
    assert (small.returncode == 0 and small.stderr == "") or \
        (small.returncode == 2 and small.stderr.startswith("tofmap: error: ")
         and small.stderr.count("\n") == 1), small.stderr


# -- 1-3. every bomb within 1 GB at the default limits ---------------------------------------
BOMBS = r'''
import contextlib, io as _io, json, resource, sys
from pathlib import Path
from tests.tool.cli import hostile_bags as hb
from tests.tool.cli.test_hostile_sweep import yaml_bomb
from tofmap import cli

Path("run.yaml").write_text(yaml_bomb("version") + "format: tofmap-sonar-log\n")
Path("m.yaml").write_text("resolution: 0.05\norigin: [0, 0, 0]\n" + yaml_bomb("image"))
Path("wide.csv").write_bytes(b"1," * 3_000_000 + b"1\n")
Path("b.csv").write_text("x,y\n0,0\n1,1\n")
hb.bomb_ros2_message(Path("zm"))                       # a message of 1 GiB
hb.bomb_ros2_file(Path("zf"))                          # a storage file of 1 GiB
hb.write1(hb.robot(), Path("bz.bag"), "bz2", lambda c: hb.bz2_bomb())   # a chunk of 4.5 GB
hb.cloud_bag(Path("cl.bag"))                           # a PointCloud2 of 4e9 points
runs = [["map", "run.yaml", "--method", "atm"], ["compare", "m.yaml", "b.csv"],
        ["compare", "wide.csv", "b.csv"], ["bag2log", "zm", *hb.MOUNTS, "--out", "o.yaml"],
        ["bag2log", "zf", *hb.MOUNTS, "--out", "o.yaml", "--max-file-mb", "64"],
        ["bag2log", "bz.bag", *hb.MOUNTS, "--out", "o.yaml", "--max-chunk-mb", "64"],
        ["bag2log", "cl.bag", "--sonar", "/sonar", "--robot", "pioneer3dx", "--out", "o.yaml"]]
res = []
for args in runs:
    err = _io.StringIO()
    with contextlib.redirect_stderr(err):
        res.append((cli.main(args), err.getvalue()))
print(json.dumps({"runs": res, "peak_kb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss}))
'''


def test_every_bomb_is_refused_in_one_line_within_1_gb(tmp_path):
    """A normal bag2log needs about 370 MB of address space and 120 MB resident; the child
    may use 2 GiB of address space, and must stay under 1 GB resident while it refuses every
    bomb (the 1 GiB zstd message at the default 256 MiB chunk limit)."""
    out = child(BOMBS, tmp_path, limit_bytes=2 * 1024**3, env={"TMPDIR": str(tmp_path)})
    assert out.returncode == 0, out.stderr[-3000:]
    report = json.loads(out.stdout.splitlines()[-1])
    for status, err in report["runs"]:
        assert status == 2 and err.startswith("tofmap: error: ") and err.count("\n") == 1, err
    assert "inflates to more than 268 MB" in report["runs"][3][1]
    assert report["peak_kb"] < 1024**2, report["peak_kb"]
