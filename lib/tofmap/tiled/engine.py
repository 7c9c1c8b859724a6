"""Every criterion of `tofmap.metrics.compare` between two maps larger than memory, exactly,
on Dask: the stages of `compare_tiled`.

1. scan: one task per chunk of each map: its count, bounds and a thin sample;
2. grid: tiles chosen from the sample so the fullest holds about `target` points
   (`grid.choose_grid`), one grid for both maps (a tiled store's own, when one is given);
3. partition: one task per chunk: its points saved by tile, core and halo (`tiles.partition`);
4. tiles: one task per tile: each point's nearest neighbour among the other map's core and
   halo points of that tile, both directions (`passes.tile_pass`);
5. resolve: one task per tile with points whose neighbour may lie beyond the halo: the exact
   one, from the other map's nearer tiles (`passes.resolve`);
6. reduce: sums, counts, maxima from the tiles' summaries, and the two exact medians
   (`passes.median`: a histogram of the distances' bits, narrowed to the median's values).

The distances equal `neighbours.nearest`'s bit for bit, so counts, minima, maxima and medians
equal `metrics.compare`'s exactly and the means to rounding (1e-15 relative).
"""
from __future__ import annotations

import dataclasses
import shutil
import tempfile
from pathlib import Path

import numpy as np

from ..criteria import DerivedCriteria, FScore
from ..validation import positive
from . import passes
from .grid import TileGrid, choose_grid, key_name
from .runner import Runner
from .tiles import ArrayChunks, ScratchTiles, merge_boxes, partition, scan

#: Points of the fuller map per tile, by default (about 200 MB per tile task in 3-D).
TARGET = 2_000_000
#: Points sampled to choose the grid.
SAMPLE = 2_000_000


@dataclasses.dataclass(frozen=True)
class TiledErrors(DerivedCriteria):
    """The criteria of `metrics.MapErrors`, from the tiled comparison (no per-point arrays).

    Besides the criteria: ``tiles`` (occupied tiles), ``unresolved`` (points whose neighbour
    lay beyond the halo, found by the second pass), ``grid`` (the `TileGrid`) and the counts
    within each F-score threshold (``f_score(tau)`` for a tau given to `compare_tiled`).

    Examples
    --------
    Four points along a line, and Q: the same 0.5 m above, and one more 2 m above the last.
    Each d_P is 0.5; d_Q is 0.5 four times and 2.0 once, so mean_qp = (4 x 0.5 + 2) / 5 = 0.8;
    the F-score at 0.5 has precision 4/4 and recall 4/5. On tiles of 1.5 m, the second pass
    resolves the 7 points whose neighbour may lie beyond their tile's halo:

    >>> from tofmap import metrics
    >>> P = np.array([(0.0, 0.0), (1.0, 0.0), (2.0, 0.0), (3.0, 0.0)])
    >>> Q = np.vstack([P + [0.0, 0.5], [(3.0, 2.0)]])
    >>> t = compare_tiled(P, Q, taus=(0.5,), target=2, scheduler="synchronous")
    >>> t.h_pq, t.h_qp, t.mean_qp, t.e_mean, t.chamfer, t.tiles, t.unresolved
    (0.5, 2.0, 0.8, 0.65, 1.3, 4, 7)
    >>> t.f_score(0.5)
    FScore(f=0.888888888888889, precision=1.0, recall=0.8)
    >>> t.as_dict() == metrics.compare(P, Q).as_dict()
    True
    """

    minimin: float
    e_mean: float
    e_median: float
    h_pq: float
    h_qp: float
    hausdorff: float
    mean_pq: float
    mean_qp: float
    n_p: int
    n_q: int
    points_a: int
    points_b: int
    tiles: int
    unresolved: int
    grid: TileGrid
    within: dict = dataclasses.field(default_factory=dict, repr=False)

    def f_score(self, tau: float) -> FScore:
        """F-score at a tau given to `compare_tiled`, as `MapErrors.f_score` computes it."""
        tau = positive(tau, "tau")
        if tau not in self.within:
            raise ValueError(f"tau {tau:g}: not computed; give it to compare_tiled(taus=...)")
        p_in, q_in = self.within[tau]
        return FScore.of(p_in / self.n_p, q_in / self.n_q)


def _source(x, dims, chunk_points):
    """A map as a chunk source, or a `StoreTiles` with its grid and cell step."""
    from .store import open_store

    if isinstance(x, np.ndarray):
        return ArrayChunks(np.ascontiguousarray(x, dtype=np.float64), chunk_points), None
    if isinstance(x, (str, Path)):
        store = open_store(x)
        if store is not None:
            return store
        from ..io.chunks import map_chunks

        return map_chunks(x, dims=dims, chunk_points=chunk_points), None
    return x, None


def _step(pixel, voxel):
    if pixel is not None and voxel is not None:
        raise ValueError("--voxel and --pixel: the tiled comparison takes one of them (voxels "
                         "in the map's units, or the paper's pixels)")
    if pixel is not None:
        return ("pixel", positive(pixel, "--pixel"))
    if voxel is not None:
        return ("voxel", positive(voxel, "--voxel"))
    return None


def compare_tiled(a, b, *, pixel=None, voxel=None, taus=(), dims=None, scheduler=None,
                  n_workers=None, memory_limit=None, target: int = TARGET, halo=None,
                  chunk_points: int = 4_000_000, scratch=None, quiet: bool = False,
                  runner: Runner | None = None) -> TiledErrors:
    """Every criterion between maps `a` (P) and `b` (Q), tile by tile on Dask, exactly.

    Parameters
    ----------
    a, b : path, tiled store, `MapChunks` or (N, d) array
        The maps: any map file (`tofmap.io.chunks.map_chunks` cuts it), a store written by
        `tiled.store.write_store` (its grid is then used for both), or an array.
    pixel, voxel : float, optional
        Compare the distinct pixels of this size, as `grid.pixelize` (criteria in pixels), or
        the voxel centroids of this size, as `voxel.voxel_downsample`.
    taus : F-score thresholds to count.
    scheduler, n_workers, memory_limit : where the tasks run (`runner.Runner`).
    target : points of the fuller map per tile (tiles are chosen from a sample).
    halo : the halo's width in the map's units (default a sixteenth of a tile's side).
    scratch : a folder for the tiles' pieces (default: a temporary one, removed after).

    See Also
    --------
    metrics.compare : the in-memory path; the same values.

    Examples
    --------
    >>> from tofmap import metrics
    >>> rng = np.random.default_rng(1)
    >>> P, Q = rng.uniform(0, 10, (3000, 3)), rng.uniform(0, 10, (2000, 3))
    >>> t = compare_tiled(P, Q, target=500, scheduler="synchronous", chunk_points=1000)
    >>> m = metrics.compare(P, Q)
    >>> t.h_pq == m.h_pq, t.e_median == m.e_median, abs(t.e_mean - m.e_mean) < 1e-12, t.tiles > 1
    (True, True, True, True)
    """
    step = _step(pixel, voxel)
    taus = [positive(t, "--tau") for t in taus]
    (sa, ga), (sb, gb) = _source(a, dims, chunk_points), _source(b, dims, chunk_points)
    own = runner is None
    runner = runner or Runner(scheduler, n_workers, memory_limit, quiet)
    tmp = Path(tempfile.mkdtemp(prefix="tofmap-tiles-", dir=scratch))
    try:
        return _run(runner, sa, ga, sb, gb, step, taus, target, halo, tmp)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
        if own:
            runner.close()


def compare_grid(runner, sources, step, target, halo):
    """(the grid for `sources`, their point counts): the scan stage, one task per chunk.

    Examples
    --------
    Two maps 3 m long, at most 2 points of each to a tile: tiles of 1.5 m (64 cells); compared as
    pixels of 0.5 m, the cells are the pixels, tiles of 3 of them:

    >>> from tofmap.tiled.tiles import ArrayChunks
    >>> P = np.array([(0.0, 0.0), (1.0, 0.0), (2.0, 0.0), (3.0, 0.0)])
    >>> maps = [ArrayChunks(P, 2), ArrayChunks(np.vstack([P + [0.0, 0.5], [(3.0, 2.0)]]), 2)]
    >>> with Runner("synchronous") as run:
    ...     compare_grid(run, maps, None, 2, None), compare_grid(run, maps, ("pixel", 0.5), 2, None)
    ((TileGrid(cell=0.0234375, tile=64, halo=4, dims=2), [4, 5]), (TileGrid(cell=1.0, tile=3, halo=1, dims=2), [4, 5]))
    """
    scans = []
    for src in sources:
        stride = max(1, int((getattr(src, "n_points", None) or SAMPLE * 64) // SAMPLE))
        scans.append(runner.map(scan, [(src, i, step, stride) for i in range(len(src))],
                                f"scan {getattr(src, 'path', 'points')}"))
    counts = [sum(s[0] for s in sc) for sc in scans]
    for src, n in zip(sources, counts):
        if not n:
            raise ValueError(f"{getattr(src, 'path', 'points')}: the map holds no points")
    ok = [s for sc in scans for s in sc if s[0]]
    lo, hi = np.min([s[1] for s in ok], axis=0), np.max([s[2] for s in ok], axis=0)
    sample = np.concatenate([s[3] for s in ok])
    cell = step[1] if step and step[0] == "voxel" else (1.0 if step else None)
    grid = choose_grid(lo, hi, sample, sum(counts), target * len(sources), len(lo), cell=cell,
                       halo=halo)
    return grid, counts


def _check_dims(sa, sb):
    if sa.dims != sb.dims:
        raise ValueError(f"{getattr(sa, 'path', 'P')} is {sa.dims}-D but {getattr(sb, 'path', 'Q')}"
                         f" is {sb.dims}-D: both maps must be 2-D or both 3-D")


def _run(runner, sa, ga, sb, gb, step, taus, target, halo, tmp) -> TiledErrors:
    _check_dims(sa, sb)
    grid = None
    for src, found in ((sa, ga), (sb, gb)):
        if found is None:
            continue
        if found[1] != step:
            raise ValueError(f"{src.path}: the tiled store was written with the cell step "
                             f"{found[1]}, not {step}; write it again with the same")
        if grid is not None and found[0] != grid:
            raise ValueError(f"{src.path}: the two tiled stores have different grids; write one "
                             "with the other's grid (tofmap.tiled.write_store(..., like=...))")
        grid = found[0]
    chunked = [src for src, found in ((sa, ga), (sb, gb)) if found is None]
    if grid is None:
        grid, _ = compare_grid(runner, chunked, step, target, halo)
    tiles, boxes, counts = {}, {}, {}
    for t, src, found in (("a", sa, ga), ("b", sb, gb)):
        if found is not None:
            tiles[t], boxes[t], counts[t] = src, src.boxes, src.points
            continue
        parts = runner.map(partition, [(src, i, grid, tmp / t, step) for i in range(len(src))],
                           f"partition {getattr(src, 'path', t)}")
        tiles[t], boxes[t] = ScratchTiles(tmp / t, grid.dims), merge_boxes(parts)
        counts[t] = sum(n for n, *_ in boxes[t].values())
    keys = sorted(set(boxes["a"]) | set(boxes["b"]))
    out = tmp / "d"
    first = runner.map(passes.tile_pass, [(k, tiles["a"], tiles["b"], grid, out, step, taus)
                                          for k in keys], "tiles")
    summaries, todo = {"p": {}, "q": {}}, []
    for k, res in zip(keys, first):
        for tag, (summ, bad) in res.items():
            if bad:
                todo.append((k, tag, bad))
            else:
                summaries[tag][k] = summ
    other = {"p": "b", "q": "a"}
    done = runner.map(passes.resolve, [(k, tag, tiles[other[tag]], boxes[other[tag]], out, step,
                                        taus) for k, tag, _ in todo], "second pass")
    for (k, tag, _), summ in zip(todo, done):
        summaries[tag][k] = summ
    comb = {tag: passes.combine(summaries[tag].values()) for tag in ("p", "q")}
    med = {tag: passes.median(runner, [out / f"d{tag}" / f"{key_name(k)}.npy" for k in
                                       sorted(summaries[tag])], comb[tag], f"median d_{tag}")
           for tag in ("p", "q")}
    cp, cq = comb["p"], comb["q"]
    mean_p, mean_q = cp["sum"] / cp["n"], cq["sum"] / cq["n"]
    h_pq, h_qp = cp["max"], cq["max"]
    return TiledErrors(
        minimin=float(min(cp["min"], cq["min"])), e_mean=0.5 * (mean_p + mean_q),
        e_median=0.5 * (med["p"] + med["q"]), h_pq=h_pq, h_qp=h_qp, hausdorff=max(h_pq, h_qp),
        mean_pq=mean_p, mean_qp=mean_q, n_p=cp["n"], n_q=cq["n"],
        points_a=int(getattr(sa, "n_points", None) or counts["a"]),
        points_b=int(getattr(sb, "n_points", None) or counts["b"]), tiles=len(keys),
        unresolved=sum(bad for *_, bad in todo), grid=grid,
        within={t: (cp["within"][i], cq["within"][i]) for i, t in enumerate(taus)})


__all__ = ["TARGET", "TiledErrors", "compare_tiled", "compare_grid"]
