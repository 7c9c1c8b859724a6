"""Speed of tofmap against the tools users would pick instead, in one process run (`make bench`).

Four sections, each a table of medians over repeated runs and the ratios between them:

1. criteria: `tofmap.metrics.compare` (all criteria, eqs. 2-6) against pykdtree called
   directly (two trees, two queries: the engine before its spatial order), the bare floor (two
   scipy cKDTree builds and queries), point-cloud-utils (chamfer_distance + hausdorff_distance),
   Open3D (t.geometry.PointCloud.compute_metrics, Chamfer + Hausdorff) and two
   scipy.spatial.distance.directed_hausdorff calls, on overlapping 2-D pixel maps (sorted, as
   `grid.pixelize` returns them, and shuffled) and 3-D clouds in random order (a room's
   surfaces; uniform in a cube) of 1e4, 1e5 and 1e6 points per side. Every tool's value is
   checked against ours before it is timed (Chamfer = 2 E_mean), ours against the engine
   before (distances, indices and every criterion, bit for bit) and against a brute-force
   computation on a subsample.
2. methods: point marking, ATM and DM on 1e3, 1e4 and 1e5 readings of a long wall-following
   run (a corridor ray cast, `workloads.corridor_readings`), with the growth per 10 x and per
   doubling.
3. large inputs (`large.py`), each in its own process for its peak memory: ATM on a robot
   standing still (the README's 40,000-reading file, and with odometry jitter), ATM on the
   1e5-reading corridor, ATM and DM on 1e6 corridor readings, compare's memory on two 1e7-point
   clouds against pykdtree's, `tofmap.io.read_map` on 1e6- and 1e7-point CSV maps.
4. the reproduction: data generation and each notebook executed into a temporary copy.

The anchors (pykdtree, point-cloud-utils, Open3D) are optional extras
(benchmarks/requirements.txt); a missing one prints "not available".
Options: --quick (smaller sizes, for a smoke run), --sections criteria,methods,large,reproduction.
"""
from __future__ import annotations

import argparse
import ctypes
import glob
import importlib
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import scipy
from scipy.spatial import cKDTree
from scipy.spatial.distance import cdist, directed_hausdorff

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "lib"))

from tofmap import metrics, neighbours  # noqa: E402

from report import RESULTS, fmt_t, table, target, timed  # noqa: E402
from workloads import (clouds, corridor_readings, pixel_maps, shuffled,  # noqa: E402
                       uniform_clouds)


# -- helpers ------------------------------------------------------------------------------

def optional(name):
    try:
        return importlib.import_module(name)
    except Exception as exc:  # noqa: BLE001 - any import failure means "not available"
        print(f"  {name}: not available ({type(exc).__name__}: {exc})")
        return None


def import_open3d():
    """Open3D's wheel links libusb-1.0; load the copy the `libusb-package` wheel ships first,
    so no system package is needed."""
    try:
        import libusb_package
        for lib in glob.glob(os.path.join(os.path.dirname(libusb_package.__file__), "libusb-1.0.so*")):
            ctypes.CDLL(lib, mode=ctypes.RTLD_GLOBAL)
            break
    except Exception:  # noqa: BLE001
        pass
    return optional("open3d")


def version(mod):
    return getattr(mod, "__version__", None) if mod is not None else None


# -- criteria data ------------------------------------------------------------------------

def brute_subsample(P, Q, e, rng, k=1000, chunk=200_000):
    """Max relative difference between compare's d_p, d_q and exact distances by cdist, for
    k sampled points each way (Q scanned in chunks)."""
    worst = 0.0
    for A, B, d in ((P, Q, e.d_p), (Q, P, e.d_q)):
        idx = rng.choice(len(A), size=min(k, len(A)), replace=False)
        best = np.full(idx.size, np.inf)
        for s in range(0, len(B), chunk):
            best = np.minimum(best, cdist(A[idx], B[s:s + chunk]).min(axis=1))
        worst = max(worst, float(np.max(np.abs(best - d[idx]) / np.maximum(best, 1e-300))))
    return worst


# -- section 1: criteria ------------------------------------------------------------------

#: (map, order, dimension, the maps of n points a side, the sizes it runs at)
WORKLOADS = [
    ("2-D pixel map", "sorted", 2, pixel_maps, None),  # as grid.pixelize returns them
    ("2-D pixel map", "random", 2, lambda n: shuffled(*pixel_maps(n)), None),
    ("3-D room", "random", 3, clouds, None),
    ("3-D uniform", "random", 3, uniform_clouds, (100_000, 1_000_000)),
]


def today(P, Q):
    """The engine before the spatial order: a pykdtree tree of each map as given (leaf size
    16), the other map asked in input order. This is also pykdtree called directly."""
    from pykdtree.kdtree import KDTree
    return KDTree(Q, leafsize=16).query(P), KDTree(P, leafsize=16).query(Q)


def same_criteria(e, d_p, d_q) -> bool:
    """Every criterion of `e` bit-identical to those derived from the distances d_p, d_q."""
    ref = metrics.MapErrors.from_distances(d_p, d_q)
    tau = float(np.median(d_p))
    return (e.as_dict() == ref.as_dict() and e.f_score(tau) == ref.f_score(tau)
            and all(e.partial_hausdorff(f) == ref.partial_hausdorff(f) for f in (0.5, 0.9)))


def indices_vs(P, Q, nn, nn0, d):
    """("yes", True) if the indices are today's; ("tied (k)", True) if k of them name another
    point of Q at the very same distance (a tie broken another way); else ("NO", False)."""
    other = np.flatnonzero(np.asarray(nn) != np.asarray(nn0))
    if not len(other):
        return "yes", True
    ok = np.array_equal(np.sqrt(((P[other] - Q[nn[other]]) ** 2).sum(1)), d[other])
    return (f"tied ({len(other)})", True) if ok else ("NO", False)


def bench_criteria(sizes, pcu, o3d, pyk, dh_max):
    print("## 1. Criteria: all of eqs. (2)-(6) for one pair of maps\n")
    print("compare = tofmap.metrics.compare (every criterion, both distance arrays); pykdtree = "
          "pykdtree called directly (two trees, two queries: also the engine before the "
          "spatial order); floor = two scipy cKDTree(...).query(..., workers=-1); pcu = "
          "chamfer_distance + hausdorff_distance; o3d = compute_metrics(Chamfer, Hausdorff) on "
          "float32 tensors; 2 x dh = scipy directed_hausdorff both ways. Ratios: tool time / "
          "compare time. Order: sorted = as grid.pixelize returns a map, random = shuffled.\n")
    rows, checks, exact = [], [], True
    rng = np.random.default_rng(42)
    for label, order, dim, make, only in WORKLOADS:
        for n in (s for s in sizes if only is None or s in only):
            P, Q = make(n)
            Pf, Qf = np.ascontiguousarray(P, np.float64), np.ascontiguousarray(Q, np.float64)
            P3 = Pf if dim == 3 else np.column_stack([Pf, np.zeros(len(Pf))])
            Q3 = Qf if dim == 3 else np.column_stack([Qf, np.zeros(len(Qf))])
            rep = 5 if n <= 100_000 else 3
            e = metrics.compare(P, Q)
            chamfer, H = e.mean_pq + e.mean_qp, e.hausdorff
            # exactness: today's engine (distances, indices, every criterion), cKDTree's
            # distances, and brute force on a subsample
            if pyk is not None:
                (dp0, ip0), (dq0, iq0) = today(Pf, Qf)
                same_d = np.array_equal(dp0, e.d_p) and np.array_equal(dq0, e.d_q)
                (text_p, ok_p), (text_q, ok_q) = (indices_vs(Pf, Qf, e.nn_p, ip0, dp0),
                                                  indices_vs(Qf, Pf, e.nn_q, iq0, dq0))
                same_c = same_criteria(e, dp0, dq0)
                exact &= same_d and ok_p and ok_q and same_c
                vs_today = " / ".join(("yes" if same_d else "NO", f"{text_p}, {text_q}",
                                       "yes" if same_c else "NO"))
            else:
                vs_today, exact = "pykdtree n/a", None
            ck_p = cKDTree(Qf).query(Pf, workers=-1)[0]
            ck_q = cKDTree(Pf).query(Qf, workers=-1)[0]
            bitexact = np.array_equal(ck_p, e.d_p) and np.array_equal(ck_q, e.d_q)
            brute = brute_subsample(Pf, Qf, e, rng)
            checks.append((label, order, f"{n:.0e}", vs_today, "yes" if bitexact else "NO",
                           f"{brute:.1e}", e.nn_p.dtype.name))
            t = {}
            t["compare"], _ = timed(lambda: metrics.compare(P, Q), rep)
            if pyk is not None:
                t["pykdtree"], _ = timed(lambda: today(Pf, Qf), rep)

            def floor():
                return (cKDTree(Qf).query(Pf, workers=-1)[0], cKDTree(Pf).query(Qf, workers=-1)[0])
            t["floor"], _ = timed(floor, rep)
            vals = {}
            if pcu is not None:
                def run_pcu():
                    return pcu.chamfer_distance(P3, Q3), pcu.hausdorff_distance(P3, Q3)
                c, h = run_pcu()
                ok = np.isclose(c, chamfer, rtol=1e-9) and np.isclose(h, H, rtol=1e-9)
                vals["pcu"] = ok
                t["pcu"] = timed(run_pcu, rep)[0] if ok else None
            if o3d is not None:
                P32, Q32 = P3.astype(np.float32), Q3.astype(np.float32)
                G = o3d.t.geometry
                which = [G.Metric.ChamferDistance, G.Metric.HausdorffDistance]

                def run_o3d():
                    a = G.PointCloud(o3d.core.Tensor(P32))
                    b = G.PointCloud(o3d.core.Tensor(Q32))
                    return a.compute_metrics(b, which, G.MetricParameters()).numpy()
                c, h = run_o3d()
                # float32 coordinates: agreement to float32 precision of the coordinates
                ok = np.isclose(c, chamfer, rtol=1e-4) and np.isclose(h, H, rtol=1e-4, atol=1e-4)
                vals["o3d"] = ok
                t["o3d"] = timed(run_o3d, rep)[0] if ok else None
            t["dh"] = None
            if n <= dh_max[dim]:
                def run_dh():
                    return max(directed_hausdorff(Pf, Qf)[0], directed_hausdorff(Qf, Pf)[0])
                tt, h = timed(run_dh, 1 if n >= 100_000 else 3)
                vals["dh"] = h == H
                t["dh"] = tt if h == H else None
            r = {k: (v / t["compare"] if v else None) for k, v in t.items()}
            rows.append((label, order, f"{n:.0e}", *(fmt_t(t.get(k)) for k in
                         ("compare", "pykdtree", "floor", "pcu", "o3d", "dh")),
                         *(f"{r[k]:.2f}" if r.get(k) else "n/a"
                           for k in ("pykdtree", "floor", "pcu", "o3d", "dh")),
                         " ".join(f"{k}:{'ok' if v else 'MISMATCH'}" for k, v in vals.items())))
            criteria_targets(label, order, dim, n, r)
            print(f"  done {label} ({order}) {n:.0e}: compare {fmt_t(t['compare'])}", flush=True)
    target("every criterion, d_p and d_q bit-identical to today's engine, nn_p, nn_q the same "
           "or a tied point, every workload above", "all identical" if exact else
           ("n/a" if exact is None else "DIFFERENT (see the table)"), exact)
    print()
    table(["map", "order", "n/side", "compare", "pykdtree", "floor", "pcu", "o3d", "2 x dh",
           "pyk/c", "floor/c", "pcu/c", "o3d/c", "dh/c", "values vs ours"], rows)
    print("Exactness: compare against today's engine (pykdtree trees of the maps as given, "
          "queried in input order): distances d_p, d_q / indices nn_p, nn_q (tied: another "
          "point at the same distance) / every criterion (bit for bit); its distances against cKDTree's (bit for bit) and against brute force "
          "(cdist) on 1000 sampled points each way (max relative difference):\n")
    table(["map", "order", "n/side", "today's: d / nn_p, nn_q / criteria", "cKDTree", "brute force",
           "index type"], checks)


def criteria_targets(label, order, dim, n, r):
    """The speed targets of the criteria, from the ratios of one row."""
    def ratio(key, name, limit, text):
        ok = (r[key] >= limit) if r.get(key) else None
        target(name, f"{text} = {r[key]:.2f}" if r.get(key) else f"{key} n/a", ok)
    if dim == 3 and n == 1_000_000 and order == "random":
        ratio("pykdtree", f"compare <= 0.5 x pykdtree called directly, {label} 1e6, random order",
              2.0, "pykdtree/compare")
        ratio("o3d", f"compare <= 0.4 x Open3D Chamfer+Hausdorff, {label} 1e6, random order",
              2.5, "o3d/compare")
        ratio("pcu", f"pcu chamfer+hausdorff >= 3 x slower than compare, {label} 1e6, random order",
              3.0, "pcu/compare")
    if dim == 2 and n == 100_000:
        ratio("dh", f"compare >= 30 x faster than 2 x directed_hausdorff, 2-D 1e5 pixel maps, "
              f"{order}", 30.0, "dh/compare")


# -- section 2: methods -------------------------------------------------------------------

def bench_methods(sizes):
    print("## 2. Mapping methods on a long wall-following run\n")
    try:
        from tofmap import mapping
        funcs = {"point marking": mapping.point_marking, "ATM": mapping.atm,
                 "DM": mapping.directional}
    except Exception as exc:  # noqa: BLE001
        print(f"not available ({type(exc).__name__}: {exc})\n")
        for name in ("DM < 0.1 s", "point marking < 0.1 s", "ATM < 1 s"):
            target(f"{name} on 1e4 readings", "methods not available", None)
        return
    readings = {n: corridor_readings(n) for n in sizes}
    times: dict = {}
    rows = []
    for name, f in funcs.items():
        for n in sizes:
            try:
                rep = 5 if n <= 10_000 else 3
                f(readings[n])  # warm-up (imports, caches)
                times[name, n], pts = timed(lambda: f(readings[n]), rep)
                times[name, n, "pts"] = len(pts)
            except Exception as exc:  # noqa: BLE001
                times[name, n] = None
                print(f"  {name} on {n}: failed ({type(exc).__name__}: {exc})")
            print(f"  done {name} {n:.0e}: {fmt_t(times.get((name, n)))}", flush=True)
        row = [name]
        for n in sizes:
            row.append(fmt_t(times.get((name, n))))
        growth = []
        for a, b in zip(sizes, sizes[1:]):
            ta, tb = times.get((name, a)), times.get((name, b))
            if ta and tb:
                g = tb / ta
                growth.append(g)
                row.append(f"{g:.1f} x ({g ** (np.log(2) / np.log(b / a)):.2f} x / doubling)")
            else:
                row.append("n/a")
        rows.append(row)
        limit = 1.0 if name == "ATM" else 0.1
        t4 = times.get((name, 10_000))
        if 10_000 in sizes:
            target(f"{name} < {limit:g} s on 1e4 readings", fmt_t(t4), (t4 < limit) if t4 else None)
        if name == "ATM" and 100_000 in sizes:
            t5 = times.get((name, 100_000))
            target("ATM < 10 s on the 1e5-reading corridor run", fmt_t(t5), (t5 < 10) if t5 else None)
        # growth between the two largest sizes measured (small sizes are dominated by overhead)
        if growth:
            a, b = sizes[-2], sizes[-1]
            per_doubling = growth[-1] ** (np.log(2) / np.log(b / a))
            target(f"{name}: time grows <= 2.3 x per doubling ({a:.0e} -> {b:.0e})",
                   f"{per_doubling:.2f} x", per_doubling <= 2.3)
    heads = ["method", *(f"{n:.0e} readings" for n in sizes),
             *(f"growth {a:.0e}->{b:.0e}" for a, b in zip(sizes, sizes[1:]))]
    table(heads, rows)


# -- section 3: the reproduction ----------------------------------------------------------

def bench_reproduction():
    print("## 4. The reproduction (wall time, one run each)\n")
    rows = []
    py = sys.executable
    total = 0.0
    with tempfile.TemporaryDirectory(prefix="tofmap_bench_") as tmp:
        t0 = time.perf_counter()
        proc = subprocess.run([py, "-m", "tofmap", "reproduce", "--out", tmp], cwd=ROOT,
                              capture_output=True, text=True)
        dt = time.perf_counter() - t0
        if proc.returncode == 0:
            rows.append(("data generation (tofmap reproduce)", fmt_t(dt)))
            total += dt
        else:
            rows.append(("data generation", "not available"))
            print("  " + (proc.stderr.strip().splitlines() or ["?"])[-1])
    try:
        import nbformat
        from nbclient import NotebookClient
    except ImportError:
        rows.append(("notebooks", "not available (nbclient)"))
        nbformat = None
    if nbformat is not None:
        notebooks = sorted((ROOT / "notebooks").glob("*.ipynb"))
        # executed inside the checkout (so `tofmap.paper.paths` finds data/), into a temporary
        # copy: the committed notebooks are never overwritten
        tmpdir = Path(tempfile.mkdtemp(prefix=".bench_", dir=ROOT / "notebooks"))
        try:
            for path in notebooks:
                nb = nbformat.read(path, as_version=4)
                t0 = time.perf_counter()
                try:
                    NotebookClient(nb, timeout=600, kernel_name="python3", record_timing=False,
                                   resources={"metadata": {"path": str(tmpdir)}}).execute()
                    dt = time.perf_counter() - t0
                    rows.append((f"notebook {path.name}", fmt_t(dt)))
                    total += dt
                except Exception as exc:  # noqa: BLE001
                    rows.append((f"notebook {path.name}", f"failed ({type(exc).__name__})"))
                nbformat.write(nb, tmpdir / path.name)
                print(f"  done {path.name}", flush=True)
        finally:
            shutil.rmtree(tmpdir, ignore_errors=True)
    rows.append(("make reproduce (data generation + notebooks)", fmt_t(total)))
    target("make reproduce under 2 minutes (sum of the above)", fmt_t(total), total < 120)
    # make test = unit tests + every notebook under nbval; time the unit tests here and add the
    # notebooks' execution time measured above (nbval re-executes them)
    t0 = time.perf_counter()
    proc = subprocess.run([py, "-m", "pytest", "-q", "-n", "2", "tests"], cwd=ROOT,
                          capture_output=True, text=True)
    dt = time.perf_counter() - t0
    tail = (proc.stdout.strip().splitlines() or ["?"])[-1]
    rows.append((f"unit tests (pytest -n 2 tests): {tail}", fmt_t(dt)))
    est = dt + sum(_secs(r[1]) for r in rows if r[0].startswith("notebook"))
    rows.append(("make test, estimate (unit tests + notebooks, 2 workers would be faster)", fmt_t(est)))
    target("make test under 5 minutes (estimate)", fmt_t(est), est < 300)
    table(["step", "wall time"], rows)


def _secs(text):
    try:
        v, unit = text.split()
        return float(v) / 1e3 if unit == "ms" else float(v)
    except ValueError:
        return 0.0


# -- main ---------------------------------------------------------------------------------

def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="small sizes only (smoke run)")
    ap.add_argument("--sections", default="criteria,methods,large,reproduction")
    args = ap.parse_args(argv)
    sections = set(args.sections.split(","))
    start = time.perf_counter()
    print("# tofmap benchmark\n")
    pcu = optional("point_cloud_utils")
    o3d = import_open3d()
    pyk = optional("pykdtree")
    import tofmap
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores; Python {platform.python_version()}; "
          f"numpy {np.__version__}; scipy {scipy.__version__}; tofmap {tofmap.__version__}; "
          f"pykdtree {_dist_version('pykdtree') if pyk else 'not installed'} (used by compare: "
          f"{neighbours._PyKDTree is not None}); point-cloud-utils "
          f"{_dist_version('point-cloud-utils') or 'n/a'}; open3d {version(o3d) or 'n/a'}\n")
    if "criteria" in sections:
        sizes = (10_000, 100_000) if args.quick else (10_000, 100_000, 1_000_000)
        bench_criteria(sizes, pcu, o3d, pyk, dh_max={2: 100_000, 3: 10_000})
    if "methods" in sections:
        bench_methods((1_000, 10_000) if args.quick else (1_000, 10_000, 100_000))
    if "large" in sections:
        from large import bench_large
        bench_large(args.quick)
    if "reproduction" in sections:
        bench_reproduction()
    print("## Targets\n")
    table(["target", "measured", "met"],
          [(n, m, "met" if ok else ("NOT met" if ok is False else "not measured"))
           for n, m, ok in RESULTS])
    print(f"benchmark wall time: {time.perf_counter() - start:.0f} s")


def _dist_version(name):
    try:
        from importlib.metadata import version as v
        return v(name)
    except Exception:  # noqa: BLE001
        return None


if __name__ == "__main__":
    main()
