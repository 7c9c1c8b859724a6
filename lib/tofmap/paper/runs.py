"""A model of the simulation and its runs: what the seed ensemble, the named variants and the
model ensemble all do, once.

A `Model` is everything a run depends on besides its seed: the sonar's, laser's, wall
follower's and odometry's parameters, the materials, the run's range-scale error and the
mapping methods' parameters. `Model()` is the documented model. `Model.key(k)` hashes it with
the generator's version and experiment k's table: the cache key of every stored row, so a
row is reused only for the very model that made it. `run_rows` generates and scores one
(model, experiment, seed) and gives one row per method; `run_jobs` runs many on worker
processes, reusing the cached rows whose key matches.
"""
from __future__ import annotations

import hashlib
import inspect
import json
import multiprocessing
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass, field, replace

import numpy as np
import pandas as pd

from .. import facts
from ..facts import TABLE_CRITERIA
from ..mapping import METHODS
from ..progress import track
from ..validation import EmptyMapError
from .experiments import EXPERIMENTS, GENERATOR_VERSION, RANGE_SCALE_SD, generate
from .results import run_experiment
from .sim import laser, materials, robot, sonar

#: The columns of a run's rows (one per method).
ROW_COLUMNS = ["seed", "experiment", "method", *(c.key for c in TABLE_CRITERIA), "n_p", "n_q",
               "model_key"]


@dataclass(frozen=True)
class Model:
    """Everything a simulated run depends on besides its seed (`Model()`: the documented model).

    materials : {name: Material} replacing the named ones (`sim.materials.MATERIALS`).
    methods : {method number: {parameter: value}} for the mapping methods.

    Examples
    --------
    >>> from dataclasses import replace
    >>> m = Model()
    >>> m.key(1) == Model().key(1), m.key(1) == replace(m, range_scale_sd=0.01).key(1)
    (True, False)
    """

    sonar: sonar.SonarParams = sonar.SonarParams()
    laser: laser.LaserParams = laser.LaserParams()
    follow: robot.WallFollowParams = robot.WallFollowParams()
    odometry: robot.Odometry = robot.Odometry()
    range_scale_sd: float = RANGE_SCALE_SD
    materials: dict = field(default_factory=dict)
    methods: dict = field(default_factory=dict)

    def all_materials(self) -> dict:
        """Every material the scenes name, this model's where it replaces one."""
        return {**materials.MATERIALS, **self.materials}

    def key(self, experiment: int) -> str:
        """12 hex digits: a hash of the generator's version, experiment's table and this model,
        with every method parameter it does not set at its default."""
        methods = {}
        for k, f in METHODS.items():
            if isinstance(k, str):
                given = self.methods.get(facts.method(k).number, {})
                methods[k] = {p: repr(given.get(p, v.default))
                              for p, v in inspect.signature(f).parameters.items()
                              if v.default is not inspect.Parameter.empty}
        spec = {
            "generator": GENERATOR_VERSION, "experiment": EXPERIMENTS[experiment],
            "sonar": self.sonar.as_dict(), "laser": self.laser.as_dict(),
            "follow": self.follow.as_dict(), "odometry": self.odometry.as_dict(),
            "range_scale_sd": self.range_scale_sd, "ring_radius": robot.RING_RADIUS,
            "materials": {n: asdict(m) for n, m in sorted(self.all_materials().items())},
            "methods": methods,
        }
        text = json.dumps(spec, sort_keys=True,
                          default=lambda o: o.tolist() if hasattr(o, "tolist") else repr(o))
        return hashlib.sha256(text.encode()).hexdigest()[:12]

    def generate(self, experiment: int, seed: int):
        """The dataset of `experiment` simulated under this model with `seed`."""
        return generate(experiment, seed, sonar_params=self.sonar, laser_params=self.laser,
                        follow_params=self.follow, range_scale_sd=self.range_scale_sd,
                        odometry=self.odometry, materials=self.all_materials())

    def with_values(self, values: dict) -> Model:
        """This model with parameters set by dotted names: ``sonar.FIELD``, ``laser.FIELD``,
        ``follow.FIELD``, ``odometry.FIELD``, ``range_scale_sd``, ``material.NAME.FIELD``,
        ``method.NUMBER.PARAMETER``.

        Examples
        --------
        >>> m = Model().with_values({"sonar.trigger_rate": 0.5, "material.cardboard.roughness": 1e-3,
        ...                          "method.3.share": 0.4})
        >>> m.sonar.trigger_rate, m.materials["cardboard"].roughness, m.methods[3]["share"]
        (0.5, 0.001, 0.4)
        """
        out = {"sonar": {}, "laser": {}, "follow": {}, "odometry": {}}
        mats, methods, top = dict(self.materials), {k: dict(v) for k, v in self.methods.items()}, {}
        for name, v in values.items():
            part = name.split(".")
            if part[0] in out and len(part) == 2:
                out[part[0]][part[1]] = v
            elif part[0] == "material" and len(part) == 3:
                base = mats.get(part[1], materials.MATERIALS[part[1]])
                mats[part[1]] = replace(base, **{part[2]: v})
            elif part[0] == "method" and len(part) == 3:
                methods.setdefault(int(part[1]), {})[part[2]] = v
            elif name == "range_scale_sd":
                top[name] = v
            else:
                raise ValueError(f"Model.with_values: unknown parameter {name!r}")
        return replace(self, sonar=replace(self.sonar, **out["sonar"]),
                       laser=replace(self.laser, **out["laser"]),
                       follow=replace(self.follow, **out["follow"]),
                       odometry=replace(self.odometry, **out["odometry"]), materials=mats,
                       methods=methods, **top)


def _rows(res, **keys) -> list[dict]:
    """One row per method: the tags of `keys` that are not row columns first, then
    `ROW_COLUMNS` in their order."""
    tags = [k for k in keys if k not in ROW_COLUMNS]
    rows = []
    for m, ev in res.evaluations.items():
        row = {**keys, "method": m, **ev.errors.as_dict()}
        rows.append({c: row[c] for c in (*tags, *ROW_COLUMNS) if c in row})
    return rows


def run_rows(job) -> list[dict]:
    """The rows (one per method, `ROW_COLUMNS` plus the job's tags) of one run: job =
    (model, experiment, seed, tags dict). A method that keeps no point inside the common view
    (possible at the edges of the model ensemble's ranges) has a row with n_p = 0 and no
    criteria (NaN): its errors are undefined, not large."""
    model, experiment, seed, tags = job
    d = model.generate(experiment, seed)
    keys = dict(seed=seed, experiment=experiment, model_key=model.key(experiment), **tags)
    try:
        return _rows(run_experiment(d, params=model.methods), **keys)
    except EmptyMapError:
        pass
    rows = []
    for m in facts.METHOD_NUMBERS:
        try:
            rows += _rows(run_experiment(d, methods=(m,), params=model.methods), **keys)
        except EmptyMapError:
            rows.append({**keys, "method": m, "n_p": 0})
    return rows


def run_jobs(jobs, workers: int = 2, cache: pd.DataFrame | None = None, tags=()) -> pd.DataFrame:
    """The rows of every job (model, experiment, seed, tags dict); those already in `cache`
    with the same experiment, seed, model key and tag values are reused (three rows a run)."""
    cols = [*tags, *ROW_COLUMNS]
    keep, todo = [], []
    for job in jobs:
        model, k, s, t = job
        hit = None
        if cache is not None and len(cache):
            sel = (cache.experiment == k) & (cache.seed == s) & (cache.model_key == model.key(k))
            for name in tags:
                sel &= cache[name] == t[name]
            if int(sel.sum()) == 3:
                hit = cache[sel][cols]
        (keep.append(hit) if hit is not None else todo.append(job))
    todo.sort(key=lambda j: -j[1])              # the longest runs (the room) first
    made = map_jobs(run_rows, todo, workers)
    df = pd.concat([pd.DataFrame([r for part in made for r in part], columns=cols), *keep],
                   ignore_index=True)
    return typed(df).sort_values([*tags, "experiment", "seed", "method"], ignore_index=True)


def read_rows(path) -> pd.DataFrame:
    """Stored run rows: the model key read as text (a hex digest; as a number it would lose
    its leading zeros, and never match again)."""
    return pd.read_csv(path, dtype={"model_key": str})


def cached_rows(path, fresh: bool = False) -> pd.DataFrame | None:
    """The rows stored at `path` to reuse, or None: when `fresh`, when there is no file, or
    when its rows carry no model key (an older layout: nothing in it can be matched)."""
    if fresh or not path.is_file():
        return None
    df = read_rows(path)
    return df if "model_key" in df.columns else None


def map_jobs(fn, jobs, workers: int = 2) -> list:
    """[fn(job) for job in jobs], on `workers` spawned processes when there are several jobs,
    with a progress bar of the simulated runs (`tofmap.progress`: on a terminal only)."""
    if workers > 1 and len(jobs) > 1:
        with ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn")) as pool:
            return list(track(pool.map(fn, jobs), len(jobs), "simulated runs", "run"))
    return [fn(j) for j in track(jobs, desc="simulated runs", unit="run")]


def typed(df: pd.DataFrame) -> pd.DataFrame:
    """Rows with integer seed, experiment and method columns. infer_objects: with every row
    cached, the frame of new rows is empty (object columns), and the concatenation would write
    its floats as "1.0" instead of "1.000000"."""
    return df.infer_objects().astype({"seed": np.int64, "experiment": np.int64, "method": np.int64})


__all__ = ["ROW_COLUMNS", "Model", "run_rows", "run_jobs", "map_jobs", "typed", "read_rows",
           "cached_rows"]
