"""`tofmap compare MAP_A MAP_B`: every criterion of Barshan (2008) between two map files,
optionally after mapping sonar readings, cropping both maps to the region both sensors
viewed and aligning them."""
from __future__ import annotations

import json
from contextlib import contextmanager
from pathlib import Path

from ..facts import CRITERIA, METHODS
from ..progress import progress
from ..validation import positive
from .common import (EXIT_OK, FORMATTER, UsageError, add_limit_options, add_quiet_option, input_files,
                     naming, note)
from .lidar import add_options as add_lidar_options
from .lidar import lidar_record, run_tiled, table_lines, voxel_size

HELP = """\
Every criterion of Barshan (2008), Section 2, between two point maps: minimin D (eq. 2),
E_mean (3), E_median (6), the directed Hausdorff distances h(A,B), h(B,A) (4), the
Hausdorff distance H (5), the modified Hausdorff distance and, for each --tau, the F-score.

Map files (chosen by extension, or --read-as): .csv .tsv .txt .xyz .dat (2 or 3 columns,
header optional), .npy, .ply (ASCII or binary), ROS map_server .yaml (+ .pgm). With
--method, MAP_A is sonar readings (a sonar log .yaml or a readings CSV), mapped first.

--crop compares only the region both sensors viewed (Section 5): MAP_A keeps the points
inside the laser's field of view from one of its scan poses (MAP_B's NAME_view.csv, written
by bag2laser, or --laser-view); MAP_B keeps the points inside a sonar beam (+-theta0) out to
that firing's first echo r / cos(theta0) + 5 cm, or to the maximum range when it heard
nothing (the readings of --method, or --sonar LOG). --align moves MAP_A onto MAP_B by trimmed
ICP (--trim, default {trim}; the motion is kept only if it lowers the trimmed error, as
metrics.compare(align=True) does) and reports rotation, translation, fitness and trim.

examples:
  tofmap compare sonar.ply laser.ply --pixel 0.01
  tofmap compare map.yaml ground_truth.yaml --tau 0.05 0.1 --format json
  tofmap compare run.yaml laser.csv --method directional --crop --align --pixel 0.01
"""


def add_parser(sub) -> None:
    from ..scoring.align import TRIM
    from .mapping import add_method_options

    c = sub.add_parser("compare", help="every criterion between two map files",
                       description=HELP.format(trim=TRIM), formatter_class=FORMATTER)
    c.add_argument("map_a", metavar="MAP_A", help="the map to score (P in the paper)")
    c.add_argument("map_b", metavar="MAP_B", help="the reference map (Q in the paper)")
    c.add_argument("--pixel", metavar="SIZE",
                   help="pixelize both maps with square pixels of SIZE (file units) and report "
                        "criteria in pixels, as the paper does (it uses 0.01 m)")
    c.add_argument("--method", choices=[m.key for m in METHODS],
                   help="MAP_A is sonar readings (log or CSV): map them with this method first")
    add_method_options(c)
    c.add_argument("--crop", action="store_true",
                   help="crop both maps to the region both sensors viewed (needs sonar readings: "
                        "--method or --sonar)")
    c.add_argument("--sonar", metavar="LOG", help="with --crop: the sonar readings MAP_A was made "
                   "from (a sonar log .yaml or a readings CSV)")
    c.add_argument("--laser-view", metavar="VIEW.csv",
                   help="with --crop: the laser's view (default: MAP_B's NAME_view.csv if present)")
    c.add_argument("--align", action="store_true",
                   help="rigidly align MAP_A to MAP_B (trimmed ICP) before scoring")
    c.add_argument("--trim", metavar="T", help=f"with --align: share of the worst matches ignored "
                   f"at each ICP step, in [0, 1) (default {TRIM}; must exceed the outlier share)")
    c.add_argument("--tau", metavar="T", nargs="+", default=[],
                   help="distance threshold(s) for the F-score, in the output units")
    c.add_argument("--format", default="table", choices=("table", "json", "csv"),
                   help="output format (default: table)")
    c.add_argument("--plot", metavar="OUT.png",
                   help="write a figure: both maps coloured by error, and the distance CDFs")
    c.add_argument("--read-as", metavar="FMT", nargs="+",
                   help="file format of both maps, or of MAP_A and MAP_B: text, npy, ply, rosmap")
    c.add_argument("--dims", type=int, choices=(2, 3),
                   help="2: drop z of 3-D maps (floor-plane projection); 3: require 3-D maps")
    add_limit_options(c)
    add_lidar_options(c)                     # --voxel, --engine, --scheduler
    add_quiet_option(c)
    c.set_defaults(run=run)


def _trim(value):
    """--trim as a number in [0, 1), or None when not given (`align_maps` owns the default)."""
    if value is None:
        return None
    try:
        t = float(value)
    except ValueError:
        raise UsageError(f"--trim must be a number in [0, 1), got {value!r}") from None
    if not 0.0 <= t < 1.0:
        raise UsageError(f"--trim must lie in [0, 1), got {value!r}")
    return t


def _views(args, readings, max_range, path_b):
    """(the sonar's view, the laser's view or None) for --crop."""
    from ..io import laserscan
    from ..scoring import views
    from .mapping import load_readings

    if readings is None:
        if args.sonar is None:
            raise UsageError("--crop: needs the sonar readings: give --method (MAP_A is then the "
                             "readings) or --sonar LOG")
        readings, max_range = load_readings(args.sonar, args, no_echo="mark")
    if max_range is None:
        raise UsageError("--crop: the sonar's maximum range is unknown (the readings give no "
                         "max_range): give --max-range")
    sonar = views.sonar_view(readings, max_range)
    view_file = Path(args.laser_view) if args.laser_view else laserscan.view_path(path_b)
    if args.laser_view is None and not view_file.is_file():
        note(f"--crop: no laser view ({view_file.name}) beside {path_b}: the reference is taken as "
             "a survey of the whole scene, and only it is cropped (to the sonar's view)")
        return sonar, None
    table = laserscan.read_view(view_file)
    poses = table[["x", "y", "theta"]].to_numpy(float)
    return sonar, views.fov_view(poses, table["angle_min"].to_numpy(), table["angle_max"].to_numpy())


@contextmanager
def _crop_errors():
    try:
        yield
    except ValueError as exc:
        raise ValueError(f"--crop: {exc}") from None


def _guard(path_a, path_b):
    """What names the files (and the option) in the errors of each step of the pipeline."""
    steps = {"crop": _crop_errors, "align": lambda: naming(path_a, path_b),
             "voxel map": lambda: naming(path_a), "voxel reference": lambda: naming(path_b),
             "pixelize map": lambda: naming(path_a), "pixelize reference": lambda: naming(path_b),
             "compare": lambda: naming(path_a, path_b)}
    return lambda step: steps[step]()


def compare_maps(path_a, path_b, pixel=None, align=False, taus=(), read_as=None, dims=None,
                 args=None):
    """Read two map files (MAP_A mapped from readings with ``args.method``) and compute every
    criterion, after the crop and the alignment the options ask for; returns
    (record, P, Q, errors).

    `record` is a dict with every criterion of `facts.CRITERIA` under its key (`MapErrors.as_dict`),
    ``f_score`` (a list of {tau, f, precision, recall}), the file names, raw point counts
    (``points_a``, ``points_b``), ``units``, ``pixel_size``, ``crop`` and ``alignment``.
    """
    from .. import io
    from ..io.files import shown
    from ..scoring.evaluate import evaluate
    from ..validation import as_point_pair
    from .mapping import load_readings, map_readings, method_params

    method = getattr(args, "method", None)
    crop = bool(getattr(args, "crop", False))
    fmts = list(read_as or [None])
    if len(fmts) > 2:
        raise UsageError(f"--read-as: give one format for both maps or one for each, got {len(fmts)}")
    fa, fb = fmts[0], fmts[-1]
    pixel = None if pixel is None else positive(pixel, "--pixel")
    taus = [positive(t, "--tau") for t in taus]
    trim = _trim(getattr(args, "trim", None)) if align else None
    if not align and getattr(args, "trim", None) is not None:
        raise UsageError("--trim: applies with --align")
    readings = max_range = None
    counts = {}
    # three steps: the map (read, or made from readings), the reference, the scoring
    with progress(3, "compare", "step") as bar:
        if method:
            params = method_params(method, args.param)
            readings, max_range = load_readings(path_a, args, no_echo="mark", counts=counts)
            A = map_readings(readings, method, params, path_a)
            if dims == 3:
                raise UsageError("--dims 3: a sonar map is 2-D")
        else:
            A = io.read_map(path_a, fa, dims)
        bar.update()
        B = io.read_map(path_b, fb, dims)
        bar.update()
        names = (shown(path_a), shown(path_b))
        A, B = as_point_pair(A, B, names=names)
        views = (None, None)
        if crop:
            if A.shape[1] != 2:
                raise UsageError("--crop: works on 2-D maps (use --dims 2)")
            views = _views(args, readings, max_range, Path(path_b))
        read_a, read_b = int(len(A)), int(len(B))
        voxel = voxel_size(getattr(args, "voxel", None))
        ev = evaluate(A, B, p_view=views[0], q_view=views[1],
                      align=align and ({} if trim is None else {"trim": trim}),
                      voxel=voxel, pixel_size=pixel, names=names, guard=_guard(path_a, path_b))
        bar.update()
    if ev.alignment is not None:
        for text in ev.alignment.warnings:
            note(text)
    alignment = None if ev.alignment is None else ev.alignment.summary()
    if alignment is not None:
        # the criteria without the motion, on the same cropped maps: what --align changed
        plain = evaluate(ev.map_points, ev.reference_points, voxel=voxel, pixel_size=pixel,
                         names=names, guard=_guard(path_a, path_b))
        alignment["criteria_before"] = {c.key: plain.errors.as_dict()[c.key] for c in CRITERIA}
    cropped = ({"dropped_a": ev.dropped_p, "dropped_b": ev.dropped_q,
                "laser_view": views[1] is not None} if crop else None)
    A, B, P, Q, errors = ev.map_points, ev.reference_points, ev.P, ev.Q, ev.errors
    record = {"map_a": str(path_a), "map_b": str(path_b), "method": method,
              "readings": counts or None, "read_a": read_a, "read_b": read_b,
              "points_a": int(len(A)), "points_b": int(len(B)),
              "units": "pixels" if pixel else "file units", "pixel_size": pixel,
              "cropped": crop, "crop": cropped, "aligned": bool(align), "alignment": alignment}
    record.update(lidar_record(args))        # the voxel size and the engine, in every output
    record.update(errors.as_dict())
    record["f_score"] = [{"tau": t, **errors.f_score(t)._asdict()} for t in taus]
    return record, P, Q, errors


def _unit(rec) -> str:
    return "px" if rec["pixel_size"] else "file units"


def _compared(rec, n) -> str:
    if rec["pixel_size"]:
        return f"{n} distinct pixels of {rec['pixel_size']:g} compared"
    return f"{n} points compared" + (" (voxel centroids)" if rec.get("voxel_size") else "")


def alignment_lines(rec) -> list[str]:
    """What --align did: its motion (in file units, and in pixels with --pixel), and which
    criteria it improved and which it worsened, by how much (it minimises the trimmed error,
    not any criterion)."""
    al, unit = rec["alignment"], _unit(rec)
    move = ", ".join(f"{v:.6g}" for v in al["translation"])
    if rec["pixel_size"]:
        move += " file units = " + ", ".join(f"{v / rec['pixel_size']:.3g}" for v in al["translation"]) + " px"
    else:
        move += " file units"
    lines = [f"A aligned to B by trimmed ICP (trim {al['trim']:g}): rotation {al['rotation_deg']:.4f} deg, "
             f"translation ({move}), fitness {al['fitness']:.3f} (share of A within the inlier distance)"]
    if not al["accepted"]:
        lines.append("  the motion did not lower the trimmed error (ICP's criterion): motion rejected, A kept "
                     "in place")
        return lines
    lines.append(f"  the motion lowered the trimmed error (ICP's criterion, file units) from "
                 f"{al['trimmed_error_before']:.4g} to {al['trimmed_error_after']:.4g}; against no motion:")
    better, worse, same = [], [], []
    for c in CRITERIA:
        label, before, after = c.label_for("A", "B"), al["criteria_before"][c.key], rec[c.key]
        text = f"{label} {before:.4g} -> {after:.4g} {unit}"
        if after < before:
            better.append(text)
        elif after > before:
            worse.append(text)
        else:  # the label whole: "minimin D" and "modified Hausdorff" hold spaces
            same.append(label)
    lines.append(f"  improved: {'; '.join(better) or 'none'}")
    lines.append(f"  worsened: {'; '.join(worse) or 'none'}")
    if same:
        lines.append(f"  unchanged: {'; '.join(same)}")
    return lines


def format_table(rec) -> str:
    unit = rec["units"] + (f" of {rec['pixel_size']:g}" if rec["pixel_size"] else "")
    made = "points read"
    if rec.get("method"):
        made = f"map points, mapped by {rec['method']}"
        if rec.get("readings"):
            made += f" from {rec['readings']['out']} readings"
    crop = rec.get("crop") or {}
    lines = []
    for side, other, n, dropped_key in (("a", "the laser's", "n_p", "dropped_a"),
                                        ("b", "the sonar's", "n_q", "dropped_b")):
        parts = [f"{rec['read_' + side]} {made if side == 'a' else 'points read'}"]
        if crop:
            parts.append(f"{crop[dropped_key]} outside {other} view, {rec['points_' + side]} kept")
        parts.append(_compared(rec, rec[n]))
        lines.append(f"{side.upper()}: {rec['map_' + side]}  ({'; '.join(parts)})")
    lines.append(f"units: {unit}")
    if crop and not crop["laser_view"]:
        lines.append("cropped to the common view: no laser view, A not cropped")
    if rec["alignment"]:
        lines += alignment_lines(rec)
    lines.append("")
    width = 24
    short = _unit(rec)
    for c in CRITERIA:
        lines.append(f"{c.label_for('A', 'B'):<{width}}{rec[c.key]:>14.6g} {short:<10} {c.equation}")
    for fs in rec["f_score"]:
        name = f"F-score (tau {fs['tau']:g})"
        lines.append(f"{name:<{width}}{fs['f']:>14.6g}   tau in {short}: precision {fs['precision']:.4f},"
                     f" recall {fs['recall']:.4f}")
    return "\n".join(lines)


def format_csv(rec) -> str:
    """One header line and one row: easy to append the runs of many map pairs."""
    import csv
    import io as _io

    row = {k: v for k, v in rec.items() if k not in ("f_score", "alignment", "crop", "readings")}
    if rec.get("crop"):
        row["dropped_a"], row["dropped_b"] = rec["crop"]["dropped_a"], rec["crop"]["dropped_b"]
    if rec["alignment"]:
        al = rec["alignment"]
        row["rotation_deg"] = al["rotation_deg"]
        for axis, v in zip("xyz", al["translation"]):
            row[f"translation_{axis}"] = v
        row.update(fitness=al["fitness"], trim=al["trim"], align_accepted=al["accepted"])
    for fs in rec["f_score"]:
        for k in ("f", "precision", "recall"):
            row[f"{'f_score' if k == 'f' else k}@{fs['tau']:g}"] = fs[k]
    buf = _io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(row), lineterminator="\n")
    w.writeheader()
    w.writerow({k: ("" if v is None else repr(v) if isinstance(v, float) else v) for k, v in row.items()})
    return buf.getvalue().rstrip("\n")


def _write_plot(plan, path, P, Q, errors, labels, unit):
    import matplotlib.pyplot as plt

    from ..plotting import write_figure
    from ..plotting.maps import comparison_figure

    with naming(path):
        fig = comparison_figure(P, Q, errors, labels=labels, unit=unit)
    try:
        with plan.write({path: ".png"}) as temps:
            write_figure(fig, temps[path])
    finally:
        plt.close(fig)


def run(args) -> int:
    plan = None
    if args.plot:  # check the target before the work, so a bad name fails fast
        from ..io.files import OutputPlan

        path = Path(args.plot)
        if path.suffix.lower() != ".png":
            raise UsageError(f"--plot: {path}: the figure is written as PNG, name a .png file")
        plan = OutputPlan(tuple(input_files(args.map_a, args.map_b, args.sonar, args.laser_view)))
        plan.add(path)
        plan.check()
    rec = run_tiled(args)                     # the tiled path, when the maps' size asks for it
    if rec is None:
        rec, P, Q, errors = compare_maps(args.map_a, args.map_b, args.pixel, args.align, args.tau,
                                         args.read_as, args.dims, args)
    if args.plot:
        _write_plot(plan, Path(args.plot), P, Q, errors,
                    (Path(args.map_a).name, Path(args.map_b).name),
                    "pixels" if args.pixel else "file units")
    if args.format == "json":
        print(json.dumps(rec, indent=2))
    elif args.format == "csv":
        print(format_csv(rec))
    else:
        print(format_table(rec) + table_lines(rec))
    return EXIT_OK
