"""Section 3 of `make bench`: large inputs, each run in its own process for its peak memory.

- ATM on a robot standing still: the README's 40,000-reading file (all arcs of a transducer
  share its centre, so they are concentric and never meet), run as the user would
  (`tofmap map still.csv --method atm --out m.csv`); and the same robot with 1 mm of odometry
  jitter, where no two arcs share a centre and the pairs grow with the square of the readings
  (exact and binned medians; refused up front beyond the limits of `tofmap.mapping.crossings`).
- ATM on the 1e5-reading corridor run of section 2, for its peak memory; ATM and DM on 1e6
  readings of the same corridor.
- `metrics.compare` on two 1e7-point 3-D clouds in random order against pykdtree's two trees
  and queries called directly: the memory each holds beyond the data (peak resident memory
  less the resident memory with the data made).
- `tofmap.io.read_map` on a 1e6- and a 1e7-point CSV map.
"""
from __future__ import annotations

import tempfile
from pathlib import Path

from report import cli_code, fmt_b, fmt_t, measured, table, target
from workloads import standing_still, write_map_csv, write_readings_csv

ROOT = Path(__file__).resolve().parents[1]
#: Limits of the map-reading runs, so that a reader that is not yet bounded cannot swamp the
#: shared machine: killed after this many seconds, or a MemoryError past this address space.
READ_TIMEOUT, READ_CAP = 120, 4 * 10 ** 9

# A child that times one call and prints the seconds (its peak memory comes from os.wait4).
_CORRIDOR = """
import sys, time
sys.path.insert(0, "benchmarks")
from workloads import corridor_readings
from tofmap.mapping import {method} as method
r = corridor_readings({n})
t0 = time.perf_counter()
m = method(r)
print(time.perf_counter() - t0, len(m))
"""
# The memory beyond the data: VmHWM is reset to the current resident size (clear_refs 5)
# once the clouds exist, so the peak printed is what the call itself added.
_MEMORY = """
import sys, time
import numpy as np
sys.path.insert(0, "benchmarks")
from workloads import uniform_clouds
from tofmap import metrics
from pykdtree.kdtree import KDTree
P, Q = uniform_clouds({n})
if {bare}:  # memory does not depend on the order: sorted along x, pykdtree's queries are quick
    P, Q = P[np.argsort(P[:, 0])], Q[np.argsort(Q[:, 0])]
def kb(key):
    for line in open("/proc/self/status"):
        if line.startswith(key):
            return int(line.split()[1]) * 1024
open("/proc/self/clear_refs", "w").write("5")
base = kb("VmRSS")
t0 = time.perf_counter()
if {bare}:
    d_p, nn_p = KDTree(Q, leafsize=16).query(P)
    d_q, nn_q = KDTree(P, leafsize=16).query(Q)
else:
    e = metrics.compare(P, Q)
print(time.perf_counter() - t0, kb("VmHWM") - base)
"""
_READ = """
import time
from tofmap.io import read_map
t0 = time.perf_counter()
P = read_map({path!r})
print(time.perf_counter() - t0, len(P))
"""
_IMPORT = "import tofmap.io, tofmap.mapping; print(0, 0)"


def _outcome(rc, out, err, what=None):
    if rc == 0:
        last = (out.strip().splitlines() or ["?"])[-1]
        return last if what is None else f"{int(last.split()[1])} {what}"
    if rc is None:
        return f"killed at this benchmark's time limit ({READ_TIMEOUT} s)"
    last = (err.strip().splitlines() or ["?"])[-1][:110]
    if last.startswith("MemoryError"):
        return f"MemoryError at this benchmark's address-space cap ({READ_CAP / 1e9:.0f} GB)"
    return f"exit {rc}: {last}"


def _seconds(rc, out):
    return float(out.split()[0]) if rc == 0 else None


def bench_large(quick: bool = False):
    print("## 3. Large inputs (each in its own process: wall time and peak resident memory)\n")
    rows = []
    base = measured(_IMPORT, cwd=ROOT)
    rows.append(("python + import tofmap (baseline of every row)", fmt_t(base[0]), fmt_b(base[2]), "-"))
    with tempfile.TemporaryDirectory(prefix="tofmap_bench_large_") as tmp:
        tmp = Path(tmp)
        # the README's standing-still file, by the same numbers as its one-line command
        write_readings_csv(tmp / "still.csv", standing_still(40_000))
        dt, rc, peak, out, err = measured(cli_code("map", "still.csv", "--method", "atm",
                                                   "--out", "m.csv"), cwd=tmp)
        rows.append(("tofmap map still.csv --method atm (40,000 readings, robot standing still)",
                     fmt_t(dt), fmt_b(peak), _outcome(rc, out, err)))
        target("ATM on the 40,000-reading standing-still file: done or exit 2, < 60 s, < 4 GB",
               f"exit {rc}, {fmt_t(dt)}, {fmt_b(peak)}",
               rc in (0, 2) and dt < 60 and peak is not None and peak < 4e9)
        n_jit = 10_000 if quick else 40_000
        write_readings_csv(tmp / "jitter.csv", standing_still(n_jit, jitter=0.001))
        for median in ("exact", "binned"):
            dt, rc, peak, out, err = measured(
                cli_code("map", "jitter.csv", "--method", "atm", "--param", f"median={median}",
                         "--out", f"j_{median}.csv"), cwd=tmp)
            rows.append((f"the same with 1 mm odometry jitter ({n_jit} readings), median={median}",
                         fmt_t(dt), fmt_b(peak), _outcome(rc, out, err)))
        n_corr = 10_000 if quick else 100_000
        dt, rc, peak, out, err = measured(_CORRIDOR.format(method="atm", n=n_corr), cwd=ROOT)
        atm_t = _seconds(rc, out)
        rows.append((f"ATM on the {n_corr:.0e}-reading corridor run (atm() alone: {fmt_t(atm_t)})",
                     fmt_t(dt), fmt_b(peak), _outcome(rc, out, err, "map points")))
        n_big = 100_000 if quick else 1_000_000
        for name, key in (("ATM", "atm"), ("DM", "directional")):
            dt, rc, peak, out, err = measured(_CORRIDOR.format(method=key, n=n_big), cwd=ROOT)
            t_m = _seconds(rc, out)
            rows.append((f"{name} on {n_big:.0e} corridor readings ({key}() alone: {fmt_t(t_m)})",
                         fmt_t(dt), fmt_b(peak), _outcome(rc, out, err, "map points")))
            target(f"{name} maps {n_big:.0e} corridor readings under 4 GB (peak, readings included)",
                   f"{fmt_b(peak)}, {fmt_t(t_m)}" if rc == 0 else _outcome(rc, out, err),
                   rc == 0 and peak is not None and peak < 4e9)
        n_mem = 1_000_000 if quick else 10_000_000
        used = {}
        for bare in (True, False):
            dt, rc, peak, out, err = measured(_MEMORY.format(n=n_mem, bare=bare), cwd=ROOT)
            used[bare] = int(out.split()[1]) if rc == 0 else None
            what = "pykdtree called directly (two trees, two queries)" if bare else "metrics.compare"
            rows.append((f"{what}, two {n_mem:.0e}-point 3-D clouds: memory beyond the data",
                         fmt_t(_seconds(rc, out)), fmt_b(used[bare]), _outcome(rc, out, err) if rc
                         else f"{used[bare] / n_mem / 2:.1f} bytes a point"))
        ok = None if None in used.values() else used[False] <= 1.2 * used[True]
        if quick:  # the target is at 1e7 points (below 64 MiB a map, compare copies it in Z-order)
            target("compare's memory beyond the data <= 1.2 x pykdtree's trees', 3-D 1e7",
                   "not in --quick", None)
        else:
            target(f"compare's memory beyond the data <= 1.2 x pykdtree's trees', 3-D {n_mem:.0e}",
                   f"{fmt_b(used[False])} vs {fmt_b(used[True])} = "
                   f"{used[False] / used[True]:.2f} x" if ok is not None else "n/a", ok)
        for n in ((1_000_000,) if quick else (1_000_000, 10_000_000)):
            path = tmp / f"map_{n:.0e}.csv"
            write_map_csv(path, n)
            dt, rc, peak, out, err = measured(_READ.format(path=str(path)), cwd=ROOT,
                                              timeout=READ_TIMEOUT, cap=READ_CAP)
            t_read = _seconds(rc, out)
            size = path.stat().st_size
            path.unlink()
            rows.append((f"read_map of a {n:.0e}-point CSV ({size / 1e6:.0f} MB; read_map alone: "
                         f"{fmt_t(t_read)})", fmt_t(dt), fmt_b(peak), _outcome(rc, out, err, "points")))
            if n == 1_000_000:
                target("read_map: 1e6-point CSV in under 1 s", fmt_t(t_read),
                       t_read is not None and t_read < 1)
            else:
                target("read_map: 1e7-point CSV in under 10 s and under 2 GB (peak)",
                       f"{fmt_t(t_read)}, {fmt_b(peak)}",
                       (t_read is not None and t_read < 10 and peak < 2e9))
        if quick:
            target("read_map: 1e7-point CSV in under 10 s and under 2 GB (peak)", "not in --quick", None)
    table(["run", "wall time (process)", "peak memory", "result"], rows)
