"""Tests of tofmap.paper.sim.sonar: the detector, the echo paths, the outlier mechanisms."""
from dataclasses import replace

import numpy as np
import pytest

from tofmap.paper.sim import beam, crosstalk, robot, sonar
from tofmap.paper.sim.scene import Scene

# noiseless, deterministic mirror physics: no timing noise, no late detection, no random
# events, no rough-surface echo, no side lobes (the rough-surface model: paper/sim/test_backscatter.py)
EXACT = sonar.SonarParams(timing_noise=0.0, rise_time=0.0, crosstalk_rate=0.0, error_rate=0.0,
                          trigger_rate=0.0, backscatter=0.0, side_lobes=False, speckle=False)
# the full model without its random parts (no noise, no random events, no speckle)
QUIET = sonar.SonarParams(timing_noise=0.0, crosstalk_rate=0.0, error_rate=0.0, trigger_rate=0.0,
                          speckle=False)
RNG = lambda: np.random.default_rng(0)  # noqa: E731


def seg(a, b, material="painted_wall"):
    return {"kind": "segment", "a": a, "b": b, "material": material}


def fire(spec, xy, los, params=EXACT, neighbours=None):
    sc = Scene.from_spec(spec)
    firings = robot.Firings(np.atleast_2d(xy), np.atleast_1d(los), neighbours=neighbours)
    return sonar.simulate(sc, firings, RNG(), params)


def test_plane_normal_incidence_gives_perpendicular_distance():
    r = fire([seg((-2, 1.3), (2, 1.3))], (0.1, 0.0), np.pi / 2)
    assert r.echo[0] and r.provenance[0] == "specular"
    assert r.range[0] == pytest.approx(1.3, abs=2e-4)


def test_plane_tilted_within_beam_still_gives_perpendicular_distance():
    # the echo comes from the foot of the perpendicular, not from the LOS point
    r = fire([seg((-2, 1.0), (2, 1.0))], (0, 0), np.pi / 2 + np.radians(6))
    assert r.range[0] == pytest.approx(1.0, abs=2e-4)
    assert r.los_points[0, 1] < 1.0


def test_plane_tilted_beyond_beam_gives_no_echo():
    r = fire([seg((-2, 1.0), (2, 1.0))], (0, 0), np.pi / 2 + np.radians(15))
    assert not r.echo[0] and r.provenance[0] == "none"
    assert r.range[0] == EXACT.r_max


def test_rough_shade_answers_beyond_beam():
    r = fire([seg((-3, 1.0), (3, 1.0), "window_shade")], (0, 0), np.pi / 2 + np.radians(15))
    assert r.echo[0] and r.range[0] > 1.0


def test_corner_answers_at_vertex_distance():
    spec = [seg((0, 1), (-1, 0)), seg((0, 1), (1, 0))]
    for rot in (0.0, 4.0):
        r = fire(spec, (0, -0.5), np.pi / 2 + np.radians(rot))
        assert r.provenance[0] == "corner"
        assert r.range[0] == pytest.approx(1.5, abs=2e-3)


def test_cylinder_answers_at_distance_minus_radius():
    p, c, R = np.array([0.3, -0.2]), np.array([1.0, 0.9]), 0.15
    los = np.arctan2(*(c - p)[::-1]) + np.radians(3)
    r = fire([{"kind": "circle", "centre": c, "radius": R, "material": "painted_wall"}], p, los)
    assert r.range[0] == pytest.approx(np.linalg.norm(p - c) - R, abs=2e-4)


def test_cylinder_weaker_than_plane():
    cyl = fire([{"kind": "circle", "centre": (0, 1.15), "radius": 0.15, "material": "painted_wall"}],
               (0, 0), np.pi / 2)
    pl = fire([seg((-2, 1.0), (2, 1.0))], (0, 0), np.pi / 2)
    ratio = cyl.extra.amplitude[0] / pl.extra.amplitude[0]
    assert ratio == pytest.approx(np.sqrt(0.15 / 1.15), rel=0.05)


def test_edge_answers_at_its_distance():
    # a wall seen edge-on: no face turned to the sensor, only the end diffracts
    r = fire([seg((0.0, 0.8), (0.0, 2.0))], (0.02, 0.0), np.pi / 2)
    assert r.provenance[0] == "edge"
    assert r.range[0] == pytest.approx(np.hypot(0.02, 0.8), abs=2e-4)


def test_multipath_range_exceeds_direct_one():
    # a 45 deg mirror at 1 m folds the beam onto a wall 1.5 m further: order-3 echo
    spec = [seg((0.5, -0.5), (1.5, 0.5)), seg((-1, 1.5), (3, 1.5))]
    r = fire(spec, (0, 0), 0.0)
    assert r.provenance[0] == "multipath"
    assert r.range[0] == pytest.approx(2.5, abs=2e-4)
    assert r.range[0] > 1.0          # the distance to the mirror along the line of sight


def test_crosstalk_range_is_half_the_bistatic_path():
    # i at x=0 faces a wall whose end stops short of j's perpendicular; j only hears i
    spec = [seg((-0.3, 1.0), (0.12, 1.0))]
    xy = np.array([[0.2, 0.0], [0.0, 0.0]])
    p = replace(EXACT, crosstalk="simultaneous", crosstalk_rate=1.0, edge_gain=0.0)
    r = fire(spec, xy, [np.pi / 2, np.pi / 2], p, neighbours=[[1, -1], [0, -1]])
    assert r.provenance[0] == "crosstalk"
    assert r.range[0] == pytest.approx(np.hypot(0.2, 2.0) / 2, abs=2e-4)


def _sequential_pair(params):
    """Transducer 0 at the origin fires, then transducer 2 at (0.2, 0), both facing a wall 1 m
    away (Nomadic's order: 0 before 2)."""
    sc = Scene.from_spec([seg((-2, 1.0), (2, 1.0))])
    firings = robot.Firings([[0.0, 0.0], [0.2, 0.0]], [np.pi / 2, np.pi / 2], pose_id=[0, 0],
                            sensor_id=[0, 2])
    return sonar.simulate(sc, firings, RNG(), params)


def test_sequential_crosstalk_a_late_echo_heard_through_the_receivers_gain():
    p = replace(EXACT, crosstalk="sequential", firing_interval=0.002)   # far shorter than 60 ms
    r = _sequential_pair(p)
    bistatic = np.hypot(0.2, 2.0)                 # 0 -> the wall -> 2, the previous pulse's path
    assert r.provenance[0] == "specular" and r.range[0] == pytest.approx(1.0, abs=2e-4)
    assert r.provenance[1] == "crosstalk"
    assert r.range[1] == pytest.approx((bistatic - p.c * 0.002) / 2, abs=2e-4)   # heard 2 ms late


def test_sequential_crosstalk_at_nomadics_interval_is_never_heard():
    p = replace(EXACT, crosstalk="sequential")    # 60 ms: the late echo is far below threshold
    assert crosstalk.late_bound(p) < p.threshold and not crosstalk.heard_late(p)
    r = _sequential_pair(p)
    assert list(r.provenance) == ["specular", "specular"]
    np.testing.assert_allclose(r.range, [1.0, 1.0], atol=2e-4)


def test_blocked_return_path_gives_no_echo():
    # a cylinder between the sensor and the wall hides the wall's foot of perpendicular
    spec = [seg((-2, 2.0), (2, 2.0)), {"kind": "circle", "centre": (0.0, 1.0), "radius": 0.5,
                                        "material": "painted_wall"}]
    r = fire(spec, (0, 0), np.pi / 2)
    assert r.range[0] == pytest.approx(0.5, abs=2e-4)   # the cylinder, not the wall


def test_late_detection_of_weak_echoes():
    p = replace(EXACT, rise_time=sonar.SonarParams().rise_time)
    strong = fire([seg((-2, 1.0), (2, 1.0))], (0, 0), np.pi / 2, p)
    weak = fire([seg((-2, 1.0), (2, 1.0))], (0, 0), np.pi / 2 + np.radians(9.5), p)
    assert weak.range[0] - 1.0 > strong.range[0] - 1.0 > 0
    assert weak.range[0] - 1.0 <= p.c * p.rise_time / 2 + 1e-9


def test_blanking_hides_close_echoes():
    r = fire([seg((-2, 0.1), (2, 0.1))], (0, 0), np.pi / 2)
    assert not r.echo[0]


def test_erroneous_rate_one_gives_noise_readings():
    p = replace(EXACT, error_rate=1.0)
    r = fire([], np.zeros((50, 2)), np.zeros(50), p)
    assert (r.provenance == "erroneous").all() and r.echo.all()
    assert np.all((r.range >= p.r_min) & (r.range <= p.r_max))


def test_simulate_is_deterministic_for_a_seed():
    sc = Scene.from_spec([seg((-2, 1.0), (2, 1.0))])
    xy, los = np.zeros((20, 2)), np.linspace(1.3, 1.8, 20)
    a = sonar.simulate(sc, robot.Firings(xy, los), np.random.default_rng(5))
    b = sonar.simulate(sc, robot.Firings(xy, los), np.random.default_rng(5))
    assert np.array_equal(a.range, b.range) and (a.provenance == b.provenance).all()


def test_timing_noise_scale():
    p = replace(EXACT, timing_noise=sonar.SonarParams().timing_noise)
    r = fire([seg((-2, 1.0), (2, 1.0))], np.zeros((400, 2)), np.full(400, np.pi / 2), p)
    assert np.std(r.range) == pytest.approx(p.c * p.timing_noise / 2, rel=0.15)


@pytest.mark.parametrize("kwargs", [dict(r_min=-0.1), dict(r_max=0.1), dict(r_max=-1.0),
                                    dict(crosstalk_rate=1.5), dict(error_rate=-0.1),
                                    dict(n_rays=0), dict(threshold=0.0), dict(max_order=0),
                                    dict(backscatter=-0.5), dict(trigger_rate=-1.0),
                                    dict(trigger_rate=np.inf), dict(pulse_cycles=0),
                                    dict(range_scale=3.0)])
def test_bad_sonar_params_raise(kwargs):
    with pytest.raises(ValueError):
        sonar.SonarParams(**kwargs)


def test_rng_must_be_a_generator():
    with pytest.raises(ValueError, match="Generator"):
        sonar.simulate(Scene.from_spec([]), robot.Firings(np.zeros((1, 2)), [0.0]), 42)


def test_echo_paths_lists_the_first_echo_first():
    df = sonar.echo_paths(Scene.from_spec([seg((-2, 1.0), (2, 1.0))]), (0, 0), np.pi / 2, EXACT)
    assert df.loc[0, "provenance"] == "specular"
    assert df.loc[0, "range_m"] == pytest.approx(1.0, abs=1e-4)
    assert df.loc[0, "vertices"].shape == (3, 2)


def test_theta0_used_by_simulator_matches_beam():
    assert EXACT.theta0 == pytest.approx(beam.THETA0)


# -- the listening window: one detector (`sonar._detect`) for every path -----------------

def test_echo_after_listening_window_is_no_echo():
    # a wall at 8 m is loud enough (the threshold is set for 10.7 m) but heard after r_max
    r = fire([seg((-3, 8.0), (3, 8.0))], (0, 0), np.pi / 2)
    assert not r.echo[0] and r.provenance[0] == "none"
    assert r.range[0] == EXACT.r_max and r.extra.amplitude[0] == 0


def test_echo_just_inside_listening_window_is_heard():
    r = fire([seg((-3, 6.4), (3, 6.4))], (0, 0), np.pi / 2)
    assert r.echo[0] and r.provenance[0] == "specular"
    assert r.range[0] == pytest.approx(6.4, abs=2e-4)


def test_crosstalk_after_listening_window_is_no_echo():
    # both sensors face a wall at 8 m: own and crosstalk echoes all come after the window
    p = replace(EXACT, crosstalk_rate=1.0)
    xy = np.array([[0.0, 0.0], [0.2, 0.0]])
    r = fire([seg((-3, 8.0), (3, 8.0))], xy, [np.pi / 2, np.pi / 2], p, neighbours=[[1, -1], [0, -1]])
    assert not r.echo.any() and set(r.provenance) == {"none"}


def test_simulate_reports_the_first_echo_heard_in_the_window_as_echo_paths_does():
    # firings in a big room, walls from 0.1 m to 9 m away: every reading is echo_paths' first
    # heard row (blanked and late echoes skipped), or no echo when no row is heard
    spec = [seg((-9, 0.0), (9, 0.0)), seg((-9, 9.0), (9, 9.0)), seg((9.0, 0), (9.0, 9)),
            seg((-9.0, 0), (-9.0, 9))]
    sc = Scene.from_spec(spec)
    n = 150
    rng = np.random.default_rng(1)
    xy = np.column_stack([rng.uniform(-8.9, 8.9, n), rng.uniform(0.1, 8.9, n)])
    los = rng.integers(0, 4, n) * np.pi / 2 + np.radians(rng.uniform(-10, 10, n))   # near a normal
    p = QUIET
    r = sonar.simulate(sc, robot.Firings(xy, los), np.random.default_rng(2), p)
    late = 0
    for i in range(n):
        df = sonar.echo_paths(sc, xy[i], los[i], p)
        late += bool(len(df) and not df["heard"].any())
        if len(df) and df.loc[0, "heard"]:
            assert r.echo[i] and r.range[i] == df.loc[0, "t_det_range_m"]
            assert r.provenance[i] == df.loc[0, "provenance"]
        else:
            assert not r.echo[i] and r.range[i] == p.r_max and r.provenance[i] == "none"
    assert late > 10 and r.echo.sum() > 50


def test_detect_window_bounds():
    p = sonar.SonarParams(rise_time=0.0)
    L = 2 * np.array([0.1, p.r_min + 1e-9, 3.0, p.r_max - 1e-9, 6.6])
    _, r, heard = sonar._detect(L, np.ones(5), p)
    np.testing.assert_allclose(r, L / 2)
    assert list(heard) == [False, True, True, True, False]
    _, _, weak = sonar._detect(L, np.full(5, p.threshold / 2), p)
    assert not weak.any()


def test_echo_paths_marks_echoes_after_the_window():
    df = sonar.echo_paths(Scene.from_spec([seg((-3, 8.0), (3, 8.0))]), (0, 0), np.pi / 2, EXACT)
    assert len(df) and not df["heard"].any()
    assert df.loc[0, "t_det_range_m"] == pytest.approx(8.0, abs=1e-4)


def test_echo_paths_first_heard_row_is_what_simulate_reports():
    # a near wall inside the blanking distance and a far one behind a gap in it
    spec = [seg((-2, 0.1), (-0.01, 0.1)), seg((0.01, 0.1), (2, 0.1)), seg((-3, 1.2), (3, 1.2))]
    p = QUIET
    df = sonar.echo_paths(Scene.from_spec(spec), (0, 0), np.pi / 2, p)
    assert not df["heard"].all()                 # the near wall's echoes are blanked
    r = fire(spec, (0, 0), np.pi / 2, p)
    assert df.loc[0, "heard"] and r.echo[0]
    assert df.loc[0, "t_det_range_m"] == r.range[0]
    assert df.loc[0, "provenance"] == r.provenance[0]
