"""The tiled Dask comparison equals the in-memory one: every criterion, 2-D and 3-D, tiles,
halos and schedulers varied, with points whose neighbour lies several tiles away; voxels,
pixels, the tiled store; and the progress bars (on a terminal only, never in JSON)."""
import json

import numpy as np
import pytest

from tests.helpers import run_on_terminal
from tofmap import grid, io, metrics
from tofmap.tiled import Runner, compare_tiled, passes, write_store
from tofmap.voxel import voxel_downsample

KEYS = ("n_p", "n_q", "h_pq", "h_qp", "hausdorff", "minimin", "e_median")


def _assert_equal(t, m, taus=()):
    for key in KEYS:  # counts, minima, maxima, medians: to the last bit
        assert getattr(t, key) == getattr(m, key), key
    for key in ("e_mean", "chamfer", "modified_hausdorff"):
        assert abs(getattr(t, key) - getattr(m, key)) <= 1e-12 * abs(getattr(m, key)), key
    for tau in taus:
        assert t.f_score(tau) == m.f_score(tau)


def _maps(n, dims, seed):
    rng = np.random.default_rng(seed)
    P, Q = rng.uniform(0, 100, (n, dims)), rng.uniform(0, 100, (n // 2, dims))
    P[:20] = rng.uniform(400, 420, (20, dims))  # a far cluster: neighbours many tiles away
    return P, Q


@pytest.mark.parametrize("dims, n, target, halo", [(2, 100_000, 30_000, None),
                                                    (3, 20_000, 5_000, 0.5)])
def test_tiled_equals_in_memory(dims, n, target, halo):
    P, Q = _maps(n, dims, dims)
    t = compare_tiled(P, Q, target=target, halo=halo, taus=[0.5, 2.0], scheduler="synchronous",
                      chunk_points=n // 3)
    _assert_equal(t, metrics.compare(P, Q), [0.5, 2.0])
    assert t.tiles > 4 and t.unresolved >= 20  # the far cluster went through the second pass
    assert t.as_dict().keys() == metrics.compare(P[:5], Q[:5]).as_dict().keys()


def test_tiled_on_a_distributed_cluster_of_two_workers():
    distributed = pytest.importorskip("distributed")
    P, Q = _maps(10_000, 3, 5)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client, Runner(client) as run:
        assert run.workers == 2
        t = compare_tiled(P, Q, target=3_000, runner=run)
    _assert_equal(t, metrics.compare(P, Q))


def test_voxel_and_pixel_steps_equal_the_in_memory_ones():
    rng = np.random.default_rng(3)
    P, Q = rng.uniform(0, 20, (12_000, 3)), rng.uniform(0, 20, (8_000, 3))
    t = compare_tiled(P, Q, voxel=0.5, target=3_000, scheduler="synchronous", chunk_points=5_000)
    _assert_equal(t, metrics.compare(voxel_downsample(P, 0.5), voxel_downsample(Q, 0.5)))
    t = compare_tiled(P[:, :2], Q[:, :2], pixel=0.05, target=3_000, scheduler="synchronous")
    m = metrics.compare(grid.pixelize(P[:, :2], 0.05), grid.pixelize(Q[:, :2], 0.05))
    _assert_equal(t, m)  # pixel maps: many equal distances, the median among ties


def test_exact_median_by_every_bit_level(monkeypatch, tmp_path):
    monkeypatch.setattr(passes, "GATHER", 3)  # force the narrowing down to all 64 bits
    rng = np.random.default_rng(4)
    d = np.concatenate([np.sqrt(rng.integers(0, 30, 4001)), rng.exponential(1, 999)])
    files = []
    for i, part in enumerate(np.array_split(rng.permutation(d), 7)):
        np.save(tmp_path / f"{i}.npy", part)
        files.append(tmp_path / f"{i}.npy")
    with Runner("synchronous") as run:
        for cut in (len(d), len(d) - 1):
            kept = [np.load(f) for f in files]
            if cut < len(d):
                kept[0] = kept[0][1:]
                np.save(files[0], kept[0])
            comb = passes.combine([passes.summary(k, []) for k in kept])
            assert passes.median(run, files, comb) == np.median(np.concatenate(kept))


def test_store_is_scored_like_the_map(tmp_path):
    P, Q = _maps(10_000, 2, 6)
    io.write_npy(tmp_path / "q.npy", Q)
    ref = write_store(tmp_path / "q.npy", tmp_path / "q.zarr", target=2_000,
                      scheduler="synchronous")
    t = compare_tiled(P, ref, scheduler="synchronous")
    _assert_equal(t, metrics.compare(P, Q))
    assert write_store(Q, ref, target=2_000, scheduler="synchronous") == ref  # a store: replaced
    (tmp_path / "mine").mkdir()
    with pytest.raises(ValueError, match="not a tiled store; not replaced"):
        write_store(Q, tmp_path / "mine", scheduler="synchronous")


def test_progress_on_a_terminal_never_in_json(tmp_path):
    P, Q = _maps(1_000, 3, 8)
    io.write_pcd(tmp_path / "p.pcd", P)
    io.write_npy(tmp_path / "q.npy", Q)
    base = ["compare", str(tmp_path / "p.pcd"), str(tmp_path / "q.npy"), "--engine", "tiled",
            "--scheduler", "synchronous", "--format", "json"]
    code, out, err = run_on_terminal(*base)
    assert code == 0 and "tiles" in err and "task" in err  # the bars, on the terminal
    rec = json.loads(out)  # stdout is the JSON alone
    assert rec["engine"] == "tiled" and rec["h_pq"] == metrics.compare(P, Q).h_pq
    code, out, err = run_on_terminal(*base, "--quiet")
    assert code == 0 and "task" not in err and json.loads(out)["n_p"] == len(P)


@pytest.mark.parametrize("fmt", ["table", "csv", "json"])
def test_the_tiled_command_writes_every_format_with_the_in_memory_fields(tmp_path, fmt, capsys):
    """`compare --engine tiled` prints what `--engine memory` prints (the same criteria, the
    same record's fields, the tiles besides), in every output format."""
    from tofmap import cli

    P, Q = _maps(600, 3, 9)
    io.write_pcd(tmp_path / "p.pcd", P)
    io.write_npy(tmp_path / "q.npy", Q)
    base = ["compare", str(tmp_path / "p.pcd"), str(tmp_path / "q.npy"), "--format", fmt]
    assert cli.main(base + ["--engine", "memory"]) == 0
    memory = capsys.readouterr().out
    assert cli.main(base + ["--engine", "tiled", "--scheduler", "synchronous"]) == 0
    tiled = capsys.readouterr().out
    if fmt == "json":
        m, t = json.loads(memory), json.loads(tiled)
        assert set(m) | {"tiles", "past_halo"} == set(t)
        assert t["read_a"] == t["points_a"] == len(P) and t["h_qp"] == m["h_qp"]
    elif fmt == "table":
        assert f"A: {tmp_path / 'p.pcd'}  ({len(P)} points read" in tiled
        assert tiled.splitlines()[:2] == memory.splitlines()[:2] and "tile by tile" in tiled
    else:
        assert tiled.splitlines()[0] == memory.splitlines()[0] + ",tiles,past_halo"


@pytest.mark.parametrize("engine", ["memory", "tiled"])
@pytest.mark.parametrize("fmt", ["table", "csv", "json"])
def test_the_voxel_size_is_stated_in_every_output(tmp_path, fmt, engine, capsys):
    """`compare --voxel SIZE` says so in every format, on both paths, and counts the voxel
    centroids it compared, not the points it read."""
    from tofmap import cli

    P, Q = _maps(2_000, 3, 10)
    io.write_pcd(tmp_path / "p.pcd", P)
    io.write_npy(tmp_path / "q.npy", Q)
    n_p, n_q = len(voxel_downsample(P, 8.0)), len(voxel_downsample(Q, 8.0))
    assert n_p < len(P) and n_q < len(Q)  # the voxels merge points: the counts tell them apart
    argv = ["compare", str(tmp_path / "p.pcd"), str(tmp_path / "q.npy"), "--voxel", "8",
            "--format", fmt, "--engine", engine] + (["--scheduler", "synchronous"]
                                                    if engine == "tiled" else [])
    assert cli.main(argv) == 0
    out = capsys.readouterr().out
    if fmt == "json":
        rec = json.loads(out)
        assert (rec["voxel_size"], rec["n_p"], rec["n_q"], rec["read_a"]) == (8.0, n_p, n_q, len(P))
    elif fmt == "csv":
        head, row = out.splitlines()[:2]
        rec = dict(zip(head.split(","), row.split(",")))
        assert (rec["voxel_size"], rec["n_p"], rec["n_q"]) == ("8.0", str(n_p), str(n_q))
    else:
        assert f"({len(P)} points read; {n_p} points compared (voxel centroids))" in out
        assert "one point per occupied voxel of 8 (file units), its centroid" in out
