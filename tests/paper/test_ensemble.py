"""Tests of tofmap.paper.ensemble and tofmap.paper.tables: Tables 1-3 and the conclusions over
many seeds, the cache of the ensemble's rows, the intervals."""
import numpy as np
import pandas as pd
import pytest

from tofmap.paper import ensemble, experiments, intervals, results, tables
from tofmap.paper.runs import Model


def fake_rows(values, exp=(1, 2, 3), seeds=3):
    """An ensemble table whose every cell is the paper's value times values[seed index]."""
    paper = results.paper_tables()
    rows = []
    for i in range(seeds):
        for _, p in paper[paper.experiment.isin(exp)].iterrows():
            seed = experiments.EXPERIMENTS[int(p.experiment)]["seed"] + i
            rows.append({"seed": seed, "experiment": int(p.experiment), "method": int(p.method),
                         **{c: p[c] * values[i] for c in ("e_mean", "e_median", "h_pq", "h_qp",
                                                           "hausdorff")},
                         "n_p": 100, "n_q": 200, "model_key": "x"})
    return pd.DataFrame(rows)[ensemble.ENSEMBLE_COLUMNS]


def test_seeds_start_at_the_committed_seed_and_there_are_enough():
    assert ensemble.seeds_of(2, 3) == [20082, 20083, 20084]
    assert ensemble.N_SEEDS >= 100 and ensemble.N_ABLATION_SEEDS >= 100


def test_run_seed_rows_are_the_tables_rows():
    rows = pd.DataFrame(ensemble.run_seed((1, 20081))[0])
    t = results.run_experiment(experiments.load(1)).table()
    assert list(rows.columns) == ensemble.ENSEMBLE_COLUMNS
    for c in ("e_mean", "e_median", "h_pq", "h_qp", "hausdorff", "n_p", "n_q"):
        np.testing.assert_array_equal(rows[c].to_numpy(), t[c].to_numpy())
    assert set(rows.model_key) == {ensemble.model_key(1)}


def test_stored_ensemble_holds_every_seed_of_the_documented_model():
    df = ensemble.load_ensemble()
    assert list(df.columns) == ensemble.ENSEMBLE_COLUMNS
    assert len(df) == 3 * 3 * ensemble.N_SEEDS
    for k in experiments.PAPER_EXPERIMENTS:
        assert set(df[df.experiment == k].model_key) == {ensemble.model_key(k)}
    c = ensemble.committed(df)
    t = results.results_table([results.run_experiment(experiments.load(k)) for k in (1, 2, 3)])
    for col in ("e_mean", "e_median", "h_pq", "h_qp", "hausdorff"):
        np.testing.assert_allclose(c[col].to_numpy(), t[col].to_numpy(), atol=1e-6)


def test_stored_rows_of_other_seeds_are_what_the_model_gives_now():
    """The cache is honest: rows of seeds other than the committed ones, run again, agree."""
    df = ensemble.load_ensemble()
    for k, i in ((1, 37), (2, 88)):
        seed = ensemble.seeds_of(k, 100)[i]
        again = pd.DataFrame(ensemble.run_seed((k, seed))[0])
        stored = df[(df.experiment == k) & (df.seed == seed)].reset_index(drop=True)
        for c in ("e_mean", "e_median", "h_pq", "h_qp", "hausdorff"):
            np.testing.assert_allclose(stored[c].to_numpy(), again[c].to_numpy(), atol=1e-6)


def test_the_cache_reuses_rows_of_the_same_key_only():
    first = ensemble.run_all((1,), n_seeds=2, workers=1, ablation_seeds=0)[0]
    marked = first.assign(e_mean=-1.0)                     # a value no run gives
    reused = ensemble.run_all((1,), n_seeds=2, workers=1, ablation_seeds=0, cache=(marked, None))[0]
    assert (reused.e_mean == -1.0).all()                   # same key: taken from the cache
    stale = marked.assign(model_key="0123456789ab")        # another model's rows
    fresh = ensemble.run_all((1,), n_seeds=2, workers=1, ablation_seeds=0, cache=(stale, None))[0]
    np.testing.assert_array_equal(fresh.e_mean.to_numpy(), first.e_mean.to_numpy())


def test_the_model_key_changes_with_any_parameter():
    from dataclasses import replace

    base = Model()
    assert base.key(1) == ensemble.model_key(1)
    assert base.with_values({"sonar.trigger_rate": 0.1}).key(1) != base.key(1)
    assert base.with_values({"material.painted_wall.roughness": 1e-4}).key(1) != base.key(1)
    assert base.with_values({"method.3.share": 0.4}).key(1) != base.key(1)
    assert replace(base, range_scale_sd=0.0).key(1) != base.key(1)


def test_cell_summary_median_interval_and_percentile():
    df = fake_rows([1.0, 2.0, 4.0])
    s = tables.cell_summary(df, results.paper_tables(), "e_mean")
    assert s.loc[(1, 1), "paper"] == 1.19
    assert s.loc[(1, 1), "committed seed"] == pytest.approx(1.19)
    assert s.loc[(1, 1), "median"] == pytest.approx(2.38)
    assert s.loc[(1, 1), "committed percentile"] == pytest.approx(100 * 0.5 / 3)
    assert s.loc[(1, 1), "median low"] <= 2.38 <= s.loc[(1, 1), "median high"]
    table = tables.paper_table(df, results.paper_tables(), "e_mean")
    assert table.shape == (3, 9)
    assert table.loc["method 1", ("experiment 1", "committed run (percentile)")] == "1.19 (17 %)"


def test_within_counts_three_classes_and_leaves_the_calibration_targets_out():
    df = fake_rows([1.0, 1.0, 1.0])                    # every cell at the paper's value
    w = tables.within(df, results.paper_tables(), "hausdorff", 3.0)
    assert w["within"] == 7 and w["undecided"] == 0 and w["outside"] == 0 and w["cells"] == 7
    assert w["calibration targets left out"] == "1.1, 2.3"
    far = tables.within(fake_rows([5.0, 5.0, 5.0]), results.paper_tables(), "e_mean", 2.0)
    assert far["outside"] == 9 and far["calibration targets left out"] == "none"


def test_conclusion_shares_count_holds_ties_and_fails_with_wilson_intervals():
    df = fake_rows([1.0, 1.0, 1.0, 1.0], seeds=4)
    first = df.seed - df.experiment.map(lambda k: experiments.EXPERIMENTS[k]["seed"])
    df.loc[(df.experiment == 2) & (first == 1), "hausdorff"] = 9.43
    df.loc[(df.experiment == 2) & (first == 2) & (df.method == 1), "hausdorff"] = 1.0
    sh = tables.conclusion_shares(df)
    assert sh.loc["C2", "seeds"] == 4
    assert sh.loc["C2", results.HOLDS] == 0.5 and sh.loc["C2", results.TIE] == 0.25
    assert sh.loc["C2", results.FAILS] == 0.25
    assert (sh.loc["C2", "holds low"], sh.loc["C2", "holds high"]) == intervals.wilson(2, 4)
    assert sh.loc["C6", results.HOLDS] == 1.0


def test_ablations_remove_or_scatter_only_the_multipath_readings():
    d = experiments.load(2)
    mp = d.readings.provenance == "multipath"
    gone = ensemble.ablate(d, "no multipath", 1)
    assert len(gone.readings) == len(d.readings) - mp.sum()
    assert not (gone.readings.provenance == "multipath").any()
    moved = ensemble.ablate(d, "multipath scattered", 1)
    np.testing.assert_array_equal(moved.readings.range[~mp], d.readings.range[~mp])
    if mp.any():
        assert not np.array_equal(moved.readings.range[mp], d.readings.range[mp])
    with pytest.raises(ValueError, match="ablation"):
        ensemble.ablate(d, "none", 1)


def test_stored_ablations_cover_their_seeds_and_variants():
    a = ensemble.load_ensemble(name=ensemble.ABLATION_FILE)
    assert list(a.columns) == ensemble.ABLATION_COLUMNS
    assert set(a.variant) == set(ensemble.ABLATIONS)
    assert len(a) == len(ensemble.ABLATIONS) * 2 * 3 * ensemble.N_ABLATION_SEEDS


def test_rows_reused_from_the_cache_are_written_as_they_were_stored(tmp_path):
    # every row cached: no run is made, and the file written is the stored one's text
    stored = ensemble.load_ensemble()
    abl = ensemble.load_ensemble(name=ensemble.ABLATION_FILE)
    rows, ablations = ensemble.run_all(n_seeds=2, ablation_seeds=2, cache=(stored, abl))
    assert rows["e_mean"].dtype == float and ablations["e_mean"].dtype == float
    written = ensemble.write_ensemble(rows, tmp_path / "seeds.csv").read_text().splitlines()
    first = stored.groupby("experiment").seed.rank(method="dense") <= 2
    expected = ensemble.write_ensemble(stored[first], tmp_path / "expected.csv").read_text().splitlines()
    assert written == expected
