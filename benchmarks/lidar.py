"""LiDAR-scale maps: the tiled Dask comparison (`tofmap.tiled`) against the in-memory one.

    python benchmarks/lidar.py --points 2e8 --in-memory 1e8 --dir /work/bench-lidar

(the in-memory run at 1e8 points a map holds about 10.3 GB; the default, 2e7, about 2 GB)

1. writes two 3-D maps of N points each as ``.npy`` files on disk, 1e7 points at a time (never
   whole in memory): Q, a reference, uniform in a 200 m x 200 m x 20 m block; P, a map of it,
   an independent sample of the same block with 0.5 % of its points moved 5-50 m away
   (outliers whose neighbours lie tiles away);
2. scores them with `compare_tiled` on a local Dask cluster of `--workers` worker processes,
   each limited to `--memory` (2 GB), and prints the time, the peak memory of the whole process
   tree (sampled every 0.2 s) and of each worker;
3. at `--in-memory` points (the largest size that fits in memory next to the other work on
   the machine), scores the same kind of maps both ways and prints the ratio and whether every
   criterion agrees (counts and maxima bit for bit, means to 1e-12 relative);
4. with `--check N`, also checks the tiled path against the in-memory one on N-point 2-D and
   3-D maps with small tiles and halos and 1, 2 workers (the slow equality checks `make test`
   skips).

Nothing is timed in the tests; this script only measures.
"""
from __future__ import annotations

import argparse
import os
import sys
import threading
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "lib"))

BLOCK = 10_000_000
EXTENT = np.array([200.0, 200.0, 20.0])


def write_map(path: Path, n: int, seed: int, outliers: float = 0.0, dims: int = 3) -> Path:
    """N uniform points in the block, written 1e7 at a time into an .npy memory map."""
    if path.exists() and np.load(path, mmap_mode="r").shape == (n, dims):
        return path
    out = np.lib.format.open_memmap(path, mode="w+", dtype=np.float64, shape=(n, dims))
    for start in range(0, n, BLOCK):
        rng = np.random.default_rng([seed, start])
        m = min(BLOCK, n - start)
        pts = rng.uniform(0, 1, (m, dims)) * EXTENT[:dims]
        if outliers:
            k = rng.random(m) < outliers
            direction = rng.normal(size=(int(k.sum()), dims))
            direction /= np.linalg.norm(direction, axis=1, keepdims=True)
            pts[k] += direction * rng.uniform(5, 50, (int(k.sum()), 1))
        out[start:start + m] = pts
    out.flush()
    del out
    return path


class PeakMemory:
    """The peak resident memory of this process and all its children, sampled: of the whole
    tree (`peak`), and of each process (`peaks`, by pid: resident, and resident less shared,
    i.e. without the file pages a memory map brings in, which the kernel can drop)."""

    def __init__(self, every: float = 0.2):
        import psutil

        self.proc, self.every, self.peak, self._stop = psutil.Process(), every, 0, False
        self.peaks = {}
        self._thread = threading.Thread(target=self._run, daemon=True)

    def _run(self):
        import psutil

        while not self._stop:
            total = 0
            try:
                for p in [self.proc] + self.proc.children(recursive=True):
                    try:
                        m = p.memory_info()
                    except psutil.Error:
                        continue
                    total += m.rss
                    rss, own = self.peaks.get(p.pid, (0, 0))
                    self.peaks[p.pid] = (max(rss, m.rss), max(own, m.rss - m.shared))
            except psutil.Error:
                pass
            self.peak = max(self.peak, total)
            time.sleep(self.every)

    def __enter__(self):
        self._thread.start()
        return self

    def __exit__(self, *exc):
        self._stop = True
        self._thread.join()


def tiled_run(a, b, workers: int, memory: str, **kw):
    """(result, seconds, the tree's peak, each worker's sampled peaks, whether a worker was
    restarted). A worker's own peak is sampled from outside (`PeakMemory`), not read from its
    ru_maxrss, which a process started by fork and exec inherits from its parent."""
    from tofmap.tiled import Runner, compare_tiled

    with PeakMemory() as mem:
        t0 = time.perf_counter()
        with Runner(None, n_workers=workers, memory_limit=memory) as run:
            before = set(run.client.run(os.getpid).values())
            res = compare_tiled(a, b, runner=run, **kw)
            after = set(run.client.run(os.getpid).values())
        seconds = time.perf_counter() - t0
    peaks = [mem.peaks.get(pid, (0, 0)) for pid in sorted(before | after)]
    return res, seconds, mem.peak, peaks, before != after


def memory_run(a, b):
    from tofmap import metrics

    with PeakMemory() as mem:
        t0 = time.perf_counter()
        P, Q = np.load(a), np.load(b)
        res = metrics.compare(P, Q)
        seconds = time.perf_counter() - t0
    del P, Q
    return res, seconds, mem.peak


def agree(t, m) -> str:
    """'equal' when counts, minima, maxima and medians are bit-equal and the means within
    1e-12 relative, else the criteria that differ."""
    bad = []
    for key in ("n_p", "n_q", "h_pq", "h_qp", "hausdorff", "minimin", "e_median"):
        if getattr(t, key) != getattr(m, key):
            bad.append(key)
    for key in ("e_mean", "chamfer", "modified_hausdorff"):
        a, b = getattr(t, key), getattr(m, key)
        if abs(a - b) > 1e-12 * abs(b):
            bad.append(key)
    return "equal" if not bad else "DIFFER: " + ", ".join(bad)


def gb(x) -> str:
    return f"{x / 1e9:.2f} GB"


def check(n: int) -> None:
    """Equality on random N-point maps, 2-D and 3-D, tiles, halos and workers varied."""
    from tofmap import metrics
    from tofmap.tiled import Runner, compare_tiled

    for dims in (2, 3):
        rng = np.random.default_rng(dims)
        P = rng.uniform(0, 100, (n, dims))
        Q = rng.uniform(0, 100, (n, dims))
        P[: n // 200] += rng.uniform(150, 300, (n // 200, dims))  # neighbours tiles away
        m = metrics.compare(P, Q)
        for target, halo, workers in ((n // 4, None, 1), (n // 20, 0.5, 2), (n // 50, None, 2)):
            with Runner(None, n_workers=workers, memory_limit="2GB") as run:
                t = compare_tiled(P, Q, target=target, halo=halo, runner=run)
            print(f"check {dims}-D n={n:.0e} target={target} halo={halo} workers={workers}: "
                  f"{t.tiles} tiles, {t.unresolved} points past the halo: {agree(t, m)}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--points", type=float, default=2e8)
    ap.add_argument("--in-memory", type=float, default=2e7,
                    help="the size also scored in memory, for the ratio (0: none)")
    ap.add_argument("--dir", default="/tmp/tofmap-bench-lidar")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--memory", default="2GB")
    ap.add_argument("--check", type=float, default=0)
    ap.add_argument("--keep", action="store_true", help="keep the map files")
    args = ap.parse_args(argv)
    folder = Path(args.dir)
    folder.mkdir(parents=True, exist_ok=True)
    print(f"machine: {os.cpu_count()} cores; workers {args.workers} x {args.memory}")
    if args.check:
        check(int(args.check))
    sizes = ([int(args.in_memory)] if args.in_memory else []) + \
        ([int(args.points)] if args.points > args.in_memory else [])
    for n in sizes:
        t0 = time.perf_counter()
        a = write_map(folder / f"P_{n}.npy", n, seed=1, outliers=0.005)
        b = write_map(folder / f"Q_{n}.npy", n, seed=2)
        print(f"n = {n:.1e}: maps written in {time.perf_counter() - t0:.0f} s "
              f"({gb(2 * n * 24)} on disk)")
        res, sec, peak, workers, restarted = tiled_run(a, b, args.workers, args.memory)
        print(f"  tiled (Dask): {sec:.1f} s, peak memory {gb(peak)} (process tree); workers' peaks "
              f"{', '.join(f'{gb(r)} resident ({gb(o)} without shared file pages)' for r, o in workers)}"
              f"; {'a worker was restarted' if restarted else 'no worker restarted'}; {res.tiles} "
              f"tiles, {res.unresolved} points past the halo; E_mean {res.e_mean:.6g}, E_median "
              f"{res.e_median:.6g}, H {res.hausdorff:.6g}")
        if n == int(args.in_memory):
            m, msec, mpeak = memory_run(a, b)
            print(f"  in memory (metrics.compare): {msec:.1f} s, peak memory {gb(mpeak)}; "
                  f"tiled / in-memory time {sec / msec:.2f}, memory {peak / mpeak:.2f}; values: "
                  f"{agree(res, m)}")
        if not args.keep:
            for p in (a, b):
                p.unlink()
    return 0


if __name__ == "__main__":
    sys.exit(main())
