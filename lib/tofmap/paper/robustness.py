"""The model's own uncertainty: each conclusion over an ensemble of plausible models.

Every parameter that is a reconstruction, a calibrated value or a range has a documented range
(`PARAMETERS`, the table of docs/model.md section 9: from its source, or a judgement said so).
The model ensemble draws `N_DRAWS` models from those ranges by a Latin hypercube (each
parameter's range cut into `N_DRAWS` strata, one draw in each, seeded), runs each on the same
`N_DRAW_SEEDS` fresh seeds per experiment (`DRAW_SEEDS`, used by nothing else), and scores
Tables 1-3 and the conclusions on every (draw, seed). `summary` gives each conclusion's share
over the model ensemble with a cluster-bootstrap interval (the seeds of one draw share its
model, so draws are resampled whole), and `effects` each parameter's tornado: the share of the
runs whose draw lies in the lowest and in the highest third of its range.

Long (about 20 minutes on two cores), so not part of ``make reproduce``: ``python -m
tofmap.paper.robustness`` writes data/robustness_runs.csv, data/robustness_draws.csv and
data/robustness_meta.json, whose ``inputs`` hash (`inputs_hash`: the parameter table, the
draws, the seeds, the generator's version and the documented model's key) a test checks
against the code, so a stale ensemble is caught.
"""
from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from ..hardware import F0
from .experiments import GENERATOR_VERSION, PAPER_EXPERIMENTS
from .intervals import BOOTSTRAP, BOOTSTRAP_SEED, LEVEL, wilson
from .paths import data_dir
from .results import HOLDS
from .runs import ROW_COLUMNS, Model, cached_rows, read_rows, run_jobs

#: Models drawn, and fresh seeds per experiment each model is run on.
N_DRAWS, N_DRAW_SEEDS = 50, 2
#: The seeds of the model ensemble (the same for every draw: common random numbers).
DRAW_SEEDS = tuple(range(600000, 600000 + N_DRAW_SEEDS))
#: The seed of the Latin hypercube.
LHS_SEED = 2008
#: Files in data/.
RUNS_FILE, DRAWS_FILE, META_FILE = "robustness_runs.csv", "robustness_draws.csv", "robustness_meta.json"


@dataclass(frozen=True)
class Parameter:
    """One parameter's plausible range: `name` as `runs.Model.with_values` takes it, its range
    [low, high] in the code's units, sampled uniformly or log-uniformly (`log`), and the
    source of the range."""

    name: str
    low: float
    high: float
    log: bool
    source: str

    def value(self, u: float) -> float:
        """The value at quantile `u` in [0, 1] of the range.

        >>> round(Parameter("x", 1.0, 100.0, True, "").value(0.5), 9), Parameter("x", 0.0, 2.0, False, "").value(0.25)
        (10.0, 0.5)
        """
        if self.log:
            return float(np.exp(np.log(self.low) + u * (np.log(self.high) - np.log(self.low))))
        return float(self.low + u * (self.high - self.low))


_ISO = "ISO 9613-1 at 49.4 kHz over 18-26 deg C and 30-70 % relative humidity (1.1-1.9 dB/m)"
_JUDGE = "judgement: "
#: Every sampled parameter, with its range's source (docs/model.md section 9).
PARAMETERS = (
    Parameter("sonar.absorption_db_per_m", 1.1, 1.9, False, _ISO),
    Parameter("sonar.temperature_c", 18.0, 26.0, False, _JUDGE + "a heated laboratory"),
    Parameter("sonar.threshold", 0.0097, 0.0388, True,
              _JUDGE + "+-6 dB, half the spread of receiver gain the TL852 data sheet allows"),
    Parameter("sonar.rise_time", 8 / F0, 24 / F0, False,
              _JUDGE + "the envelope rises over 8 to 24 carrier cycles (16: a matched receiver)"),
    Parameter("sonar.timing_noise", 2.5e-6, 20e-6, True,
              _JUDGE + "an eighth of a carrier period to one period"),
    Parameter("sonar.backscatter", 0.5, 2.0, True,
              _JUDGE + "+-3 dB on Lambert's law, a room-acoustics convention, not a 50 kHz measurement"),
    Parameter("sonar.edge_gain", 0.03, 0.3, True, _JUDGE + "+-10 dB; edges are much weaker than planes"),
    Parameter("sonar.focus_limit", 2.0, 10.0, True,
              _JUDGE + "a finite aperture and the surface's height bound the caustic"),
    Parameter("sonar.trigger_rate", 0.0, 1.46, False,
              "the corner evidence: from the rate fitted on 440 corner runs (0) to the 90 % "
              "likelihood-ratio bound the paper's clean corner run sets (calibration.rate_bound)"),
    Parameter("sonar.firing_interval", 0.040, 0.120, True,
              "Nomadic's examples give 60 ms; a multiplexed module needs its 37.8 ms window "
              "(judgement for the ends)"),
    Parameter("range_scale_sd", 0.0033, 0.01, False,
              "the data sheet's +-1 % read as 3, 2 (the model) or 1 standard deviations"),
    Parameter("material.painted_wall.roughness", 0.15e-3, 0.5e-3, True,
              "the coverage calibration: from the fitted value (its 90 % interval 0.15-0.2 mm) to "
              "the end of the flat stretch of its misfit (data/calibration_coverage.csv)"),
    Parameter("material.smooth_wood.roughness", 0.03e-3, 0.1e-3, True,
              "the coverage calibration: the values tried next to the fitted 0.05 mm, whose misfit "
              "is more than twice its (data/calibration_coverage.csv)"),
    Parameter("material.cardboard.roughness", 0.4e-3, 1.0e-3, True,
              "the coverage calibration: the fitted value's 90 % interval (0.4-0.8 mm) and the "
              "flat stretch of its misfit to the largest value tried (data/calibration_coverage.csv)"),
    Parameter("material.window_shade.roughness", 0.2e-3, 1.0e-3, True,
              _JUDGE + "a woven slat face"),
    Parameter("material.painted_wall.reflectance", 0.97, 0.99, False,
              "painted and smooth plaster absorb 0.02-0.05 at 4 kHz (tables)"),
    Parameter("material.smooth_wood.reflectance", 0.96, 0.99, False,
              "wood doors and panels absorb 0.04-0.08 at 4 kHz (tables); varnish"),
    Parameter("material.cardboard.reflectance", 0.80, 0.97, False,
              _JUDGE + "a thin sheet flexes and transmits"),
    Parameter("material.window_shade.reflectance", 0.60, 0.90, False,
              _JUDGE + "open gaps between the slats"),
    Parameter("material.painted_wall.lobe", np.radians(1.0), np.radians(4.0), True,
              _JUDGE + "the waviness of a plastered wall"),
    Parameter("material.smooth_wood.lobe", np.radians(0.5), np.radians(2.0), True,
              _JUDGE + "panel flatness"),
    Parameter("material.cardboard.lobe", np.radians(1.5), np.radians(6.0), True,
              _JUDGE + "a sheet bent by hand"),
    Parameter("material.window_shade.lobe", np.radians(5.0), np.radians(15.0), False,
              _JUDGE + "the slats' tilt, doubled on reflection"),
    Parameter("odometry.k_t", 0.005, 0.02, True, _JUDGE + "x0.5-x2 about UMBmark's orders of magnitude"),
    Parameter("odometry.k_h", np.radians(0.25), np.radians(1.0), True, _JUDGE + "x0.5-x2"),
    Parameter("odometry.k_r", np.radians(0.5), np.radians(2.0), True, _JUDGE + "x0.5-x2"),
    Parameter("follow.distance", 0.5, 1.0, False, _JUDGE + "the paper says only \"a fixed distance\""),
    Parameter("laser.fov_deg", 45.0, 75.0, False, _JUDGE + "a camera lens; the laser's data not found"),
    Parameter("method.3.share", 0.3, 0.7, False, _JUDGE + "one half is the natural cut of the relative threshold"),
    Parameter("method.3.delta", 0.01, 0.04, False, _JUDGE + "a pixel plus 1 cm of range error"),
    Parameter("method.2.gamma_min", 0.0, np.radians(6.0), False,
              "the paper's corner result rules out more than the 6 deg its arcs cross at"),
)


def _shown(p: Parameter, v: float) -> str:
    """A range's end in the unit docs/model.md writes it in."""
    if p.name.endswith((".roughness",)):
        return f"{v * 1e3:.3g} mm"
    if p.name.endswith((".lobe", ".k_h", ".k_r", ".gamma_min")):
        return f"{np.degrees(v):.3g} deg"
    if p.name == "sonar.rise_time":
        return f"{v * F0:.3g} cycles"
    if p.name == "sonar.timing_noise":
        return f"{v * 1e6:.3g} us"
    if p.name == "sonar.firing_interval":
        return f"{v * 1e3:.3g} ms"
    return f"{v:.3g}{_UNITS.get(p.name, '')}"


#: Units of the parameters shown in their code's unit.
_UNITS = {"sonar.absorption_db_per_m": " dB/m", "sonar.temperature_c": " deg C",
          "sonar.trigger_rate": " /s", "follow.distance": " m", "laser.fov_deg": " deg",
          "method.3.delta": " m", "odometry.k_t": " m/sqrt(m)"}


def ranges_table() -> str:
    """The table of `PARAMETERS` as docs/model.md section 9 prints it (markdown; a test keeps
    the two the same).

    >>> print(ranges_table().splitlines()[2].split(" | ")[:3])
    ['| sonar.absorption_db_per_m', '1.1 dB/m - 1.9 dB/m', 'uniform']
    """
    rows = ["| parameter | range | sampled | source of the range |", "|---|---|---|---|"]
    rows += [f"| {p.name} | {_shown(p, p.low)} - {_shown(p, p.high)} | "
             f"{'log-uniform' if p.log else 'uniform'} | {p.source} |" for p in PARAMETERS]
    return "\n".join(rows)


def draws(n: int = N_DRAWS, seed: int = LHS_SEED) -> pd.DataFrame:
    """The model ensemble's draws: one row per draw, one column of values per parameter, and
    a column ``u:NAME`` of each value's quantile in its range (Latin hypercube).

    Examples
    --------
    >>> d = draws(10)
    >>> len(d), sorted((d["u:sonar.threshold"] * 10).astype(int)) == list(range(10))
    (10, True)
    """
    from scipy.stats import qmc

    u = qmc.LatinHypercube(d=len(PARAMETERS), seed=seed).random(int(n))
    out = {p.name: [p.value(x) for x in u[:, i]] for i, p in enumerate(PARAMETERS)}
    out.update({f"u:{p.name}": u[:, i] for i, p in enumerate(PARAMETERS)})
    return pd.DataFrame(out).rename_axis("draw").reset_index()


def model_of(row) -> Model:
    """The `runs.Model` of one draw (a row of `draws`)."""
    return Model().with_values({p.name: float(row[p.name]) for p in PARAMETERS})


def inputs_hash(n: int = N_DRAWS, seeds=DRAW_SEEDS) -> str:
    """A hash of what the stored model ensemble must have been made from: the parameter table,
    the draws, the seeds, the generator's version and the documented model's keys."""
    spec = {"parameters": [vars(p) for p in PARAMETERS], "draws": draws(n).round(12).to_dict("list"),
            "seeds": list(seeds), "generator": GENERATOR_VERSION,
            "model": [Model().key(k) for k in PAPER_EXPERIMENTS]}
    return hashlib.sha256(json.dumps(spec, sort_keys=True).encode()).hexdigest()[:16]


def run(n: int = N_DRAWS, seeds=DRAW_SEEDS, workers: int = 2, cache: pd.DataFrame | None = None
        ) -> pd.DataFrame:
    """Every draw on every seed of every paper experiment: rows (`draw`, then `runs.ROW_COLUMNS`)."""
    jobs = [(model_of(row), k, s, {"draw": int(row["draw"])}) for _, row in draws(n).iterrows()
            for k in PAPER_EXPERIMENTS for s in seeds]
    return run_jobs(jobs, workers, cache, tags=("draw",))


def write(directory=None, workers: int = 2, fresh: bool = False) -> list[Path]:
    """Run the model ensemble and write its three files into `directory` (default data/)."""
    directory = data_dir() if directory is None else Path(directory)
    runs_path = directory / RUNS_FILE
    cache = cached_rows(runs_path, fresh)
    rows = run(workers=workers, cache=cache)
    rows[["draw", *ROW_COLUMNS]].to_csv(runs_path, index=False, float_format="%.6f", lineterminator="\n")
    d = draws()
    d.to_csv(directory / DRAWS_FILE, index=False, float_format="%.9g", lineterminator="\n")
    meta = {"inputs": inputs_hash(), "draws": N_DRAWS, "seeds": list(DRAW_SEEDS),
            "generator": GENERATOR_VERSION, "level": LEVEL}
    (directory / META_FILE).write_text(json.dumps(meta, indent=1) + "\n")
    return [runs_path, directory / DRAWS_FILE, directory / META_FILE]


def load(directory=None) -> tuple[pd.DataFrame, pd.DataFrame, dict]:
    """(runs, draws, meta) as stored in data/."""
    directory = data_dir() if directory is None else Path(directory)
    if not (directory / RUNS_FILE).is_file():
        raise FileNotFoundError(f"{directory / RUNS_FILE} is missing: run `python -m tofmap.paper.robustness`")
    return (read_rows(directory / RUNS_FILE),
            pd.read_csv(directory / DRAWS_FILE), json.loads((directory / META_FILE).read_text()))


def empty_runs(runs: pd.DataFrame) -> pd.DataFrame:
    """The (draw, seed) runs in which some method kept no point to score (its row has n_p = 0
    and no criteria): the paper's tables are undefined there, so `outcomes` leaves them out."""
    bad = runs[runs["e_mean"].isna()]
    return bad[["draw", "seed"]].drop_duplicates().reset_index(drop=True)


def outcomes(runs: pd.DataFrame) -> pd.DataFrame:
    """Each conclusion's verdict on every (draw, seed): rows (draw, seed index), columns C1-C6.
    Runs with an empty map (`empty_runs`) are left out, in every experiment of that seed."""
    from .tables import conclusions_by_seed

    bad = set(map(tuple, empty_runs(runs).to_numpy()))
    if bad:
        runs = runs[[(d, s) not in bad for d, s in zip(runs["draw"], runs["seed"])]]
    parts = []
    for draw, rows in runs.groupby("draw"):
        v = conclusions_by_seed(rows.drop(columns="draw"))
        parts.append(v.assign(draw=int(draw)).reset_index().set_index(["draw", "seed index"]))
    return pd.concat(parts).sort_index()


def summary(runs: pd.DataFrame, level: float = LEVEL, n: int = BOOTSTRAP,
            seed: int = BOOTSTRAP_SEED) -> pd.DataFrame:
    """Per conclusion: its share of (draw, seed) runs over the model ensemble, with a
    cluster-bootstrap interval (draws resampled whole, `n` times)."""
    holds = (outcomes(runs) == HOLDS).groupby(level="draw").agg(["sum", "count"])
    rng = np.random.default_rng(seed)
    draws_ = holds.index.to_numpy()
    pick = rng.integers(0, len(draws_), (int(n), len(draws_)))
    out = {}
    for c in holds.columns.get_level_values(0).unique():
        k, m = holds[(c, "sum")].to_numpy(), holds[(c, "count")].to_numpy()
        boot = k[pick].sum(axis=1) / m[pick].sum(axis=1)
        lo, hi = np.quantile(boot, [(1 - level) / 2, (1 + level) / 2])
        out[c] = {"runs": int(m.sum()), "draws": len(draws_), HOLDS: k.sum() / m.sum(),
                  "holds low": float(lo), "holds high": float(hi)}
    return pd.DataFrame(out).T


def effects(runs: pd.DataFrame, draws_: pd.DataFrame, level: float = LEVEL) -> pd.DataFrame:
    """The tornado: for each conclusion and parameter, the share of runs in which it holds
    among the draws in the lowest third of the parameter's range and among those in the
    highest third, with Wilson intervals, and their difference."""
    v = (outcomes(runs) == HOLDS).reset_index()
    rows = []
    for p in PARAMETERS:
        u = draws_.set_index("draw")[f"u:{p.name}"]
        third = pd.cut(v["draw"].map(u), [0, 1 / 3, 2 / 3, 1], labels=["low", "mid", "high"],
                       include_lowest=True)
        for c in [col for col in v.columns if col.startswith("C")]:
            row = {"conclusion": c, "parameter": p.name}
            for t in ("low", "high"):
                sel = v.loc[third == t, c]
                lo, hi = wilson(int(sel.sum()), len(sel), level)
                row.update({f"{t}": sel.mean(), f"{t} low": lo, f"{t} high": hi, f"{t} runs": len(sel)})
            row["effect"] = row["high"] - row["low"]
            rows.append(row)
    return pd.DataFrame(rows)


__all__ = ["N_DRAWS", "N_DRAW_SEEDS", "DRAW_SEEDS", "LHS_SEED", "RUNS_FILE", "DRAWS_FILE", "META_FILE",
           "Parameter", "PARAMETERS", "ranges_table", "draws", "model_of", "inputs_hash", "run", "write", "load",
           "empty_runs", "outcomes", "summary", "effects"]

if __name__ == "__main__":
    for path in write():
        print(path)
