"""The paper's three experiments (Section 4), re-created as data + the physical simulators.

Each experiment is a table (`EXPERIMENTS`): the scene's surfaces, the robot's motion, the
transducers fired, the reference the maps are compared with, the default seed.
`generate(k)` runs the simulators on it with one seeded `numpy.random.Generator`;
`reproduce.write_all` stores the result in `data/` (what `tofmap reproduce` does); `load(k)` reads it
back, exactly (values are rounded inside `generate` to the physical resolution: 0.1 mm for
lengths, 1e-6 rad for angles). Experiments 1-3 are the paper's (`PAPER_EXPERIMENTS`);
experiment 4 is a clean synthetic room for the Section 5 studies.

Geometry [recon: the paper gives only prose and photographs]:

1. a 90 deg painted corner, vertex 1.0 m in front of the turret centre, walls 1.0 m long;
   the front five transducers rotate from -30 to +30 deg in 1 deg steps [paper];
2. a cardboard surface 3.65 m long (1.05 m high), a smooth curve through control points
   about 1.0 m from the path y = 0, the robot translating from x = -0.75 to 0.75 m every
   2.5 cm with the turret facing it [paper]; other lab objects that reflect: the lab's
   walls, a metal cabinet and a pillar;
3. a 4.2 m x 3.6 m room, read from the paper's photograph of Figure 4(b), which looks to the
   right of the map and shows "smooth wooden (left) and painted walls (middle) and a window
   shade (right)": the wooden wall at the top of the map, the painted wall on its right with
   a cylinder of radius 15 cm whose centre is 30 cm from the wall's centre [paper], the
   shade (15 cm slats, their edges diffracting) at the bottom, hanging 12 cm in front of the
   window glass and stopping 18 cm short of the painted wall (the imperfect corner on the
   right), a painted left wall [recon]; the robot follows the walls with the rule-based
   controller of `robot.wall_following`, with the Nomad's odometry error, firing all 16
   transducers (no restriction to the front five is stated for this experiment; the front
   three close the loop);
4. (not in the paper) an L-shaped room, 4.0 m x 3.5 m with a 1.5 m x 1.5 m notch, painted
   walls, the ring fired every 10 cm along a loop 0.8 m from the walls; its reference is a
   survey of the true outline (every 5 mm, 1 mm noise, the laser's at 1 m), not a laser scan,
   so that maps of it have no partial-view effect.

The reference of each experiment (the paper's Q) is in its table: the laser points, or for
experiment 2 "a 9th-order polynomial fit to the laser data" [paper], which
`evaluation.reference_points` fits when the maps are scored.
"""
from __future__ import annotations

import json
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
import pandas as pd

from ..facts import PROVENANCES
from ..io.readings_csv import read_readings, write_readings
from ..readings import Readings
from .paths import data_dir
from .sim import laser as laser_mod
from .sim import robot, sonar
from .sim.scene import Scene

#: Bump when the generator's output changes; stored in meta and checked by `load`.
GENERATOR_VERSION = "4"
#: Sd of a run's range-scale error: the Polaroid 6500 data sheet gives a "typical absolute
#: accuracy of +-1 % of the reading", taken as the 95 % bound (docs/model.md, section 3).
RANGE_SCALE_SD = 0.005

#: Physical resolution of the stored values.
LENGTH_DECIMALS = 4      # 0.1 mm: finer than the sonar's 0.9 mm timing noise, the laser's 1 mm
ANGLE_DECIMALS = 6       # 1e-6 rad: 1 um at 1 m

_CARDBOARD_X = np.round(np.linspace(-1.825, 1.825, 9), 6).tolist()
#: The room's window shade: 15 cm slats [paper] from the left wall to 18 cm short of the
#: painted wall (the imperfect corner on the right); the edges between slats diffract.
_SHADE_END = 4.02
_SLAT_EDGES = np.arange(0.15, _SHADE_END, 0.15).tolist()

EXPERIMENTS = {
    1: {
        "name": "90 deg corner",
        "seed": 20081,
        "surfaces": [
            {"kind": "segment", "a": (0.0, 1.0), "b": (-0.7071, 0.2929), "material": "painted_wall",
             "name": "corner wall left"},
            {"kind": "segment", "a": (0.0, 1.0), "b": (0.7071, 0.2929), "material": "painted_wall",
             "name": "corner wall right"},
        ],
        "motion": {"kind": "rotation", "centre": (0.0, 0.0), "heading_deg": 90.0,
                   "start_deg": -30.0, "stop_deg": 30.0, "step_deg": 1.0},
        "sensors": list(robot.FRONT_FIVE),
        "reference": {"kind": "laser"},
    },
    2: {
        "name": "curved cardboard surface",
        "seed": 20082,
        "surfaces": [
            {"kind": "curve", "x": _CARDBOARD_X,
             "y": [1.10, 0.95, 0.85, 0.95, 1.10, 1.15, 1.05, 0.90, 0.95],
             "material": "cardboard", "name": "cardboard surface"},
            {"kind": "polyline", "points": [(-3.0, -1.8), (3.2, -1.8), (3.2, 3.0), (-3.0, 3.0)],
             "closed": True, "material": "painted_wall", "name": "lab walls"},
            {"kind": "polyline", "points": [(2.2, 0.2), (2.8, 0.2), (2.8, 0.8), (2.2, 0.8)],
             "closed": True, "material": "metal", "name": "cabinet"},
            {"kind": "edge", "point": (2.2, 0.2)}, {"kind": "edge", "point": (2.8, 0.2)},
            {"kind": "edge", "point": (2.2, 0.8)}, {"kind": "edge", "point": (2.8, 0.8)},
            {"kind": "circle", "centre": (-2.3, 0.9), "radius": 0.2, "material": "painted_wall",
             "name": "pillar"},
        ],
        "motion": {"kind": "translation", "start": (-0.75, 0.0), "stop": (0.75, 0.0),
                   "step": 0.025, "heading_deg": 90.0},
        "sensors": list(robot.FRONT_FIVE),
        "reference": {"kind": "polynomial", "order": 9, "spacing": 0.002},
    },
    3: {
        "name": "room",
        "seed": 20083,
        "surfaces": [
            {"kind": "segment", "a": (0.0, 3.6), "b": (0.0, 0.0), "material": "painted_wall",
             "name": "left wall"},
            {"kind": "segment", "a": (4.2, 3.6), "b": (0.0, 3.6), "material": "smooth_wood",
             "name": "wooden wall"},
            {"kind": "segment", "a": (4.2, 0.0), "b": (4.2, 3.6), "material": "painted_wall",
             "name": "painted wall"},
            {"kind": "segment", "a": (0.0, 0.0), "b": (4.2, 0.0), "material": "glass",
             "name": "window"},
            {"kind": "segment", "a": (0.0, 0.12), "b": (_SHADE_END, 0.12),
             "material": "window_shade", "name": "window shade"},
            *({"kind": "edge", "point": (round(x, 4), 0.12)} for x in _SLAT_EDGES),
            {"kind": "circle", "centre": (3.9, 1.8), "radius": 0.15, "material": "painted_wall",
             "name": "cylinder"},
        ],
        "motion": {"kind": "wall_following", "start": (1.0, 0.85, 0.0)},
        "sensors": list(robot.ALL_SIXTEEN),
        "reference": {"kind": "laser"},
    },
    4: {
        "name": "synthetic L-room",
        "seed": 20085,
        "surfaces": [
            {"kind": "polyline", "closed": True, "material": "painted_wall", "name": "L-shaped room",
             "points": [(0.0, 0.0), (4.0, 0.0), (4.0, 2.0), (2.5, 2.0), (2.5, 3.5), (0.0, 3.5)]},
        ],
        "motion": {"kind": "path", "step": 0.1,
                   "waypoints": [(0.8, 0.8), (3.2, 0.8), (3.2, 1.2), (1.7, 1.2), (1.7, 2.7),
                                 (0.8, 2.7), (0.8, 0.8)]},
        "sensors": list(robot.ALL_SIXTEEN),
        "reference": {"kind": "survey", "spacing": 0.005, "noise_m": 0.001},
    },
}
#: The paper's experiments (Section 4); 4 is ours.
PAPER_EXPERIMENTS = (1, 2, 3)



@dataclass(frozen=True, eq=False)
class Dataset:
    """One experiment's data: sonar readings, laser points (or, for a survey reference, the
    surveyed points, pose id -1), the scene and the poses (where the robot believes it was:
    its odometry) and where it really was (`true_poses`; equal without odometry error)."""

    experiment: int
    readings: Readings
    laser: np.ndarray
    laser_pose_id: np.ndarray
    poses: np.ndarray
    scene: Scene
    meta: dict = field(repr=False)
    true_poses: np.ndarray | None = field(default=None, repr=False)

    def __repr__(self):
        return (f"Dataset(experiment={self.experiment}, readings={len(self.readings)}, "
                f"laser={len(self.laser)}, poses={len(self.poses)})")


def _check(experiment) -> int:
    if experiment not in EXPERIMENTS or isinstance(experiment, bool):
        raise ValueError(f"unknown experiment {experiment!r}; valid experiments are {sorted(EXPERIMENTS)}")
    return int(experiment)


def _jsonable(obj):
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, (np.floating, float)):
        return float(obj)
    if isinstance(obj, (np.integer, int)) and not isinstance(obj, bool):
        return int(obj)
    return obj


def _round_readings(r: Readings) -> Readings:
    return r.replace(np.round(r.sensor_xy, LENGTH_DECIMALS), np.round(r.los, ANGLE_DECIMALS),
                     np.round(r.range, LENGTH_DECIMALS),
                     extra=None if r.extra is None else r.extra.round(4))


def poses_of(motion: dict, follow: robot.WallFollowParams | None = None, sense=None) -> np.ndarray:
    """The robot's poses for an experiment's motion (rotation, translation, path), or, for
    wall following, the closed loop driven by `sense` (see `robot.wall_following`)."""
    kind = motion["kind"]
    if kind == "rotation":
        return robot.rotation(motion["centre"], motion["heading_deg"], motion["start_deg"],
                              motion["stop_deg"], motion["step_deg"])
    if kind == "translation":
        return robot.translation(motion["start"], motion["stop"], motion["step"], motion["heading_deg"])
    if kind == "path":
        return robot.path(motion["waypoints"], motion["step"])
    if kind == "wall_following":
        return robot.wall_following(sense, motion["start"], follow or robot.WallFollowParams())
    raise ValueError(f"unknown motion kind {kind!r}")


def _sonar(scene, spec, rng, sonar_params, follow_params, odometry):
    """(believed poses, true poses, readings): fire the ring along the motion; wall following
    closes the loop on the front three readings at every pose, with the odometry's errors.
    The readings are placed where the robot believes it fired them (its log)."""
    motion, sensors = spec["motion"], spec["sensors"]
    if motion["kind"] != "wall_following":
        poses = poses_of(motion)
        return poses, poses, sonar.simulate(scene, robot.fire(poses, sensors), rng, sonar_params)
    parts = []
    front = [sensors.index(s) for s in robot.FRONT_THREE]

    def sense(pose_id, pose):
        firings = robot.fire(pose[None, :], sensors, first_pose=pose_id)
        parts.append(sonar.simulate(scene, firings, rng, sonar_params))
        return parts[-1].range[front]

    believed, true = robot.wall_following_odometry(sense, motion["start"], follow_params,
                                                   odometry=odometry, rng=rng)
    logged = robot.fire(believed, sensors)
    return believed, true, Readings.concat(parts).replace(logged.sensor_xy, logged.los)


def survey(scene: Scene, spacing: float) -> np.ndarray:
    """Points every `spacing` m along every straight piece of the scene (each piece's first
    end included), (k, 2) metres: the true outline of a scene of polylines."""
    parts = []
    for a, b in zip(scene.p0, scene.p1):
        n = max(int(np.ceil(np.linalg.norm(b - a) / spacing)), 1)
        parts.append(a + (np.arange(n)[:, None] / n) * (b - a))
    return np.vstack(parts)


def _reference_sensor(scene, spec, poses, true_poses, rng, laser_params):
    """(points, pose ids) of the reference sensor: a laser scan from every (true) pose, placed
    where the robot believes it was, or a survey of the true outline with Gaussian noise
    (pose id -1)."""
    ref = spec["reference"]
    if ref["kind"] != "survey":
        pts, pid = laser_mod.scan(scene, true_poses, rng, laser_params)
        return robot.to_believed(pts, true_poses[pid], poses[pid]), pid
    pts = survey(scene, ref["spacing"])
    pts = pts + rng.normal(0.0, ref["noise_m"], pts.shape)
    return pts, np.full(len(pts), -1)


def generate(experiment, seed: int | None = None, sonar_params: sonar.SonarParams = sonar.SonarParams(),
             laser_params: laser_mod.LaserParams = laser_mod.LaserParams(),
             follow_params: robot.WallFollowParams = robot.WallFollowParams(),
             range_scale_sd: float = RANGE_SCALE_SD,
             odometry: robot.Odometry | None = robot.Odometry(),
             materials: dict | None = None) -> Dataset:
    """Simulate an experiment (Section 4 of the paper) from its table in `EXPERIMENTS`.

    Parameters
    ----------
    experiment : 1, 2, 3 (the paper's) or 4 (the synthetic room)
    seed : int, optional
        Seed of the experiment's one numpy Generator; default the table's seed.
    sonar_params, laser_params, follow_params : the simulators' parameters.
    range_scale_sd : float
        Sd of the run's range-scale error (`SonarParams.range_scale`), drawn once per run
        (first draw of the generator, always made); 0 for none. Default `RANGE_SCALE_SD`.
    odometry : robot.Odometry or None
        Dead-reckoning error of a wall-following run (experiment 3); None for none.
    materials : dict, optional
        Materials to use instead of the named ones, {name: sim.materials.Material} (for
        calibration and ablations); the scene `load` rebuilds uses the named ones.

    Returns
    -------
    Dataset, with values rounded to 0.1 mm / 1e-6 rad (what `load` returns); the readings
    carry the simulated beam's theta0.
    """
    k = _check(experiment)
    spec = EXPERIMENTS[k]
    seed = spec["seed"] if seed is None else int(seed)
    rng = np.random.default_rng(seed)
    scale = 1.0 + float(range_scale_sd) * rng.standard_normal()
    sonar_params = replace(sonar_params, range_scale=scale)
    surfaces = [dict(item, material=materials[item["material"]])
                if materials and item.get("material") in materials else item
                for item in spec["surfaces"]]
    scene = Scene.from_spec(surfaces)
    poses, true_poses, readings = _sonar(scene, spec, rng, sonar_params, follow_params, odometry)
    poses = np.round(poses, LENGTH_DECIMALS)
    poses[:, 2] = np.round(poses[:, 2], ANGLE_DECIMALS)
    true_poses = np.round(true_poses, LENGTH_DECIMALS)
    true_poses[:, 2] = np.round(true_poses[:, 2], ANGLE_DECIMALS)
    pts, pid = _reference_sensor(scene, spec, poses, true_poses, rng, laser_params)
    pts = np.round(pts, LENGTH_DECIMALS)
    readings = _round_readings(readings)
    motion = spec["motion"]
    meta = _jsonable({
        "experiment": k, "name": spec["name"], "seed": seed, "generator_version": GENERATOR_VERSION,
        "surfaces": spec["surfaces"], "motion": motion, "sensors": spec["sensors"],
        "reference": spec["reference"],
        "ring_radius_m": robot.RING_RADIUS, "sonar": sonar_params.as_dict(),
        "materials": {m.name: {"reflectance": m.reflectance, "lobe_rad": m.lobe,
                               "roughness_m": m.roughness} for m in scene.materials},
        "laser": laser_params.as_dict(),
        "wall_following": follow_params.as_dict() if motion["kind"] == "wall_following" else None,
        "odometry": (odometry.as_dict() if odometry is not None and motion["kind"] == "wall_following"
                     else None),
        "range_scale_sd": float(range_scale_sd),
        "pose_error_max_m": float(np.max(np.hypot(*(poses[:, :2] - true_poses[:, :2]).T))),
        "speed_of_sound_m_s": sonar_params.c, "theta0_rad": sonar_params.theta0,
        "n_readings": len(readings), "n_echoes": int(readings.echo.sum()), "n_poses": len(poses),
        "n_laser_points": len(pts),
        "provenance_counts": {p: int((readings.provenance == p).sum())
                              for p in PROVENANCES if p != "unknown"},
        "rounding": {"length_decimals_m": LENGTH_DECIMALS, "angle_decimals_rad": ANGLE_DECIMALS},
    })
    meta = json.loads(json.dumps(meta))        # exactly what a JSON round trip gives
    return Dataset(k, readings, pts, pid, poses, scene, meta, true_poses)


def in_true_frame(dataset: Dataset) -> Dataset:
    """The same readings and laser points placed where the robot really was (its true poses)
    instead of where its odometry says: the maps without their shared pose error."""
    if dataset.true_poses is None:
        raise ValueError("in_true_frame: the dataset has no true poses")
    true, believed = dataset.true_poses, dataset.poses
    r = dataset.readings
    rel = robot.to_believed(r.sensor_xy, believed[r.pose_id], true[r.pose_id])
    los = r.los + (true[r.pose_id, 2] - believed[r.pose_id, 2])
    pid = dataset.laser_pose_id
    laser = robot.to_believed(dataset.laser, believed[pid], true[pid]) if (pid >= 0).all() else dataset.laser
    return replace(dataset, readings=r.replace(rel, los), laser=laser, poses=true)


def _files(directory: Path, k: int) -> dict:
    return {name: directory / f"experiment{k}_{name}.{ext}" for name, ext in
            (("readings", "csv"), ("laser", "csv"), ("poses", "csv"), ("meta", "json"))}


def _write_xy(path, xy, cols, extra=None):
    df = pd.DataFrame(np.asarray(xy), columns=cols)
    if extra:
        for c, v in extra.items():
            df[c] = v
    df.to_csv(path, index=False, lineterminator="\n")


def write(dataset: Dataset, directory) -> list[Path]:
    """Write one dataset's files into `directory` (created if missing)."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    fs = _files(directory, dataset.experiment)
    write_readings(dataset.readings, fs["readings"])
    _write_xy(fs["laser"], dataset.laser, ["x_m", "y_m"], {"pose_id": dataset.laser_pose_id})
    true = dataset.poses if dataset.true_poses is None else dataset.true_poses
    _write_xy(fs["poses"], np.column_stack([dataset.poses, true]),
              ["x_m", "y_m", "heading_rad", "true_x_m", "true_y_m", "true_heading_rad"])
    with open(fs["meta"], "w") as fh:
        json.dump(dataset.meta, fh, sort_keys=True, indent=1)
        fh.write("\n")
    return [fs["readings"], fs["laser"], fs["poses"], fs["meta"]]


def load(experiment, directory=None) -> Dataset:
    """Read an experiment from `data/` (or `directory`), exactly as `generate` made it."""
    k = _check(experiment)
    directory = data_dir() if directory is None else Path(directory)
    fs = _files(directory, k)
    for key in ("readings", "laser", "poses", "meta"):
        if not fs[key].is_file():
            raise FileNotFoundError(f"{fs[key]} is missing: run `make reproduce` (or "
                                    "`tofmap reproduce`) to generate the datasets")
    with open(fs["meta"]) as fh:
        meta = json.load(fh)
    if meta.get("generator_version") != GENERATOR_VERSION:
        raise ValueError(f"{fs['meta']}: made by generator version {meta.get('generator_version')!r}, "
                         f"this is {GENERATOR_VERSION!r}: run `make reproduce` to regenerate")
    readings = read_readings(fs["readings"], theta0=meta["theta0_rad"])
    las = pd.read_csv(fs["laser"])
    table = pd.read_csv(fs["poses"])
    poses = table[["x_m", "y_m", "heading_rad"]].to_numpy(float)
    true = table[["true_x_m", "true_y_m", "true_heading_rad"]].to_numpy(float)
    scene = Scene.from_spec(EXPERIMENTS[k]["surfaces"])
    return Dataset(k, readings, las[["x_m", "y_m"]].to_numpy(float), las["pose_id"].to_numpy(np.int64),
                   poses, scene, meta, true)


__all__ = ["EXPERIMENTS", "PAPER_EXPERIMENTS", "Dataset", "generate", "in_true_frame", "write",
           "load", "poses_of", "survey"]
