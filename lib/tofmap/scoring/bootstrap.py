"""How sure a score is: bootstrap intervals for E_mean and E_median (eqs. 3 and 6).

A map's E_mean is one draw: another run of the same robot, or another laser sweep, gives
other points and another value. `bootstrap` resamples both maps' points (each with
replacement, to its own size), scores every resample, and gives an interval for each
criterion from the spread of the resampled values.

Resampling a map with replacement keeps about 63 % of its distinct points, so the nearest
neighbour of a point is, on average, farther in a resample than in the map: the resampled
values sit above the map's value by a bias that has nothing to do with the map's error.
The interval is therefore centred on the map's own value: [v + q_lo, v + q_hi], q_lo and
q_hi the (1 - level) / 2 and (1 + level) / 2 quantiles of the resampled values less their
mean. Its coverage (the share of draws whose interval holds the value expected at those
map sizes) is tested on synthetic maps of known error, over many seeds, in
tests/tool/scoring/test_bootstrap.py.

Each resample needs the nearest point of the other map among the points it drew: the `k`
nearest neighbours of every point are found once, and a resample takes the first of them it
drew; a point none of whose k = 8 neighbours was drawn (probability 0.37^8, about 4e-4) is
asked of a tree of the drawn points, so the values are exact.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..neighbours import query, tree
from ..progress import track
from ..validation import as_point_pair

#: Resamples drawn by default, and the interval's default level.
B, LEVEL = 200, 0.95
#: Neighbours found once per point (see the module's docstring).
K = 8


@dataclass(frozen=True)
class Interval:
    """A criterion's value and its bootstrap interval, in the maps' units.

    Examples
    --------
    >>> a, b = Interval(3.0, 2.5, 3.6), Interval(3.9, 3.5, 4.4)
    >>> a.overlaps(b), str(a)
    (True, '3 [2.5, 3.6]')
    """

    value: float
    low: float
    high: float

    def overlaps(self, other: Interval) -> bool:
        """Do the two intervals share a value?

        Examples
        --------
        >>> Interval(1.0, 0.8, 1.2).overlaps(Interval(2.0, 1.5, 2.5))
        False
        """
        return self.low <= other.high and other.low <= self.high

    def __str__(self) -> str:
        return f"{self.value:.4g} [{self.low:.4g}, {self.high:.4g}]"


def _first_drawn(d, idx, drawn, rows, points, targets):
    """Distances from points[rows] to their nearest drawn target: the first of their k
    neighbours that was drawn, or a tree of the drawn targets for the rare row whose k
    neighbours were all left out."""
    mask = drawn[idx[rows]]
    j = np.argmax(mask, axis=1)
    out = d[rows, j]
    lost = ~mask[np.arange(len(rows)), j]
    if lost.any():
        out[lost] = query(tree(targets[drawn]), points[rows[lost]])[0]
    return out


def _weighted_median(values, weights) -> float:
    """The median of the multiset holding values[i] weights[i] times (np.median's rule)."""
    return float(np.median(np.repeat(values, weights)))


def bootstrap(P, Q, b: int = B, seed: int = 0, level: float = LEVEL, k: int = K) -> dict:
    """Bootstrap intervals for E_mean and E_median of map P against reference Q.

    Parameters
    ----------
    P, Q : array_like (N1, d), (N2, d)
        The maps as they are compared (cropped, aligned, pixelized).
    b : int
        Resamples; each draws len(P) points of P and len(Q) of Q with replacement.
    seed : int
        Seeds the one generator of the resamples (the same seed, the same intervals).
    level : float
        The intervals' nominal coverage, in (0, 1).

    Returns
    -------
    dict
        ``e_mean`` and ``e_median``: `Interval` (the maps' own value, centred as the
        module's docstring says); ``b``, ``seed``, ``level``.

    Examples
    --------
    A map 2 cm off a wall, with 1 cm of noise, against 400 points of the wall:

    >>> rng = np.random.default_rng(1)
    >>> Q = np.column_stack([rng.uniform(0, 4, 400), np.zeros(400)])
    >>> P = np.column_stack([rng.uniform(0, 4, 100), 0.02 + 0.01 * rng.standard_normal(100)])
    >>> out = bootstrap(P, Q, b=100, seed=0)
    >>> print(out["e_mean"], out["e_median"], out["b"])
    0.02545 [0.02223, 0.02828] 0.02351 [0.02123, 0.02595] 100
    """
    P, Q = as_point_pair(P, Q)
    if not 0 < level < 1:
        raise ValueError(f"bootstrap: level must lie in (0, 1), got {level!r}")
    if int(b) < 2:
        raise ValueError(f"bootstrap: needs at least 2 resamples, got {b!r}")
    n, m = len(P), len(Q)
    dP, iP = query(tree(Q), P, k=min(k, m))
    dQ, iQ = query(tree(P), Q, k=min(k, n))
    dP, iP, dQ, iQ = (a.reshape(len(a), -1) for a in (dP, iP, dQ, iQ))
    own = {"e_mean": 0.5 * (dP[:, 0].mean() + dQ[:, 0].mean()),
           "e_median": 0.5 * (float(np.median(dP[:, 0])) + float(np.median(dQ[:, 0])))}
    rng = np.random.default_rng(seed)
    values = {"e_mean": [], "e_median": []}
    for _ in track(range(int(b)), desc="bootstrap", unit="resample"):
        cP = np.bincount(rng.integers(0, n, n), minlength=n)
        cQ = np.bincount(rng.integers(0, m, m), minlength=m)
        rp, rq = np.flatnonzero(cP), np.flatnonzero(cQ)
        dp = _first_drawn(dP, iP, cQ > 0, rp, P, Q)
        dq = _first_drawn(dQ, iQ, cP > 0, rq, Q, P)
        values["e_mean"].append(0.5 * (np.dot(cP[rp], dp) / n + np.dot(cQ[rq], dq) / m))
        values["e_median"].append(0.5 * (_weighted_median(dp, cP[rp]) + _weighted_median(dq, cQ[rq])))
    out = {"b": int(b), "seed": int(seed), "level": float(level)}
    for key, v in values.items():
        v = np.asarray(v) - np.mean(v)
        lo, hi = np.quantile(v, [(1 - level) / 2, (1 + level) / 2])
        out[key] = Interval(float(own[key]), float(own[key] + lo), float(own[key] + hi))
    return out


__all__ = ["B", "LEVEL", "K", "Interval", "bootstrap"]
