"""The held-out check: a fresh block of seeds, drawn when the check runs, against the shares the
project states.

The ensemble's shares were computed on fixed seeds; a reader may fear they are a lucky block.
`check` draws a block of seeds nobody has used (from the operating system's entropy, outside
every block the project uses: `USED_BLOCKS`), runs the documented model on them, and compares
each conclusion's share with the stated one. A share over a fresh block of m seeds varies by
itself, so the right yardstick is the 90 % prediction interval of a fresh block of m seeds
(`prediction_interval`: the beta-binomial predictive of the stated k of n, Jeffreys prior),
wider than the stated confidence interval of the share; the check also gives Fisher's exact
test of the two samples.

``python -m tofmap.paper.heldout --seeds 100`` runs it (about 10 minutes on two cores);
``make heldout`` runs its test (tests/paper/test_heldout.py), which asks every conclusion at a
family-wise level.
"""
from __future__ import annotations

import secrets

import pandas as pd
from scipy.stats import betabinom, fisher_exact

from .calibration import CORNER_SEEDS, COVERAGE_SEEDS
from .ensemble import N_SEEDS
from .experiments import EXPERIMENTS, PAPER_EXPERIMENTS
from .intervals import LEVEL
from .results import HOLDS
from .robustness import DRAW_SEEDS
from .runs import Model, run_jobs
from .variants import N_VARIANT_SEEDS

#: Seed blocks the project uses, (first, last) inclusive: the ensemble's, the calibration's,
#: the model ensemble's.
USED_BLOCKS = (
    *((EXPERIMENTS[k]["seed"], EXPERIMENTS[k]["seed"] + max(N_SEEDS, N_VARIANT_SEEDS)) for k in EXPERIMENTS),
    (min(COVERAGE_SEEDS), max(COVERAGE_SEEDS)), (min(CORNER_SEEDS), max(CORNER_SEEDS)),
    (min(DRAW_SEEDS), max(DRAW_SEEDS)),
)


def fresh_block(n: int, rng=None) -> int:
    """The first seed of a block of `n` consecutive seeds in [10^6, 2^31) that overlaps none of
    `USED_BLOCKS`, drawn from `rng` (default: the operating system's entropy).

    Examples
    --------
    >>> first = fresh_block(100)
    >>> all(first + 99 < lo or first > hi for lo, hi in USED_BLOCKS)
    True
    """
    draw = (lambda: 10**6 + secrets.randbelow(2**31 - 10**6 - n)) if rng is None else (
        lambda: int(rng.integers(10**6, 2**31 - n)))
    while True:
        first = draw()
        if all(first + n - 1 < lo or first > hi for lo, hi in USED_BLOCKS):
            return first


def prediction_interval(k: int, n: int, m: int, level: float = LEVEL) -> tuple[float, float]:
    """The interval, as shares, that a fresh block of `m` trials falls in with probability about
    `level`, given k successes in n (beta-binomial predictive, Jeffreys prior).

    Examples
    --------
    >>> prediction_interval(80, 100, 100), prediction_interval(100, 100, 50)
    ((0.7, 0.88), (0.98, 1.0))
    """
    dist = betabinom(int(m), k + 0.5, n - k + 0.5)
    lo, hi = dist.ppf((1 - level) / 2), dist.ppf((1 + level) / 2)
    return float(lo / m), float(hi / m)


def run_block(first: int, n: int, workers: int = 2) -> pd.DataFrame:
    """The documented model's rows on seeds first .. first + n - 1 of every paper experiment."""
    jobs = [(Model(), k, first + i, {}) for k in PAPER_EXPERIMENTS for i in range(n)]
    return run_jobs(jobs, workers)


def compare(stated: pd.DataFrame, fresh: pd.DataFrame, level: float = LEVEL) -> pd.DataFrame:
    """Per conclusion: the stated share (k of n) with its interval, the prediction interval of a
    block of the fresh block's size, the fresh share, whether it falls inside, and Fisher's p."""
    from .tables import conclusion_shares

    s, f = conclusion_shares(stated, level), conclusion_shares(fresh, level)
    rows = {}
    for c in s.index:
        n, m = int(s.loc[c, "seeds"]), int(f.loc[c, "seeds"])
        k, j = round(s.loc[c, HOLDS] * n), round(f.loc[c, HOLDS] * m)
        lo, hi = prediction_interval(k, n, m, level)
        rows[c] = {"stated": f"{k / n:.2f} [{s.loc[c, 'holds low']:.2f}-{s.loc[c, 'holds high']:.2f}]",
                   "fresh block predicted": f"{lo:.2f}-{hi:.2f}", "fresh": j / m,
                   "inside": bool(lo <= j / m <= hi),
                   "Fisher p": float(fisher_exact([[k, n - k], [j, m - j]])[1])}
    return pd.DataFrame(rows).T


def check(n: int = N_SEEDS, workers: int = 2, stated: pd.DataFrame | None = None, first=None,
          level: float = LEVEL):
    """Draw a fresh block (or use `first`), run it and `compare` it with the stated ensemble
    (default: data/results_seeds.csv). Returns (first seed, the fresh rows, the comparison)."""
    from .ensemble import load_ensemble

    stated = load_ensemble() if stated is None else stated
    first = fresh_block(n) if first is None else int(first)
    fresh = run_block(first, n, workers)
    return first, fresh, compare(stated, fresh, level)


__all__ = ["USED_BLOCKS", "fresh_block", "prediction_interval", "run_block", "compare", "check"]

if __name__ == "__main__":
    import argparse

    ap = argparse.ArgumentParser(description="The held-out check on a fresh block of seeds.")
    ap.add_argument("--seeds", type=int, default=N_SEEDS)
    args = ap.parse_args()
    first, _, table = check(args.seeds)
    print(f"fresh seeds {first}-{first + args.seeds - 1} of each experiment")
    print(table.to_string())
    print("all inside their predicted intervals:", bool(table["inside"].all()))
