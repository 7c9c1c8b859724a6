"""A verdict per conclusion of the paper, from the tables that back it.

Three numbers decide it, each with its 90 % interval: the conclusion's share of seeds at the
documented model (`tables.conclusion_shares`, Wilson), its share over the model ensemble
(`robustness.summary`, cluster bootstrap), and for every sampled parameter its share in the
lowest and in the highest third of the parameter's range (`robustness.effects`, Wilson).
"Holds in most runs" means a share above one half. The verdicts, checkable from the tables:

- **reproduces robustly**: the nominal and the model-ensemble intervals lie above 1/2, and so
  does every third of every parameter's range;
- **does not reproduce**: the nominal and the model-ensemble intervals lie below 1/2, and no
  third of any parameter's range, nor any sourced variant (`SOURCED_VARIANTS`), lies above;
- **fragile**: it holds in most runs somewhere in the plausible range and fails in most runs
  elsewhere (one interval above 1/2, another below); the deciding parameters are those whose
  low and high thirds' intervals do not overlap, largest effect first;
- **undecided at this sample size**: none of these (an interval straddles 1/2 and none lies
  wholly on the other side).

With some 200 tercile intervals at 90 %, a few miss by chance; a parameter is named as
deciding only when its two thirds' intervals are disjoint, a much stricter test.
"""
from __future__ import annotations

import pandas as pd


ROBUST, FRAGILE, NOT_REPRODUCED, UNDECIDED = ("reproduces robustly", "fragile",
                                              "does not reproduce", "undecided at this sample size")
#: Named variants whose settings are sourced, so they count as part of the plausible range.
SOURCED_VARIANTS = ("noise triggers at the corner evidence's bound",)


def _deciding(eff: pd.DataFrame) -> list[str]:
    disjoint = eff[(eff["low high"] < eff["high low"]) | (eff["high high"] < eff["low low"])]
    disjoint = disjoint.reindex(disjoint["effect"].abs().sort_values(ascending=False).index)
    return [f"{p} ({'higher' if e > 0 else 'lower'} holds more: {lo:.2f} -> {hi:.2f})"
            for p, e, lo, hi in zip(disjoint.parameter, disjoint.effect, disjoint["low"], disjoint["high"])]


def verdict(nominal: pd.Series, model: pd.Series, eff: pd.DataFrame,
            variants: pd.DataFrame | None = None) -> tuple[str, list[str]]:
    """The verdict of one conclusion and its deciding parameters.

    nominal, model : rows of `tables.conclusion_shares` and `robustness.summary` (with
        ``holds low``, ``holds high``);
    eff : the conclusion's rows of `robustness.effects`;
    variants : rows of sourced variants' shares (columns ``holds low``, ``holds high``).

    Examples
    --------
    >>> row = lambda lo, hi: pd.Series({"holds low": lo, "holds high": hi})
    >>> eff = pd.DataFrame({"parameter": ["a"], "low": [0.9], "high": [0.95], "low low": [0.8],
    ...                     "low high": [0.97], "high low": [0.85], "high high": [0.99], "effect": [0.05]})
    >>> verdict(row(0.9, 1.0), row(0.85, 0.99), eff)[0]
    'reproduces robustly'
    >>> verdict(row(0.0, 0.03), row(0.0, 0.1), eff.assign(**{"low low": 0.0, "low high": 0.1,
    ...         "high low": 0.0, "high high": 0.2}))[0]
    'does not reproduce'
    """
    above = [nominal["holds low"] > 0.5, model["holds low"] > 0.5]
    below = [nominal["holds high"] < 0.5, model["holds high"] < 0.5]
    thirds_above = list((eff["low low"] > 0.5) | (eff["high low"] > 0.5))
    thirds_below = list((eff["low high"] < 0.5) | (eff["high high"] < 0.5))
    all_thirds_above = bool(((eff["low low"] > 0.5) & (eff["high low"] > 0.5)).all())
    variant_above = bool(variants is not None and len(variants) and (variants["holds low"] > 0.5).any())
    deciding = _deciding(eff)
    if all(above) and all_thirds_above:
        return ROBUST, deciding
    if all(below) and not any(thirds_above) and not variant_above:
        return NOT_REPRODUCED, deciding
    if (any(above) or any(thirds_above) or variant_above) and (any(below) or any(thirds_below)):
        return FRAGILE, deciding
    return UNDECIDED, deciding


def verdict_table(nominal: pd.DataFrame, model: pd.DataFrame, eff: pd.DataFrame,
                  variants: pd.DataFrame | None = None) -> pd.DataFrame:
    """One row per conclusion: its share of seeds at the documented model and over the model
    ensemble (each "share [90 % interval]"), the verdict and the deciding parameters.
    `variants`: the sourced variants' conclusion shares, indexed (variant, conclusion)."""
    from .tables import shares_text  # the shares' one text form: "share [low-high]"

    at, over = shares_text(nominal), shares_text(model)
    rows = {}
    for c in nominal.index:
        v = None
        if variants is not None and len(variants):
            v = variants.xs(c, level="conclusion") if c in variants.index.get_level_values(1) else None
        name, deciding = verdict(nominal.loc[c], model.loc[c], eff[eff.conclusion == c], v)
        rows[c] = {"at the model": at[c], "over the model ensemble": over[c], "verdict": name, "deciding parameters": "; ".join(deciding[:3]) or "none"}
    return pd.DataFrame(rows).T.rename_axis("conclusion")


def markdown(table: pd.DataFrame, claims: pd.Series) -> str:
    """The verdict table as the README prints it: one row per conclusion with its claim
    (`claims`, indexed by conclusion), its shares and its verdict (a test keeps the README's
    table equal to this).

    >>> t = pd.DataFrame({"at the model": ["0.90 [0.84-0.94]"], "over the model ensemble":
    ...                   ["0.88 [0.80-0.94]"], "verdict": [ROBUST], "deciding parameters": ["none"]},
    ...                  index=pd.Index(["C4"], name="conclusion"))
    >>> print(markdown(t, pd.Series({"C4": "H is much larger than E_mean"})).splitlines()[2])
    | C4 | H is much larger than E_mean | 0.90 [0.84-0.94] | 0.88 [0.80-0.94] | reproduces robustly |
    """
    lines = ["| | the paper's conclusion | share of seeds [90 %] | over the model ensemble [90 %] | verdict |",
             "|---|---|---|---|---|"]
    for c, row in table.iterrows():
        verdict_text = row["verdict"]
        if row["verdict"] != ROBUST and row["deciding parameters"] != "none":
            verdict_text += f"; moved most by {row['deciding parameters']}"
        lines.append(f"| {c} | {claims[c]} | {row['at the model']} | {row['over the model ensemble']} | "
                     f"{verdict_text} |")
    return "\n".join(lines)


__all__ = ["markdown", "ROBUST", "FRAGILE", "NOT_REPRODUCED", "UNDECIDED", "SOURCED_VARIANTS", "verdict",
           "verdict_table"]
