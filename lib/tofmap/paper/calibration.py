"""Calibration of the simulator's open parameters on the two pieces of evidence allowed
(docs/model.md, section 5), and nothing else:

- coverage, the paper's h(Q,P) column of Table 2: how far the laser profile lies from the
  nearest map pixel. It is set by how far off normal the walls still answer, i.e. by the
  materials' roughness (`sim.materials.ROUGHNESS`). Each roughness is fitted on the one
  experiment whose reference it shapes: the painted wall on the corner (experiment 1), the
  cardboard on the curved surface (experiment 2), the smooth wood on the room (experiment 3,
  with the painted wall as fitted on the corner and the shade as its make-up gives it);
- the corner run's h(P,Q) = 7.28 px: no reading of the paper's corner run was more than
  about 7 cm from the laser profile. It bounds the rate of noise triggers
  (`sim.sonar_params.TRIGGER_RATE`): the rate is the one at which a clean corner run has
  probability 1/2 under the model (`clean_corner_probability`).

E_mean, E_median and H are never computed here: they stay held out. The calibration draws
its own seeds, fresh blocks that no other run of the project uses (`COVERAGE_SEEDS`: 50 per
roughness value tried, `CORNER_SEEDS`: 440 corner runs), so that a fit rests on hundreds of
runs and never on the committed datasets' luck; each fitted value comes with a bootstrap
interval over its seeds (`coverage_interval`, `rate_interval`), and whatever value the rule
gives is the value, zero included. The sweeps take about 15 minutes on two cores; their
tables are stored in data/ (`write_calibration`, run as ``python -m tofmap.paper.calibration``)
and notebook 11 reads them.
"""
from __future__ import annotations

import multiprocessing
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd

from ..facts import METHOD_NUMBERS
from .experiments import PAPER_EXPERIMENTS, generate
from .paths import data_dir
from .results import paper_tables, paper_value, run_experiment
from .sim import materials as mat
from .sim import sonar

#: Seeds of the coverage sweeps, one block for every roughness value tried (the committed
#: datasets and the ensemble use each experiment's seed 20080 + k and the next ones).
COVERAGE_SEEDS = tuple(range(700000, 700050))
#: Seeds of the corner runs that set the noise-trigger rate.
CORNER_SEEDS = tuple(range(800000, 800440))
#: Resamples of the bootstrap intervals of the fitted values, and its seed.
BOOTSTRAP, BOOTSTRAP_SEED = 2000, 2008
#: What each sweep fits: the material, the experiment whose h(Q,P) it is fitted on, and
#: the roughness values tried (m): from a polished face (0.01 mm) to a coarse texture.
SWEEPS = (
    ("painted_wall", 1, (0.05e-3, 0.1e-3, 0.15e-3, 0.2e-3, 0.25e-3, 0.3e-3, 0.4e-3, 0.5e-3)),
    ("cardboard", 2, (0.02e-3, 0.05e-3, 0.1e-3, 0.2e-3, 0.3e-3, 0.4e-3, 0.5e-3, 0.6e-3, 0.8e-3,
                      1.0e-3)),
    ("smooth_wood", 3, (0.01e-3, 0.03e-3, 0.05e-3, 0.1e-3, 0.15e-3, 0.2e-3, 0.3e-3)),
)
#: The corner evidence: the paper's h(P,Q) of point marking in experiment 1, as a cell of
#: data/paper_tables.csv (`corner_hpq`).
CORNER_CELL = (1, 1, "h_pq")
#: The cells of the paper's tables the calibration fits, as (criterion, experiment, method):
#: the coverage column h(Q,P) of every experiment and method (the roughness), and the corner
#: run's h(P,Q) of point marking (the trigger rate). Agreement with them is no evidence.
TARGET_CELLS = (*(("h_qp", k, m) for k in PAPER_EXPERIMENTS for m in METHOD_NUMBERS),
                (CORNER_CELL[2], CORNER_CELL[0], CORNER_CELL[1]))


def is_target(criterion: str, experiment: int, method: int, paper: pd.DataFrame | None = None) -> bool:
    """Whether a cell of the paper's tables was a calibration target (`TARGET_CELLS`): the cell
    itself, or for H a cell whose paper value is that of a target h(P,Q) or h(Q,P) (H = 7.28 at
    the corner, H = 9.43 for method 3 on the curved surface).

    Examples
    --------
    >>> is_target("hausdorff", 1, 1), is_target("hausdorff", 2, 3), is_target("hausdorff", 3, 3)
    (True, True, False)
    >>> is_target("h_qp", 3, 2), is_target("e_mean", 1, 1)
    (True, False)
    """
    if (criterion, experiment, method) in TARGET_CELLS:
        return True
    if criterion != "hausdorff":
        return False
    paper = paper_tables() if paper is None else paper
    row = paper[(paper.experiment == experiment) & (paper.method == method)].iloc[0]
    return any(row["hausdorff"] == row[c] and (c, experiment, method) in TARGET_CELLS
               for c in ("h_pq", "h_qp"))


#: Probability of a clean corner run at the calibrated trigger rate.
CLEAN_TARGET = 0.5


def _coverage_row(job):
    """h(Q,P) of the three methods for one (material, roughness, experiment, seed)."""
    name, value, experiment, seed, fixed = job
    materials = {n: replace(mat.MATERIALS[n], roughness=v) for n, v in fixed.items()}
    materials[name] = replace(mat.MATERIALS[name], roughness=value)
    params = replace(sonar.SonarParams(), trigger_rate=0.0)
    res = run_experiment(generate(experiment, seed, sonar_params=params, materials=materials))
    return [{"material": name, "roughness_mm": value * 1e3, "experiment": experiment,
             "seed": seed, "method": m, "h_qp": ev.errors.h_qp}
            for m, ev in res.evaluations.items()]


def coverage_sweep(name: str, experiment: int, values, seeds=COVERAGE_SEEDS,
                   fixed: dict | None = None, workers: int = 2) -> pd.DataFrame:
    """h(Q,P) of every method for each roughness of material `name`, one row per (value,
    seed, method); `fixed` sets other materials' roughness (m) during the sweep."""
    jobs = [(name, v, experiment, s, dict(fixed or {})) for v in values for s in seeds]
    with ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn")) as pool:
        rows = [r for part in pool.map(_coverage_row, jobs) for r in part]
    return pd.DataFrame(rows)


def coverage_fit(sweep: pd.DataFrame, paper: pd.DataFrame | None = None) -> pd.DataFrame:
    """Per roughness value: the median h(Q,P) over seeds of each method beside the paper's,
    and the misfit sum over methods of ln(ours / paper)^2; the best value has the least."""
    paper = paper_tables() if paper is None else paper
    exp = int(sweep.experiment.iloc[0])
    theirs = paper[paper.experiment == exp].set_index("method")["h_qp"]
    med = sweep.groupby(["roughness_mm", "method"])["h_qp"].median().unstack("method")
    out = med.rename(columns=lambda m: f"h(Q,P) m{m}")
    out["misfit"] = sum(np.log(med[m] / theirs[m]) ** 2 for m in med.columns)
    return out


def best_value(fit: pd.DataFrame) -> float:
    """The roughness (mm) of least misfit."""
    return float(fit["misfit"].idxmin())


def _resampler(table: pd.DataFrame):
    """A function of a generator: `table` with its seeds drawn again with replacement (every
    row of a drawn seed kept); the rows are grouped by seed once, not at every draw."""
    seeds = table.seed.unique()
    groups = dict(tuple(table.groupby("seed")))

    def resampled(rng: np.random.Generator) -> pd.DataFrame:
        return pd.concat([groups[s] for s in rng.choice(seeds, len(seeds))], ignore_index=True)

    return resampled


def coverage_interval(sweep: pd.DataFrame, level: float = 0.9, n: int = BOOTSTRAP,
                      seed: int = BOOTSTRAP_SEED, paper: pd.DataFrame | None = None) -> tuple:
    """A bootstrap interval of the fitted roughness (mm): the seeds resampled `n` times, the
    value of least misfit taken each time; the (1 - level) / 2 and (1 + level) / 2 quantiles
    of those values (grid values: the interval's ends are values tried)."""
    paper = paper_tables() if paper is None else paper
    rng, resampled = np.random.default_rng(seed), _resampler(sweep)
    best = [best_value(coverage_fit(resampled(rng), paper)) for _ in range(int(n))]
    return tuple(float(v) for v in np.quantile(best, [(1 - level) / 2, (1 + level) / 2],
                                               method="inverted_cdf"))


# -- the corner evidence ------------------------------------------------------------------
def corner_hpq() -> float:
    """The corner evidence, pixels (= cm): the paper's h(P,Q) of point marking in experiment 1
    (7.28), read from data/paper_tables.csv."""
    return paper_value(*CORNER_CELL)


def corner_exposure(seed: int, materials: dict | None = None, hpq: float | None = None,
                    step: float = 0.005, params: sonar.SonarParams | None = None):
    """For one corner run without noise triggers: whether it is clean (point marking's
    h(P,Q) <= `hpq` px), its exposure, the listening time (s) during which a noise trigger
    would give a reading more than `hpq` cm from the laser profile inside the common view,
    and the same as the expected number of such readings per unit of the earlier model's
    uniform `error_rate` (sum over firings of the share of the window that lands them there).
    A trigger at time t after blanking reads r_min + c t / 2 along the line of sight, until
    the first echo (or the end of the window for a silent firing). `params`: the sonar model
    (default this one's), run with no noise triggers at all; `hpq` defaults to `corner_hpq`."""
    from ..grid import pixel_centres
    from ..neighbours import nearest
    from .evaluation import laser_view

    hpq = corner_hpq() if hpq is None else hpq
    params = sonar.SonarParams() if params is None else params
    params = replace(params, trigger_rate=0.0, error_rate=0.0)
    d = generate(1, seed, sonar_params=params, materials=materials)
    res = run_experiment(d, methods=(1,))
    ev = res.evaluations[1]
    clean = ev.errors.h_pq <= hpq
    ref = pixel_centres(ev.Q, ev.pixel_size)
    r = d.readings
    first = np.where(r.echo, r.range, params.r_max)
    ranges = np.arange(params.r_min, params.r_max, step)
    reading = np.repeat(np.arange(len(r)), len(ranges))
    t = np.tile(ranges, len(r))
    ok = t < first[reading]
    reading, t = reading[ok], t[ok]
    pts = r.sensor_xy[reading] + t[:, None] * r.directions[reading]
    view = laser_view(d)
    inside = view.contains(pts) if view is not None else np.ones(len(pts), bool)
    far = nearest(pts, ref)[0] > hpq * ev.pixel_size
    bad = inside & far
    exposure = float(np.sum(bad) * step * 2.0 / params.c)
    uniform = float(np.sum(bad) * step / (params.r_max - params.r_min))
    return bool(clean), exposure, uniform


def clean_corner_probability(rate: float, table: pd.DataFrame, uniform: bool = False) -> float:
    """P(a corner run has no reading more than `corner_hpq` cm off) at noise-trigger rate `rate`
    (1/s): the mean over seeds of clean x exp(-rate x exposure) (`corner_exposure` rows);
    with `uniform`, `rate` is the earlier model's share of firings triggered uniformly in the
    window, and the factor exp(-rate x uniform exposure)."""
    col = "uniform_exposure" if uniform else "exposure_s"
    return float(np.mean(table["clean"] * np.exp(-rate * table[col])))


def corner_table(seeds=CORNER_SEEDS, materials: dict | None = None,
                 params: sonar.SonarParams | None = None) -> pd.DataFrame:
    """`corner_exposure` of each seed, one row each."""
    cols = ("clean", "exposure_s", "uniform_exposure")
    rows = [dict(zip(cols, corner_exposure(s, materials, params=params)), seed=s) for s in seeds]
    return pd.DataFrame(rows)[["seed", *cols]]


def calibrated_rate(table: pd.DataFrame, target: float = CLEAN_TARGET) -> float:
    """The trigger rate (1/s) at which a clean corner run has probability `target`; 0 when
    the model's corner runs are not clean that often even with no triggers."""
    return rate_for(table, target, xtol=2e-12)  # brentq's own tolerance


def rate_interval(table: pd.DataFrame, target: float = CLEAN_TARGET, level: float = 0.9,
                  n: int = BOOTSTRAP, seed: int = BOOTSTRAP_SEED) -> tuple:
    """A bootstrap interval of `calibrated_rate`: the corner runs resampled `n` times."""
    rng, resampled = np.random.default_rng(seed), _resampler(table)
    rates = [calibrated_rate(resampled(rng), target) for _ in range(int(n))]
    return tuple(float(v) for v in np.quantile(rates, [(1 - level) / 2, (1 + level) / 2]))


#: The level of the likelihood-ratio bound of the trigger rate (`rate_bound`).
BOUND_LEVEL = 0.90


def corner_evidence(directory=None) -> pd.DataFrame:
    """The stored corner table (data/calibration_corner.csv, `corner_table` of `CORNER_SEEDS`)."""
    return pd.read_csv((data_dir() if directory is None else Path(directory)) / "calibration_corner.csv")


def rate_bound(level: float = BOUND_LEVEL, table: pd.DataFrame | None = None) -> float:
    """The highest noise-trigger rate (1/s) the paper's one clean corner run allows at `level`:
    the likelihood of a rate lambda is P(clean | lambda) (`clean_corner_probability`), largest
    at lambda = 0, and the bound is where its ratio to that falls to exp(-chi2_1(level) / 2)
    (the likelihood-ratio interval of one parameter; 0.258 at 90 %). The top of the rate's
    plausible range; it depends on the corner runs' exposures only, not on how often they are
    clean without triggers.

    Examples
    --------
    >>> t = pd.DataFrame({"seed": [1, 2], "clean": [True, True], "exposure_s": [0.5, 0.5]})
    >>> round(rate_bound(table=t), 3)     # exp(-0.5 lambda) = 0.258
    2.706
    """
    from scipy.stats import chi2

    table = corner_evidence() if table is None else table
    ratio = float(np.exp(-chi2.ppf(level, 1) / 2))
    return rate_for(table, ratio * clean_corner_probability(0.0, table))


def rate_for(table: pd.DataFrame, probability: float, xtol: float = 1e-9) -> float:
    """The trigger rate (1/s) at which a clean corner run has this probability: what a rate
    must not exceed for the paper's one clean run to stay likelier than `probability` (0 when
    it has no more even with no triggers); found to `xtol`."""
    from scipy.optimize import brentq

    if clean_corner_probability(0.0, table) <= probability:
        return 0.0
    return float(brentq(lambda lam: clean_corner_probability(lam, table) - probability, 0.0, 1e4,
                        xtol=xtol))


# -- a check: how far off normal the surfaces answer -------------------------------------
def widest_answer(names=("painted_wall", "smooth_wood", "cardboard", "window_shade"),
                  distances=(0.5, 1.0, 2.0, 3.0), params: sonar.SonarParams | None = None,
                  step_deg: float = 1.0) -> pd.DataFrame:
    """The largest tilt of the transducer's axis off a wall's normal (deg) at which the wall
    still answers, per material (rows) and distance (columns, m): a wall 40 m wide, the full
    model without its random parts (no noise, speckle, crosstalk or triggers) by default."""
    from .sim import robot
    from .sim.scene import Scene

    p = params or replace(sonar.SonarParams(), timing_noise=0.0, crosstalk="none",
                          trigger_rate=0.0, speckle=False)
    tilts = np.arange(0.0, 89.0, step_deg)
    out = {}
    for name in names:
        row = {}
        for d in distances:
            sc = Scene.from_spec([{"kind": "segment", "a": (-20.0, d), "b": (20.0, d), "material": name}])
            f = robot.Firings(np.zeros((len(tilts), 2)), np.pi / 2 + np.radians(tilts))
            heard = sonar.simulate(sc, f, np.random.default_rng(0), p).echo
            row[f"{d:g} m"] = float(tilts[heard].max()) if heard.any() else np.nan
        out[name] = row
    return pd.DataFrame(out).T


# -- all of it ----------------------------------------------------------------------------
def write_calibration(directory=None, workers: int = 2, seeds=COVERAGE_SEEDS,
                      corner_seeds=CORNER_SEEDS) -> list[Path]:
    """Run every sweep in order (each fitted roughness is used by the next sweeps), the corner
    table, and the earlier model's corner table, and write them as CSV into `directory`
    (default data/)."""
    directory = data_dir() if directory is None else Path(directory)
    fixed, parts = {}, []
    for name, experiment, values in SWEEPS:
        sweep = coverage_sweep(name, experiment, values, seeds, fixed, workers)
        fixed[name] = best_value(coverage_fit(sweep)) * 1e-3
        parts.append(sweep)
    paths = [directory / "calibration_coverage.csv", directory / "calibration_corner.csv"]
    pd.concat(parts).to_csv(paths[0], index=False, float_format="%.6f", lineterminator="\n")
    materials = {n: replace(mat.MATERIALS[n], roughness=v) for n, v in fixed.items()}
    corner_table(corner_seeds, materials).to_csv(paths[1], index=False, float_format="%.9f",
                                                 lineterminator="\n")
    return paths + [write_fits(directory), write_specular_corner(directory, corner_seeds)]


#: The file of the fitted values and their intervals in data/.
FITS_FILE = "calibration_fits.csv"


def fit_summary(coverage: pd.DataFrame, corner: pd.DataFrame, level: float = 0.9) -> pd.DataFrame:
    """Every calibrated value with its bootstrap interval (`coverage_interval`, `rate_interval`)
    and the seeds it was fitted on; for the trigger rate also the evidence's bound
    (`rate_bound`), and the share of corner runs clean without triggers with its Wilson
    interval. One row per value (about a minute: the bootstrap refits 2,000 times)."""
    from .intervals import wilson

    rows = []
    for name, experiment, _ in SWEEPS:
        sweep = coverage[coverage.material == name]
        lo, hi = coverage_interval(sweep, level)
        rows.append({"value": f"{name} roughness (mm)", "fitted": best_value(coverage_fit(sweep)),
                     "low": lo, "high": hi, "seeds": sweep.seed.nunique(), "experiment": experiment})
    lo, hi = rate_interval(corner, level=level)
    rows.append({"value": "noise-trigger rate (1/s)", "fitted": calibrated_rate(corner), "low": lo,
                 "high": hi, "seeds": len(corner), "experiment": 1})
    rows.append({"value": "its bound (1/s, likelihood ratio)", "fitted": rate_bound(table=corner),
                 "low": float("nan"), "high": float("nan"), "seeds": len(corner), "experiment": 1})
    k = int(corner.clean.sum())
    lo, hi = wilson(k, len(corner), level)
    rows.append({"value": "clean corner runs without triggers (share)", "fitted": k / len(corner),
                 "low": lo, "high": hi, "seeds": len(corner), "experiment": 1})
    return pd.DataFrame(rows).set_index("value")


def write_fits(directory=None) -> Path:
    """`fit_summary` of the stored tables, as data/calibration_fits.csv."""
    directory = data_dir() if directory is None else Path(directory)
    coverage = pd.read_csv(directory / "calibration_coverage.csv")
    path = directory / FITS_FILE
    fit_summary(coverage, corner_evidence(directory)).to_csv(path, float_format="%.6g", lineterminator="\n")
    return path


def load_fits(directory=None) -> pd.DataFrame:
    """data/calibration_fits.csv (`fit_summary` of the stored calibration)."""
    return pd.read_csv((data_dir() if directory is None else Path(directory)) / FITS_FILE, index_col=0)


def write_specular_corner(directory=None, seeds=CORNER_SEEDS) -> Path:
    """The corner table of the earlier, specular-only model (`sim.sonar.SPECULAR_MODEL`), for
    comparison: data/calibration_corner_specular.csv."""
    directory = data_dir() if directory is None else Path(directory)
    path = directory / "calibration_corner_specular.csv"
    corner_table(seeds, params=sonar.SPECULAR_MODEL).to_csv(path, index=False, float_format="%.9f",
                                                           lineterminator="\n")
    return path


__all__ = ["TARGET_CELLS", "is_target", "COVERAGE_SEEDS", "CORNER_SEEDS", "BOOTSTRAP", "BOOTSTRAP_SEED", "SWEEPS", "CORNER_CELL", "corner_hpq", "CLEAN_TARGET", "coverage_sweep",
           "coverage_fit", "best_value", "corner_exposure", "clean_corner_probability",
           "corner_table", "calibrated_rate", "rate_interval", "rate_for", "coverage_interval",
           "BOUND_LEVEL", "corner_evidence", "rate_bound", "FITS_FILE", "fit_summary", "write_fits", "load_fits",
           "widest_answer", "write_calibration",
           "write_specular_corner"]

if __name__ == "__main__":
    for p in write_calibration():
        print(p)
