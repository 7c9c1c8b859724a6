"""`tofmap rank REF MAP ...`: several maps against one reference, each criterion with its
bootstrap interval, metric and pixelised side by side, and whether the ranking is settled."""
from __future__ import annotations

import json
from pathlib import Path

from ..facts import METHODS
from ..validation import positive
from .common import EXIT_OK, FORMATTER, UsageError, add_limit_options, add_repeat_options, naming
from .common import add_quiet_option, whole_number

HELP = """\
Score several maps against one reference and rank them, with the spread of each score: for
every map, E_mean (eq. 3) and E_median (eq. 6) with a bootstrap interval (B resamples of
both maps' points, seeded; tofmap.scoring.bootstrap), both directed terms (map to reference:
how far the map's points lie from it; reference to map: how much of it the map misses), the
directed Hausdorff distances and the F-score at --tau. Every value is given in the file's
units and in pixels of --pixel side by side: pixelising merges the points that share a
pixel, so a dense laser reference counts each pixel of wall once instead of once per laser
point, and the values differ (docs/file_formats.md). The maps are then ranked by each
criterion, and two maps whose intervals overlap are said to be not separated.

The maps: files (MAP ...), and/or the sonar readings of --sonar mapped by each --method
(default all three). --crop compares only the region both sensors viewed, as `tofmap
compare --crop` does (the sonar's view from --sonar, the laser's from REF_view.csv).

examples:
  tofmap rank laser.csv --sonar run.yaml --crop
  tofmap rank laser.csv pm.csv atm.csv dm.csv --pixel 0.01 --tau 0.05 --format json
"""


def add_parser(sub) -> None:
    from ..scoring.bootstrap import B, LEVEL

    r = sub.add_parser("rank", help="several maps against one reference, with bootstrap intervals",
                       description=HELP, formatter_class=FORMATTER)
    r.add_argument("reference", metavar="REF", help="the reference map (Q in the paper)")
    r.add_argument("maps", metavar="MAP", nargs="*", help="map files to rank")
    r.add_argument("--sonar", metavar="LOG", help="sonar readings (a sonar log .yaml or a readings "
                   "CSV), mapped by each --method")
    r.add_argument("--method", dest="methods", nargs="+", choices=[m.key for m in METHODS],
                   help="the methods that map --sonar (default: all three)")
    r.add_argument("--max-range", metavar="M", help="the sonar's no-echo value, m (default: the log's)")
    add_repeat_options(r, "sonar log: drop a transducer's repeated unchanged reading",
                       "sonar log: keep them even when the log says to drop them")
    r.add_argument("--crop", action="store_true", help="crop to the region both sensors viewed "
                   "(needs --sonar)")
    r.add_argument("--laser-view", metavar="VIEW.csv", help="with --crop: the laser's view (default: "
                   "REF's NAME_view.csv)")
    r.add_argument("--pixel", metavar="SIZE", default="0.01", help="pixel side for the pixelised "
                   "values, file units (default 0.01: 1 cm, the paper's)")
    r.add_argument("--tau", metavar="T", default="0.05", help="the F-score's threshold, file units "
                   "(default 0.05; in pixels, T / SIZE)")
    r.add_argument("--bootstrap", metavar="B", type=whole_number, default=B,
                   help=f"resamples per interval (default {B})")
    r.add_argument("--seed", metavar="S", type=int, default=0, help="the resamples' seed (default 0)")
    r.add_argument("--level", metavar="L", default=str(LEVEL), help=f"the intervals' level (default {LEVEL})")
    r.add_argument("--format", default="table", choices=("table", "json"), help="output format")
    add_limit_options(r)
    add_quiet_option(r)
    r.set_defaults(run=run)


#: The values of each map, as (key, label, what it says); the intervals are for the first two.
VALUES = (("e_mean", "E_mean", "eq. (3)"), ("e_median", "E_median", "eq. (6)"),
          ("mean_pq", "mean d(map->ref)", "how far the map's points lie from the reference"),
          ("mean_qp", "mean d(ref->map)", "how much of the reference the map misses"),
          ("median_pq", "median d(map->ref)", ""), ("median_qp", "median d(ref->map)", ""),
          ("h_pq", "h(map,ref)", "eq. (4)"), ("h_qp", "h(ref,map)", "eq. (4)"))


def _scores(ev, tau, b, seed, level) -> dict:
    import numpy as np

    from ..scoring.bootstrap import bootstrap

    e = ev.errors
    out = {"compared": int(e.n_p), "reference_compared": int(e.n_q), "e_mean": e.e_mean,
           "e_median": e.e_median, "mean_pq": e.mean_pq, "mean_qp": e.mean_qp,
           "median_pq": float(np.median(e.d_p)), "median_qp": float(np.median(e.d_q)),
           "h_pq": e.h_pq, "h_qp": e.h_qp, "tau": tau, **{f"f_score_{k}": v for k, v in
                                                          e.f_score(tau)._asdict().items()}}
    spread = bootstrap(ev.P, ev.Q, b=b, seed=seed, level=level)
    for key in ("e_mean", "e_median"):
        out[f"{key}_interval"] = [spread[key].low, spread[key].high]
    return out


def _maps(args):
    """[(label, points, source)] of the map files and of --sonar mapped by each method, and
    (readings, max_range) of --sonar."""
    from .. import io
    from .mapping import load_readings, map_readings

    maps, readings, max_range = [], None, None
    for path in args.maps:
        maps.append((Path(path).name, io.read_map(path, None, 2), path))
    if args.sonar:
        readings, max_range = load_readings(args.sonar, args, no_echo="mark")
        for key in args.methods or [m.key for m in METHODS]:
            maps.append((key, map_readings(readings, key, {}, args.sonar), args.sonar))
    elif args.methods:
        raise UsageError("--method: maps the readings of --sonar; give --sonar LOG")
    if not maps:
        raise UsageError("rank: give map files (MAP ...) or --sonar LOG to map")
    labels = [m[0] for m in maps]
    if len(set(labels)) != len(labels):
        raise UsageError(f"rank: two maps have the same name ({', '.join(labels)}); rename one")
    return maps, readings, max_range


def rank_maps(args) -> dict:
    """Every map's scores (metric and pixelised) and the rankings (see HELP)."""
    from .. import io
    from ..io.files import shown
    from ..scoring.evaluate import evaluate
    from ..validation import as_point_pair
    from .compare import _guard, _views

    pixel, tau = positive(args.pixel, "--pixel"), positive(args.tau, "--tau")
    level = positive(args.level, "--level")
    if level >= 1:
        raise UsageError(f"--level: must lie in (0, 1), got {args.level!r}")
    if args.crop and not args.sonar:
        raise UsageError("--crop: needs the sonar readings: give --sonar LOG")
    maps, readings, max_range = _maps(args)
    Q = io.read_map(args.reference, None, 2)
    views = _views(args, readings, max_range, Path(args.reference)) if args.crop else (None, None)
    records = []
    for label, P, source in maps:
        names = (shown(source), shown(args.reference))
        A, B = as_point_pair(P, Q, names=names)
        rec = {"map": label, "source": str(source), "points": int(len(A))}
        with naming(source, args.reference):
            ev = evaluate(A, B, p_view=views[0], q_view=views[1], names=names,
                          guard=_guard(source, args.reference))
            # the pixels from the points the crop kept: the crop is done once
            px = evaluate(ev.map_points, ev.reference_points, pixel_size=pixel, names=names,
                          guard=_guard(source, args.reference))
        rec["kept"], rec["reference_kept"] = int(len(ev.map_points)), int(len(ev.reference_points))
        rec["metric"] = _scores(ev, tau, args.bootstrap, args.seed, level)
        rec["pixels"] = _scores(px, tau / pixel, args.bootstrap, args.seed, level)
        records.append(rec)
    rankings = {f"{unit}:{key}": ranking(records, unit, key)
                for unit in ("metric", "pixels") for key in ("e_mean", "e_median")}
    return {"reference": str(args.reference), "reference_points": int(len(Q)), "pixel_size": pixel,
            "tau": tau, "tau_px": tau / pixel, "bootstrap": args.bootstrap, "seed": args.seed,
            "level": level, "cropped": bool(args.crop), "maps": records, "rankings": rankings}


def ranking(records, unit: str, key: str) -> list:
    """The maps in order of `key` (least first), each with whether its interval overlaps the
    next one's (then the order between them is not settled).

    Examples
    --------
    >>> recs = [{"map": m, "px": {"e_mean": v, "e_mean_interval": [v - 1, v + 1]}}
    ...         for m, v in (("atm", 5.0), ("pm", 2.0), ("dm", 4.5))]
    >>> ranking(recs, "px", "e_mean")
    [{'map': 'pm', 'value': 2.0, 'overlaps_next': False}, {'map': 'dm', 'value': 4.5, 'overlaps_next': True}, {'map': 'atm', 'value': 5.0, 'overlaps_next': None}]
    """
    from ..scoring.bootstrap import Interval

    order = sorted(records, key=lambda r: r[unit][key])
    out = []
    for a, b in zip(order, order[1:] + [None]):
        overlap = None
        if b is not None:
            ia, ib = (Interval(r[unit][key], *r[unit][f"{key}_interval"]) for r in (a, b))
            overlap = bool(ia.overlaps(ib))
        out.append({"map": a["map"], "value": a[unit][key], "overlaps_next": overlap})
    return out


def format_table(res) -> str:
    px = f"px of {res['pixel_size']:g}"
    lines = [f"reference: {res['reference']} ({res['reference_points']} points read)",
             f"intervals: {res['level']:.0%} bootstrap, B = {res['bootstrap']} resamples of both maps' "
             f"points, seed {res['seed']}; F-score at tau = {res['tau']:g} file units = "
             f"{res['tau_px']:g} px",
             "values in file units and, after pixelising both maps, in pixels (pixelising merges the "
             "points sharing a pixel: a dense reference counts each pixel once)"]
    for rec in res["maps"]:
        m, p = rec["metric"], rec["pixels"]
        lines += ["", f"{rec['map']}: {rec['points']} map points; {rec['kept']} kept"
                      + (" in the common view" if res["cropped"] else "")
                      + f" ({p['compared']} distinct pixels); reference {rec['reference_kept']} points kept "
                      f"({p['reference_compared']} distinct pixels)",
                  f"  {'':<20}{'file units':>32}   {px:>32}"]
        for key, label, what in VALUES:
            def cell(s, key=key):
                if f"{key}_interval" in s:
                    lo, hi = s[f"{key}_interval"]
                    return f"{s[key]:.4g} [{lo:.4g}, {hi:.4g}]"
                return f"{s[key]:.4g}"
            lines.append(f"  {label:<20}{cell(m):>32}   {cell(p):>32}   {what}")
        for s, unit in ((m, "file units"), (p, "px")):
            lines.append(f"  F-score at tau {s['tau']:g} {unit}: {s['f_score_f']:.4f} (precision "
                         f"{s['f_score_precision']:.4f}, recall {s['f_score_recall']:.4f})")
    lines.append("")
    for name, order in res["rankings"].items():
        unit, key = name.split(":")
        label = dict((k, lab) for k, lab, _ in VALUES)[key]
        text = []
        for i, r in enumerate(order):
            text.append(f"{i + 1}. {r['map']} {r['value']:.4g}")
            if r["overlaps_next"] is not None:
                text.append("~" if r["overlaps_next"] else "<")
        lines.append(f"ranked by {label} ({'file units' if unit == 'metric' else 'px'}): "
                     + " ".join(text))
    lines.append("  (<: the intervals are apart; ~: they overlap, the order between the two is not "
                 "settled)")
    return "\n".join(lines)


def run(args) -> int:
    res = rank_maps(args)
    if args.format == "json":
        print(json.dumps(res, indent=2))
    else:
        print(format_table(res))
    return EXIT_OK


__all__ = ["rank_maps", "ranking", "format_table", "run", "add_parser"]
