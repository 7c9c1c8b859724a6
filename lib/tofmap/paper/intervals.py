"""How sure a number over seeds is: the intervals every table of the reproduction reports.

A single simulated run is an anecdote; the ensemble gives each conclusion a share of seeds and
each table cell a distribution over seeds. Their uncertainty:

- a share (a conclusion holds in k of n seeds): the Wilson score interval (`wilson`), whose
  average coverage is the nominal one; at n = 100 it is within 0.006 of the exact
  (Clopper-Pearson) interval;
- a cell's median over seeds: a percentile bootstrap over the seeds (`median_interval`),
  seeded, so the tables are the same at every run;
- a committed run against the ensemble: its percentile among the seeds (`percentile_of`).
"""
from __future__ import annotations

import numpy as np

#: The level of every interval the tables report.
LEVEL = 0.9
#: Bootstrap resamples and the seed of their generator.
BOOTSTRAP, BOOTSTRAP_SEED = 2000, 20081


def _z(level: float) -> float:
    from scipy.stats import norm

    if not 0 < level < 1:
        raise ValueError(f"level must lie in (0, 1), got {level!r}")
    return float(norm.ppf(0.5 + level / 2))


def wilson(k: int, n: int, level: float = LEVEL) -> tuple[float, float]:
    """The Wilson score interval of a share k / n at `level` (two-sided).

    Examples
    --------
    >>> [round(v, 3) for v in wilson(16, 20)], [round(v, 3) for v in wilson(0, 100)]
    ([0.622, 0.907], [0.0, 0.026])
    """
    k, n = int(k), int(n)
    if n <= 0 or not 0 <= k <= n:
        raise ValueError(f"wilson: need 0 <= k <= n and n > 0, got k={k}, n={n}")
    z = _z(level)
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * np.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return float(max(0.0, centre - half)), float(min(1.0, centre + half))


def median_interval(values, level: float = LEVEL, n: int = BOOTSTRAP, seed: int = BOOTSTRAP_SEED
                    ) -> tuple[float, float, float]:
    """(median, low, high): the median of `values` and its percentile-bootstrap interval at
    `level`, from `n` resamples drawn by a generator seeded with `seed`.

    Examples
    --------
    >>> med, lo, hi = median_interval(np.arange(1.0, 101.0))
    >>> med, lo <= 50.5 <= hi, hi - lo < 20
    (50.5, True, True)
    """
    x = np.asarray(values, dtype=float)
    if x.ndim != 1 or not len(x) or not np.isfinite(x).all():
        raise ValueError("median_interval: needs a non-empty 1-D array of finite values")
    rng = np.random.default_rng(seed)
    boot = np.median(x[rng.integers(0, len(x), (int(n), len(x)))], axis=1)
    lo, hi = np.quantile(boot, [(1 - level) / 2, (1 + level) / 2])
    return float(np.median(x)), float(lo), float(hi)


def percentile_of(value: float, values) -> float:
    """The percentile of `value` among `values` (mid-rank: ties count half), in [0, 100].

    Examples
    --------
    >>> percentile_of(3.0, [1.0, 2.0, 3.0, 4.0]), percentile_of(0.0, [1.0, 2.0])
    (62.5, 0.0)
    """
    x = np.asarray(values, dtype=float)
    if not len(x):
        raise ValueError("percentile_of: no values")
    below, equal = float(np.sum(x < value)), float(np.sum(x == value))
    return 100.0 * (below + 0.5 * equal) / len(x)


__all__ = ["LEVEL", "BOOTSTRAP", "BOOTSTRAP_SEED", "wilson", "median_interval", "percentile_of"]
