"""Section 4 of Barshan (2008) end to end: each experiment's readings mapped by the three
methods, scored against the laser in 1 cm pixels, tabulated beside the paper's Tables 1-3,
and the paper's conclusions checked.

P is the ultrasonic map and Q the laser map (experiment 2: the 9th-order polynomial fitted to
the laser points, as in the paper). Both are cropped to the region both sensors viewed before
they are compared (Section 5: "the same sectoral scan"):

- P keeps the points that lie inside the laser's field of view from at least one pose, as an
  angular sector (unbounded in range). Points *behind* a surface the laser saw stay: they lie
  in its sectoral scan, and they are exactly the multipath outliers the paper's h(P, Q) counts.
- Q keeps the points inside the beam (+-theta0 about the line of sight) of at least one
  sonar firing, out to just past its first echo, or to the sonar's maximum range for a
  firing that heard nothing (`scoring.views.sonar_view`): the sonar looked there.

The conclusions C1-C6 are checked on one table (`conclusions`, equal values reported as
ties); their shares over many seeds are in `ensemble`.
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import pandas as pd

from .. import facts
from ..facts import METHOD_NUMBERS, PAPER_CRITERIA, PIXEL_SIZE
from ..grid import pixel_centres
from ..mapping import METHODS
from ..neighbours import nearest
from ..validation import EmptyMapError
from .evaluation import evaluate_map, laser_view, reference_points, views
from .experiments import PAPER_EXPERIMENTS, Dataset
from .paths import data_dir

#: Table columns, as in figures/results.csv and data/paper_tables.csv.
RESULT_COLUMNS = ["experiment", "method", *(c.key for c in PAPER_CRITERIA), "n_p", "n_q"]


@dataclass(frozen=True, eq=False)
class ExperimentResult:
    """The three maps of one experiment and their evaluations against the reference."""

    dataset: Dataset
    maps: dict            # method number -> map points in metres, before cropping
    evaluations: dict     # method number -> Evaluation (cropped pixel maps and MapErrors)
    reference: np.ndarray  # the paper's Q before cropping, metres (`reference_points`)
    views: tuple          # (sonar's view, reference sensor's view or None): the crop used

    @property
    def experiment(self) -> int:
        return self.dataset.experiment

    def table(self) -> pd.DataFrame:
        """One row per method with every criterion, in pixels."""
        rows = [ev.row(experiment=self.experiment, method=m) for m, ev in self.evaluations.items()]
        return pd.DataFrame(rows)[RESULT_COLUMNS]


def run_experiment(dataset: Dataset, methods=METHOD_NUMBERS, pixel_size: float = PIXEL_SIZE,
                   params: dict | None = None) -> ExperimentResult:
    """Map the dataset's readings with each method and score each map against the reference.

    `params` may give keyword arguments per method number, e.g. {2: {"gamma_min": ...}};
    the defaults are the methods' documented ones.
    """
    params = params or {}
    p_view, q_view = views(dataset)
    Q = reference_points(dataset)
    # the crop of Q to the sonar's view does not depend on the map: once for all methods
    seen = p_view.contains(Q)
    if not seen.any():
        raise EmptyMapError("no point of Q lies inside the mapping sensor's view")
    maps, evaluations = {}, {}
    for m in methods:
        maps[m] = METHODS[m](dataset.readings, **params.get(m, {}))
        ev = evaluate_map(maps[m], Q[seen], pixel_size, q_view=q_view)
        evaluations[m] = replace(ev, dropped_q=int((~seen).sum()))
    return ExperimentResult(dataset, maps, evaluations, Q, (p_view, q_view))


def results_table(results) -> pd.DataFrame:
    """Every (experiment, method) row of several ExperimentResults, sorted."""
    df = pd.concat([r.table() for r in results], ignore_index=True)
    return df.sort_values(["experiment", "method"], ignore_index=True)


def write_results(df: pd.DataFrame, path) -> None:
    """Write the results table as CSV with 6 decimals (stable text for diffs)."""
    df[RESULT_COLUMNS].to_csv(path, index=False, float_format="%.6f", lineterminator="\n")


def paper_tables(path=None) -> pd.DataFrame:
    """Tables 1-3 of the paper, in the columns of `RESULT_COLUMNS` (minimin and counts empty):
    data/paper_tables.csv, the one place the paper's numbers are typed."""
    return pd.read_csv(data_dir() / "paper_tables.csv" if path is None else path)


def paper_value(experiment: int, method: int, criterion: str, paper: pd.DataFrame | None = None
                ) -> float:
    """One number of the paper's Tables 1-3 (pixels), e.g. ``paper_value(1, 1, "h_pq")`` = 7.28,
    the corner run's farthest reading of point marking."""
    return _cell(paper_tables() if paper is None else paper, experiment, method, criterion)


def side_by_side(ours: pd.DataFrame, paper: pd.DataFrame, criterion: str) -> pd.DataFrame:
    """One criterion as the paper tabulates it (methods x experiments), ours beside theirs."""
    cols = {}
    for exp in PAPER_EXPERIMENTS:
        for name, df in (("ours", ours), ("paper", paper)):
            sel = df[df.experiment == exp].set_index("method")[criterion]
            cols[(f"experiment {exp}", name)] = sel
    out = pd.DataFrame(cols)
    out.index = [f"method {m}" for m in out.index]
    out.columns = pd.MultiIndex.from_tuples(out.columns)
    return out


#: "Much larger" / "far below" in the paper's conclusions, made a number: a factor of 3.
#: The paper's own smallest H / E_mean ratio is 4.04 (experiment 1, method 2).
FACTOR = 3.0


def _cell(df, exp, m, col):
    return float(df[(df.experiment == exp) & (df.method == m)][col].iloc[0])


#: The three verdicts of a conclusion: equal values are a tie, never broken by method number.
HOLDS, TIE, FAILS = "holds", "tie", "does not hold"


def _verdict(parts) -> str:
    """One verdict from several: fails if any part fails, else a tie if any part ties."""
    parts = list(parts)
    return FAILS if FAILS in parts else TIE if TIE in parts else HOLDS


def _lowest(vals: dict, want: int) -> str:
    """Whether method `want` has the lowest value: holds alone, a tie when another method
    has exactly the same value, fails otherwise."""
    low = min(vals.values())
    winners = [m for m, v in vals.items() if v == low]
    return FAILS if want not in winners else HOLDS if len(winners) == 1 else TIE


def conclusions(df: pd.DataFrame) -> pd.DataFrame:
    """The paper's conclusions C1-C6 checked on a results table; one row each with its
    verdict (`HOLDS`, `TIE` or `FAILS`: equal values are ties, reported as ties), ``holds``
    (True only when it holds outright) and the numbers behind it."""
    rows = []

    def add(key, claim, verdict, evidence):
        rows.append({"conclusion": key, "claim": claim, "verdict": verdict,
                     "holds": verdict == HOLDS, "evidence": evidence})

    def values(exp, col):
        return {m: _cell(df, exp, m, col) for m in METHOD_NUMBERS}

    for key, col, name in (("C1", "e_mean", "E_mean"), ("C2", "hausdorff", "H")):
        parts, verdicts = [], []
        for exp in (2, 3):
            vals = values(exp, col)
            verdicts.append(_lowest(vals, 3))
            parts.append(f"exp {exp}: " + ", ".join(f"m{m} {v:.2f}" for m, v in vals.items()))
        add(key, f"method 3 has the lowest {name} in experiments 2 and 3", _verdict(verdicts),
            "; ".join(parts))

    parts, verdicts = [], []
    for exp in (2, 3):
        for m in (1, 2):
            hpq, hqp = _cell(df, exp, m, "h_pq"), _cell(df, exp, m, "h_qp")
            verdicts.append(HOLDS if hpq > hqp else TIE if hpq == hqp else FAILS)
            parts.append(f"e{exp} m{m}: {hpq:.2f} vs {hqp:.2f}")
    add("C3", "h(P,Q) > h(Q,P) for methods 1 and 2 in experiments 2 and 3", _verdict(verdicts),
        "; ".join(parts))

    ratio = df["hausdorff"] / df["e_mean"]
    add("C4", f"H is much larger (>= {FACTOR:g} x) than E_mean everywhere",
        HOLDS if (ratio >= FACTOR).all() else FAILS,
        f"H / E_mean from {ratio.min():.2f} to {ratio.max():.2f}")

    below = int((df["e_median"] < df["e_mean"]).sum())
    far = (df["e_median"] * FACTOR <= df["hausdorff"])
    add("C5", f"E_median < E_mean in most cells and <= H / {FACTOR:g} in all",
        HOLDS if below > len(df) / 2 and far.all() else FAILS,
        f"E_median < E_mean in {below} of {len(df)} cells; E_median <= H / {FACTOR:g} in "
        f"{int(far.sum())} of {len(df)}")

    vals = values(1, "e_mean")
    add("C6", "in experiment 1 method 1 has the lowest E_mean", _lowest(vals, 1),
        ", ".join(f"m{m} {v:.2f}" for m, v in vals.items()))
    return pd.DataFrame(rows).set_index("conclusion")


def outliers_by_provenance(result: ExperimentResult, threshold_px: float = 5.0) -> pd.DataFrame:
    """Where method 1's outliers come from: each echo's line-of-sight point (the point-marking
    map, cropped to the laser's view as in the evaluation), its distance to the reference in
    pixels, grouped by the simulated mechanism behind the reading."""
    echoes = result.dataset.readings.echoes()
    q_view = laser_view(result.dataset)
    if q_view is not None:
        echoes = echoes[q_view.contains(echoes.los_points)]
    ev = next(iter(result.evaluations.values()))
    ref = pixel_centres(ev.Q, ev.pixel_size)
    d = nearest(echoes.los_points, ref)[0] / ev.pixel_size
    df = pd.DataFrame({"provenance": echoes.provenance.astype(str), "d": d})
    out = df.groupby("provenance")["d"].agg(
        readings="size", beyond=lambda s: int((s > threshold_px).sum()), max_px="max")
    out = out.rename(columns={"beyond": f"beyond {threshold_px:g} px"})
    return out.sort_values("max_px", ascending=False)


def compare_with_paper(result: ExperimentResult, paper: pd.DataFrame | None = None) -> pd.DataFrame:
    """One experiment's criteria (ours) beside the paper's, one row per method."""
    paper = paper_tables() if paper is None else paper
    ours = result.table().set_index("method")
    theirs = paper[paper.experiment == result.experiment].set_index("method")
    cols = {}
    for c in ("e_mean", "e_median", "h_pq", "h_qp"):
        cols[(c, "ours")] = ours[c]
        cols[(c, "paper")] = theirs[c]
    out = pd.DataFrame(cols)
    out.columns = pd.MultiIndex.from_tuples(out.columns)
    out.index = [facts.method(m).label for m in out.index]
    return out


def error_terms(result: ExperimentResult) -> pd.DataFrame:
    """The two directed terms of eq. (3) per method: mean d_P (map to reference: outliers,
    spread) and mean d_Q (reference to map: gaps), with the pixel counts."""
    rows = {}
    for m, ev in result.evaluations.items():
        e = ev.errors
        rows[facts.method(m).label] = {"pixels of P": e.n_p, "pixels of Q": e.n_q,
                                  "mean d_P (P to Q)": e.mean_pq, "mean d_Q (Q to P)": e.mean_qp,
                                  "E_mean": e.e_mean, "map points outside the laser view": ev.dropped_p}
    return pd.DataFrame(rows).T


def artifacts_by_method(result: ExperimentResult, threshold_px: float = 5.0) -> pd.DataFrame:
    """Per method: how many of its map pixels lie more than `threshold_px` from the reference
    (its artifacts), and the mechanism of the echo behind each, attributed to the nearest
    line-of-sight point of an echo (exact for methods 1 and 3, whose points lie on lines of
    sight; approximate for ATM, whose points lie on arcs)."""
    echoes = result.dataset.readings.echoes()
    los_points = echoes.los_points
    rows = {}
    for m, ev in result.evaluations.items():
        far = ev.errors.d_p > threshold_px
        prov = echoes.provenance[nearest(pixel_centres(ev.P[far], ev.pixel_size), los_points)[1]]
        row = {"map pixels": ev.errors.n_p, f"beyond {threshold_px:g} px": int(far.sum()),
               "share": float(far.mean())}
        row.update({p: int((prov == p).sum()) for p in np.unique(prov.astype(str))})
        rows[facts.method(m).label] = row
    out = pd.DataFrame(rows).T.fillna(0)
    counts = [c for c in out.columns if c != "share"]
    out[counts] = out[counts].astype(int)
    return out
