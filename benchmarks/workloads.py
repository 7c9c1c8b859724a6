"""The inputs of the benchmarks: pixel maps and 3-D clouds for the criteria, sonar readings
of a long corridor run and of a robot standing still for the methods, big map files."""
from __future__ import annotations

import numpy as np

from tofmap import grid


def pixel_maps(n: int, seed: int = 0):
    """Two overlapping 2-D pixel maps of ~n distinct pixels each, as `grid.pixelize` returns
    them (sorted int64 pixel indices, 1 cm pixels): a floor plan of 5 m rooms; Q (the
    reference) the walls with 3 mm noise, P (the map) with 2 cm noise and 2 % outliers
    (40 cm spread), as ultrasonic maps have."""
    rng = np.random.default_rng(seed)
    k = max(1, int(np.sqrt(n / 1000)))  # k x k rooms of 5 m: ~2 k (k + 1) 500 px of wall
    m = int(n * 1.25)
    horiz = rng.random(m) < 0.5
    line = rng.integers(0, k + 1, m) * 5.0
    along = rng.uniform(0, k * 5.0, m)
    walls = np.column_stack([np.where(horiz, along, line), np.where(horiz, line, along)])
    Q = grid.pixelize(walls + rng.normal(0, 0.003, walls.shape))
    P = walls + rng.normal(0, 0.02, walls.shape)
    out = rng.random(m) < 0.02
    P[out] += rng.normal(0, 0.4, (int(out.sum()), 2))
    P = grid.pixelize(P)
    P = P[np.sort(rng.permutation(len(P))[:n])]
    Q = Q[np.sort(rng.permutation(len(Q))[:n])]
    return P, Q


def clouds(n: int, seed: int = 0):
    """Two overlapping 3-D clouds of n points each (float64, metres): samples of the same
    surfaces (a 10 m box room's walls, floor and ceiling), Q with 1 mm noise, P with 1 cm noise
    and 1 % outliers (20 cm), in random order as scanners write them."""
    rng = np.random.default_rng(seed)

    def surface(count):
        face = rng.integers(0, 6, count)
        uv = rng.uniform(0, 10, (count, 2))
        axis, side = face // 2, (face % 2) * 10.0
        pts = np.empty((count, 3))
        for a in range(3):
            others = [b for b in range(3) if b != a]
            sel = axis == a
            pts[sel, a] = side[sel]
            pts[sel, others[0]] = uv[sel, 0]
            pts[sel, others[1]] = uv[sel, 1]
        return pts

    Q = surface(n) + rng.normal(0, 0.001, (n, 3))
    P = surface(n) + rng.normal(0, 0.01, (n, 3))
    out = rng.random(n) < 0.01
    P[out] += rng.normal(0, 0.2, (int(out.sum()), 3))
    return P, Q


def uniform_clouds(n: int, seed: int = 0):
    """Two independent uniform clouds of n points each in the unit cube (float64, random
    order): the hardest case for a KD-tree's cache, with no structure to follow."""
    rng = np.random.default_rng(seed + 7)
    return rng.random((n, 3)), rng.random((n, 3))


def shuffled(P, Q, seed: int = 0):
    """P and Q in random order (the order scanners and real maps arrive in), each its own
    permutation."""
    rng = np.random.default_rng(seed + 11)
    return P[rng.permutation(len(P))], Q[rng.permutation(len(Q))]


def corridor_readings(n: int, seed: int = 0):
    """Readings of a long wall-following run: a robot drives along a 2.4 m wide corridor at
    0.6 m from its left wall, one pose every 5 cm, firing its 16-transducer ring (22.5 deg
    apart); the corridor has a doorway every 6 m and a 15 cm column every 4 m. Ranges are a
    geometric ray cast of each line of sight (first hit within 4 m) with 5 mm noise; misses
    are dropped. The corridor is as long as needed for n readings, so density stays constant."""
    from tofmap import Readings
    rng = np.random.default_rng(seed)
    ang = np.deg2rad(22.5) * np.arange(16)
    ring = 0.2
    out_xy, out_los, out_r = [], [], []
    got, pose0 = 0, 0
    while got < n:
        npose = max(64, (n - got) // 8)
        x = 0.05 * np.arange(pose0, pose0 + npose)
        pose0 += npose
        heading = 0.02 * np.sin(x / 3.0)
        los = (heading[:, None] + ang[None, :]).ravel()
        sx = np.repeat(x, 16) + ring * np.cos(los)
        sy = 0.6 + ring * np.sin(los)
        c, s = np.cos(los), np.sin(los)
        best = np.full(sx.size, np.inf)
        for wall_y in (0.0, 2.4):  # walls, with 1 m doorways every 6 m
            with np.errstate(divide="ignore", invalid="ignore"):
                t = (wall_y - sy) / s
                hx = sx + t * c
                door = np.mod(hx, 6.0) < 1.0
            ok = (t > 0) & ~door & np.isfinite(t)
            best = np.where(ok & (t < best), t, best)
        for cy in (0.075, 2.325):  # columns against the walls, every 4 m
            cx = np.round(sx / 4.0) * 4.0 + 2.0
            for off in (-4.0, 0.0, 4.0):
                dx, dy = cx + off - sx, cy - sy
                b = dx * c + dy * s
                disc = b * b - (dx * dx + dy * dy - 0.15 ** 2)
                t = b - np.sqrt(np.maximum(disc, 0))
                ok = (disc > 0) & (t > 0)
                best = np.where(ok & (t < best), t, best)
        keep = best < 4.0
        out_xy.append(np.column_stack([sx, sy])[keep])
        out_los.append(los[keep])
        out_r.append(best[keep] + rng.normal(0, 0.005, int(keep.sum())))
        got += int(keep.sum())
    xy, los, r = (np.concatenate(a)[:n] for a in (out_xy, out_los, out_r))
    return Readings(xy, los, np.maximum(r, 0.0))


def standing_still(n: int, jitter: float = 0.0, seed: int = 0):
    """A 16-sonar robot standing still at the origin, each transducer firing n / 16 times at a
    surface 2 m away (5 mm range noise): the file of the README's reliability notes, made by
    the same numbers (`write_still_csv`). `jitter` > 0 (m) adds odometry noise to every
    firing's position, so that no two arcs share a centre (then arcs of one transducer do
    meet, and the pairs grow with the square of n)."""
    from tofmap import Readings
    a = np.tile(np.linspace(-np.pi, np.pi, 16, endpoint=False), n // 16)
    r = 2 + np.random.default_rng(0).normal(0, .005, len(a))
    xy = np.zeros((len(a), 2))
    if jitter > 0:
        xy += np.random.default_rng(seed + 1).normal(0, jitter, xy.shape)
    return Readings(xy, a, r)


def write_readings_csv(path, readings):
    """A readings CSV (sensor_x, sensor_y, los_rad, range_m) that round-trips the floats."""
    np.savetxt(path, np.c_[readings.sensor_xy, readings.los, readings.range], delimiter=",",
               header="sensor_x,sensor_y,los_rad,range_m", comments="")


def write_map_csv(path, n: int, seed: int = 0, chunk: int = 1_000_000):
    """A 2-D map CSV of n points (x,y header; metres with 6 decimals, up to 100 m), written in
    chunks so that making a 1e7-point file costs little memory."""
    import pandas as pd
    rng = np.random.default_rng(seed)
    with open(path, "w") as fh:
        fh.write("x,y\n")
        for start in range(0, n, chunk):
            xy = rng.uniform(0, 100, (min(chunk, n - start), 2))
            pd.DataFrame(xy).to_csv(fh, header=False, index=False, float_format="%.6f",
                                    lineterminator="\n")
