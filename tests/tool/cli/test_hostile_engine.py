"""Hostile inputs whose fix lives in the nearest-neighbour engine (`tofmap.neighbours`),
which another branch is changing: many copies of one point (the KD-tree is quadratic on raw
duplicates, and Ctrl-C lands only after its C query), and a KD-tree that runs out of address
space (its allocations are not checked: a segfault, exit 139). They are checked here at the
command line and marked xfail until that branch is merged; remove the marks then.

The two that would spend their whole deadline on today's engine run only with
TOFMAP_ENGINE_TESTS=1 (the rest of the suite must stay fast).
"""
import os
import resource
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

ENGINE = pytest.mark.xfail(strict=False, reason="engine fix on another branch")
SLOW = os.environ.get("TOFMAP_ENGINE_TESTS") == "1"


def tofmap(args, cwd, limit_bytes=None, **kw):
    def cap():
        if limit_bytes:
            resource.setrlimit(resource.RLIMIT_AS, (limit_bytes, resource.RLIM_INFINITY))
    return subprocess.Popen([sys.executable, "-m", "tofmap", *args], cwd=cwd, preexec_fn=cap,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kw)


def one_point_many_times(path, n):
    path.write_text("x,y\n" + "1.5,2.5\n" * n)


@ENGINE
@pytest.mark.skipif(not SLOW, reason="spends its 60 s deadline until the engine is fixed")
def test_compare_of_1e5_copies_of_one_point_answers_exactly(tmp_path):
    one_point_many_times(tmp_path / "a.csv", 100_000)
    (tmp_path / "b.csv").write_text("x,y\n1.5,2.5\n4.5,6.5\n")
    proc = tofmap(["compare", "a.csv", "b.csv", "--format", "json"], tmp_path)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 0, err
    assert '"hausdorff": 5.0' in out  # B's far point is 5 from A; every other distance is 0


@ENGINE
@pytest.mark.skipif(not SLOW, reason="spends its deadline until the engine is fixed")
def test_ctrl_c_during_the_nearest_neighbour_query_stops_the_command(tmp_path):
    one_point_many_times(tmp_path / "a.csv", 300_000)
    proc = tofmap(["compare", "a.csv", "a.csv"], tmp_path)
    time.sleep(8)  # reading done, inside the query (a deadline only: the query takes minutes)
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=20)
    assert proc.returncode == 130 and err == "tofmap: interrupted\n"


@ENGINE
def test_a_kd_tree_out_of_address_space_is_one_line_not_a_segfault(tmp_path):
    # where the address space runs out depends on the machine: 550 MB crashed here in 5 s (at
    # 650 MB the comparison took 36 s and passed); the fixed engine answers or says so in a line
    rng = np.random.default_rng(0)
    np.save(tmp_path / "a.npy", rng.random((2_000_000, 2)))
    np.save(tmp_path / "b.npy", rng.random((2_000_000, 2)))
    proc = tofmap(["compare", "a.npy", "b.npy"], tmp_path, limit_bytes=550_000 * 1024)
    out, err = proc.communicate(timeout=120)
    assert proc.returncode in (0, 2), (proc.returncode, err[-2000:])
    assert "Traceback" not in err and err.count("\n") <= 1
