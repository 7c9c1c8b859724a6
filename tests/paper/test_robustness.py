"""Tests of tofmap.paper.robustness, variants, verdicts and heldout: the model ensemble is
what the code would make, its statistics are the stated ones, the held-out block is fresh."""
import numpy as np
import pandas as pd
import pytest

from tofmap.paper import heldout, results, robustness, tables, variants, verdicts
from tofmap.paper.runs import Model


def test_every_parameter_has_a_range_and_a_source_and_its_default_inside():
    nominal = Model()
    for p in robustness.PARAMETERS:
        assert p.low < p.high and p.source
        part = p.name.split(".")
        if part[0] == "sonar":
            value = getattr(nominal.sonar, part[1])
        elif part[0] == "material":
            value = getattr(nominal.all_materials()[part[1]], part[2])
        else:
            continue
        assert p.low - 1e-12 <= value <= p.high + 1e-12, p.name


def test_draws_are_a_latin_hypercube():
    d = robustness.draws(20)
    for p in robustness.PARAMETERS:
        strata = np.floor(d[f"u:{p.name}"] * 20).astype(int)
        assert sorted(strata) == list(range(20)), p.name
        assert d[p.name].between(p.low, p.high).all()


def test_the_stored_model_ensemble_is_what_the_code_makes():
    runs, draws, meta = robustness.load()
    assert meta["inputs"] == robustness.inputs_hash()
    assert len(runs) == robustness.N_DRAWS * robustness.N_DRAW_SEEDS * 3 * 3
    np.testing.assert_allclose(draws[robustness.PARAMETERS[0].name],
                               robustness.draws()[robustness.PARAMETERS[0].name], rtol=1e-8)


def test_summary_shares_and_their_cluster_bootstrap():
    runs, _, _ = robustness.load()
    s = robustness.summary(runs, n=200)
    o = robustness.outcomes(runs)
    for c in s.index:
        assert s.loc[c, results.HOLDS] == pytest.approx((o[c] == results.HOLDS).mean())
        assert s.loc[c, "holds low"] <= s.loc[c, results.HOLDS] <= s.loc[c, "holds high"]


def test_the_stored_variants_are_the_named_models():
    df = variants.load_variants()
    models = variants.variants()
    assert set(df.variant) == set(models)
    for name, rows in df.groupby("variant"):
        for k, part in rows.groupby("experiment"):
            assert set(part.model_key) == {models[name].key(int(k))}, name


def test_verdict_rules():
    row = lambda lo, hi: pd.Series({"holds low": lo, "holds high": hi})  # noqa: E731
    eff = pd.DataFrame({"parameter": ["a", "b"], "low": [0.2, 0.5], "high": [0.9, 0.5],
                        "low low": [0.1, 0.4], "low high": [0.3, 0.6], "high low": [0.8, 0.4],
                        "high high": [0.95, 0.6], "effect": [0.7, 0.0]})
    name, deciding = verdicts.verdict(row(0.45, 0.62), row(0.4, 0.7), eff)
    assert name == verdicts.FRAGILE and deciding[0].startswith("a ")
    assert verdicts.verdict(row(0.45, 0.55), row(0.45, 0.55), eff.iloc[1:])[0] == verdicts.UNDECIDED


def test_a_fresh_block_is_fresh_and_the_prediction_interval_is_wider():
    rng = np.random.default_rng(1)
    for _ in range(50):
        first = heldout.fresh_block(100, rng)
        assert all(first + 99 < lo or first > hi for lo, hi in heldout.USED_BLOCKS)
    lo, hi = heldout.prediction_interval(80, 100, 100)
    from tofmap.paper.intervals import wilson

    wlo, whi = wilson(80, 100)
    assert lo < wlo and hi > whi


def test_compare_states_the_fresh_share_against_its_prediction():
    from tests.paper.test_ensemble import fake_rows

    stated, fresh = fake_rows([1.0] * 10, seeds=10), fake_rows([1.0] * 5, seeds=5)
    c = heldout.compare(stated, fresh)
    assert c.loc["C6", "fresh"] == 1.0 and bool(c.loc["C6", "inside"])
    assert tables.conclusion_shares(stated).loc["C6", results.HOLDS] == 1.0


def test_the_model_document_lists_every_range_as_the_code_samples_it():
    from tests.helpers import ROOT

    assert robustness.ranges_table() in (ROOT / "docs" / "model.md").read_text(encoding="utf-8")


def test_a_method_that_keeps_nothing_has_a_row_without_criteria_and_its_run_is_left_out():
    from tofmap.paper import runs as runs_

    rows = runs_.run_rows((Model(methods={3: {"tau": 10**9}}), 1, 20081, {"draw": 0}))
    by = {r["method"]: r for r in rows}
    assert by[3]["n_p"] == 0 and "e_mean" not in by[3] and by[1]["e_mean"] > 0
    df = pd.DataFrame(rows, columns=["draw", *runs_.ROW_COLUMNS])
    assert robustness.empty_runs(df).to_dict("records") == [{"draw": 0, "seed": 20081}]
