"""Figures of the verdicts (notebook 12): each conclusion's share with its interval under the
documented model, over the model ensemble and under named variants, and the tornado of the
parameters that move it (`paper.robustness.effects`).

Each helper draws on given matplotlib Axes.
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from ...plotting import COLORS
from ..results import HOLDS

#: The marker of each kind of share: the documented model over seeds, the model ensemble.
KINDS = {"seeds": ("o", "k"), "model ensemble": ("s", "0.45")}


def shares(ax, tables: dict[str, pd.DataFrame], title: str = "") -> None:
    """Each conclusion's share of runs in which it holds, with its interval, one marker per
    table of `tables` (name -> rows of `tables.conclusion_shares` or `robustness.summary`:
    columns ``holds``, ``holds low``, ``holds high``), conclusions top to bottom.

    Examples
    --------
    >>> import matplotlib; matplotlib.use("Agg")
    >>> import matplotlib.pyplot as plt
    >>> t = pd.DataFrame({"holds": [0.2, 0.9], "holds low": [0.1, 0.8], "holds high": [0.3, 0.95]},
    ...                  index=["C1", "C2"])
    >>> fig, ax = plt.subplots()
    >>> shares(ax, {"seeds": t})
    >>> [t.get_text() for t in ax.get_yticklabels()]
    ['C1', 'C2']
    >>> plt.close(fig)
    """
    names = list(tables)
    conclusions = list(next(iter(tables.values())).index)
    y0 = np.arange(len(conclusions))
    offsets = np.linspace(-0.2, 0.2, len(names)) if len(names) > 1 else [0.0]
    for off, name in zip(offsets, names):
        t = tables[name].reindex(conclusions)
        marker, colour = KINDS.get(name, ("D", COLORS["laser"]))
        share = t[HOLDS].to_numpy(float)
        err = [share - t["holds low"].to_numpy(float), t["holds high"].to_numpy(float) - share]
        ax.errorbar(share, y0 + off, xerr=err, fmt=marker, color=colour, ms=5, capsize=3, label=name)
    ax.axvline(0.5, color="0.6", lw=0.8, ls="--")
    ax.set_yticks(y0, conclusions)
    ax.invert_yaxis()
    ax.set_xlim(-0.02, 1.02)
    ax.set_xlabel("share of runs in which the conclusion holds (90 % interval)")
    ax.legend(loc="lower left", fontsize=8)
    if title:
        ax.set_title(title)


def tornado(ax, eff: pd.DataFrame, conclusion: str, overall: float | None = None, top: int = 6,
            title: str = "") -> None:
    """The parameters that move one conclusion most: for each, a bar from the conclusion's
    share among the model ensemble's draws in the lowest third of the parameter's range (open
    end) to that in the highest third (filled end), largest |effect| on top; `overall`, the
    share over the whole ensemble, as a dashed line.

    Examples
    --------
    >>> import matplotlib; matplotlib.use("Agg")
    >>> import matplotlib.pyplot as plt
    >>> eff = pd.DataFrame({"conclusion": ["C1", "C1"], "parameter": ["a", "b"],
    ...                     "low": [0.2, 0.5], "high": [0.8, 0.45], "effect": [0.6, -0.05]})
    >>> fig, ax = plt.subplots()
    >>> tornado(ax, eff, "C1", overall=0.5)
    >>> [t.get_text() for t in ax.get_yticklabels()]
    ['a', 'b']
    >>> plt.close(fig)
    """
    e = eff[eff.conclusion == conclusion]
    e = e.reindex(e["effect"].abs().sort_values(ascending=False).index).head(top)
    y = np.arange(len(e))
    for k, (lo, hi) in enumerate(zip(e["low"], e["high"])):
        ax.plot([lo, hi], [k, k], color="0.3", lw=2.5, solid_capstyle="butt")
        ax.plot(lo, k, "o", mfc="white", mec="0.3", ms=6)
        ax.plot(hi, k, "o", color="0.3", ms=6)
    if overall is not None:
        ax.axvline(overall, color="k", lw=0.8, ls="--")
    ax.set_yticks(y, [p.replace("material.", "").replace("sonar.", "") for p in e["parameter"]])
    ax.invert_yaxis()
    ax.set_xlim(-0.02, 1.02)
    ax.set_xlabel("share holding: lowest (o) to highest (\u25cf) third")
    ax.set_title(title or conclusion)


__all__ = ["KINDS", "shares", "tornado"]
