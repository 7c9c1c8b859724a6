"""Tests of tofmap.scoring.align (ICP) and of how the criteria respond to a rigid shift."""
import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tofmap import metrics
from tofmap.scoring.align import icp, rigid_fit


def rot2(deg):
    a = np.deg2rad(deg)
    return np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])


def room_outline(n=600):
    """An L-shaped wall and a curved wall: a shape with no sliding symmetry."""
    t = np.linspace(0, 1, n)
    wall = np.column_stack([4 * t, np.zeros(n)])
    side = np.column_stack([np.zeros(n // 2), 2 * t[: n // 2]])
    curve = np.column_stack([4 + 0.5 * np.sin(3 * t), 2.5 * t])
    return np.vstack([wall, side, curve])


def test_rigid_fit_exact_on_exact_matches():
    rng = np.random.default_rng(1)
    A = rng.normal(size=(30, 3))
    R = np.linalg.qr(rng.normal(size=(3, 3)))[0]
    R *= np.sign(np.linalg.det(R))
    B = A @ R.T + [1, 2, 3]
    R_est, t_est = rigid_fit(A, B)
    np.testing.assert_allclose(R_est, R, atol=1e-12)
    np.testing.assert_allclose(t_est, [1, 2, 3], atol=1e-12)


def test_rigid_fit_never_reflects():
    A = np.array([[0, 0], [1, 0], [0, 1.0]])
    B = A * [-1, 1]  # a mirror image
    R, _ = rigid_fit(A, B)
    assert np.linalg.det(R) == pytest.approx(1.0)


def test_icp_recovers_known_motion_of_noisy_map():
    rng = np.random.default_rng(2)
    Q = room_outline()
    R_true, t_true = rot2(5.0), np.array([0.12, -0.08])
    P = (Q @ R_true.T + t_true) + rng.normal(0, 0.004, Q.shape)
    al = icp(P, Q)
    # the recovered motion undoes the applied one
    np.testing.assert_allclose(al.rotation, R_true.T, atol=2e-3)
    np.testing.assert_allclose(al.apply(Q @ R_true.T + t_true), Q, atol=5e-3)
    assert al.angle_deg == pytest.approx(-5.0, abs=0.1)
    assert al.converged and al.fitness > 0.99


def test_icp_identical_maps_fitness_one():
    Q = room_outline()
    al = icp(Q, Q.copy())
    assert al.fitness == 1.0 and al.rmse == pytest.approx(0.0, abs=1e-12)
    np.testing.assert_allclose(al.rotation, np.eye(2), atol=1e-12)
    np.testing.assert_allclose(al.translation, 0, atol=1e-12)


def test_icp_3d():
    rng = np.random.default_rng(3)
    Q = rng.uniform(-1, 1, size=(800, 3)) * [3, 2, 1]
    a = np.deg2rad(3)
    R = np.array([[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]])
    P = Q @ R.T + [0.02, 0.01, -0.03]
    al = icp(P, Q)
    np.testing.assert_allclose(al.apply(P), Q, atol=1e-6)
    assert al.angle_deg == pytest.approx(3.0, abs=1e-4)


def test_trimming_ignores_injected_outliers():
    rng = np.random.default_rng(4)
    Q = room_outline()
    R_true, t_true = rot2(-3.0), np.array([-0.05, 0.1])
    moved = Q @ R_true.T + t_true
    outliers = rng.uniform([5, 3], [7, 5], size=(150, 2))  # 10 % far multipath-like points
    P = np.vstack([moved, outliers])
    plain, trimmed = icp(P, Q), icp(P, Q, trim=0.15)
    err_plain = np.abs(plain.apply(moved) - Q).max()
    err_trim = np.abs(trimmed.apply(moved) - Q).max()
    # point-to-point ICP stops at a fixed point of its matching, within about one sample
    # spacing of the reference (6.7 mm here); the untrimmed fit is pulled by the outliers
    spacing = 4 / 600
    assert err_trim < 2 * spacing
    assert err_plain > 20 * spacing
    assert trimmed.fitness == pytest.approx(len(moved) / len(P), abs=0.01)


def test_icp_bad_input():
    Q = room_outline()
    with pytest.raises(ValueError, match="trim"):
        icp(Q, Q, trim=1.0)
    with pytest.raises(ValueError, match="cannot fix"):
        icp(Q[:2], Q)
    with pytest.raises(ValueError, match="2-D but Q is 3-D"):
        icp(Q, np.zeros((5, 3)))
    with pytest.raises(ValueError, match="inlier_distance"):
        icp(Q, Q, inlier_distance=-1)


@settings(deadline=None, max_examples=30)
@given(st.floats(0.0, 0.5), st.floats(0, 2 * np.pi))
def test_shift_raises_e_mean_by_about_delta_on_dense_wall(delta, heading):
    # a dense straight wall 10 m long, sampled every 1 mm; a shift delta across it raises E_mean
    # by delta (P to Q and Q to P both grow by delta); along it, by almost nothing
    x = np.arange(0, 10, 0.001)
    Q = np.column_stack([x, np.zeros_like(x)])
    shift = delta * np.array([np.cos(heading), np.sin(heading)])
    e = metrics.compare(Q + shift, Q)
    across = abs(shift[1])
    assert e.e_mean == pytest.approx(across, abs=1e-3 + 0.6 * abs(shift[0]) * abs(shift[0]) / 10 + 5e-4)
    assert e.e_mean >= across - 1e-12


def test_icp_init_of_wrong_dimension_is_named():
    Q = room_outline()
    with pytest.raises(ValueError, match="init: expected a \\(2, 2\\) rotation"):
        icp(Q, Q, init=(np.eye(3), np.zeros(3)))


# -- align_maps: trimmed by default, a guard, warnings -----------------------------------
def room_walls(n, rng):
    """Points on the four walls of a 4 x 3 m room."""
    t, side = rng.uniform(0, 1, n), rng.integers(0, 4, n)
    x = np.select([side == 0, side == 1, side == 2], [4 * t, np.full(n, 4.0), 4 * t], np.zeros(n))
    y = np.select([side == 0, side == 1, side == 2], [np.zeros(n), 3 * t, np.full(n, 3.0)], 3 * t)
    return np.column_stack([x, y])


@pytest.mark.parametrize("seed", range(12))
def test_align_never_makes_an_aligned_map_with_5_percent_outliers_worse_by_01_px(seed):
    from tofmap.grid import pixelize
    from tofmap.scoring.align import align_maps

    rng = np.random.default_rng(seed)
    Q = room_walls(4000, rng)
    P = room_walls(800, rng) + rng.normal(0, 0.01, (800, 2))       # aligned, 1 cm noise
    k = len(P) // 20                                               # 5 % outliers in the room
    P[:k] = rng.uniform([-0.5, -0.5], [4.5, 3.5], (k, 2))
    before = metrics.compare(pixelize(P, 0.01), pixelize(Q, 0.01)).e_mean
    safe = align_maps(P, Q)
    after = metrics.compare(pixelize(safe.apply(P), 0.01), pixelize(Q, 0.01)).e_mean
    assert after <= before + 0.1


def test_align_maps_recovers_a_shifted_map_and_reports_everything():
    from tofmap.scoring.align import TRIM, align_maps

    rng = np.random.default_rng(3)
    Q = room_outline()
    P = Q @ rot2(2.0).T + [0.05, -0.03] + rng.normal(0, 0.002, Q.shape)
    safe = align_maps(P, Q)
    assert safe.accepted and safe.error_after < safe.error_before
    s = safe.summary()
    assert s["trim"] == TRIM and s["rotation_deg"] == pytest.approx(-2.0, abs=0.1)
    assert set(s) >= {"rotation_deg", "translation", "fitness", "trim", "accepted", "converged"}
    np.testing.assert_allclose(safe.apply(P), Q, atol=0.01)


def test_align_maps_keeps_a_map_in_place_when_the_motion_does_not_help():
    from tofmap.scoring.align import align_maps

    Q = room_outline()
    safe = align_maps(Q.copy(), Q)
    assert not safe.accepted and np.array_equal(safe.apply(Q), Q)
    assert any("kept in place" in w for w in safe.warnings)
    assert safe.summary()["translation"] == [0.0, 0.0]


def test_align_maps_warns_on_low_fitness_and_large_motion():
    from tofmap.scoring.align import align_maps

    Q = room_outline()
    far = align_maps(Q + [0.5, 0.4], Q, trim=0.0, max_iterations=3)
    text = " ".join(far.warnings)
    assert "low fitness" in text or "more than twice its own median error" in text
    with pytest.raises(ValueError, match="trim"):
        align_maps(Q, Q, trim=1.5)


# -- the inlier distance behind fitness: the coarser map's sampling ----------------------
def test_sample_spacing_counts_repeated_points_once():
    from tofmap.scoring.align import sample_spacing

    assert sample_spacing([(0.0, 0.0), (0.0, 0.0), (1.0, 0.0), (3.0, 0.0)]) == 1.0
    assert sample_spacing([(2.0, 1.0)] * 5) == 0.0
    wall = np.column_stack([np.arange(0, 1, 0.01), np.zeros(100)])
    assert sample_spacing(np.vstack([wall, wall])) == pytest.approx(0.01)


def test_default_inlier_distance_is_three_spacings_of_the_coarser_map():
    from tofmap.scoring.align import INLIER_SPACINGS

    wall = np.column_stack([np.arange(0, 4, 0.001), np.zeros(4000)])
    sparse = wall[::25].copy()                                # every 2.5 cm, 4 mm either side
    sparse[:, 1] = np.where(np.arange(len(sparse)) % 2, 0.004, -0.004)
    spacing = np.hypot(0.025, 0.008)                          # from a point to the next
    for P, Q in ((sparse, wall), (wall, sparse)):             # whichever map is the reference
        assert icp(P, Q).inlier_distance == pytest.approx(INLIER_SPACINGS * spacing)
    assert icp(sparse, wall, resolution=0.05).inlier_distance == pytest.approx(0.15)
    assert icp(sparse, wall, resolution=0.001).inlier_distance == pytest.approx(3 * spacing)
    assert icp(sparse, wall).fitness == 1.0
    assert icp(sparse, wall, inlier_distance=0.002).fitness == 0.0   # an explicit one wins
    with pytest.raises(ValueError, match="resolution"):
        icp(sparse, wall, resolution=0)


def sonar_like_map(rng, Q_walls, n=300, noise=0.005, outliers=0.1):
    """A sparse map of a room's walls (n points, Gaussian noise), a share of them scattered."""
    P = room_walls(n, rng) + rng.normal(0, noise, (n, 2))
    k = int(outliers * n)
    P[:k] = rng.uniform([-1.0, -1.0], [5.0, 4.0], (k, 2))
    return P


@pytest.mark.parametrize("seed", range(5))
def test_a_sparse_aligned_map_against_a_dense_reference_is_not_called_low_fitness(seed):
    # a laser-dense reference (points 0.6 mm apart) and a sonar-like map (300 points, 5 mm
    # noise, 10 % scattered): well aligned, yet within 3 of the laser's spacings (1.8 mm)
    # of it lie only a third of its points, so the reference's spacing alone made it warn
    from tofmap.scoring.align import LOW_FITNESS, align_maps, sample_spacing

    rng = np.random.default_rng(seed)
    Q = room_walls(24000, rng)
    P = sonar_like_map(rng, Q)
    safe = align_maps(P, Q)
    assert safe.fitness > 0.8 and not any("low fitness" in w for w in safe.warnings)
    assert icp(P, Q, inlier_distance=3 * sample_spacing(Q)).fitness < LOW_FITNESS


@pytest.mark.parametrize("seed", range(5))
def test_the_low_fitness_warning_fires_when_no_motion_can_make_the_maps_overlap(seed):
    from tofmap.scoring.align import align_maps

    rng = np.random.default_rng(seed)
    Q = room_walls(24000, rng)
    P = sonar_like_map(rng, Q)
    c = P.mean(axis=0)
    # the map turned 60 deg about its centre: ICP settles where few of its points lie on a wall
    # (turned 30 deg it finds the way back, and rightly does not warn)
    for turned, low in ((60, True), (30, False)):
        safe = align_maps((P - c) @ rot2(turned).T + c, Q)
        assert (safe.fitness < 0.5) == low == any("low fitness" in w for w in safe.warnings)
    # a room 30 % larger than the reference's: no rigid motion puts it on the walls
    safe = align_maps((P - c) * 1.3 + c, Q)
    assert safe.fitness < 0.5 and any("low fitness" in w for w in safe.warnings)


def test_pioneer_bag_aligned_map_passes_and_a_turned_copy_warns(tmp_path, capsys, monkeypatch):
    # the case that motivated the default: a directional-processing map of a simulated Pioneer
    # run, cropped and aligned to its laser (0.6 mm apart), and the same map turned 60 deg
    from tofmap import cli, io
    from tofmap.paper.sim.synthbag import write_pioneer_bag

    monkeypatch.chdir(tmp_path)
    write_pioneer_bag(tmp_path / "pioneer.bag", seed=1, duration=20.0)
    assert cli.main(["bag2log", "pioneer.bag", "--robot", "pioneer3dx", "--out", "run.yaml"]) == 0
    assert cli.main(["bag2laser", "pioneer.bag", "--out", "laser.csv"]) == 0
    capsys.readouterr()
    assert cli.main(["compare", "run.yaml", "laser.csv", "--method", "directional", "--crop",
                     "--align", "--pixel", "0.01", "--format", "json"]) == 0
    out, err = capsys.readouterr()
    al = json.loads(out)["alignment"]
    # the map is in place: ICP finds at most a tiny motion (applied or, when it does not lower
    # the trimmed error, kept in place) and no low-fitness warning
    assert al["fitness"] > 0.8 and "low fitness" not in err
    assert abs(al["rotation_deg"]) < 0.5 and np.hypot(*al["translation"]) < 0.02
    assert cli.main(["map", "run.yaml", "--method", "directional", "--out", "dm.csv"]) == 0
    P = io.read_map("dm.csv")
    c = P.mean(axis=0)
    io.write_map("turned.csv", (P - c) @ rot2(60).T + c)
    capsys.readouterr()
    assert cli.main(["compare", "turned.csv", "laser.csv", "--align", "--format", "json"]) == 0
    out, err = capsys.readouterr()
    assert json.loads(out)["alignment"]["fitness"] < 0.5 and "low fitness" in err
