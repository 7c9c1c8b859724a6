"""Tests of tofmap.studies: each curve measures what it says."""
import numpy as np
import pandas as pd
import pytest

from tofmap import Readings, studies


def corner(step=0.002):
    x = np.arange(0, 3, step)
    y = np.arange(0, 1, step)
    return np.vstack([np.column_stack([x, np.zeros_like(x)]), np.column_stack([np.zeros_like(y), y])])


def test_shift_across_wall_moves_every_criterion_by_the_shift():
    Q = corner()[:1500]  # the straight wall only
    c = studies.shift_curve(Q, Q, [0.0, 0.05, 0.1], direction=(0, 1))
    np.testing.assert_allclose(c["hausdorff"], [0, 5, 10])
    np.testing.assert_allclose(c["e_median"], [0, 5, 10])
    assert list(c.columns) == ["shift_m", *studies.COLUMNS]


def test_rotation_about_centre_grows_with_angle_and_distance():
    Q = corner()
    c = studies.rotation_curve(Q, Q, [0, 1, 2, 4], centre=(0, 0))
    assert c["e_mean"].iloc[0] == 0 and c["e_mean"].is_monotonic_increasing
    # the far end of the 3 m wall moves by 3 m * angle
    assert c["h_pq"].iloc[-1] == pytest.approx(300 * np.deg2rad(4), abs=2)


def test_sector_crop_leaves_h_qp_zero_and_raises_h_pq():
    Q = corner()
    c = studies.sector_curve(Q, Q, centre=(1.5, 1.5), heading=-np.pi / 2, half_angles_deg=[89, 30])
    assert (c["h_qp"] == 0).all()          # every reference point is still in the map
    assert c["h_pq"].iloc[1] > 100         # the map has walls the cropped reference lacks
    with pytest.raises(ValueError, match="holds no point"):
        studies.sector_curve(Q, Q, (1.5, 1.5), np.pi / 2, [5])


def readings(n=50):
    return Readings(np.zeros((n, 2)), np.zeros(n), np.full(n, 2.0))


def test_noisy_readings_noise_level_and_clip():
    rng = np.random.default_rng(9)
    r = studies.noisy_readings(readings(20000), 0.05, rng)
    assert np.std(r.range - 2.0) == pytest.approx(0.05, rel=0.05)
    assert (studies.noisy_readings(readings(100), 10.0, rng).range >= 0).all()
    with pytest.raises(ValueError, match="sigma"):
        studies.noisy_readings(readings(), -1, rng)


def test_with_outliers_replaces_the_share_asked():
    rng = np.random.default_rng(10)
    out = Readings(np.zeros((40, 2)), np.zeros(40), np.full(40, 7.0), provenance=["multipath"] * 40)
    r = studies.with_outliers(readings(50), out, 0.3, rng)
    assert len(r) == 50 and (r.range == 7.0).sum() == 15
    with pytest.raises(ValueError, match="available"):
        studies.with_outliers(readings(200), out, 0.5, rng)


def test_breakdown_reads_first_setting_past_threshold():
    c = pd.DataFrame({"f": [0, 0.1, 0.2, 0.3], "y": [1.0, 1.5, 3.5, 9.0]})
    assert studies.breakdown(c, "f", "y") == 0.2
    assert studies.breakdown(c, "f", "y", factor=10) is None
