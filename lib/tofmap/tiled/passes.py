"""The tasks of the tiled comparison: nearest neighbours per tile, the second pass for the
points whose neighbour may lie beyond the halo, and the exact reductions.

Exactness. Distances are computed only by `tofmap.neighbours.nearest`, on the points'
own coordinates (never shifted), so each is bit-identical to the in-memory one: the KD-tree
returns the least of the computed distances to its points, and the least over the tiles of
those is the least over the map. A point whose neighbour, found among its tile's core and halo,
lies beyond `TileGrid.margin` is unresolved; `resolve` looks for it in every tile of the other
map whose box is nearer than the distance found so far (all of them if none was found), the
nearest boxes first, so nothing nearer is missed.

Reductions (`summary`, `select`). Per tile: count, sum (pairwise, then `math.fsum` across
tiles), minimum, maximum, the counts within each F-score threshold, and a histogram of the top
16 bits of each distance's float64 pattern (for non-negative floats the bit pattern orders as
the value). The exact k-th smallest distance is found by narrowing 16 bits at a time inside the
bin that holds rank k, then selecting among the few values left (np.partition), so the median
is numpy's exactly: the middle value, or the mean of the two middle values.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..neighbours import nearest
from .grid import key_name
from .tiles import reduce_tile

#: Values gathered at most for the final selection (else one more 16-bit level).
GATHER = 2_000_000
_SAFETY = 1e-9
#: Below this many query points a single-threaded tree answers sooner (OpenMP start-up costs
#: more than the queries); the distances are the same either way (`tofmap.neighbours`).
_THREADED = 50_000


def _nearest(X, Y) -> np.ndarray:
    return nearest(X, Y, -1 if len(X) >= _THREADED else 1)[0]


def _bits(d) -> np.ndarray:
    return np.ascontiguousarray(d, dtype=np.float64).view(np.uint64)


def summary(d, taus) -> dict:
    """The reductions of one tile's distances (see the module's notes).

    Examples
    --------
    1.0, 1.5, 2.0 and 4.0 have the top 16 bits 0x3ff0, 0x3ff8, 0x4000 and 0x4010: one count
    in each of those bins of the histogram:

    >>> s = summary(np.array([1.0, 1.5, 2.0, 4.0]), taus=(1.5,))
    >>> s["n"], s["sum"], s["min"], s["max"], s["within"], [hex(b) for b in np.flatnonzero(s["hist"])]
    (4, 8.5, 1.0, 4.0, [2], ['0x3ff0', '0x3ff8', '0x4000', '0x4010'])
    """
    return {"n": int(d.size), "sum": float(np.sum(d)), "max": float(d.max()), "min": float(d.min()),
            "within": [int(np.count_nonzero(d <= t)) for t in taus],
            "hist": np.bincount((_bits(d) >> np.uint64(48)).astype(np.int64), minlength=1 << 16)}


def tile_pass(key, a, b, grid, out, step, taus) -> dict:
    """Both directions for tile `key`: {"p": ..., "q": ...}, each (summary or None when some
    points are unresolved, the number unresolved); distances saved as ``out/dX/KEY.npy``.

    Examples
    --------
    Map a has (0.5, 0.5) and (3.5, 0.5), map b (0.5, 1.5) and (10.5, 0.5), on tiles of 4 m
    with a 1 m halo. In tile (0, 0), (0.5, 0.5) finds (0.5, 1.5) 1 m away, nearer than the
    faces of the tile's box grown by the halo, [-1, 5) x [-1, 5): resolved. (3.5, 0.5) finds it
    sqrt(10) = 3.16 away, farther than those faces (1.5): unresolved. In tile (2, 0), b's point
    has no point of a at all:

    >>> import tempfile
    >>> from tofmap.tiled.grid import TileGrid
    >>> from tofmap.tiled.tiles import ArrayChunks, ScratchTiles, merge_boxes, partition
    >>> g = TileGrid(cell=1.0, tile=4, halo=1, dims=2)
    >>> tmp = tempfile.TemporaryDirectory()
    >>> root, out = Path(tmp.name), Path(tmp.name) / "d"
    >>> maps = {"a": [(0.5, 0.5), (3.5, 0.5)], "b": [(0.5, 1.5), (10.5, 0.5)]}
    >>> boxes = {t: merge_boxes([partition(ArrayChunks(np.array(m), 10), 0, g, root / t, None)])
    ...          for t, m in maps.items()}
    >>> a, b = ScratchTiles(root / "a", 2), ScratchTiles(root / "b", 2)
    >>> first = tile_pass((0, 0), a, b, g, out, None, ())
    >>> first["p"][1], first["q"][0]["max"], np.load(out / "dp" / "0_0.npy").round(4).tolist()
    (1, 1.0, [1.0, 3.1623])
    >>> tile_pass((2, 0), a, b, g, out, None, ())
    {'q': (None, 1)}
    >>> tmp.cleanup()
    """
    A, B = reduce_tile(a.load("core", key), step), reduce_tile(b.load("core", key), step)
    result = {}
    for tag, X, other, Y in (("p", A, b, B), ("q", B, a, A)):
        if not len(X):
            continue
        cand = np.concatenate([Y, reduce_tile(other.load("halo", key), step)])
        d = _nearest(X, cand) if len(cand) else np.full(len(X), np.inf)
        bad = ~(d < grid.margin(X, key))
        folder = Path(out) / f"d{tag}"
        folder.mkdir(parents=True, exist_ok=True)
        np.save(folder / f"{key_name(key)}.npy", d)
        if bad.any():
            for what, arr in (("u", X[bad]), ("r", np.flatnonzero(bad))):
                (Path(out) / f"{what}{tag}").mkdir(parents=True, exist_ok=True)
                np.save(Path(out) / f"{what}{tag}" / f"{key_name(key)}.npy", arr)
            result[tag] = (None, int(bad.sum()))
        else:
            result[tag] = (summary(d, taus), 0)
    return result


def _box_distance(points, lo, hi) -> np.ndarray:
    gap = np.maximum(np.maximum(lo - points, points - hi), 0.0)
    return np.sqrt(np.sum(gap * gap, axis=-1))


def resolve(key, tag, other, boxes, out, step, taus) -> dict:
    """The exact distances of tile `key`'s unresolved points (direction `tag`), searching the
    other map's tiles (`boxes`: {key: (points, lo, hi)}) nearest box first; saves the tile's
    distances and returns its `summary`.

    Examples
    --------
    The maps of `tile_pass`'s example: after the first pass, (3.5, 0.5) of map a keeps
    sqrt(10) (no point of b nearer in any tile); (10.5, 0.5) of b finds (3.5, 0.5), 7 m away:

    >>> import tempfile
    >>> from tofmap.tiled.grid import TileGrid
    >>> from tofmap.tiled.tiles import ArrayChunks, ScratchTiles, merge_boxes, partition
    >>> g = TileGrid(cell=1.0, tile=4, halo=1, dims=2)
    >>> tmp = tempfile.TemporaryDirectory()
    >>> root, out = Path(tmp.name), Path(tmp.name) / "d"
    >>> maps = {"a": [(0.5, 0.5), (3.5, 0.5)], "b": [(0.5, 1.5), (10.5, 0.5)]}
    >>> boxes = {t: merge_boxes([partition(ArrayChunks(np.array(m), 10), 0, g, root / t, None)])
    ...          for t, m in maps.items()}
    >>> a, b = ScratchTiles(root / "a", 2), ScratchTiles(root / "b", 2)
    >>> for key in ((0, 0), (2, 0)):
    ...     _ = tile_pass(key, a, b, g, out, None, ())
    >>> round(resolve((0, 0), "p", b, boxes["b"], out, None, ())["max"], 4)
    3.1623
    >>> resolve((2, 0), "q", a, boxes["a"], out, None, ())["max"], np.load(out / "dq" / "2_0.npy")
    (7.0, array([7.]))
    >>> tmp.cleanup()
    """
    name = f"{key_name(key)}.npy"
    d = np.load(Path(out) / f"d{tag}" / name)
    U = np.load(Path(out) / f"u{tag}" / name)
    rows = np.load(Path(out) / f"r{tag}" / name)
    best = d[rows].copy()
    ulo, uhi = U.min(axis=0), U.max(axis=0)
    for other_key in sorted(boxes, key=lambda k: _gap(ulo, uhi, boxes[k][1], boxes[k][2])):
        _, lo, hi = boxes[other_key]
        if _gap(ulo, uhi, lo, hi) > float(best.max()) * (1 + _SAFETY) + _slack(lo, hi):
            break  # every box left is farther than every distance still in question
        low = _box_distance(U, lo, hi)
        sel = np.flatnonzero(low <= best * (1 + _SAFETY) + _slack(lo, hi))
        if not sel.size:
            continue
        Y = reduce_tile(other.load("core", other_key), step)
        if len(Y):
            best[sel] = np.minimum(best[sel], _nearest(U[sel], Y))
    d[rows] = best
    np.save(Path(out) / f"d{tag}" / name, d)
    return summary(d, taus)


def _gap(alo, ahi, blo, bhi) -> float:
    """Least distance between two boxes."""
    gap = np.maximum(np.maximum(blo - ahi, alo - bhi), 0.0)
    return float(np.sqrt(np.sum(gap * gap)))


def _slack(lo, hi) -> float:
    return 1e-12 * float(max(np.abs(lo).max(), np.abs(hi).max()))


def combine(parts) -> dict:
    """One direction's reductions from its tiles' summaries.

    Examples
    --------
    Two tiles' summaries (and a tile of no points) give those of all four distances:

    >>> d = np.array([1.0, 1.5, 2.0, 4.0])
    >>> c = combine([summary(d[:2], (1.5,)), summary(d[2:], (1.5,)), None])
    >>> c["n"], c["sum"], c["min"], c["max"], c["within"], int(c["hist"].sum())
    (4, 8.5, 1.0, 4.0, [2], 4)
    """
    parts = [p for p in parts if p is not None]
    return {"n": sum(p["n"] for p in parts), "sum": math.fsum(p["sum"] for p in parts),
            "max": max(p["max"] for p in parts), "min": min(p["min"] for p in parts),
            "within": [sum(c) for c in zip(*(p["within"] for p in parts))],
            "hist": np.sum([p["hist"] for p in parts], axis=0)}


def level_pass(path, hists, gathers) -> tuple[list, list]:
    """One file's part of a selection level: for each (shift, prefix) of `hists`, the
    histogram of the next 16 bits of the distances whose bits >> shift are `prefix`; for each
    of `gathers`, those distances themselves.

    Examples
    --------
    The distances 1.0 (bits 0x3ff0 0000 ...) and 1.5 (0x3ff8 0000 ...): below the prefix
    0x3ff0 the next 16 bits of 1.0 are 0; the prefix 0x3ff8 gathers 1.5 itself:

    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     np.save(Path(tmp) / "d.npy", np.array([1.0, 1.5]))
    ...     hists, gathered = level_pass(Path(tmp) / "d.npy", [(48, 0x3FF0)], [(48, 0x3FF8)])
    >>> np.flatnonzero(hists[0]).tolist(), gathered[0].tolist()
    ([0], [1.5])
    """
    bits = _bits(np.load(path))
    out_h, out_g = [], []
    for shift, prefix in hists:
        sel = bits[(bits >> np.uint64(shift)) == np.uint64(prefix)]
        nxt = ((sel >> np.uint64(shift - 16)) & np.uint64(0xFFFF)).astype(np.int64)
        out_h.append(np.bincount(nxt, minlength=1 << 16))
    for shift, prefix in gathers:
        sel = bits[(bits >> np.uint64(shift)) == np.uint64(prefix)]
        out_g.append(sel.view(np.float64))
    return out_h, out_g


def _locate(hist, k) -> tuple[int, int, int]:
    """(bin holding rank k, rank inside it, values in it)."""
    cum = np.cumsum(hist)
    b = int(np.searchsorted(cum, k, side="right"))
    before = int(cum[b - 1]) if b else 0
    return b, k - before, int(hist[b])


def select(runner, files, hist, ranks, desc="median") -> dict:
    """{k: the exact k-th smallest distance (0-based)} over the distance `files`, from their
    combined top-16-bit histogram `hist`.

    Examples
    --------
    The smallest and the largest of four distances in two files:

    >>> import tempfile
    >>> from tofmap.tiled.runner import Runner
    >>> d = np.array([1.0, 1.5, 2.0, 4.0])
    >>> with tempfile.TemporaryDirectory() as tmp, Runner("synchronous") as run:
    ...     np.save(Path(tmp) / "a.npy", d[:2]); np.save(Path(tmp) / "b.npy", d[2:])
    ...     select(run, [Path(tmp) / "a.npy", Path(tmp) / "b.npy"], summary(d, ())["hist"], [0, 3])
    {0: 1.0, 3: 4.0}
    """
    state = {}
    for k in ranks:
        b, r, count = _locate(hist, k)
        state[k] = (48, b, r, count)
    values = {}
    while state:
        hists = sorted({(s, p) for s, p, r, c in state.values() if c > GATHER and s > 0})
        for k, (s, p, _r, _c) in list(state.items()):
            if s == 0:  # all 64 bits known: the value itself
                values[k] = float(np.array([p], dtype=np.uint64).view(np.float64)[0])
                del state[k]
        gathers = sorted({(s, p) for s, p, r, c in state.values() if c <= GATHER})
        if not state:
            break
        parts = runner.map(level_pass, [(f, hists, gathers) for f in files], desc)
        for k, (s, p, r, _c) in list(state.items()):
            if (s, p) in gathers:
                vals = np.concatenate([g[gathers.index((s, p))] for _, g in parts])
                values[k] = float(np.partition(vals, r)[r])
                del state[k]
            else:
                h = np.sum([hh[hists.index((s, p))] for hh, _ in parts], axis=0)
                b, r2, count = _locate(h, r)
                state[k] = (s - 16, (p << 16) | b, r2, count)
    return values


def median(runner, files, combined, desc="median") -> float:
    """numpy's median of the distances in `files` (n = combined["n"]), exactly.

    Examples
    --------
    Four distances in two files: the mean of the two middle ones, (1.5 + 2.0) / 2:

    >>> import tempfile
    >>> from tofmap.tiled.runner import Runner
    >>> d = np.array([1.0, 1.5, 2.0, 4.0])
    >>> with tempfile.TemporaryDirectory() as tmp, Runner("synchronous") as run:
    ...     np.save(Path(tmp) / "a.npy", d[:2]); np.save(Path(tmp) / "b.npy", d[2:])
    ...     median(run, [Path(tmp) / "a.npy", Path(tmp) / "b.npy"], summary(d, ()))
    1.75
    """
    n = combined["n"]
    ranks = sorted({(n - 1) // 2, n // 2})
    v = select(runner, files, combined["hist"], ranks, desc)
    if n % 2:
        return v[n // 2]
    return float(np.mean(np.array([v[n // 2 - 1], v[n // 2]])))


__all__ = ["GATHER", "summary", "tile_pass", "resolve", "combine", "level_pass", "select",
           "median"]
