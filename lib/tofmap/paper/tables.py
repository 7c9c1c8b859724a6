"""The ensemble's tables (notebooks 04-07, the README): each cell's median over seeds with its
interval, the committed run's value with its percentile among the seeds, each conclusion's
share of seeds with its interval, and the count of cells near the paper's.

The headline number of a cell is the ensemble's median (with its 90 % bootstrap interval,
`intervals.median_interval`); the committed run is one seed of the ensemble, shown with its
percentile (`intervals.percentile_of`). A conclusion's share is k of n paired seeds (the i-th
seed of each experiment), with its 90 % Wilson interval. Cells whose paper value was a
calibration target (`calibration.is_target`) are listed apart and never counted as agreement.
"""
from __future__ import annotations

import pandas as pd

from ..facts import TABLE_CRITERIA
from .calibration import is_target
from .ensemble import committed
from .intervals import LEVEL, median_interval, percentile_of, wilson
from .results import FAILS, HOLDS, TIE, conclusions


def cell_summary(df: pd.DataFrame, paper: pd.DataFrame, criterion: str) -> pd.DataFrame:
    """One criterion per (experiment, method): the paper's value, the median over seeds and its
    90 % interval, the 10-90 % range of the seeds, the committed seed's value and its
    percentile among the seeds."""
    rows = {}
    mine = committed(df).set_index(["experiment", "method"])[criterion]
    theirs = paper.set_index(["experiment", "method"])[criterion]
    for (k, m), g in df.groupby(["experiment", "method"])[criterion]:
        med, lo, hi = median_interval(g.to_numpy())
        first = float(mine.get((k, m), float("nan")))
        rows[(k, m)] = {"paper": float(theirs.get((k, m), float("nan"))), "median": med,
                        "median low": lo, "median high": hi, "10 %": float(g.quantile(0.1)),
                        "90 %": float(g.quantile(0.9)), "committed seed": first,
                        "committed percentile": percentile_of(first, g.to_numpy()),
                        "seeds": int(g.size)}
    out = pd.DataFrame(rows).T
    out.index.names = ["experiment", "method"]
    return out.astype({"seeds": int})


def paper_table(df: pd.DataFrame, paper: pd.DataFrame, criterion: str) -> pd.DataFrame:
    """One criterion as the paper tabulates it, methods x experiments: per experiment the
    paper's value, the median over seeds [its 90 % interval], and the committed run (its
    percentile among the seeds)."""
    s = cell_summary(df, paper, criterion)
    cols = {}
    for exp in sorted(s.index.get_level_values(0).unique()):
        part = s.loc[exp]
        cols[(f"experiment {exp}", "paper")] = part["paper"].map(lambda v: f"{v:.2f}")
        cols[(f"experiment {exp}", "median [90 % interval]")] = [
            f"{m:.2f} [{lo:.2f}-{hi:.2f}]"
            for m, lo, hi in zip(part["median"], part["median low"], part["median high"])]
        cols[(f"experiment {exp}", "committed run (percentile)")] = [
            f"{v:.2f} ({p:.0f} %)" for v, p in zip(part["committed seed"], part["committed percentile"])]
    out = pd.DataFrame(cols)
    out.index = [f"method {m}" for m in out.index]
    out.columns = pd.MultiIndex.from_tuples(out.columns)
    return out


def markdown_table(df: pd.DataFrame, paper: pd.DataFrame, criterion: str) -> str:
    """One criterion as the README prints it: methods x experiments, each cell "paper ·
    **median** [90 % interval] · committed run (its percentile)", a calibration target marked
    with a dagger (a test keeps the README's tables equal to this)."""
    s = cell_summary(df, paper, criterion)
    exps = sorted(s.index.get_level_values(0).unique())
    lines = ["| | " + " | ".join(f"experiment {k}" for k in exps) + " |", "|---" * (len(exps) + 1) + "|"]
    for m in sorted(s.index.get_level_values(1).unique()):
        cells = []
        for k in exps:
            r = s.loc[(k, m)]
            mark = " †" if is_target(criterion, int(k), int(m), paper) else ""
            cells.append(f"{r['paper']:.2f}{mark} · **{r['median']:.2f}** [{r['median low']:.2f}-"
                         f"{r['median high']:.2f}] · {r['committed seed']:.2f} ({r['committed percentile']:.0f} %)")
        lines.append(f"| method {m} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def experiment_table(df: pd.DataFrame, paper: pd.DataFrame, experiment: int) -> pd.DataFrame:
    """One experiment's five criteria per method over seeds: rows (criterion, method), columns
    the paper's value, the median over seeds with its interval, the 10-90 % range and the
    committed seed's value with its percentile (notebooks 04-06)."""
    cols = ["paper", "median", "median low", "median high", "10 %", "90 %", "committed seed",
            "committed percentile"]
    parts = {c.label: cell_summary(df[df.experiment == experiment], paper, c.key).loc[experiment][cols]
             for c in TABLE_CRITERIA}
    return pd.concat(parts, names=["criterion", "method"]).astype(float).round(2)


def conclusions_by_seed(df: pd.DataFrame) -> pd.DataFrame:
    """The verdict of each conclusion on each seed's table, (seed index x conclusion). The
    seeds of the three experiments are paired by their rank (the i-th seed of each)."""
    parts = {}
    rank = df.groupby("experiment")["seed"].rank(method="dense").astype(int) - 1
    for i, table in df.assign(rank=rank).groupby("rank"):
        if table.experiment.nunique() < 3:
            continue
        parts[int(i)] = conclusions(table.drop(columns="rank"))["verdict"]
    return pd.DataFrame(parts).T.rename_axis("seed index")


def conclusion_shares(df: pd.DataFrame, level: float = LEVEL) -> pd.DataFrame:
    """Per conclusion: the seeds, the share in which it holds with its Wilson interval, and
    the shares of ties and fails."""
    v = conclusions_by_seed(df)
    n = len(v)
    out = pd.DataFrame({name: (v == name).mean() for name in (HOLDS, TIE, FAILS)})
    k = (v == HOLDS).sum()
    ci = [wilson(int(x), n, level) for x in k]
    out.insert(0, "seeds", n)
    out.insert(2, "holds low", [c[0] for c in ci])
    out.insert(3, "holds high", [c[1] for c in ci])
    return out


def variant_shares(rows: pd.DataFrame, level: float = LEVEL, by: str = "variant") -> pd.DataFrame:
    """`conclusion_shares` of each variant's rows (data/results_variants.csv), indexed
    (variant, conclusion), variants in their stored order."""
    parts = {v: conclusion_shares(part.drop(columns=by), level)
             for v, part in rows.groupby(by, sort=False)}
    return pd.concat(parts, names=[by, "conclusion"])


def shares_text(shares: pd.DataFrame) -> pd.Series:
    """Each share of `conclusion_shares` (or `variant_shares`) as "share [low-high]"."""
    return pd.Series([f"{h:.2f} [{lo:.2f}-{hi:.2f}]" for h, lo, hi in
                      zip(shares[HOLDS], shares["holds low"], shares["holds high"])], index=shares.index)


def variant_table(rows: pd.DataFrame, level: float = LEVEL, by: str = "variant") -> pd.DataFrame:
    """Variants x conclusions: each conclusion's share of seeds with its interval, as text."""
    return shares_text(variant_shares(rows, level, by)).unstack("conclusion")


def ablation_shares(ensemble_rows: pd.DataFrame, ablation_rows: pd.DataFrame,
                    conclusions_=("C1", "C2", "C3")) -> pd.DataFrame:
    """Share of seeds in which each conclusion holds, as simulated and under each ablation
    (the ablated experiments' rows replace theirs, the others' kept), on the ablation's seeds,
    each as "share [90 % interval]"."""
    out = {}
    seeds = ablation_rows[["experiment", "seed"]].drop_duplicates()
    ranks = seeds.groupby("experiment")["seed"].rank(method="dense").astype(int)
    n = int(ranks.max()) if len(ranks) else 0
    keep = ensemble_rows.groupby("experiment")["seed"].rank(method="dense") <= n
    base = ensemble_rows[keep]

    def shown(rows):
        s = conclusion_shares(rows)
        return list(shares_text(s)), s.index

    text, index = shown(base)
    out["as simulated"] = pd.Series(text, index=index)
    for v, part in ablation_rows.groupby("variant", sort=False):
        swapped = pd.concat([base[~base.experiment.isin(part.experiment.unique())],
                             part.drop(columns="variant")], ignore_index=True)
        text, index = shown(swapped)
        out[v] = pd.Series(text, index=index)
    return pd.DataFrame(out).loc[list(conclusions_)]


def within(df: pd.DataFrame, paper: pd.DataFrame, criterion: str, factor: float) -> pd.Series:
    """The cells of one criterion against the paper's, on the ensemble's medians: how many lie
    within `factor` x (the whole 90 % interval of the median inside [1/factor, factor] x the
    paper's), outside (the whole interval outside), or undecided (it straddles a bound); the
    calibration targets (`calibration.is_target`) are left out and named."""
    s = cell_summary(df, paper, criterion)
    counts = {"within": 0, "undecided": 0, "outside": 0}
    targets = []
    for (k, m), row in s.iterrows():
        if is_target(criterion, int(k), int(m), paper):
            targets.append(f"{k}.{m}")
            continue
        lo, hi = row["median low"] / row["paper"], row["median high"] / row["paper"]
        if lo >= 1 / factor and hi <= factor:
            counts["within"] += 1
        elif hi < 1 / factor or lo > factor:
            counts["outside"] += 1
        else:
            counts["undecided"] += 1
    return pd.Series({**counts, "cells": sum(counts.values()),
                      "calibration targets left out": ", ".join(targets) or "none"})


__all__ = ["cell_summary", "paper_table", "markdown_table", "experiment_table", "conclusions_by_seed",
           "conclusion_shares", "variant_shares", "shares_text", "variant_table", "ablation_shares",
           "within"]
