"""Tests of tofmap.paper.calibration: the fits on coverage and on the corner evidence, their
samples, intervals and targets."""
import numpy as np
import pandas as pd
import pytest

from tofmap.paper import calibration, ensemble, experiments, results


def test_coverage_fit_misfit_and_best_value():
    paper = results.paper_tables()
    theirs = paper[paper.experiment == 1].set_index("method")["h_qp"]
    rows = []
    for v, f in ((0.1, 2.0), (0.2, 1.0), (0.3, 0.5)):
        for seed in (1, 2, 3):
            for m in (1, 2, 3):
                rows.append({"material": "x", "roughness_mm": v, "experiment": 1, "seed": seed,
                             "method": m, "h_qp": theirs[m] * f * (1 + 0.01 * (seed - 2))})
    fit = calibration.coverage_fit(pd.DataFrame(rows))
    assert fit.loc[0.2, "misfit"] == pytest.approx(0.0, abs=1e-12)     # medians = the paper's
    assert fit.loc[0.1, "misfit"] == pytest.approx(3 * np.log(2.0) ** 2)
    assert calibration.best_value(fit) == 0.2
    assert calibration.coverage_interval(pd.DataFrame(rows), n=200) == (0.2, 0.2)


def test_clean_corner_probability_and_its_inverses():
    t = pd.DataFrame({"seed": [1, 2, 3, 4], "clean": [True, True, True, False],
                      "exposure_s": [0.5, 0.6, 0.7, 0.5]})
    p = calibration.clean_corner_probability(1.0, t)
    assert p == pytest.approx(np.mean([np.exp(-0.5), np.exp(-0.6), np.exp(-0.7), 0.0]))
    assert calibration.clean_corner_probability(0.0, t) == 0.75
    lam = calibration.calibrated_rate(t, 0.5)
    assert calibration.clean_corner_probability(lam, t) == pytest.approx(0.5)
    assert calibration.calibrated_rate(t, 0.8) == 0.0           # not clean that often anyway
    assert calibration.rate_for(t, 0.5) == pytest.approx(lam)
    lo, hi = calibration.rate_interval(t, 0.5, n=200)
    assert 0.0 <= lo <= hi


def test_the_calibration_seeds_are_fresh_and_enough():
    used = {s for k in experiments.EXPERIMENTS for s in ensemble.seeds_of(k, ensemble.N_SEEDS)}
    assert len(calibration.CORNER_SEEDS) >= 400
    assert len(calibration.COVERAGE_SEEDS) >= 50
    assert not used & (set(calibration.CORNER_SEEDS) | set(calibration.COVERAGE_SEEDS))


def test_stored_calibration_gives_the_models_values():
    from tofmap.paper.sim import materials, sonar

    cov = pd.read_csv(calibration.data_dir() / "calibration_coverage.csv")
    for name, _, _ in calibration.SWEEPS:
        sweep = cov[cov.material == name]
        assert set(sweep.seed) == set(calibration.COVERAGE_SEEDS)
        best = calibration.best_value(calibration.coverage_fit(sweep))
        assert materials.ROUGHNESS[name] == pytest.approx(best * 1e-3)
    corner = calibration.corner_evidence()
    assert list(corner.seed) == list(calibration.CORNER_SEEDS)
    assert pytest.approx(calibration.calibrated_rate(corner), abs=5e-3) == sonar.TRIGGER_RATE


def test_the_stored_fits_are_the_models_values_inside_their_intervals():
    from tofmap.paper.sim import materials, sonar

    fits = calibration.load_fits()
    for name, _, _ in calibration.SWEEPS:
        row = fits.loc[f"{name} roughness (mm)"]
        assert row.fitted == pytest.approx(materials.ROUGHNESS[name] * 1e3)
        assert row.low <= row.fitted <= row.high and row.seeds == len(calibration.COVERAGE_SEEDS)
    rate = fits.loc["noise-trigger rate (1/s)"]
    assert rate.fitted == pytest.approx(sonar.TRIGGER_RATE, abs=5e-3) and rate.low <= rate.fitted <= rate.high
    corner = calibration.corner_evidence()
    assert fits.loc["its bound (1/s, likelihood ratio)"].fitted == pytest.approx(calibration.rate_bound(table=corner), rel=1e-5)
    assert fits.loc["clean corner runs without triggers (share)"].fitted == pytest.approx(corner.clean.mean())


def test_the_rates_range_in_the_model_ensemble_is_the_evidences():
    from tofmap.paper import robustness

    rate = next(p for p in robustness.PARAMETERS if p.name == "sonar.trigger_rate")
    corner = calibration.corner_evidence()
    assert rate.low == pytest.approx(calibration.calibrated_rate(corner), abs=5e-3)
    assert rate.high == pytest.approx(calibration.rate_bound(table=corner), abs=5e-3)


def test_calibration_targets_are_the_coverage_column_and_the_corner_evidence():
    paper = results.paper_tables()
    targets = {(c, k, m) for c in ("e_mean", "e_median", "h_pq", "h_qp", "hausdorff")
               for k in (1, 2, 3) for m in (1, 2, 3) if calibration.is_target(c, k, m, paper)}
    assert {t for t in targets if t[0] == "h_qp"} == {("h_qp", k, m) for k in (1, 2, 3) for m in (1, 2, 3)}
    assert {t for t in targets if t[0] != "h_qp"} == {("h_pq", 1, 1), ("hausdorff", 1, 1),
                                                      ("hausdorff", 2, 3)}
