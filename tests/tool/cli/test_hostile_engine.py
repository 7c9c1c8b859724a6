"""Hostile inputs whose answer lives in the nearest-neighbour engine (`tofmap.neighbours`),
checked at the command line: many copies of one point (a KD-tree on raw duplicates is quadratic;
the engine collapses repeated points before it builds), and a KD-tree that runs out of address
space (the engine reserves the tree's memory first, so the answer is a line, not a segfault).
Ctrl-C during a command is checked in test_hostile_processes.py.
"""
import resource
import subprocess
import sys

import numpy as np

from tests.helpers import DEADLINE


def tofmap(args, cwd, limit_bytes=None, **kw):
    def cap():
        if limit_bytes:
            resource.setrlimit(resource.RLIMIT_AS, (limit_bytes, resource.RLIM_INFINITY))
    return subprocess.Popen([sys.executable, "-m", "tofmap", *args], cwd=cwd, preexec_fn=cap,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kw)


def one_point_many_times(path, n):
    path.write_text("x,y\n" + "1.5,2.5\n" * n)


def test_compare_of_1e5_copies_of_one_point_answers_exactly(tmp_path):
    one_point_many_times(tmp_path / "a.csv", 100_000)
    (tmp_path / "b.csv").write_text("x,y\n1.5,2.5\n4.5,6.5\n")
    proc = tofmap(["compare", "a.csv", "b.csv", "--format", "json"], tmp_path)
    out, err = proc.communicate(timeout=DEADLINE)
    assert proc.returncode == 0, err
    assert '"hausdorff": 5.0' in out  # B's far point is 5 from A; every other distance is 0


def test_a_kd_tree_out_of_address_space_is_one_line_not_a_segfault(tmp_path):
    # where the address space runs out depends on the machine (before the engine reserved its
    # trees' memory, 550 MB crashed here); either answer is fine, as one line
    rng = np.random.default_rng(0)
    np.save(tmp_path / "a.npy", rng.random((2_000_000, 2)))
    np.save(tmp_path / "b.npy", rng.random((2_000_000, 2)))
    proc = tofmap(["compare", "a.npy", "b.npy"], tmp_path, limit_bytes=550_000 * 1024)
    out, err = proc.communicate(timeout=DEADLINE)
    assert proc.returncode in (0, 2), (proc.returncode, err[-2000:])
    assert "Traceback" not in err and err.count("\n") <= 1
