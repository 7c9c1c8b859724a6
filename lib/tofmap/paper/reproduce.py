"""`tofmap reproduce`: regenerate the data of the paper's experiments (the data step of `make
reproduce`).

This is the reproduction's own subcommand of the `tofmap` command: the tool's command line
knows nothing of the reproduction, and finds this one through the package's entry point
``tofmap.commands`` (pyproject.toml), the way it would find any other plugin.
"""
from __future__ import annotations

from pathlib import Path

from ..cli.common import EXIT_OK, FORMATTER, UsageError, add_quiet_option
from . import ensemble
from .experiments import EXPERIMENTS, generate, write
from .paths import data_dir

HELP = """\
Regenerate the data of the paper's three experiments (the data step of `make reproduce`): the
committed datasets (one seed each) and the ensemble over seeds. The ensemble's rows already in
--out are reused where their model key (a hash of the generator's version and every default
parameter) matches; --fresh runs them all again (about 4 minutes on two cores for 100 seeds).

examples:
  tofmap reproduce --out data
  tofmap reproduce --out /tmp/quick --seeds 3
"""


def write_all(directory=None, seeds: bool = True, workers: int = 2, n_seeds: int = ensemble.N_SEEDS,
              fresh: bool = False) -> list[Path]:
    """Generate every experiment with its default seed and write its files, then (with
    `seeds`) the seed ensemble of the paper's experiments and its ablations (`ensemble`:
    data/results_seeds.csv, data/results_ablation.csv) with `n_seeds` seeds each, computed by
    `workers` processes; the rows already in `directory` are reused where their model key
    matches (`ensemble.run_all`), unless `fresh`."""
    directory = data_dir() if directory is None else Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    out = []
    for k in sorted(EXPERIMENTS):
        out += write(generate(k), directory)
    if seeds:
        cache = (None, None) if fresh else ensemble.read_cache(directory)
        rows, ablations = ensemble.run_all(n_seeds=n_seeds, workers=workers,
                                           ablation_seeds=min(n_seeds, ensemble.N_ABLATION_SEEDS),
                                           cache=cache)
        out += [ensemble.write_ensemble(rows, directory / ensemble.ENSEMBLE_FILE),
                ensemble.write_ensemble(ablations, directory / ensemble.ABLATION_FILE)]
    return out


def add_parser(sub) -> None:
    """The `reproduce` subcommand (called by the tool's `tofmap.cli.build_parser`)."""
    r = sub.add_parser("reproduce", help="regenerate the experiments' data", description=HELP,
                       formatter_class=FORMATTER)
    r.add_argument("--out", metavar="DIR", help="output folder (default: the project's data/)")
    r.add_argument("--seeds", metavar="N", type=int, default=ensemble.N_SEEDS,
                   help=f"seeds per experiment of the ensemble (default {ensemble.N_SEEDS}; a small "
                        "number for a quick look)")
    r.add_argument("--fresh", action="store_true",
                   help="run every seed of the ensemble again instead of reusing the rows already in "
                        "--out whose model key matches")
    add_quiet_option(r)
    r.set_defaults(run=run)


def run(args) -> int:
    out = Path(args.out) if args.out else data_dir()
    if out.exists() and not out.is_dir():
        raise UsageError(f"--out: {out}: is a file, not a folder")
    if args.seeds < 1:
        raise UsageError(f"--seeds: give a positive number of seeds, got {args.seeds}")
    out.mkdir(parents=True, exist_ok=True)
    for p in write_all(out, n_seeds=args.seeds, fresh=args.fresh):
        print(p)
    print(f"data written to {out}")
    return EXIT_OK


__all__ = ["write_all", "add_parser", "run"]
