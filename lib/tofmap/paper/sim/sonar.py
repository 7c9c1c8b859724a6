"""Time-of-flight simulator for the Polaroid 6500 ring: trace sound, not lines of sight.

The model is in docs/model.md, with the source of every parameter. Per firing of
transducer j:

1-4. the echoes that reach the receiver, with their amplitudes and paths
   (`echoes.echo_candidates`: a fan of rays across the beam, up to `max_order` specular
   reflections, the rough-surface echo of every surface hit, diffracting edges);
   the receiver's time-varying gain cancels spherical spreading (see `SonarParams.threshold`),
   so a plane at normal incidence gives a = 10^(-alpha_air 2 d / 20) at any distance d. A
   rough-surface echo sums many scatterers with random phases, so its amplitude is
   Rayleigh-distributed from firing to firing (speckle, one draw per firing and range cell);
5. the detector fires at the first candidate time t = L / c + t_rise * threshold / a over
   candidates with a >= threshold (the envelope of the echo rises over one pulse length, so
   weak echoes cross the threshold later), plus Gaussian timing noise; r = s c t / 2, s the
   run's range-scale error (`range_scale`). It listens only from the end of the blanking
   time to the end of the listening window: an echo detected at r < r_min or r > r_max is not
   heard (`_detect`, the one place where this is decided);
6. crosstalk (`crosstalk`): the late echoes of the pulses fired before, in the ring's firing
   order (`firing_interval`, `firing_order`), heard through the receiver's time-varying gain,
   compete for the first arrival ("sequential", the default); or, as in earlier versions,
   with probability `crosstalk_rate` a ring neighbour's pulse is in the air at the same time
   ("simultaneous");
7. noise triggers: the detector is triggered by interference at the times of a Poisson
   process of rate `trigger_rate` per second of listening; one that comes before the first
   echo is what the module reports (`error_rate`: the older model, a trigger at a uniformly
   random time in the window of a share of firings);
8. nothing above threshold in the window -> no echo (range = r_max, `echo = False`).

Every random draw comes from the one `numpy.random.Generator` passed in, always the same
number of draws per firing for a given `SonarParams`, so that data are reproducible.
`SPECULAR_MODEL` is the specular-only model of earlier versions, kept as a comparison.
"""
from __future__ import annotations

import numpy as np

from ...facts import OUTLIER_PROVENANCES, PROVENANCES
from ...readings import Readings
from . import beam
from .crosstalk import heard_late, previous_firings, tvg_gain
from .echoes import CROSSTALK, DIFFUSE, ERRONEOUS, MULTIPATH, NONE, echo_candidates
from .robot import Firings
from .scene import Scene
from .sonar_params import SPECULAR_MODEL, TRIGGER_RATE, SonarParams  # noqa: F401 (re-exported)


def _detect(length, amplitude, params, delay=0.0, noise=0.0):
    """The detector (step 5): when it fires on an echo, the range it reports, and whether it
    hears the echo at all. Every path from candidates to readings goes through here.

    Parameters
    ----------
    length, amplitude : arrays
        Acoustic path (m) and amplitude of each candidate echo.
    params : SonarParams
    delay : float or array, s
        How long before the receiver's own firing the transmitter fired (crosstalk): a late
        echo is heard through the receiver's time-varying gain, which has compensated only
        the spreading of the path c t it heard (`crosstalk.tvg_gain`).
    noise : float or array, s
        Timing noise of the firing each candidate belongs to.

    Returns
    -------
    t : detection time without noise, L / c - delay + t_rise * threshold / a (s): weak echoes
        cross the threshold later on the rising envelope;
    r : the range reported, c (t + noise) / 2 (m);
    heard : amplitude >= threshold and r_min <= r <= r_max: the receiver is blanked while the
        transducer rings, and stops listening at the end of the window (the Sensus 200
        reports nothing beyond r_max).
    """
    c = params.c
    length, amplitude = np.asarray(length, float), np.asarray(amplitude, float)
    if np.any(np.asarray(delay) > 0):
        amplitude = amplitude * tvg_gain(length, delay, c)
    with np.errstate(divide="ignore"):
        t = length / c - delay + params.rise_time * params.threshold / amplitude
    r = c * (t + noise) / 2.0
    heard = (amplitude >= params.threshold) & (r >= params.r_min) & (r <= params.r_max)
    return t, r, heard


def _first_arrival(cand, n, params, delay=0.0, noise=None):
    """Per firing: the first candidate the detector hears (`_detect`): its detection time
    (inf: nothing heard), reported range (inf: nothing heard), kind and amplitude. `noise`
    is each firing's timing noise (s), the same for all of its candidates; `delay` is a time
    (s), or one per firing."""
    t_det = np.full(n, np.inf)
    r_det = np.full(n, np.inf)
    kind = np.full(n, NONE)
    amp = np.zeros(n)
    noise = np.zeros(n) if noise is None else np.asarray(noise, float)
    if len(cand["firing"]):
        f = cand["firing"]
        d = np.asarray(delay, float)[f] if np.ndim(delay) else delay
        t, r, ok = _detect(cand["length"], cand["amplitude"], params, d, noise[f])
        f, t, r, k, a = f[ok], t[ok], r[ok], cand["kind"][ok], cand["amplitude"][ok]
        order = np.lexsort((t, f))
        f, t, r, k, a = f[order], t[order], r[order], k[order], a[order]
        first = np.r_[True, f[1:] != f[:-1]] if len(f) else np.zeros(0, bool)
        t_det[f[first]], r_det[f[first]] = t[first], r[first]
        kind[f[first]], amp[f[first]] = k[first], a[first]
    return t_det, r_det, kind, amp


def _check_rng(who: str, rng) -> None:
    if not isinstance(rng, np.random.Generator):
        raise ValueError(f"{who}: rng must be a numpy.random.Generator (seed it for reproducible data)")


def _check_firings(who: str, firings) -> Firings:
    if not isinstance(firings, Firings):
        raise ValueError(f"{who}: expected a robot.Firings (the batch of firings), got "
                         f"{type(firings).__name__}")
    return firings


def _speckle(cand, speckle, params) -> dict:
    """The candidates with each rough-surface echo's amplitude times its firing's speckle
    draw for its range cell (cells of c T_pulse / 2; `speckle` is (n, SPECKLE_CELLS))."""
    if speckle is None or not len(cand["firing"]):
        return cand
    diffuse = cand["kind"] == DIFFUSE
    if not diffuse.any():
        return cand
    cell = params.c * params.pulse_cycles / beam.F0 / 2.0
    k = np.floor(cand["length"][diffuse] / 2.0 / cell).astype(np.int64) % speckle.shape[1]
    amp = cand["amplitude"].copy()
    amp[diffuse] *= speckle[cand["firing"][diffuse], k]
    return {**cand, "amplitude": amp}


def _late_echoes(scene, firings, params, noise, speckle, t_det, r_det, kind, amp) -> None:
    """Sequential crosstalk (step 6): each firing hears the late echoes of the pulses fired
    before it in the ring's order (`crosstalk.previous_firings`), traced with
    `late_max_order` bounces, through its time-varying gain; one that the detector hears
    before the firing's own first echo becomes its reading (in place, on the arrays)."""
    from dataclasses import replace

    rows, earlier, k = previous_firings(firings.pose_id, firings.sensor_id, params.firing_order,
                                        params.late_pulses)
    if not len(rows):
        return
    xy, los = firings.sensor_xy, firings.los
    cand = echo_candidates(scene, xy[earlier], los[earlier], xy[rows], los[rows],
                           replace(params, max_order=params.late_max_order))
    cand = _speckle(cand, None if speckle is None else speckle[rows], params)
    t, r, _, a = _first_arrival(cand, len(rows), params, k * params.firing_interval, noise[rows])
    order = np.lexsort((t, rows))                    # each receiver's earliest late arrival
    first = order[np.r_[True, rows[order][1:] != rows[order][:-1]]]
    rw, t, r, a = rows[first], t[first], r[first], a[first]
    win = t < t_det[rw]
    t_det[rw[win]], r_det[rw[win]] = t[win], r[win]
    kind[rw[win]], amp[rw[win]] = CROSSTALK, a[win]


#: Range cells per firing with their own speckle draw: 128 cells of 5.6 cm cover 7.1 m, more
#: than the listening window, so no two cells of one firing share a draw.
SPECKLE_CELLS = 128


def simulate(scene: Scene, firings: Firings, rng: np.random.Generator,
             params: SonarParams = SonarParams()) -> Readings:
    """Simulate one reading per firing; the batch's rows are the firings.

    Parameters
    ----------
    scene : Scene
    firings : robot.Firings
        Where each transducer is and looks, its pose and id (which sets the firing order of
        sequential crosstalk), and its ring neighbours fired at the same pose (the partners of
        simultaneous crosstalk).
    rng : numpy.random.Generator
        The experiment's one generator; per firing always 5 draws, plus `SPECKLE_CELLS`
        speckle draws when rough-surface echoes and speckle are on, plus one waiting time
        when `trigger_rate` > 0, plus `SPECKLE_CELLS` more for the late echoes when any can
        be heard (`crosstalk.heard_late`: never at the documented 60 ms).
    params : SonarParams

    Returns
    -------
    Readings with provenance, the beam's theta0 and an ``amplitude`` extra column (0 for no
    echo and erroneous readings).
    """
    import pandas as pd

    _check_rng("simulate", rng)
    firings = _check_firings("simulate", firings)
    sensor_xy, los, n = firings.sensor_xy, firings.los, len(firings)
    # draws, a fixed number per firing whatever happens, so streams stay aligned
    noise = rng.normal(0.0, params.timing_noise, n)
    xt_event = rng.random(n) < params.crosstalk_rate
    xt_side = rng.integers(0, 2, n)
    err_event = rng.random(n) < params.error_rate
    err_range = rng.uniform(params.r_min, params.r_max, n)
    speckle = None
    if params.backscatter > 0 and params.speckle:
        # Rayleigh amplitude with mean square 1: the mean echo energy is kept
        speckle = rng.rayleigh(np.sqrt(0.5), (n, SPECKLE_CELLS))
    wait = rng.exponential(1.0 / params.trigger_rate, n) if params.trigger_rate > 0 else None

    late = heard_late(params)             # depends on params only: the draws stay aligned
    late_speckle = None
    if late and speckle is not None:
        late_speckle = rng.rayleigh(np.sqrt(0.5), (n, SPECKLE_CELLS))

    # simultaneous crosstalk (earlier versions): the firings whose ring neighbour's pulse is in
    # the air, with that partner
    rows = np.zeros(0, np.int64)
    if n and params.crosstalk == "simultaneous":
        nb = firings.neighbours
        partner = np.where(xt_side == 0, nb[:, 0], nb[:, 1])
        partner = np.where(partner < 0, np.where(xt_side == 0, nb[:, 1], nb[:, 0]), partner)
        rows = np.flatnonzero(xt_event & (partner >= 0))
    # one batch: the own (monostatic) firings, then the bistatic ones of crosstalk
    tx = np.r_[np.arange(n), partner[rows]] if len(rows) else np.arange(n)
    rx = np.r_[np.arange(n), rows]
    cand = echo_candidates(scene, sensor_xy[tx], los[tx], sensor_xy[rx], los[rx], params)
    cand = _speckle(cand, None if speckle is None else speckle[rx], params)
    mine = cand["firing"] < n
    own = {key: v[mine] for key, v in cand.items()}
    t_det, r_det, kind, amp = _first_arrival(own, n, params, noise=noise)
    if len(rows):
        xt = {key: v[~mine] for key, v in cand.items()}
        xt["firing"] = xt["firing"] - n
        tx_t, tx_r, _, tx_a = _first_arrival(xt, len(rows), params, params.crosstalk_delay,
                                             noise[rows])
        win = tx_t < t_det[rows]
        t_det[rows[win]], r_det[rows[win]] = tx_t[win], tx_r[win]
        kind[rows[win]], amp[rows[win]] = CROSSTALK, tx_a[win]
    if late and n:
        _late_echoes(scene, firings, params, noise, late_speckle, t_det, r_det, kind, amp)

    echo = np.isfinite(t_det)             # an echo heard in the listening window
    rng_m = np.where(echo, r_det, params.r_max)
    spike = err_event & (err_range < np.where(echo, rng_m, np.inf))
    if wait is not None:
        # the first noise trigger after blanking, if it comes before the first echo
        trig = params.r_min + params.c * wait / 2.0
        early = (trig < np.where(echo, rng_m, np.inf)) & (trig <= params.r_max) & ~spike
        err_range = np.where(early, trig, err_range)
        spike |= early
    rng_m = np.where(spike, err_range, rng_m)
    kind = np.where(spike, ERRONEOUS, kind)
    amp = np.where(spike, 0.0, amp)
    echo = echo | spike
    if params.range_scale != 1.0:
        rng_m = np.where(echo, rng_m * params.range_scale, rng_m)
    prov = np.array(PROVENANCES, dtype=object)[kind]
    return Readings(sensor_xy, los, rng_m, echo, firings.pose_id, firings.sensor_id, prov,
                    extra=pd.DataFrame({"amplitude": amp}), theta0=params.theta0)


def echo_paths(scene: Scene, sensor_xy, los, params: SonarParams = SonarParams(), rx_xy=None, rx_los=None,
               delay: float | None = None):
    """The candidate echoes of ONE firing, with their paths, as the detector sees them.

    For figures and for tracing a reading to its mechanism. Returns a pandas DataFrame with
    columns range_m (half the path), amplitude, order, provenance, t_det_range_m (range at
    which the detector fires, including late detection; no timing noise), heard (the
    detector hears it: in the listening window [r_min, r_max], `_detect`, as `simulate`
    decides) and vertices. Rows the detector hears come first, earliest first (so row 0 is
    the echo `simulate` would report, if any), then the rest (blanked, or after the end
    of the window), earliest first. With `rx_xy`, the firing is bistatic (crosstalk): the
    transmitter fired `delay` s before the receiver (default: `params.firing_interval` for
    sequential crosstalk, `params.crosstalk_delay` for simultaneous).
    """
    import pandas as pd

    sx = np.asarray(sensor_xy, float).reshape(1, 2)
    rx = sx if rx_xy is None else np.asarray(rx_xy, float).reshape(1, 2)
    rl = los if rx_los is None else rx_los
    if delay is None:
        delay = (0.0 if rx_xy is None else params.crosstalk_delay if params.crosstalk == "simultaneous"
                 else params.firing_interval)
    cand = echo_candidates(scene, sx, [los], rx, [rl], params, paths=True)
    _, r, heard = _detect(cand["length"], cand["amplitude"], params, delay)
    df = pd.DataFrame({"range_m": cand["length"] / 2, "amplitude": cand["amplitude"],
                       "order": cand["order"], "provenance": np.array(PROVENANCES)[cand["kind"]],
                       "t_det_range_m": r, "heard": heard, "vertices": cand["vertices"]})
    df = df.iloc[np.lexsort((r, ~heard))] if len(df) else df
    return df.reset_index(drop=True)


#: What `outlier_readings` can make: the outlier mechanisms of Section 4.
OUTLIER_KINDS = OUTLIER_PROVENANCES


def outlier_readings(scene: Scene, firings: Firings, rng: np.random.Generator,
                     params: SonarParams = SonarParams(), kind: str = "multipath") -> Readings:
    """The reading each firing WOULD give if its first detectable arrival were an outlier echo.

    For the outlier studies of Section 5 (Barshan 2008 names higher-order reflections and
    crosstalk as the sources of the ultrasonic maps' outliers, Section 4): the same physics
    as `simulate` (candidates of `echo_candidates`, detection threshold, blanking, late
    detection of weak echoes, Gaussian timing noise), but the first arrival is taken over
    one kind of echo only, with no rate deciding whether it happens:

    - ``"multipath"``: the own echoes of order >= 2 that are not a corner's retro-reflection
      (provenance code multipath of `echo_candidates`);
    - ``"crosstalk"``: the bistatic echoes s_i -> surfaces -> s_j of either ring neighbour i
      of firing j, both pulses leaving at once (`params.crosstalk_delay` is honoured), so
      the range is half the bistatic path (plus late detection and noise): what a crosstalk
      reading would look like if a neighbour's pulse were in the air, whatever the model's
      `crosstalk` mechanism (at the documented 60 ms firing interval, sequential crosstalk
      itself gives none);
    - ``"erroneous"``: the detector triggered by noise (step 7 of `simulate`) at a uniformly
      random range in [r_min, r_max], for every firing.

    A firing with no such echo that the detector hears (above threshold, inside the listening
    window [r_min, r_max] after timing noise: `_detect`, exactly as in `simulate`)
    contributes nothing.

    Parameters
    ----------
    scene, firings, params : as for `simulate` (``kind="crosstalk"`` needs the firings'
        ring neighbours, as `robot.fire` gives them).
    rng : numpy.random.Generator
        One timing-noise draw per firing, always (reproducible whatever the scene), and for
        ``"erroneous"`` one uniform range per firing.
    kind : "multipath", "crosstalk" or "erroneous"

    Returns
    -------
    Readings of the firings that have such an echo, in batch order, with provenance `kind`,
    and extra columns ``firing`` (row in the batch) and ``amplitude``.
    """
    import pandas as pd

    if kind not in OUTLIER_KINDS:
        raise ValueError(f"outlier_readings: kind must be one of {OUTLIER_KINDS}, got {kind!r}")
    _check_rng("outlier_readings", rng)
    firings = _check_firings("outlier_readings", firings)
    sensor_xy, los, n = firings.sensor_xy, firings.los, len(firings)
    noise = rng.normal(0.0, params.timing_noise, n)
    t_det, r_det, amp = np.full(n, np.inf), np.full(n, np.inf), np.zeros(n)
    if kind == "multipath" and n:
        cand = echo_candidates(scene, sensor_xy, los, sensor_xy, los, params)
        m = cand["kind"] == MULTIPATH
        t_det, r_det, _, amp = _first_arrival({key: v[m] for key, v in cand.items()}, n, params,
                                              noise=noise)
    elif kind == "crosstalk" and n:
        nb = firings.neighbours
        # both neighbours' pulses in one batch; each firing keeps the earliest arrival
        rows = np.r_[np.flatnonzero(nb[:, 0] >= 0), np.flatnonzero(nb[:, 1] >= 0)]
        tx = np.r_[nb[nb[:, 0] >= 0, 0], nb[nb[:, 1] >= 0, 1]]
        if len(rows):
            cand = echo_candidates(scene, sensor_xy[tx], los[tx], sensor_xy[rows], los[rows], params)
            t, r, _, a = _first_arrival(cand, len(rows), params, params.crosstalk_delay, noise[rows])
            for part in (slice(0, int((nb[:, 0] >= 0).sum())), slice(int((nb[:, 0] >= 0).sum()), None)):
                rw, tt, rr, aa = rows[part], t[part], r[part], a[part]
                win = tt < t_det[rw]
                t_det[rw[win]], r_det[rw[win]], amp[rw[win]] = tt[win], rr[win], aa[win]
    elif kind == "erroneous" and n:
        r_det = rng.uniform(params.r_min, params.r_max, n)     # a noise trigger in the window
    keep = np.flatnonzero(np.isfinite(r_det))
    rng_m = r_det[keep]
    return Readings(sensor_xy[keep], los[keep], rng_m, provenance=np.full(len(keep), kind, object),
                    extra=pd.DataFrame({"firing": keep, "amplitude": amp[keep]}),
                    theta0=params.theta0)


__all__ = ["SonarParams", "SPECULAR_MODEL", "TRIGGER_RATE", "SPECKLE_CELLS", "OUTLIER_KINDS", "simulate", "echo_candidates", "echo_paths",
           "outlier_readings"]
