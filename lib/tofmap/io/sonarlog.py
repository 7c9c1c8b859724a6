"""Real robots' sonar logs -> `Readings` (world-frame sensor positions and lines of sight).

A time-of-flight reading only means something with the transducer's position and line of
sight (Section 3 of Barshan 2008); a robot logs instead its poses, where each transducer is
mounted, and raw ranges. The documented log format (docs/file_formats.md) is a small YAML
manifest naming three CSV tables:

    poses.csv      t, x, y, theta           robot pose in the world (m, rad) at time t (s)
    mountings.csv  sensor_id, x, y, angle   transducer pose in the robot frame (m, rad)
    ranges.csv     t, sensor_id, range      raw range (m) of one firing at time t

`to_readings` (`tofmap.io.sonartables`, re-exported here with the tables' checks) puts each
firing at the robot pose interpolated at its time, transforms the mounting to the world
frame, and

- drops readings at the "no echo" maximum (`max_range`; +inf too, as ROS REP 117 says) or keeps
  them marked ``echo=False`` (`no_echo="mark"`), as `Readings` records no-echo firings;
- optionally drops a repeated unchanged value of one transducer (a driver re-publishing its
  last reading): `drop_repeats=True`;
- drops firings outside the logged pose times (their pose is unknown), or raises (`strict`).

`tofmap.io.rosbag.read_rosbag` reads the same three things from a ROS 1 or ROS 2 bag.

The examples write and read the small log of `tofmap.io.sonartables`: a robot facing a wall
1 m away, one transducer 0.2 m ahead of its centre, echoes at 0.8 m and one no-echo 6.5 m.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from ..readings import Readings, half_angle
from ..validation import FormatError, brief, flag, whole_number
from .files import OutputPlan, existing, shown
from .readings_csv import read_readings
from .yamlsafe import read_yaml
from .sonartables import (MOUNTING_COLUMNS, POSE_COLUMNS, RANGE_COLUMNS, _table, check_tables,
                          interpolate_poses, to_readings)
from .text import read_table

#: The manifest's ``format`` value and version.
LOG_FORMAT = "tofmap-sonar-log"
LOG_VERSION = 1
_UNITS = {"m": 1.0, "cm": 0.01, "mm": 0.001}
_ANGLES = {"rad": 1.0, "deg": np.pi / 180.0}


# -- the log on disk -------------------------------------------------------------------
@dataclass(frozen=True)
class SonarLog:
    """A sonar log: its three tables and the manifest's options (see `read_log`).

    See Also
    --------
    read_log : reads one from disk; `rosbag.read_sonar_bag` from a ROS bag.
    write_log : writes one.

    Examples
    --------
    >>> poses = pd.DataFrame({"t": [0.0, 1.0, 2.0], "x": [0.0, 0.1, 0.2], "y": 0.0, "theta": np.pi / 2})
    >>> mountings = pd.DataFrame({"sensor_id": [0], "x": [0.2], "y": [0.0], "angle": [0.0]})
    >>> ranges = pd.DataFrame({"t": [0.5, 1.0, 1.5, 2.5], "sensor_id": 0, "range": [0.8, 0.8, 6.5, 0.8]})
    >>> log = SonarLog(poses, mountings, ranges, max_range=6.5, options={"no_echo": "mark"})
    >>> len(log.to_readings()), len(log.to_readings(no_echo="drop"))
    (3, 2)
    """

    poses: pd.DataFrame
    mountings: pd.DataFrame
    ranges: pd.DataFrame
    max_range: float | None = None
    options: dict = field(default_factory=dict)
    source: str = "log"

    def to_readings(self, **overrides) -> Readings:
        """`to_readings` with the manifest's options, any of them overridden by keyword."""
        kw = {"no_echo": "drop", "drop_repeats": False, "interpolation": "linear", "strict": False,
              "theta0": None}
        kw.update({k: v for k, v in self.options.items() if k in kw})
        kw.update(overrides)
        max_range = kw.pop("max_range", self.max_range)
        return to_readings(self.poses, self.mountings, self.ranges, max_range, source=self.source, **kw)


def _read_csv(path, what, manifest) -> pd.DataFrame:
    if "\0" not in str(path) and not path.exists():
        raise FileNotFoundError(f"{shown(path)}: no such file (the {what} table named in "
                                f"{shown(manifest)})")
    return read_table(path, f"{what} table")


def _option(meta, key, path, convert):
    try:
        return convert(meta[key])
    except (TypeError, ValueError):
        raise FormatError(f"{shown(path)}: {key} must be a number, got {brief(meta[key])}") from None


def read_log(path) -> SonarLog:
    """Read a sonar log from its YAML manifest (format documented in docs/file_formats.md).

    Manifest keys: ``format: tofmap-sonar-log``, ``version: 1``, ``poses``, ``mountings``,
    ``ranges`` (CSV file names, relative to the manifest), ``max_range`` (the no-echo value,
    in the range unit), optional ``range_unit`` (m, cm, mm), ``angle_unit`` (rad, deg),
    ``no_echo``, ``drop_repeats``, ``interpolation``, ``strict``, ``theta0`` (the beam's
    half-angle, in the angle unit; see `to_readings`), ``robot`` (a preset's name, kept as a
    record of where the mountings came from).
    Units are converted here: the tables of the returned `SonarLog` are in m and rad. Every
    value is checked: ``version: abc``, ``drop_repeats: maybe`` or ``interpolation: cubic``
    is a FormatError naming the manifest.

    See Also
    --------
    write_log : the other way.
    load_readings : the readings of a log (or a readings CSV) in one call.

    Examples
    --------
    A log written in millimetres and degrees reads back in metres and radians:

    >>> import tempfile
    >>> poses = pd.DataFrame({"t": [0.0, 1.0, 2.0], "x": [0.0, 0.1, 0.2], "y": 0.0, "theta": np.pi / 2})
    >>> mountings = pd.DataFrame({"sensor_id": [0], "x": [0.2], "y": [0.0], "angle": [0.0]})
    >>> ranges = pd.DataFrame({"t": [0.5, 1.0, 1.5, 2.5], "sensor_id": 0, "range": [0.8, 0.8, 6.5, 0.8]})
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = write_log(Path(tmp) / "run.yaml", poses.assign(theta=90.0), mountings,
    ...                      ranges.assign(range=1000 * ranges["range"]), max_range=6500,
    ...                      range_unit="mm", angle_unit="deg")
    ...     log = read_log(path)
    >>> log.max_range, log.ranges["range"].tolist()
    (6.5, [0.8, 0.8, 6.5, 0.8])
    >>> log.to_readings().los_points.round(4).tolist()
    [[0.05, 1.0], [0.1, 1.0]]
    """
    path = Path(path)
    meta = read_yaml(path, "YAML manifest")
    if meta.get("format") != LOG_FORMAT:
        raise FormatError(f"{shown(path)}: not a sonar log manifest (expected 'format: {LOG_FORMAT}')")
    version = whole_number(meta.get("version", LOG_VERSION), f"{shown(path)}: version")
    if version != LOG_VERSION:
        raise FormatError(f"{shown(path)}: sonar log version {version} is not supported (1 is)")
    missing = [k for k in ("poses", "mountings", "ranges") if k not in meta]
    if missing:
        raise FormatError(f"{shown(path)}: the manifest lacks {', '.join(missing)}")
    range_unit, angle_unit = meta.get("range_unit", "m"), meta.get("angle_unit", "rad")
    for key, unit, units in (("range_unit", range_unit, _UNITS), ("angle_unit", angle_unit, _ANGLES)):
        if not isinstance(unit, str) or unit not in units:  # (a list is no key of a dict)
            raise FormatError(f"{shown(path)}: unknown {key} {brief(unit)}; use one of {list(units)}")
    tables = {}
    for what, cols in (("poses", POSE_COLUMNS), ("mountings", MOUNTING_COLUMNS), ("ranges", RANGE_COLUMNS)):
        if not isinstance(meta[what], str) or not meta[what].strip():
            raise FormatError(f"{shown(path)}: {what} must name a CSV file, got {brief(meta[what])}")
        csv = path.parent / meta[what]
        tables[what] = _table(_read_csv(csv, what, path), cols, shown(csv))
    scale, ascale = _UNITS[range_unit], _ANGLES[angle_unit]
    tables["poses"]["theta"] *= ascale
    tables["mountings"]["angle"] *= ascale
    tables["ranges"]["range"] *= scale  # the mounting offsets are in metres
    max_range = None
    if meta.get("max_range") is not None:
        max_range = _option(meta, "max_range", path, float) * scale
        if not (np.isfinite(max_range) and max_range > 0):
            raise FormatError(f"{shown(path)}: max_range must be a finite number > 0, got "
                              f"{brief(meta['max_range'])}")
    options = {}
    for key in ("drop_repeats", "strict"):
        if key in meta:
            options[key] = flag(meta[key], f"{shown(path)}: {key}")
    for key, allowed in (("no_echo", ("drop", "mark")), ("interpolation", ("linear", "previous"))):
        if key in meta:
            if not isinstance(meta[key], str) or meta[key] not in allowed:
                raise FormatError(f"{shown(path)}: {key} must be one of {list(allowed)}, got "
                                  f"{brief(meta[key])}")
            options[key] = meta[key]
    if meta.get("theta0") is not None:
        options["theta0"] = half_angle(_option(meta, "theta0", path, float) * ascale,
                                       f"{shown(path)}: theta0")
    return SonarLog(tables["poses"], tables["mountings"], tables["ranges"], max_range, options,
                    shown(path))


def _names_tables(manifest: Path, table: Path) -> bool:
    """Is `table` one of the tables that the existing sonar-log manifest names? (Then a new
    log written there replaces it; any other file of that name is kept.)"""
    try:
        meta = read_yaml(manifest)
    except (ValueError, OSError):
        return False
    if meta.get("format") != LOG_FORMAT:
        return False
    return any(isinstance(meta.get(k), str) and (manifest.parent / meta[k]).resolve() == table.resolve()
               for k in ("poses", "mountings", "ranges"))


def log_outputs(path, inputs=()) -> OutputPlan:
    """The four files of a sonar log (NAME.yaml and its three NAME_*.csv tables), as a plan:
    an existing table is replaced only when the existing NAME.yaml names it.

    Examples
    --------
    >>> [target.name for target, *_ in log_outputs("logs/run.yaml").targets]
    ['run.yaml', 'run_poses.csv', 'run_mountings.csv', 'run_ranges.csv']
    """
    path = Path(path)
    if path.suffix.lower() not in (".yaml", ".yml"):
        raise FormatError(f"{shown(path)}: a sonar log is written as NAME.yaml")
    need_yaml(path)  # before any work: the manifest cannot be written without it
    plan = OutputPlan(tuple(inputs))
    plan.add(path)
    for what in ("poses", "mountings", "ranges"):
        plan.add(path.parent / f"{path.stem}_{what}.csv", named=False,
                 belongs=lambda t: _names_tables(path, t), label=f"the log {shown(path)}")
    return plan


def write_log(path, poses, mountings, ranges, max_range: float | None = None, inputs=(),
              **options) -> Path:
    """Write a sonar log: the manifest `path` (``NAME.yaml``) and NAME_poses.csv,
    NAME_mountings.csv, NAME_ranges.csv beside it (m, rad). `options` go into the manifest.

    The tables are checked (`check_tables`) and the four files (`log_outputs`) before any is
    written; then all four are written together, or none.

    See Also
    --------
    read_log : the other way.

    Examples
    --------
    >>> import tempfile
    >>> poses = pd.DataFrame({"t": [0.0, 1.0, 2.0], "x": [0.0, 0.1, 0.2], "y": 0.0, "theta": np.pi / 2})
    >>> mountings = pd.DataFrame({"sensor_id": [0], "x": [0.2], "y": [0.0], "angle": [0.0]})
    >>> ranges = pd.DataFrame({"t": [0.5, 1.0, 1.5, 2.5], "sensor_id": 0, "range": [0.8, 0.8, 6.5, 0.8]})
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = write_log(Path(tmp) / "run.yaml", poses, mountings, ranges, max_range=6.5)
    ...     print(sorted(p.name for p in Path(tmp).iterdir()))
    ...     print(path.read_text(), end="")
    ['run.yaml', 'run_mountings.csv', 'run_poses.csv', 'run_ranges.csv']
    format: tofmap-sonar-log
    version: 1
    poses: run_poses.csv
    mountings: run_mountings.csv
    ranges: run_ranges.csv
    max_range: 6.5
    range_unit: m
    angle_unit: rad
    """
    path = Path(path)
    plan = log_outputs(path, inputs).check()
    yaml = need_yaml(path)
    poses, mountings, ranges = (_table(df, cols, f"{shown(path)}: {what}") for df, cols, what in (
        (poses, POSE_COLUMNS, "poses"), (mountings, MOUNTING_COLUMNS, "mountings"),
        (ranges, RANGE_COLUMNS, "ranges")))
    units = {"range_unit": "m", "angle_unit": "rad", **options}
    if units["range_unit"] not in _UNITS or units["angle_unit"] not in _ANGLES:
        raise FormatError(f"{shown(path)}: unknown range_unit or angle_unit in {units}")
    a, r = _ANGLES[units["angle_unit"]], _UNITS[units["range_unit"]]
    check_tables(poses.assign(theta=poses["theta"] * a), mountings.assign(angle=mountings["angle"] * a),
                 ranges.assign(range=ranges["range"] * r), shown(path))
    frames, names = {}, {}
    for what, df, cols in (("poses", poses, POSE_COLUMNS), ("mountings", mountings, MOUNTING_COLUMNS),
                           ("ranges", ranges, RANGE_COLUMNS)):
        if what != "ranges":
            df = df[list(cols)]
        if "sensor_id" in df.columns:
            df = df.assign(sensor_id=df["sensor_id"].astype(np.int64))
        names[what] = f"{path.stem}_{what}.csv"
        frames[path.parent / names[what]] = df
    meta = {"format": LOG_FORMAT, "version": LOG_VERSION, **names}
    if max_range is not None:
        meta["max_range"] = float(max_range)
    meta.update(units)
    with plan.write() as temps:
        for target, df in frames.items():
            df.to_csv(temps[target], index=False, lineterminator="\n")
        temps[path].write_text(yaml.safe_dump(meta, sort_keys=False))
    return path


def need_yaml(path):
    from .files import need

    return need("yaml", path)


def load_readings(path, max_range: float | None = None, **overrides) -> Readings:
    """Readings from a sonar log manifest (``.yaml``/``.yml``) or a readings CSV.

    `max_range` (m) marks readings at or beyond it as no echo, overriding a log's own.

    See Also
    --------
    read_log : the log itself, with its tables and options (a log's readings: its example).
    readings_csv.read_readings : the readings CSV.

    Examples
    --------
    A readings CSV whose sensor reports 6.5 m when it hears nothing:

    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = Path(tmp) / "r.csv"
    ...     _ = path.write_text("sensor_x,sensor_y,los_rad,range_m\\n0,0,0,1.5\\n0,0,1,6.5\\n")
    ...     everything, marked = load_readings(path), load_readings(path, max_range=6.5)
    >>> everything.echo.tolist(), marked.echo.tolist(), marked.echoes().los_points.tolist()
    ([True, True], [True, False], [[1.5, 0.0]])
    """
    path = Path(path)
    if path.suffix.lower() in (".yaml", ".yml"):
        if max_range is not None:
            overrides["max_range"] = max_range
        return read_log(path).to_readings(**overrides)
    existing(path)
    if overrides:
        raise FormatError(f"{shown(path)}: {', '.join(sorted(overrides))} apply to a sonar log "
                          "(.yaml), not a readings CSV")
    return read_readings(path, max_range=max_range)


__all__ = ["LOG_FORMAT", "LOG_VERSION", "POSE_COLUMNS", "MOUNTING_COLUMNS", "RANGE_COLUMNS",
           "SonarLog", "check_tables", "interpolate_poses", "to_readings", "read_log",
           "write_log", "log_outputs", "load_readings"]
