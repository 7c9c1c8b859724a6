"""Named variants of the model, each run on the same seeds as the ensemble's first ones: what a
change did, and what the sources' other settings do.

Three kinds (`VARIANTS`, each a `runs.Model`):

- **the record**: the model as it was before each change made after the held-out criteria
  had been looked at (docs/model.md, section 5), so that what each change did to every
  conclusion and cell is measured, not asserted: the earlier model (simultaneous crosstalk,
  the noise-trigger rate 0.33 /s and the roughness fitted on 8 seeds), the same with the
  rough-surface echo at the first surface only (the model before the later-bounce echo), and
  the steps from the earlier model to this one;
- **what-ifs** outside the sourced ranges, to measure a mechanism: the ring firing every 4 ms
  (far faster than Nomadic's documented 60 ms), noise triggers at the highest rate the
  paper's one clean corner run allows (`calibration.rate_bound`, 90 % likelihood ratio), and at rates
  far above it (`WHAT_IF_RATES`), to measure how many pose-to-pose outliers C1 needs;
- **the specular-only model** of earlier versions (`sim.sonar.SPECULAR_MODEL`).

All run on `seeds_of(k, N_VARIANT_SEEDS)`, the ensemble's first seeds, so that a variant and
the model differ by the model only (the same random draws). ``python -m tofmap.paper.variants``
writes data/results_variants.csv; its rows are cached by model key like the ensemble's.
"""
from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd

from .ensemble import seeds_of
from .experiments import PAPER_EXPERIMENTS
from .paths import data_dir
from .runs import ROW_COLUMNS, Model, cached_rows, read_rows, run_jobs
from .sim import sonar

#: Seeds per experiment of each variant (the ensemble's first ones).
N_VARIANT_SEEDS = 30
#: The file of the variants' rows in data/.
VARIANTS_FILE = "results_variants.csv"
#: Columns of data/results_variants.csv.
VARIANT_COLUMNS = ["variant", *ROW_COLUMNS]

#: Noise-trigger rates (1/s) far above what the corner evidence allows, to measure how many
#: outliers that change from pose to pose the paper's C1 needs.
WHAT_IF_RATES = (10.0,)
#: The noise-trigger rate and roughness (m) of the earlier model, fitted on 8 seeds.
EARLIER_TRIGGER_RATE = 0.33
EARLIER_ROUGHNESS = {"painted_wall": 0.2e-3, "smooth_wood": 0.05e-3, "cardboard": 0.3e-3}


def earlier_model() -> Model:
    """The model before this revision: simultaneous crosstalk (5 % of firings), noise triggers
    at 0.33 /s, the roughness fitted on 8 calibration seeds."""
    return Model().with_values({"sonar.crosstalk": "simultaneous",
                                "sonar.trigger_rate": EARLIER_TRIGGER_RATE,
                                **{f"material.{n}.roughness": v for n, v in EARLIER_ROUGHNESS.items()}})


def _steps() -> dict:
    earlier = earlier_model()
    sequential = replace(earlier, sonar=replace(earlier.sonar, crosstalk="sequential"))
    return {
        "earlier model": earlier,
        "earlier, rough echo at the first surface only": replace(
            earlier, sonar=replace(earlier.sonar, diffuse_max_order=1)),
        "earlier + sequential crosstalk": sequential,
        "earlier + sequential crosstalk + roughness refitted": replace(sequential, materials={}),
    }


def _what_ifs() -> dict:
    from .calibration import rate_bound

    nominal = Model()
    return {
        "what-if: the ring fires every 4 ms": replace(
            nominal, sonar=replace(nominal.sonar, firing_interval=0.004)),
        "noise triggers at the corner evidence's bound": replace(
            nominal, sonar=replace(nominal.sonar, trigger_rate=rate_bound())),
        **{f"what-if: noise triggers at {rate:g} /s": replace(
            nominal, sonar=replace(nominal.sonar, trigger_rate=rate)) for rate in WHAT_IF_RATES},
        "specular-only model": replace(nominal, sonar=sonar.SPECULAR_MODEL),
    }


def listening_time(dataset, params=None) -> float:
    """The seconds a run's firings listen in all (from the end of blanking to the first echo, or
    to the end of the window for a silent firing): a noise-trigger rate times this is the
    expected number of noise triggers the run would have without them being masked.

    >>> from tofmap.paper import experiments
    >>> round(listening_time(experiments.load(1)), 2) > 0
    True
    """
    p = sonar.SonarParams() if params is None else params
    r = dataset.readings
    first = np.where(r.echo, np.minimum(r.range, p.r_max), p.r_max)
    return float(np.sum(2 * np.clip(first - p.r_min, 0, None) / p.c))


def variants() -> dict:
    """Every named variant, {name: runs.Model}, in the order of the module's list."""
    return {**_steps(), **_what_ifs()}


def run_variants(names=None, n_seeds: int = N_VARIANT_SEEDS, workers: int = 2,
                 cache: pd.DataFrame | None = None) -> pd.DataFrame:
    """The rows (`VARIANT_COLUMNS`) of the named variants (default: all) on the ensemble's first
    `n_seeds` seeds of each paper experiment, reusing `cache`'s rows of the same model key."""
    models = variants()
    names = list(models) if names is None else list(names)
    jobs = [(models[v], k, s, {"variant": v}) for v in names for k in PAPER_EXPERIMENTS
            for s in seeds_of(k, n_seeds)]
    return run_jobs(jobs, workers, cache, tags=("variant",))


def write_variants(directory=None, workers: int = 2, fresh: bool = False) -> Path:
    """Run every variant and write data/results_variants.csv (6 decimals, stable text)."""
    directory = data_dir() if directory is None else Path(directory)
    path = directory / VARIANTS_FILE
    cache = cached_rows(path, fresh)
    df = run_variants(workers=workers, cache=cache)
    df[VARIANT_COLUMNS].to_csv(path, index=False, float_format="%.6f", lineterminator="\n")
    return path


def load_variants(directory=None) -> pd.DataFrame:
    """The variants' rows from data/."""
    path = (data_dir() if directory is None else Path(directory)) / VARIANTS_FILE
    if not path.is_file():
        raise FileNotFoundError(f"{path} is missing: run `python -m tofmap.paper.variants`")
    return read_rows(path)


__all__ = ["WHAT_IF_RATES", "listening_time", "N_VARIANT_SEEDS", "VARIANTS_FILE", "VARIANT_COLUMNS", "EARLIER_TRIGGER_RATE",
           "EARLIER_ROUGHNESS", "earlier_model", "variants", "run_variants", "write_variants",
           "load_variants"]

if __name__ == "__main__":
    print(write_variants())
