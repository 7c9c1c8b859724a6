"""What ``tofmap compare`` needs for LiDAR-scale maps: the options ``--voxel``, ``--engine``,
``--scheduler``, the choice between the in-memory and the tiled path by size
(`choose_engine`), the voxel step, and the tiled run giving the command's record.

`tofmap.cli.compare` calls these: `add_options` in its parser, `voxel_size` for the voxel
step of the scoring pipeline (`scoring.evaluate`), `run_tiled` at the start of its run (the
tiled record, or None to go on in memory) and `table_lines` after its table.
"""
from __future__ import annotations

from pathlib import Path

#: Bytes one point costs the in-memory comparison (coordinates, trees, distances, indices,
#: the reader's copy), measured on 1e6-point 3-D maps, with room to spare.
BYTES_PER_POINT = 160
#: Share of the available memory the in-memory path may plan to use.
MEMORY_SHARE = 0.5


def add_options(parser) -> None:
    """--voxel, --engine, --scheduler on `tofmap compare`."""
    g = parser.add_argument_group("LiDAR-scale maps")
    g.add_argument("--voxel", metavar="SIZE",
                   help="first keep one point per occupied voxel of SIZE (file units): the centroid"
                        " of its points, as LiDAR map evaluations do; stated in every output")
    g.add_argument("--engine", choices=("auto", "memory", "tiled"), default="auto",
                   help="in memory, or tile by tile on Dask (exact, for maps larger than memory); "
                        "auto (default): in memory when both maps fit, with a note otherwise")
    g.add_argument("--scheduler", metavar="ADDRESS",
                   help="run the tiled comparison on this Dask scheduler (tcp://host:8786) instead"
                        " of a local cluster (the Dask config's scheduler-address too)")


def estimate_points(path, format=None) -> int:
    """The points of a map file, from its header (an estimate from the size for text)."""
    from ..io.chunks import map_chunks
    from ..io.maps import format_for

    try:
        if format_for(path, format) in ("text", "rosmap", "ply"):
            return Path(path).stat().st_size // 16  # at least 16 bytes a point as text
        return int(map_chunks(path, format).n_points or 0)
    except (OSError, ValueError):  # the reader of the in-memory path reports it, its own way
        return 0


def choose_engine(n_points: int, available: int | None = None, limit: int | None = None):
    """("memory" or "tiled", the reason): in memory when `n_points` (both maps) cost at most
    half the `available` memory (default: what the machine has free) and each map is within
    the points limit `limit`.

    Examples
    --------
    >>> choose_engine(2_000_000, available=16 * 10**9)[0]
    'memory'
    >>> choose_engine(400_000_000, available=16 * 10**9)
    ('tiled', '4e+08 points need about 64 GB in memory, more than half of the 16 GB available: scored tile by tile on Dask (exact)')
    """
    if available is None:
        import psutil

        available = psutil.virtual_memory().available
    need = n_points * BYTES_PER_POINT
    if limit is not None and n_points > 2 * limit:
        return "tiled", (f"{n_points:.0e} points exceed the points limit of the in-memory path: "
                         "scored tile by tile on Dask (exact)")
    if need <= MEMORY_SHARE * available:
        return "memory", f"{n_points:.0e} points fit in memory"
    return "tiled", (f"{n_points:.0e} points need about {need / 1e9:.0f} GB in memory, more than "
                     f"half of the {available / 1e9:.0f} GB available: scored tile by tile on Dask "
                     "(exact)")


def voxel_size(value):
    """--voxel as a positive number, or None when not given."""
    if value is None:
        return None
    return _size(value)


def _size(value):
    from .common import UsageError
    from ..validation import positive

    try:
        return positive(value, "--voxel")
    except ValueError as exc:
        raise UsageError(str(exc)) from None


def lidar_record(args) -> dict:
    """The record's entries for the voxel step and the path taken."""
    v = getattr(args, "voxel", None)
    return {"voxel_size": None if v is None else _size(v),
            "engine": getattr(args, "_engine", "memory")}


def run_tiled(args):
    """The command's record from the tiled path, or None when the in-memory path is taken
    (`choose_engine`, unless ``--engine`` or ``--scheduler`` decide)."""
    from .common import UsageError, note
    from ..io.files import LIMITS, shown

    engine = getattr(args, "engine", "auto")
    if getattr(args, "scheduler", None) and engine == "memory":
        raise UsageError("--scheduler: runs the tiled comparison; it cannot go with --engine memory")
    if getattr(args, "scheduler", None):
        engine = "tiled"
    blocking = [o for o, on in (("--method", args.method), ("--crop", args.crop),
                                ("--align", args.align), ("--plot", args.plot)) if on]
    fmts = list(args.read_as or [None])
    if engine == "auto":
        if blocking:
            return None
        n = sum(estimate_points(p, f) for p, f in ((args.map_a, fmts[0]), (args.map_b, fmts[-1])))
        engine, why = choose_engine(n, limit=LIMITS.points)
        if engine == "memory":
            return None
        note(why)
    if engine == "memory":
        return None
    if blocking:
        raise UsageError(f"{blocking[0]}: works on the in-memory path only (--engine memory)")
    from ..tiled.engine import compare_tiled

    args._engine = "tiled"
    res = compare_tiled(args.map_a, args.map_b, pixel=args.pixel,
                        voxel=None if args.voxel is None else _size(args.voxel), taus=args.tau,
                        dims=args.dims, scheduler=args.scheduler, quiet=args.quiet)
    # the in-memory record's keys (nothing is cropped here: every point read is kept)
    rec = {"map_a": str(args.map_a), "map_b": str(args.map_b), "method": None, "readings": None,
           "read_a": res.points_a, "read_b": res.points_b,
           "points_a": res.points_a, "points_b": res.points_b,
           "units": "pixels" if args.pixel else "file units",
           "pixel_size": None if args.pixel is None else float(args.pixel), "cropped": False,
           "crop": None, "aligned": False, "alignment": None, **lidar_record(args)}
    rec.update(res.as_dict())
    rec.update(tiles=res.tiles, past_halo=res.unresolved)  # last: a CSV row of either path lines up
    rec["f_score"] = [{"tau": float(t), **res.f_score(float(t))._asdict()} for t in args.tau]
    if res.unresolved:
        note(f"{shown(args.map_a)} and {shown(args.map_b)}: {res.unresolved} point(s) had their "
             "nearest neighbour beyond their tile's halo; found exactly by the second pass")
    return rec


def table_lines(rec) -> str:
    """The lines the table adds for the voxel step and the tiled path ('' when neither)."""
    lines = []
    if rec.get("voxel_size"):
        lines.append(f"voxel downsampled: one point per occupied voxel of {rec['voxel_size']:g}"
                     " (file units), its centroid")
    if rec.get("engine") == "tiled":
        lines.append(f"scored tile by tile on Dask: {rec['tiles']} tiles, {rec['past_halo']} "
                     "point(s) resolved beyond the halo (exact)")
    return "".join("\n" + ln for ln in lines)


__all__ = ["BYTES_PER_POINT", "add_options", "estimate_points", "choose_engine", "voxel_size",
           "lidar_record", "run_tiled", "table_lines"]
