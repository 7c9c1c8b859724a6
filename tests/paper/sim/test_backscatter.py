"""The rough-surface echo, the side lobes, speckle, noise triggers and the range scale of
`tofmap.paper.sim`: limits (`SPECULAR_MODEL`'s settings give the specular-only model of earlier
versions exactly; backscatter 0 alone does not), closed forms,
symmetry, monotony and determinism per seed."""
from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tofmap.paper.sim import beam, echoes, materials, robot, sonar
from tofmap.paper.sim.scene import Scene

DATA = Path(__file__).parent / "data"
# the full model without its random parts
QUIET = sonar.SonarParams(timing_noise=0.0, crosstalk_rate=0.0, trigger_rate=0.0, speckle=False)


#: The painted wall of these physics checks, at a fixed roughness of 0.2 mm rather than the
#: calibrated one, so that a recalibration does not move what they check.
PLASTER = replace(materials.MATERIALS["painted_wall"], roughness=0.2e-3)


def wall(d, material=PLASTER, half=20.0):
    return Scene.from_spec([{"kind": "segment", "a": (-half, d), "b": (half, d), "material": material}])


def tilted(scene, tilts_deg, params=QUIET, seed=0):
    f = robot.Firings(np.zeros((len(tilts_deg), 2)), np.pi / 2 + np.radians(tilts_deg))
    return sonar.simulate(scene, f, np.random.default_rng(seed), params)


# -- the specular-only model is kept exactly ----------------------------------------------
# the scenes and motions of experiments 1 and 2 as the earlier version generated them
_EARLIER = {
    1: ([{"kind": "segment", "a": (0.0, 1.0), "b": (-0.7071, 0.2929), "material": "painted_wall"},
         {"kind": "segment", "a": (0.0, 1.0), "b": (0.7071, 0.2929), "material": "painted_wall"}],
        robot.rotation((0.0, 0.0), 90.0, -30.0, 30.0, 1.0)),
    2: ([{"kind": "curve", "x": np.round(np.linspace(-1.825, 1.825, 9), 6).tolist(),
          "y": [1.10, 0.95, 0.85, 0.95, 1.10, 1.15, 1.05, 0.90, 0.95], "material": "cardboard"},
         {"kind": "polyline", "points": [(-3.0, -1.8), (3.2, -1.8), (3.2, 3.0), (-3.0, 3.0)],
          "closed": True, "material": "painted_wall"},
         {"kind": "polyline", "points": [(2.2, 0.2), (2.8, 0.2), (2.8, 0.8), (2.2, 0.8)],
          "closed": True, "material": "metal"},
         {"kind": "edge", "point": (2.2, 0.2)}, {"kind": "edge", "point": (2.8, 0.2)},
         {"kind": "edge", "point": (2.2, 0.8)}, {"kind": "edge", "point": (2.8, 0.8)},
         {"kind": "circle", "centre": (-2.3, 0.9), "radius": 0.2, "material": "painted_wall"}],
        robot.translation((-0.75, 0.0), (0.75, 0.0), 0.025, 90.0)),
}


@pytest.mark.parametrize("experiment", [1, 2])
def test_specular_model_gives_the_earlier_versions_readings_exactly(experiment):
    # data/specular_model_reference.csv: simulate(..., default_rng(7), SonarParams()) of the
    # version before the rough-surface model, on these scenes (curves sampled every 2 cm)
    spec, poses = _EARLIER[experiment]
    r = sonar.simulate(Scene.from_spec(spec, curve_spacing=0.02), robot.fire(poses, robot.FRONT_FIVE),
                       np.random.default_rng(7), sonar.SPECULAR_MODEL)
    ref = pd.read_csv(DATA / "specular_model_reference.csv")
    ref = ref[ref.experiment == experiment]
    np.testing.assert_array_equal(np.round(r.range, 9), ref.range_m.to_numpy())
    np.testing.assert_array_equal(r.provenance.astype(str), ref.provenance.to_numpy())
    np.testing.assert_array_equal(np.round(r.extra.amplitude.to_numpy(), 9), ref.amplitude.to_numpy())


def test_backscatter_zero_alone_is_not_the_specular_model():
    """The specular-only model takes SPECULAR_MODEL's seven settings; backscatter 0 alone keeps
    the side lobes, the 16-cycle rise, noise triggers and today's crosstalk."""
    spec, poses = _EARLIER[2]
    args = (Scene.from_spec(spec, curve_spacing=0.02), robot.fire(poses, robot.FRONT_FIVE))
    alone = sonar.simulate(*args, np.random.default_rng(7), replace(sonar.SonarParams(), backscatter=0.0))
    ref = pd.read_csv(DATA / "specular_model_reference.csv")
    assert not np.array_equal(np.round(alone.range, 9), ref[ref.experiment == 2].range_m.to_numpy())


def test_backscatter_zero_leaves_no_diffuse_candidate_and_the_mirror_echo_whole():
    sc = wall(1.0)
    p0 = replace(QUIET, backscatter=0.0)
    c0 = echoes.echo_candidates(sc, [[0, 0]], [np.pi / 2], [[0, 0]], [np.pi / 2], p0)
    c1 = echoes.echo_candidates(sc, [[0, 0]], [np.pi / 2], [[0, 0]], [np.pi / 2], QUIET)
    assert echoes.DIFFUSE not in c0["kind"] and echoes.DIFFUSE in c1["kind"]
    s = PLASTER.scattering(beam.wavenumber(QUIET.c))
    spec0 = c0["amplitude"][c0["kind"] == echoes.SPECULAR].max()
    spec1 = c1["amplitude"][c1["kind"] == echoes.SPECULAR].max()
    assert spec1 == pytest.approx(spec0 * np.sqrt(1 - s), rel=1e-12)   # energy kept


# -- the rough-surface echo ---------------------------------------------------------------
def test_scattering_share_is_the_rayleigh_kirchhoff_loss():
    m = materials.Material("x", 1.0, 0.01, roughness=0.3e-3)
    k = beam.wavenumber()
    assert m.scattering(k) == pytest.approx(1 - np.exp(-(2 * k * 0.3e-3) ** 2))
    assert materials.Material("y", 1.0, 0.01).scattering(k) == 0.0


def test_bad_roughness_raises():
    with pytest.raises(ValueError, match="roughness"):
        materials.Material("x", 1.0, 0.01, roughness=-1e-4)
    with pytest.raises(ValueError, match="roughness"):
        materials.Material("x", 1.0, 0.01, roughness=0.05)


def test_diffuse_amplitude_closed_form_on_axis():
    # a wall at d, the sensor's axis tilted by i: the on-axis ray hits at range d / cos i
    d, i = 1.2, np.radians(30.0)
    sc = wall(d)
    p = replace(QUIET, side_lobes=False, n_rays=1)       # one ray, on the axis
    c = echoes.echo_candidates(sc, [[0, 0]], [np.pi / 2 + i], [[0, 0]], [np.pi / 2 + i], p)
    diff = c["kind"] == echoes.DIFFUSE
    assert diff.sum() == 1
    rho = d / np.cos(i)
    m = PLASTER
    s = m.scattering(beam.wavenumber(p.c))
    cell = p.c * p.pulse_cycles / beam.F0 / 2
    width = beam.two_way_width(p.c)
    want = (m.reflectance * np.cos(i) * np.sqrt(4 * s * width * cell / (np.pi * rho * np.sin(i)))
            * np.exp(-echoes.absorption(p) * 2 * rho))
    assert c["amplitude"][diff][0] == pytest.approx(want, rel=1e-9)
    assert c["length"][diff][0] == pytest.approx(2 * rho, rel=1e-12)


def test_diffuse_echo_falls_with_range_and_incidence():
    p = replace(QUIET, side_lobes=False, n_rays=1)

    def amp(d, tilt):
        los = np.pi / 2 + np.radians(tilt)
        c = echoes.echo_candidates(wall(d), [[0, 0]], [los], [[0, 0]], [los], p)
        return c["amplitude"][c["kind"] == echoes.DIFFUSE][0]

    ranges = [amp(d, 20.0) for d in (0.4, 0.7, 1.0, 1.4)]
    assert np.all(np.diff(ranges) < 0)
    tilts = [amp(0.4, t) for t in (20.0, 30.0, 40.0, 50.0)]
    assert np.all(np.diff(tilts) < 0)


def test_painted_wall_answers_off_normal_where_the_mirror_model_is_silent():
    tilts = np.array([15.0, 25.0, 35.0])
    rough = tilted(wall(1.0), tilts)
    mirror = tilted(wall(1.0), tilts, replace(QUIET, backscatter=0.0))
    assert rough.echo.all() and set(rough.provenance) == {"diffuse"}
    assert not mirror.echo.any()
    # the point heard lies inside the beam, so no farther than d / cos(tilt + theta0), plus
    # the late detection of a weak echo
    lo = 1.0
    hi = 1.0 / np.cos(np.radians(tilts) + beam.THETA0) + QUIET.c * QUIET.rise_time / 2
    assert np.all((rough.range >= lo) & (rough.range <= hi))


def test_rougher_surfaces_answer_further_off_normal():
    tilts = np.arange(0.0, 80.0, 1.0)

    def widest(roughness):
        m = replace(materials.MATERIALS["painted_wall"], roughness=roughness)
        sc = Scene.from_spec([{"kind": "segment", "a": (-20, 1.0), "b": (20, 1.0), "material": m}])
        r = tilted(sc, tilts)
        return tilts[r.echo].max()

    w = [widest(v) for v in (0.0, 0.05e-3, 0.2e-3, 0.8e-3)]
    assert w[0] < beam.np.degrees(beam.THETA0) < w[2] and np.all(np.diff(w) >= 0) and w[3] > w[1]


@settings(max_examples=25, deadline=None)
@given(st.floats(0.4, 2.5), st.floats(-60.0, 60.0), st.floats(-1.0, 1.0))
def test_mirrored_scene_gives_the_same_reading(d, tilt, x0):
    # the model is symmetric: mirror the scene and the firing about x = 0
    spec = lambda s: [{"kind": "segment", "a": (s * -3.0, d), "b": (s * 2.0, d),  # noqa: E731
                       "material": "painted_wall"},
                      {"kind": "segment", "a": (s * 2.0, d), "b": (s * 2.0, 0.0),
                       "material": "smooth_wood"}]
    los = np.pi / 2 + np.radians(tilt)
    a = sonar.simulate(Scene.from_spec(spec(1)), robot.Firings([[x0, 0.0]], [los]),
                       np.random.default_rng(0), QUIET)
    b = sonar.simulate(Scene.from_spec(spec(-1)), robot.Firings([[-x0, 0.0]], [np.pi - los]),
                       np.random.default_rng(0), QUIET)
    assert a.echo[0] == b.echo[0] and a.provenance[0] == b.provenance[0]
    assert a.range[0] == pytest.approx(b.range[0], abs=2e-3)


# -- speckle --------------------------------------------------------------------------------
def test_speckle_keeps_the_mean_echo_energy():
    rng = np.random.default_rng(3)
    sp = rng.rayleigh(np.sqrt(0.5), (4000, sonar.SPECKLE_CELLS))
    n = 4000
    cand = {"firing": np.arange(n), "length": np.full(n, 2.0), "amplitude": np.ones(n),
            "kind": np.full(n, echoes.DIFFUSE), "order": np.ones(n, int)}
    out = sonar._speckle(cand, sp, QUIET)
    assert np.mean(out["amplitude"] ** 2) == pytest.approx(1.0, rel=0.06)
    cand["kind"] = np.full(n, echoes.SPECULAR)                      # mirror echoes untouched
    assert np.array_equal(sonar._speckle(cand, sp, QUIET)["amplitude"], np.ones(n))


def test_simulate_is_deterministic_per_seed_with_every_random_part_on():
    sc = Scene.from_spec([{"kind": "polyline", "points": [(-2, 0), (2, 0), (2, 3), (-2, 3)],
                           "closed": True, "material": "painted_wall"}])
    f = robot.fire(robot.translation((-1, 1), (1, 1), 0.1, 60.0), robot.ALL_SIXTEEN)
    p = sonar.SonarParams(crosstalk_rate=0.3, trigger_rate=5.0)
    a, b = (sonar.simulate(sc, f, np.random.default_rng(11), p) for _ in range(2))
    c = sonar.simulate(sc, f, np.random.default_rng(12), p)
    assert np.array_equal(a.range, b.range) and (a.provenance == b.provenance).all()
    assert not np.array_equal(a.range, c.range)


# -- noise triggers and the range scale -----------------------------------------------------
def test_trigger_probability_follows_the_listening_time_before_the_first_echo():
    lam, n = 4.0, 6000
    p = replace(QUIET, trigger_rate=lam)
    silent = tilted(Scene.from_spec([]), np.zeros(n), p)
    window = 2 * (p.r_max - p.r_min) / p.c
    assert (silent.provenance == "erroneous").mean() == pytest.approx(1 - np.exp(-lam * window), rel=0.1)
    near = tilted(wall(1.0), np.zeros(n), p, seed=1)
    err = near.provenance == "erroneous"
    t = 2 * (1.0 - p.r_min) / p.c
    assert err.mean() == pytest.approx(1 - np.exp(-lam * t), rel=0.25)
    assert np.all(near.range[err] < 1.0) and np.all(near.range[err] >= p.r_min)


def test_range_scale_multiplies_every_reported_range():
    r1 = tilted(wall(1.3), [0.0, 20.0])
    r2 = tilted(wall(1.3), [0.0, 20.0], replace(QUIET, range_scale=1.01))
    np.testing.assert_allclose(r2.range, 1.01 * r1.range)


def test_rough_wall_seen_through_a_mirror_answers_at_the_folded_range():
    # a smooth 45 deg mirror folds the beam onto a rough wall; the wall's backscatter comes
    # back along the mirror: multipath at the folded range, with the amplitude of that wall
    # seen head-on through a mirror: R_mirror^2 R_wall x the rough-surface factor
    mirror = replace(materials.MATERIALS["glass"], reflectance=0.99)
    rough = replace(materials.MATERIALS["painted_wall"], roughness=0.5e-3)
    spec = [{"kind": "segment", "a": (0.5, -0.5), "b": (1.5, 0.5), "material": mirror},
            {"kind": "segment", "a": (-1.0, 1.5), "b": (3.0, 1.5), "material": rough}]
    p = replace(QUIET, side_lobes=False, n_rays=1, max_order=2)
    los = np.radians(8.0)           # the folded ray meets the rough wall 8 deg off its normal
    c = echoes.echo_candidates(Scene.from_spec(spec), [[0, 0]], [los], [[0, 0]], [los], p)
    back = (c["kind"] == echoes.MULTIPATH) & (c["order"] == 2)
    assert back.sum() == 1
    t1 = 1.0 / (np.cos(los) - np.sin(los))                 # to the mirror y = x - 1
    t2 = (1.5 - t1 * np.sin(los)) / np.cos(los)           # on to the wall, 8 deg off normal
    d = t1 + t2
    assert c["length"][back][0] == pytest.approx(2 * d, rel=1e-9)
    s_wall = rough.scattering(beam.wavenumber(p.c))
    cell = p.c * p.pulse_cycles / beam.F0 / 2
    width = beam.two_way_width(p.c)
    want = (0.99 ** 2 * rough.reflectance * np.cos(los)
            * np.sqrt(4 * s_wall * width * cell / (np.pi * d * np.sin(los)))
            * np.exp(-echoes.absorption(p) * 2 * d))
    assert c["amplitude"][back][0] == pytest.approx(want, rel=1e-9)
