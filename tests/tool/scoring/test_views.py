"""Tests of tofmap.scoring.views: the sectors a sensor looked through."""
import numpy as np
import pytest

from tofmap.scoring.views import in_sectors


def test_single_sector_angles_and_range():
    pts = [(1, 0), (1, 0.99), (1, 1.01), (0, 1), (-1, 0), (3, 0)]
    mask = in_sectors(pts, [(0, 0)], [0.0], np.deg2rad(45), max_range=2.0)
    np.testing.assert_array_equal(mask, [True, True, False, False, False, False])


def test_union_of_sectors():
    pts = [(1, 0), (0, 1), (-1, 0)]
    mask = in_sectors(pts, [(0, 0), (0, 0)], [0.0, np.pi / 2], np.deg2rad(10))
    np.testing.assert_array_equal(mask, [True, True, False])


def test_matches_brute_force_angles():
    rng = np.random.default_rng(5)
    pts = rng.uniform(-5, 5, size=(400, 2))
    O = rng.uniform(-2, 2, size=(30, 2))
    h = rng.uniform(-np.pi, np.pi, 30)
    half = np.deg2rad(12.2)
    brute = np.zeros(len(pts), bool)
    for o, a in zip(O, h):
        v = pts - o
        diff = np.angle(np.exp(1j * (np.arctan2(v[:, 1], v[:, 0]) - a)))
        brute |= np.abs(diff) <= half
    np.testing.assert_array_equal(in_sectors(pts, O, h, half, chunk=1000), brute)


@pytest.mark.parametrize("kw,msg", [({"half_angle": 0.0}, "half_angle"),
                                    ({"half_angle": 4.0}, "half_angle"),
                                    ({"max_range": -1.0}, "max_range")])
def test_bad_parameters(kw, msg):
    args = {"half_angle": 0.2, "max_range": 1.0, **kw}
    with pytest.raises(ValueError, match=msg):
        in_sectors([(1, 0)], [(0, 0)], [0.0], args["half_angle"], args["max_range"])


def test_per_sector_arrays_of_wrong_shape_are_named():
    with pytest.raises(ValueError, match="headings: expected a scalar or shape \\(2,\\)"):
        in_sectors([(1, 0)], [(0, 0), (1, 1)], [0.0, 1.0, 2.0], 0.2)


# -- the fast path (cells) gives the pairwise answer ------------------------------------
@pytest.mark.parametrize("seed", range(6))
def test_cell_path_equals_the_pairwise_test(seed):
    rng = np.random.default_rng(seed)
    # points on walls (1-D, dense) and scattered (2-D), sectors of every kind
    walls = np.column_stack([rng.uniform(-4, 4, 3000), rng.choice([-2.0, 2.0], 3000)])
    walls += rng.normal(0, 0.003, walls.shape)
    pts = np.vstack([walls, rng.uniform(-5, 5, (3000, 2))])
    K = 40
    O = rng.uniform(-3, 3, (K, 2))
    h = rng.uniform(-np.pi, np.pi, K)
    half = rng.choice([0.02, 0.2129, 0.8, 1.3, 2.2, np.pi], K, p=[0.3, 0.4, 0.1, 0.1, 0.05, 0.05])
    r = rng.choice([0.4, 1.5, 3.0, np.inf], K, p=[0.3, 0.4, 0.25, 0.05])
    r = np.where(half > 1.0, np.minimum(r, 1.5), r)   # wide sectors short, or all is inside
    pairwise = in_sectors(pts, O, h, half, r, chunk=10**12)
    cells = in_sectors(pts, O, h, half, r, chunk=10_000)
    assert 0.05 < pairwise.mean() < 0.95           # a real mix of inside and outside
    np.testing.assert_array_equal(cells, pairwise)


def test_points_on_sector_edges_agree_between_paths():
    # points exactly on the rays and on the arc of a sector: both paths use one predicate
    a = np.linspace(-0.2129, 0.2129, 41)
    r = np.linspace(0, 2, 41)
    edge = np.vstack([np.column_stack([r * np.cos(0.2129), r * np.sin(0.2129)]),
                      np.column_stack([2 * np.cos(a), 2 * np.sin(a)])])
    pts = np.vstack([edge, np.random.default_rng(1).uniform(-3, 3, (5000, 2))])
    args = (np.zeros((3, 2)), [0.0, 2.0, -2.0], 0.2129, 2.0)
    np.testing.assert_array_equal(in_sectors(pts, *args, chunk=10**12), in_sectors(pts, *args, chunk=100))
    assert in_sectors(edge, *args).all()


def test_fov_view_is_the_sector_from_angle_min_to_angle_max():
    from tofmap.scoring.views import fov_view

    v = fov_view([[1.0, 2.0, np.pi / 2]], -np.pi / 4, np.pi / 2)
    assert v.headings[0] == pytest.approx(np.pi / 2 + np.pi / 8) and v.half_angle[0] == pytest.approx(3 * np.pi / 8)
    pts = [(1.0, 3.0), (0.0, 2.0 + 1e-9), (2.0, 2.0 - 1e-3), (1.5, 100.0)]
    np.testing.assert_array_equal(v.contains(pts), [True, True, False, True])
    with pytest.raises(ValueError, match="angle_max must exceed angle_min"):
        fov_view([[0, 0, 0]], 1.0, 0.5)


def test_sonar_view_reaches_past_the_echo_or_to_the_maximum_range():
    from tofmap import Readings
    from tofmap.scoring.views import ECHO_MARGIN, sonar_view

    theta0 = 0.2
    R = Readings([[0, 0], [0, 0]], [0.0, np.pi], [1.0, 6.5], echo=[True, False], theta0=theta0)
    v = sonar_view(R, 6.5)
    np.testing.assert_allclose(v.max_range, [1.0 / np.cos(theta0) + ECHO_MARGIN, 6.5])
    inside = v.contains([(1.0 / np.cos(theta0) + 0.04, 0.0), (1.0 / np.cos(theta0) + 0.06, 0.0),
                         (-6.4, 0.0)])
    np.testing.assert_array_equal(inside, [True, False, True])


def test_nothing_to_score_is_its_own_exception_type():
    """A run with nothing to score is recognised by its type (tofmap.errors.EmptyMapError, a
    ValueError), never by a message's wording: too few points, nothing inside the other
    sensor's view, readings without an echo."""
    from tofmap import Readings
    from tofmap.errors import EmptyMapError, InputError
    from tofmap.mapping import atm
    from tofmap.scoring.views import View, crop_to_common_view
    from tofmap.validation import as_points

    with pytest.raises(EmptyMapError, match="P: is empty"):
        as_points(np.empty((0, 2)), "P")
    with pytest.raises(EmptyMapError, match="has 1 point"):
        as_points([(0.0, 0.0)], "P", min_points=2)
    far = View(np.array([[0.0, 0.0]]), np.array([-np.pi / 2]), 0.1)
    wall = [(x, 1.0) for x in np.linspace(-1, 1, 5)]
    with pytest.raises(EmptyMapError, match="no point of P lies inside"):
        crop_to_common_view(wall, wall, q_view=far)
    with pytest.raises(EmptyMapError, match="no point of Q lies inside"):
        crop_to_common_view(wall, wall, p_view=far)
    silent = Readings([[0.0, 0.0]], [0.0], [5.0], echo=[False])
    with pytest.raises(EmptyMapError, match="has no echoes"):
        atm(silent)
    # other bad input is not "empty": a NaN is a ValueError of another kind
    with pytest.raises(ValueError) as info:
        as_points([(0.0, np.nan)], "P")
    assert not isinstance(info.value, (EmptyMapError, InputError))
