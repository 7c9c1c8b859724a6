"""Bootstrap intervals of E_mean and E_median (tofmap.scoring.bootstrap): exact on the maps'
own values, deterministic by seed, and covering the expected value on synthetic maps of
known error over many seeds."""
import numpy as np
import pytest

from tofmap.criteria import compare
from tofmap.scoring.bootstrap import Interval, _weighted_median, bootstrap

#: Seeds of the coverage test, resamples per interval, and the tolerance: a 95 % interval
#: may cover less than 95 % of the seeds by at most this much (binomial spread over 100 seeds
#: is 2 points; the rest is the bootstrap's own approximation).
SEEDS, RESAMPLES, TOLERANCE = 100, 100, 0.05


def draw(rng, n=60, m=150, offset=0.02, sigma=0.01):
    """A map `offset` m off a wall with Gaussian noise, and a reference sampled on the wall."""
    Q = np.column_stack([rng.uniform(0, 3, m), np.zeros(m)])
    P = np.column_stack([rng.uniform(0, 3, n), offset + sigma * rng.standard_normal(n)])
    return P, Q


def test_the_value_is_the_maps_own_and_the_seed_fixes_the_interval():
    P, Q = draw(np.random.default_rng(0))
    a, b = bootstrap(P, Q, b=50, seed=3), bootstrap(P, Q, b=50, seed=3)
    e = compare(P, Q)
    assert a["e_mean"].value == pytest.approx(e.e_mean, rel=1e-12)
    assert a["e_median"].value == pytest.approx(e.e_median, rel=1e-12)
    assert a == b and bootstrap(P, Q, b=50, seed=4)["e_mean"] != a["e_mean"]
    for key in ("e_mean", "e_median"):
        assert a[key].low < a[key].value < a[key].high


def test_the_shortcut_through_k_neighbours_is_exact():
    """k = 1 forces the fall-back tree for every point whose neighbour was not drawn."""
    P, Q = draw(np.random.default_rng(1))
    assert bootstrap(P, Q, b=30, seed=0, k=1) == bootstrap(P, Q, b=30, seed=0, k=8)


def test_weighted_median_is_numpys_median_of_the_multiset():
    rng = np.random.default_rng(2)
    for n in (1, 2, 5, 10):
        values, weights = rng.random(n), rng.integers(1, 4, n)
        assert _weighted_median(values, weights) == np.median(np.repeat(values, weights))


def test_intervals_overlap_as_numbers_do():
    assert Interval(1, 0, 2).overlaps(Interval(3, 2, 4)) and not Interval(1, 0, 1.9).overlaps(Interval(3, 2, 4))


def test_bad_levels_and_resample_counts_are_refused():
    P, Q = draw(np.random.default_rng(0))
    with pytest.raises(ValueError, match="level"):
        bootstrap(P, Q, level=1.0)
    with pytest.raises(ValueError, match="at least 2 resamples"):
        bootstrap(P, Q, b=1)


def criteria(P, Q):
    """E_mean and E_median straight from scipy's KD-tree (a cross-check of the engine's)."""
    from scipy.spatial import cKDTree

    d_p, d_q = cKDTree(Q).query(P)[0], cKDTree(P).query(Q)[0]
    return 0.5 * (d_p.mean() + d_q.mean()), 0.5 * (np.median(d_p) + np.median(d_q))


def test_intervals_cover_the_expected_value_of_maps_of_known_error():
    """The expected E_mean and E_median at these map sizes, from 2000 independent draws;
    then one 95 % interval per seed, each from its own draw."""
    rng = np.random.default_rng(12345)
    truth = np.array([criteria(*draw(rng)) for _ in range(2000)])
    target = {"e_mean": truth[:, 0].mean(), "e_median": truth[:, 1].mean()}
    hits = {"e_mean": 0, "e_median": 0}
    for seed in range(SEEDS):
        out = bootstrap(*draw(np.random.default_rng(seed)), b=RESAMPLES, seed=seed)
        for key in hits:
            hits[key] += out[key].low <= target[key] <= out[key].high
    coverage = {key: n / SEEDS for key, n in hits.items()}
    assert all(c >= 0.95 - TOLERANCE for c in coverage.values()), coverage
