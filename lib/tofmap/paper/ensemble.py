"""Tables 1-3 and the conclusions over many seeds: a single simulated run is an anecdote.

Each of the paper's experiments is generated with `N_SEEDS` seeds (its table's seed and the
next ones: `seeds_of`), mapped by the three methods and scored exactly as Tables 1-3
(`results.run_experiment`). The committed datasets in data/ are the first seed of each. The
ensemble is a sample, not a selection: every seed is kept. `write_ensemble` stores the rows in
data/results_seeds.csv (`tofmap reproduce` regenerates it); `tables` summarises them (each
cell's median with its interval, each conclusion's share with its interval).

**The cache.** Every row carries `model_key` (`runs.Model.key`): a hash of everything its run
depends on (the generator's version, the experiment's table, the default parameters of the
sonar, the materials, the laser, the wall follower and its odometry, the range-scale error
and the mapping methods). `run_all` given earlier rows reuses a row only when its experiment, seed and
key all match, and runs the rest; a changed parameter or a new generator version changes the
key, so no stale row survives. ``tofmap reproduce --fresh`` (``make reproduce FRESH=1``)
ignores the cache and runs every seed again.
"""
from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd

from .experiments import EXPERIMENTS, PAPER_EXPERIMENTS
from .paths import data_dir
from .results import run_experiment
from .runs import ROW_COLUMNS, Model, _rows, cached_rows, map_jobs, read_rows, typed

#: Seeds per experiment.
N_SEEDS = 100
#: Columns of data/results_seeds.csv and figures/results_seeds.csv.
ENSEMBLE_COLUMNS = ROW_COLUMNS
#: The file of the ensemble's rows in data/.
ENSEMBLE_FILE = "results_seeds.csv"
#: The ablations of the outliers (`ablate`): what kind of outlier the conclusions need.
ABLATIONS = ("no multipath", "multipath scattered")
#: Seeds per experiment on which the ablations run (the first ones of the ensemble).
N_ABLATION_SEEDS = 100
#: Columns of data/results_ablation.csv.
ABLATION_COLUMNS = ["variant", *ENSEMBLE_COLUMNS]
ABLATION_FILE = "results_ablation.csv"


def seeds_of(experiment: int, n: int = N_SEEDS) -> list[int]:
    """The ensemble's seeds of an experiment: its table's seed (the committed dataset's),
    then the next n - 1 integers.

    Examples
    --------
    >>> seeds_of(2, 3)
    [20082, 20083, 20084]
    """
    base = EXPERIMENTS[experiment]["seed"]
    return [base + i for i in range(int(n))]


def model_key(experiment: int) -> str:
    """The cache key of the documented model's runs of `experiment` (`runs.Model.key`).

    Examples
    --------
    >>> len(model_key(1)), model_key(1) == model_key(1), model_key(1) != model_key(2)
    (12, True, True)
    """
    return Model().key(experiment)


def ablate(dataset, variant: str, seed: int):
    """The dataset with its multipath readings removed ("no multipath"), or given random
    ranges in the listening window ("multipath scattered": outliers of the same number and
    directions, but inconsistent from pose to pose, as noise triggers are)."""
    r = dataset.readings
    mp = r.echo & (r.provenance.astype(str) == "multipath")
    if variant == "no multipath":
        return replace(dataset, readings=r[~mp])
    if variant == "multipath scattered":
        sonar_meta = dataset.meta["sonar"]
        rng = np.random.default_rng(seed)
        ranges = r.range.copy()
        ranges[mp] = rng.uniform(sonar_meta["r_min"], sonar_meta["r_max"], int(mp.sum()))
        return replace(dataset, readings=r.replace(range=ranges))
    raise ValueError(f"unknown ablation {variant!r}; use one of {ABLATIONS}")


def run_seed(job):
    """Rows (one per method) of one experiment generated with one seed; with job[2] true,
    also the rows of every ablation (`ablate`) of that dataset. Returns (rows, ablation rows)."""
    experiment, seed, *more = job
    key = model_key(experiment)
    d = Model().generate(experiment, seed)
    rows = _rows(run_experiment(d), seed=seed, experiment=experiment, model_key=key)
    extra = []
    if more and more[0]:
        for v in ABLATIONS:
            extra += _rows(run_experiment(ablate(d, v, seed)), variant=v, seed=seed,
                           experiment=experiment, model_key=key)
    return rows, extra


def _cached(cache, experiment, seed, key, columns, variants=(None,)):
    """The cached rows of (experiment, seed) under `key`, or None when any is missing."""
    if cache is None or not len(cache):
        return None
    sel = cache[(cache.experiment == experiment) & (cache.seed == seed) & (cache.model_key == key)]
    if "variant" in columns:
        if set(sel.variant) != set(variants) or len(sel) != 3 * len(variants):
            return None
    elif len(sel) != 3:
        return None
    return sel[columns]


def run_all(experiments=PAPER_EXPERIMENTS, n_seeds: int = N_SEEDS, workers: int = 2,
            ablation_experiments=(2, 3), ablation_seeds: int = N_ABLATION_SEEDS,
            cache: tuple[pd.DataFrame | None, pd.DataFrame | None] = (None, None)):
    """The ensemble (every experiment x seed x method, `ENSEMBLE_COLUMNS`) and the ablations of
    `ablation_experiments` on their first `ablation_seeds` seeds (`ABLATION_COLUMNS`). `cache`:
    earlier (ensemble, ablation) rows; those of the same experiment, seed and `model_key` are
    reused, every other run is made (by `workers` processes)."""
    ens_cache, abl_cache = cache
    keep_rows, keep_abl, jobs = [], [], []
    for k in experiments:
        key = model_key(k)
        for i, s in enumerate(seeds_of(k, n_seeds)):
            want_abl = k in ablation_experiments and i < ablation_seeds
            rows = _cached(ens_cache, k, s, key, ENSEMBLE_COLUMNS)
            abl = _cached(abl_cache, k, s, key, ABLATION_COLUMNS, ABLATIONS) if want_abl else None
            if rows is not None and (abl is not None or not want_abl):
                keep_rows.append(rows)
                if abl is not None:
                    keep_abl.append(abl)
            else:
                jobs.append((k, s, want_abl))
    # the longest runs first, so that the workers finish together
    jobs.sort(key=lambda j: (-j[0], -j[2]))
    parts = map_jobs(run_seed, jobs, workers)
    df = pd.concat([pd.DataFrame([r for part, _ in parts for r in part], columns=ENSEMBLE_COLUMNS),
                    *keep_rows], ignore_index=True)
    abl = pd.concat([pd.DataFrame([r for _, part in parts for r in part], columns=ABLATION_COLUMNS),
                     *keep_abl], ignore_index=True)
    return (typed(df).sort_values(["experiment", "seed", "method"], ignore_index=True),
            typed(abl).sort_values(["variant", "experiment", "seed", "method"], ignore_index=True))


def ensemble(experiments=PAPER_EXPERIMENTS, n_seeds: int = N_SEEDS, workers: int = 2) -> pd.DataFrame:
    """Every experiment x seed x method, in `ENSEMBLE_COLUMNS`, sorted."""
    return run_all(experiments, n_seeds, workers, ablation_seeds=0)[0]


def write_ensemble(df: pd.DataFrame, path) -> Path:
    """Write the rows (ensemble or ablation) as CSV with 6 decimals (stable text)."""
    path = Path(path)
    cols = ABLATION_COLUMNS if "variant" in df.columns else ENSEMBLE_COLUMNS
    df[cols].to_csv(path, index=False, float_format="%.6f", lineterminator="\n")
    return path


def load_ensemble(directory=None, name: str = ENSEMBLE_FILE) -> pd.DataFrame:
    """The ensemble's rows (or, with name=`ABLATION_FILE`, the ablations') from data/."""
    path = (data_dir() if directory is None else Path(directory)) / name
    if not path.is_file():
        raise FileNotFoundError(f"{path} is missing: run `make reproduce` (or `tofmap reproduce`)")
    return read_rows(path)


def read_cache(directory) -> tuple[pd.DataFrame | None, pd.DataFrame | None]:
    """The (ensemble, ablation) rows stored in `directory`, to reuse (None where absent or of
    an older layout without `model_key`)."""
    return tuple(cached_rows(Path(directory) / name) for name in (ENSEMBLE_FILE, ABLATION_FILE))


def committed(df: pd.DataFrame) -> pd.DataFrame:
    """The rows of each experiment's committed seed (its table's seed)."""
    first = df.experiment.map(lambda k: EXPERIMENTS[int(k)]["seed"])
    return df[df.seed == first].reset_index(drop=True)


__all__ = ["N_SEEDS", "ENSEMBLE_COLUMNS", "ENSEMBLE_FILE", "ABLATIONS", "N_ABLATION_SEEDS",
           "ABLATION_COLUMNS", "ABLATION_FILE", "seeds_of", "model_key", "ablate", "run_seed",
           "run_all", "ensemble", "write_ensemble", "load_ensemble", "read_cache", "committed"]
