"""`tofmap map READINGS --method M`: one of the paper's three mapping methods on sonar readings."""
from __future__ import annotations

import inspect
import sys
from pathlib import Path

from .. import facts, mapping
from ..facts import METHODS
from .common import (EXIT_OK, FORMATTER, UsageError, add_limit_options, add_quiet_option,
                     add_repeat_options, input_files, note)

HELP = """\
Run one of the paper's three mapping methods (Section 3) on sonar readings and write the
map points (metres). Input: a readings CSV with columns sensor_x, sensor_y, los_rad,
range_m (optional echo, pose_id, sensor_id, provenance; other columns ignored), or a sonar
log manifest (.yaml: robot poses, transducer mountings, raw ranges; docs/file_formats.md).
Readings at or beyond --max-range (the sensor's no-echo value) are not mapped.

examples:
  tofmap map readings.csv --method point_marking --max-range 6.5 --out pm.csv
  tofmap map run.yaml --method directional --param tau=3 --out dm.ply
"""


def add_parser(sub) -> None:
    p = sub.add_parser("map", help="map sonar readings with one of the paper's methods",
                       description=HELP, formatter_class=FORMATTER)
    p.add_argument("readings", metavar="READINGS", help="readings CSV or sonar log manifest (.yaml)")
    p.add_argument("--method", required=True, choices=[m.key for m in METHODS],
                   help="mapping method")
    add_method_options(p)
    p.add_argument("--out", metavar="MAP", help="write the map here (.csv .tsv .txt .npy .ply "
                   ".yaml); default: CSV on standard output")
    add_limit_options(p)
    add_quiet_option(p)
    p.set_defaults(run=run)


def add_method_options(p) -> None:
    """--param, --max-range, --drop-repeats/--keep-repeats: shared with `compare --method`."""
    p.add_argument("--param", metavar="NAME=VALUE", action="append", default=[],
                   help="a parameter of the method (e.g. theta0=0.2129, tau=2), repeatable")
    p.add_argument("--max-range", metavar="M",
                   help="the sensor's no-echo value, m: readings at or beyond it are no echo "
                        "(default: a log's max_range; none for a readings CSV)")
    add_repeat_options(p, "sonar log: drop a transducer's repeated unchanged reading",
                       "sonar log: keep them even when the log says to drop them")


def _param(text):
    name, sep, value = text.partition("=")
    if not sep or not name.strip():
        raise UsageError(f"--param: expected NAME=VALUE, got {text!r}")
    value = value.strip()
    for conv in (int, float):
        try:
            return name.strip(), conv(value)
        except ValueError:
            pass
    return name.strip(), value


def method_params(method_key: str, texts) -> dict:
    """--param NAME=VALUE options checked against the method's signature."""
    params = dict(_param(p) for p in texts)
    accepted = set(inspect.signature(mapping.METHODS[facts.method(method_key).key]).parameters) - {"readings"}
    unknown = sorted(set(params) - accepted)
    if unknown:
        raise UsageError(f"--param: {method_key} has no parameter {', '.join(unknown)}"
                         f" (it has {', '.join(sorted(accepted))})")
    return params


def load_readings(path, args, no_echo: str = "drop", counts: dict | None = None):
    """(Readings, the no-echo value or None) from a readings CSV or a sonar log, with the
    --max-range and --drop-repeats/--keep-repeats options; `counts` is filled with the
    readings in, dropped by each rule and out (`sonartables.to_readings`'s report)."""
    from ..io import sonarlog
    from ..io.files import existing
    from ..io.readings_csv import read_readings
    from ..validation import positive

    path = Path(path)
    max_range = None if args.max_range is None else positive(args.max_range, "--max-range")
    if path.suffix.lower() in (".yaml", ".yml"):
        log = sonarlog.read_log(path)
        overrides = {"no_echo": no_echo}
        if args.drop_repeats or args.keep_repeats:
            overrides["drop_repeats"] = bool(args.drop_repeats)
        if max_range is not None:
            overrides["max_range"] = max_range
        readings = log.to_readings(**overrides, report=counts)
        if counts is not None:
            counts["drop_repeats"] = overrides.get("drop_repeats", log.options.get("drop_repeats", False))
        return readings, max_range if max_range is not None else log.max_range
    if args.drop_repeats or args.keep_repeats:
        raise UsageError(f"--drop-repeats/--keep-repeats: {path}: apply to a sonar log (.yaml), "
                         "not a readings CSV")
    existing(path)
    readings = read_readings(path, max_range=max_range)
    out = readings if no_echo == "mark" else readings.echoes()
    if counts is not None:
        counts.update({"in": len(readings), "no_echo": len(readings) - len(out), "out": len(out)})
    return out, max_range


def counts_note(source, counts: dict, max_range) -> str:
    """One line: the readings in, dropped by each rule, and mapped.

    Examples
    --------
    >>> print(counts_note("run.yaml", {"in": 1592, "repeats": 1228, "no_echo": 30,
    ...                                "outside_poses": 2, "out": 332}, 5.0))
    run.yaml: 1592 readings in; dropped: 1228 repeats of their transducer's previous value (drop_repeats), 30 no echo (range >= 5 m), 2 outside the pose times; 332 readings mapped
    """
    rules = (("repeats", "repeats of their transducer's previous value (drop_repeats)"),
             ("no_echo", "no echo (range >= {} m)".format(f"{max_range:g}") if max_range is not None
              else "no echo (echo = 0, or an infinite range)"),
             ("outside_poses", "outside the pose times"))
    dropped = [f"{counts[k]} {text}" for k, text in rules if counts.get(k)]
    return (f"{source}: {counts['in']} readings in; dropped: {', '.join(dropped) or 'none'}; "
            f"{counts['out']} readings mapped")


def map_readings(readings, method_key: str, params: dict, source) -> object:
    """The map points (N, 2) of a method on readings; an empty or non-finite map is an error."""
    import numpy as np

    from ..io.files import shown
    from ..validation import as_points

    method = mapping.METHODS[facts.method(method_key).key]
    try:
        points = method(readings, **params)
    except (ValueError, TypeError) as exc:
        # the file, then the method once: its own messages may already start with its name
        text = str(exc).removeprefix(f"{method_key}: ")
        raise ValueError(f"{shown(source)}: {method_key}: {text}") from None
    if not len(points):
        # an empty map is a result, but not a map file: say so the same way with or without --out
        raise ValueError(f"{shown(source)}: {method_key} kept no map point from {len(readings)} "
                         "readings (e.g. no arc reached the vote threshold)")
    if not np.isfinite(points).all():
        raise ValueError(f"{shown(source)}: {method_key} gave points at infinity; are the readings "
                         "in metres?")
    return as_points(points, name=shown(source))


def run(args) -> int:
    from .. import io

    params = method_params(args.method, args.param)
    path = Path(args.readings)
    plan = io.output_plan(args.out, inputs=input_files(path)) if args.out else None  # fail before the work
    counts = {}
    readings, max_range = load_readings(path, args, counts=counts)
    if max_range is None and path.suffix.lower() not in (".yaml", ".yml") and len(readings):
        import numpy as np

        top = float(np.max(readings.range))
        if np.sum(readings.range == top) >= 10 and np.mean(readings.range == top) > 0.05:
            note(f"{path}: {np.mean(readings.range == top):.0%} of the readings have the range "
                 f"{top:g} m, a sensor's no-echo value? give --max-range {top:g} not to map them")
    note(counts_note(path, counts, max_range))
    points = map_readings(readings, args.method, params, path)
    if args.out:
        plan.check()
        io.write_map(args.out, points)
        print(f"{args.method}: {len(points)} map points from {len(readings)} readings -> {args.out} "
              "(x, y in m)")
    else:
        import pandas as pd

        sys.stdout.write(pd.DataFrame(points, columns=["x", "y"]).to_csv(index=False, lineterminator="\n"))
    return EXIT_OK
