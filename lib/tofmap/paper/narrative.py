"""The cells the three experiment notebooks (04-06) share, one function each, so that each
notebook is its experiment's story and not a copy of the others' code.

>>> import matplotlib
>>> matplotlib.use("Agg")
>>> from tofmap.paper import experiments
>>> provenance = describe(experiments.load(1))
305 firings from 61 poses, ... with an echo; ... laser points
>>> "specular" in provenance.columns
True
"""
from __future__ import annotations

import pandas as pd

from . import ensemble, plots, results, tables
from .plots import results as result_plots


def setup() -> None:
    """The house style for the notebook's figures and two decimals in its tables."""
    plots.use_style()
    pd.set_option("display.precision", 2)


def describe(dataset) -> pd.DataFrame:
    """Print the dataset's size in one line and return its readings counted by the mechanism
    that made them (one row)."""
    r = dataset.readings
    print(f"{len(r)} firings from {len(dataset.poses)} poses, {int(r.echo.sum())} with an echo; "
          f"{len(dataset.laser)} laser points")
    return pd.Series(dataset.meta["provenance_counts"], name="readings").to_frame().T


def show(fig, name: str) -> None:
    """Save `fig` as figures/NAME.png and show it below the cell."""
    import matplotlib.pyplot as plt

    plots.save_figure(fig, name)
    plt.show()


def reference_figure(dataset):
    """The laser's points and the sensors' positions of the dataset (Figure 3's top row)."""
    fig, ax = plots.new_figure("single")
    result_plots.draw_reference(ax, results.run_experiment(dataset, methods=(1,)))
    return fig  # `save_figure` adds the legend under the panel


def seed_share(holds, text: str) -> str:
    """One line: `text`, then in how many seeds it holds (`holds`: one bool per seed) and the
    share's 90 % Wilson interval.

    >>> seed_share([True, True, False, True], "clean")
    'clean: 3 of 4 seeds, 0.75 [0.36-0.94]'
    """
    from .intervals import wilson

    holds = [bool(h) for h in holds]
    k, n = sum(holds), len(holds)
    lo, hi = wilson(k, n)
    return f"{text}: {k} of {n} seeds, {k / n:.2f} [{lo:.2f}-{hi:.2f}]"


def cell(rows: pd.DataFrame, experiment: int, method: int, criterion: str) -> pd.Series:
    """One cell's value on every seed of the ensemble's `rows`, indexed by seed."""
    part = rows[(rows.experiment == experiment) & (rows.method == method)]
    return part.set_index("seed")[criterion]


def lowest(rows: pd.DataFrame, experiment: int, criterion: str) -> pd.Series:
    """The method with the lowest value of `criterion` on every seed (NaN where two tie)."""
    wide = rows[rows.experiment == experiment].pivot(index="seed", columns="method", values=criterion)
    best = wide.idxmin(axis=1)
    ties = wide.eq(wide.min(axis=1), axis=0).sum(axis=1) > 1
    return best.where(~ties)


def seed_table(experiment: int) -> pd.DataFrame:
    """The experiment's five criteria over the ensemble's seeds beside the paper's
    (`tables.experiment_table`)."""
    return tables.experiment_table(ensemble.load_ensemble(), results.paper_tables(), experiment)


__all__ = ["setup", "describe", "show", "reference_figure", "seed_share", "cell", "lowest", "seed_table"]
