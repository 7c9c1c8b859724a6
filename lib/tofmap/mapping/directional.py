"""Method 3 of Barshan (2008): directional processing of the ultrasonic arc map (Barshan 2007).

Section 3 of the paper: each echo has a direction of interest (DOI), ideally the
perpendicular from the sensor to the reflecting surface, approximated by the line of sight
(LOS). The method looks for the reflector along the DOI in the ultrasonic arc map (UAM):
where many arcs agree, a surface is likely.

The window along the DOI and the vote threshold were not found in the sources; this is
a reconstruction [recon, docs/model.md section 6]:
  build the UAM V; for each reading sample V along s + t u, t in [r - delta, r / cos(theta0)
  + delta]; take the sample of maximum V (ties: nearest to t = r); keep it if V reaches the
  vote threshold.
The window's far end is r / cos(theta0) because a plane tilted by beta <= theta0 that
returns the range r crosses the LOS at r / cos(beta); delta allows for pixel quantisation
and range error.

The threshold (`tau`) is relative to the evidence along the reading's own arc by default
("relative"): a reading is kept when its LOS maximum has at least `share` of the votes of the
best-supported pixel anywhere on its arc, and at least `TAU_MIN` votes. The same rule serves
a corner run of 300 readings and a room of 3,000, since it scales with the local density of
arcs; it removes the readings whose evidence lies off their line of sight, where the DOI
assumption fails (a corner heard off-axis), and isolated arcs. A fixed count (`tau` = 2,
the earlier default) stays selectable.

The examples use five transducers 10 cm apart, 1 m below a wall and looking up at it, and a
sixth reading, alone, 2 m to the right and looking along x (beam +-15 deg, 1 m ranges).
"""
from __future__ import annotations

import numpy as np

from ..facts import PIXEL_SIZE
from ..grid import pixel_index
from ..progress import track
from ..readings import Readings
from ..validation import positive
from .arcmap import BLOCK_SAMPLES, MAX_ARC_SAMPLES, ArcMap, arc_map
from .arcs import arc_samples, as_readings, beam_of, run_index
from .decision import Decision

#: Default window margin, m [recon]: one pixel for the quantisation of the window's ends
#: into 1 cm pixels plus about 1 cm of range error (timing noise and the late threshold
#: crossing of weak echoes), so the true reflector is not cut off at either end.
DELTA = 0.02
#: The earlier, fixed vote threshold [recon]: 2 = the reading's own arc plus at least one
#: other arc agreeing; an isolated arc (crosstalk, an erroneous reading) then leaves no point.
TAU = 2
#: Default threshold rule: relative to the votes along the reading's own arc.
RELATIVE = "relative"
#: Share of the best vote count along its arc that a reading's LOS maximum must reach
#: [recon]: one half, "the line of sight carries at least half the evidence of the arc's
#: best point" (docs/model.md section 6: a plane heard off-axis keeps about the same count
#: along the LOS as at its tangent point, a corner heard off-axis far less).
SHARE = 0.5
#: Floor of the relative rule: the reading's own arc and one other, as `TAU`.
TAU_MIN = 2
#: Most window samples `doi_samples` builds at once (far more means a unit error or an
#: absurd window); `directional` builds them in blocks, up to its `max_samples`.
MAX_DOI_SAMPLES = 5e7
#: Variants: the directional maximum, or directional non-maximum suppression.
VARIANTS = ("max", "nms")


def doi_samples(readings: Readings, theta0: float | None = None, delta: float = DELTA,
                step: float = PIXEL_SIZE / 2):
    """Samples of each reading's window along its direction of interest (the LOS).

    Returns
    -------
    reading : (m,) int array, non-decreasing
        Which reading each sample belongs to.
    t : (m,) array
        Distance of the sample from the transducer along the LOS, m, in
        [max(r - delta, 0), r / cos(theta0) + delta], both ends included.
    points : (m, 2) array
        The samples s + t u, m.

    Examples
    --------
    A reading of 1 m up, beam +-15 deg: its window runs from r - delta = 0.98 m to
    r / cos(15 deg) + delta = 1.0553 m, sampled every half pixel (5 mm):

    >>> r = Readings([(0.0, 0.0)], [np.pi / 2], [1.0], theta0=np.radians(15))
    >>> reading, t, points = doi_samples(r)
    >>> len(reading), t[[0, -1]].round(4).tolist(), points[-1].round(4).tolist()
    (17, [0.98, 1.0553], [0.0, 1.0553])
    """
    theta0 = beam_of(readings, theta0)
    reading, t, x, y = _window_columns(readings, theta0, delta, step)
    return reading, t, np.column_stack([x, y])


def _window_columns(readings: Readings, theta0: float, delta, step):
    """`doi_samples` as columns (reading, t, x, y): the same floating-point operations."""
    t0, t1, step, counts = _window_plan(readings, theta0, delta, step)
    _refuse_windows(counts, MAX_DOI_SAMPLES, delta, step)
    counts = counts.astype(np.int64)
    reading = np.repeat(np.arange(len(counts)), counts)
    t = np.repeat(t0, counts) + run_index(counts) * np.repeat((t1 - t0) / np.maximum(counts - 1, 1),
                                                             counts)
    sx, sy, los = readings.sensor_xy[:, 0], readings.sensor_xy[:, 1], readings.los
    return (reading, t, np.repeat(sx, counts) + t * np.repeat(np.cos(los), counts),
            np.repeat(sy, counts) + t * np.repeat(np.sin(los), counts))


def _window_plan(readings: Readings, theta0: float, delta, step):
    """Each reading's window [t0, t1] along its LOS, the step, and its number of samples (as
    floats: an absurd window must not overflow an integer before it is refused)."""
    delta = float(delta)
    if not (np.isfinite(delta) and delta >= 0):
        raise ValueError(f"delta must be a finite number >= 0 (metres), got {delta!r}")
    step = positive(step, "step")
    r = readings.range
    t0 = np.maximum(r - delta, 0.0)
    t1 = r / np.cos(theta0) + delta
    return t0, t1, step, np.ceil((t1 - t0) / step) + 1


def _refuse_windows(counts, limit: float, delta, step) -> None:
    """ValueError when the windows need more than `limit` samples, or one window more than
    a block: delta is a margin of centimetres."""
    total = float(np.sum(counts))
    if not total <= limit or (len(counts) and not counts.max() <= BLOCK_SAMPLES):
        raise ValueError(
            f"directional: delta = {delta!r} m (window margin) with step {step} m would need "
            f"{total:.3g} window samples (up to {counts.max():.3g} for one reading), more than "
            f"{limit:.3g}; delta is a margin of centimetres (default 0.02 m)")


def _best_in_groups(group, score, tiebreak):
    """Index of the element with the largest score in each group (ties: smallest tiebreak).

    `group` is non-decreasing (groups are contiguous), so segmented reductions do it in
    O(n), with no sort: the group's best score, then the smallest tiebreak among the
    elements that reach it, then the first element that has both.
    """
    if len(group) == 0:
        return np.empty(0, dtype=np.int64)
    start = np.flatnonzero(np.r_[True, group[1:] != group[:-1]])
    size = np.diff(np.r_[start, len(group)])
    top = np.repeat(np.maximum.reduceat(score, start), size)
    tb = np.where(score == top, tiebreak, np.inf)
    low = np.repeat(np.minimum.reduceat(tb, start), size)
    hit = (score == top) & (tb == low)
    idx = np.flatnonzero(hit)
    g = group[idx]
    return idx[np.r_[True, g[1:] != g[:-1]]]


def directional(readings: Readings, theta0: float | None = None, delta: float = DELTA,
                tau=RELATIVE, pixel_size: float = PIXEL_SIZE, variant: str = "max",
                share: float = SHARE, max_samples: float = MAX_ARC_SAMPLES) -> np.ndarray:
    """Map points of method 3, directional processing, shape (N, 2), metres.

    Paper, Section 3 (after Barshan 2007), with the DOI taken as the line of sight; the
    window and threshold are a reconstruction (module docstring, docs/model.md section 6).

    Parameters
    ----------
    readings : Readings
        Sonar readings; those with no echo are skipped (`Readings.echoes`).
    theta0 : float, optional
        Half-angle of the arcs, rad; default the readings' own (`arcs.beam_of`).
    delta : float
        Window margin, m; default `DELTA` = 0.02 [recon].
    tau : "relative" or a number
        Vote threshold. "relative" (default, `RELATIVE`): at least `share` of the largest
        vote count along the reading's own arc, and at least `TAU_MIN`; a number: that fixed
        count (`TAU` = 2, the earlier default).
    pixel_size : float
        UAM pixel size, m; default 0.01 (the paper's 1 cm).
    variant : {"max", "nms"}
        "max" (default): one point per reading, the directional maximum of its window.
        "nms": directional non-maximum suppression: every local maximum (plateau) of V
        along the window, each at its sample nearest t = r; a reading may then give
        several points (two surfaces at similar range) or none.
    share : float in (0, 1]
        The relative rule's share; default `SHARE` = 0.5 [recon].
    max_samples : float
        Refuse (ValueError) a run whose arcs, or whose windows, need more samples than this
        (default `arcmap.MAX_ARC_SAMPLES`, about a minute of work; on the command line
        ``--param max_samples=N``). The memory does not grow with it: arcs and windows are
        sampled in blocks (`arcmap.BLOCK_SAMPLES`), and what is kept is the arc map's voted
        pixels (1e6 readings of a corridor: 3e7 pixels).

    Returns
    -------
    (N, 2) array: points on the readings' lines of sight, in input order of the readings.

    Examples
    --------
    The module's readings: each of the five below the wall gives a point on its line of sight
    in the wall's row of pixels (y in [0.99, 1.00)); the lone sixth has no other arc to agree
    with, and is kept only by a fixed threshold of one vote:

    >>> x = np.r_[np.arange(5) * 0.1, 2.0]
    >>> r = Readings(np.column_stack([x, 0 * x]), np.r_[np.full(5, np.pi / 2), 0.0], np.ones(6),
    ...              theta0=np.radians(15))
    >>> directional(r).round(4).tolist()
    [[0.0, 0.9988], [0.1, 0.9988], [0.2, 0.9988], [0.3, 0.9988], [0.4, 0.9988]]
    >>> len(directional(r, tau=1)), len(directional(r, variant="nms"))
    (6, 5)
    """
    h = positive(pixel_size, "pixel_size")
    relative = isinstance(tau, str)
    if relative and tau != RELATIVE:
        raise ValueError(f"tau must be {RELATIVE!r} or a vote count, got {tau!r}")
    if not relative:
        try:
            tau_f = float(tau)
        except (TypeError, ValueError):
            raise ValueError(f"tau must be {RELATIVE!r} or a vote count (a number), got {tau!r}") from None
        if not np.isfinite(tau_f) or tau_f < 0:
            raise ValueError(f"tau must be a finite vote count >= 0, got {tau!r}")
    share = float(share)
    if not (np.isfinite(share) and 0.0 < share <= 1.0):
        raise ValueError(f"share must lie in (0, 1], got {share!r}")
    if variant not in VARIANTS:
        raise ValueError(f"variant must be one of {VARIANTS}, got {variant!r}")
    r, th = as_readings(readings, "directional", theta0)
    uam, support = arc_map(r, th, h, with_support=True, max_samples=max_samples)
    counts = _window_plan(r, th, delta, h / 2)[3]
    _refuse_windows(counts, positive(max_samples, "max_samples"), delta, h / 2)
    need = _needed(len(r), RELATIVE if relative else tau_f, share, support)
    points = []
    for block in track(_reading_blocks(counts), desc="DM windows", unit="block"):  # input order
        part = r if block == slice(0, len(r)) else r[block]
        reading, x, y, v, dist = _scored_windows(part, uam, th, delta, h)
        best = _best_in_groups(reading, v, dist) if variant == "max" else _nms(reading, v, dist)
        best = best[kept(v[best], need[block][reading[best]])]
        points.append(np.column_stack([x[best], y[best]]))
    return np.concatenate(points)


def _reading_blocks(counts) -> list:
    """Slices of consecutive readings whose windows hold at most `BLOCK_SAMPLES` samples."""
    cum = np.cumsum(counts)
    cuts = np.searchsorted(cum, np.arange(BLOCK_SAMPLES, cum[-1], BLOCK_SAMPLES), side="right")
    edges = np.unique(np.r_[0, cuts, len(counts)])
    return [slice(int(a), int(b)) for a, b in zip(edges[:-1], edges[1:])]


def kept(votes, needed) -> np.ndarray:
    """The vote threshold's rule: a directional maximum is kept when its votes reach the
    count needed (`votes_needed`).

    >>> kept([1, 2, 3], [2.0, 2.0, 3.5]).tolist()
    [False, True, False]
    """
    return np.asarray(votes) >= np.asarray(needed)


def votes_needed(readings: Readings, uam: ArcMap, theta0: float | None = None, tau=RELATIVE,
                 share: float = SHARE, support=None) -> np.ndarray:
    """The vote count each echo's directional maximum must reach to be kept, (n,) floats:
    the relative rule's max(`TAU_MIN`, share x `arc_support`), or a fixed `tau` for every echo
    (the rule `directional` applies). `support`: the echoes' `arc_support` if known (as
    `arc_map(..., with_support=True)` gives it for the map of these very echoes).

    Examples
    --------
    The module's readings: at most 3 votes along each wall arc, so the relative rule needs
    max(2, 0.5 x 3) = 2 votes; a fixed `tau` is the same for every echo:

    >>> from tofmap.mapping.arcmap import arc_map
    >>> x = np.r_[np.arange(5) * 0.1, 2.0]
    >>> r = Readings(np.column_stack([x, 0 * x]), np.r_[np.full(5, np.pi / 2), 0.0], np.ones(6),
    ...              theta0=np.radians(15))
    >>> votes_needed(r, arc_map(r)).tolist(), votes_needed(r, arc_map(r), tau=3).tolist()
    ([2.0, 2.0, 2.0, 2.0, 2.0, 2.0], [3.0, 3.0, 3.0, 3.0, 3.0, 3.0])
    """
    r, th = as_readings(readings, "votes_needed", theta0)
    if isinstance(tau, str) and support is None:
        support = arc_support(r, uam, th)
    return _needed(len(r), tau, share, support)


def _needed(n: int, tau, share: float, support) -> np.ndarray:
    if not isinstance(tau, str):
        return np.full(n, float(tau))
    return np.maximum(TAU_MIN, share * np.asarray(support)).astype(float)


def arc_support(readings: Readings, uam: ArcMap, theta0: float | None = None) -> np.ndarray:
    """The largest vote count of `uam` along each echo's own arc, (n,) ints: the evidence
    for the best-supported reflector the reading could have heard, on or off its LOS.

    Examples
    --------
    The module's readings: up to 3 of the wall arcs share a pixel (on 1 cm pixels); the lone
    arc only ever meets itself:

    >>> from tofmap.mapping.arcmap import arc_map
    >>> x = np.r_[np.arange(5) * 0.1, 2.0]
    >>> r = Readings(np.column_stack([x, 0 * x]), np.r_[np.full(5, np.pi / 2), 0.0], np.ones(6),
    ...              theta0=np.radians(15))
    >>> arc_support(r, arc_map(r)).tolist()
    [3, 3, 3, 3, 3, 1]
    """
    r, th = as_readings(readings, "arc_support", theta0)
    arc_id, _, pts = arc_samples(r.sensor_xy, r.range, r.los, th, spacing=uam.pixel_size)
    votes = uam.votes_at(pts)
    start = np.flatnonzero(np.r_[True, arc_id[1:] != arc_id[:-1]])
    out = np.zeros(len(r), np.int64)
    out[arc_id[start]] = np.maximum.reduceat(votes, start)
    return out


def _scored_windows(r: Readings, uam: ArcMap, theta0: float, delta, h: float):
    """Every echo's window samples along its DOI, with the arc map's votes there and their
    distance from t = r: (reading, x, y, votes, dist), grouped by reading."""
    reading, t, x, y = _window_columns(r, theta0, delta, h / 2)
    votes = uam._votes_of(pixel_index(x, uam.pixel_size), pixel_index(y, uam.pixel_size))
    return reading, x, y, votes, np.abs(t - r.range[reading])


def window_maxima(readings: Readings, uam: ArcMap | None = None, theta0: float | None = None,
                  delta: float = DELTA, pixel_size: float = PIXEL_SIZE):
    """Each echo's directional maximum, before the vote threshold: the point of its window
    with the most votes (ties: nearest t = r) and that vote count.

    `uam` is the arc map to read (default: the arc map of `readings` themselves); giving the
    arc map of a larger set shows how a few readings fare among all of them.

    Returns
    -------
    points : (n, 2) array, m, one per echo of `readings`, in order
    votes : (n,) int array; `directional` keeps the points with votes >= tau

    Examples
    --------
    The module's readings: every window's maximum, the lone reading's (one vote, its own) too;
    the first reading alone has only its own vote, among all six 2:

    >>> from tofmap.mapping.arcmap import arc_map
    >>> x = np.r_[np.arange(5) * 0.1, 2.0]
    >>> r = Readings(np.column_stack([x, 0 * x]), np.r_[np.full(5, np.pi / 2), 0.0], np.ones(6),
    ...              theta0=np.radians(15))
    >>> points, votes = window_maxima(r)
    >>> points[[0, 5]].round(4).tolist(), votes.tolist()
    ([[0.0, 0.9988], [2.9988, 0.0]], [2, 3, 3, 3, 2, 1])
    >>> window_maxima(r[:1])[1].tolist(), window_maxima(r[:1], uam=arc_map(r))[1].tolist()
    ([1], [2])
    """
    h = positive(pixel_size, "pixel_size")
    r, theta0 = as_readings(readings, "window_maxima", theta0)
    uam = arc_map(r, theta0, h) if uam is None else uam
    reading, x, y, v, dist = _scored_windows(r, uam, theta0, delta, h)
    best = _best_in_groups(reading, v, dist)
    return np.column_stack([x[best], y[best]]), v[best]


def _nms(reading, v, dist):
    """Local maxima of v along each reading's window (plateaus: the sample nearest r)."""
    # Runs of equal votes inside one reading's window.
    new = np.r_[True, (v[1:] != v[:-1]) | (reading[1:] != reading[:-1])]
    run = np.cumsum(new) - 1
    rstart = np.flatnonzero(new)
    rv = v[rstart]
    rr = reading[rstart]
    nrun = len(rstart)
    # Neighbouring runs' votes; outside the window counts as -1, so window ends can be maxima.
    left = np.full(nrun, -1)
    right = np.full(nrun, -1)
    same_l = np.r_[False, rr[1:] == rr[:-1]]
    left[same_l] = rv[:-1][same_l[1:]]
    same_r = np.r_[rr[:-1] == rr[1:], False]
    right[same_r] = rv[1:][same_r[:-1]]
    peak = (rv > left) & (rv > right)
    members = peak[run]
    idx = np.flatnonzero(members)
    return idx[_best_in_groups(run[idx], np.zeros(len(idx)), dist[idx])]


def _votes_text(n: int) -> str:
    return f"{n} vote" if n == 1 else f"{n} votes"


def explain(readings: Readings, theta0: float | None = None, delta: float = DELTA, tau=RELATIVE,
            pixel_size: float = PIXEL_SIZE, share: float = SHARE) -> list[Decision]:
    """What directional processing (the "max" variant) makes of each echo, and why
    (`decision.Decision`): its window's maximum in the arc map of all the echoes
    (`window_maxima`), kept if its votes reach the threshold (`votes_needed`, `kept`).
    Evidence: ``window_point`` (the maximum, m), ``votes``, ``needed`` and ``support`` (the
    best vote count along the echo's own arc).

    Examples
    --------
    Five arcs below a wall agree where they overlap; a sixth reading, alone, has only its own
    arc's vote in its window, and is dropped:

    >>> x = np.r_[np.arange(5) * 0.1, 2.0]
    >>> r = Readings(np.column_stack([x, 0 * x]), np.r_[np.full(5, np.pi / 2), 0.0], np.ones(6),
    ...              theta0=np.radians(15))
    >>> [(d.evidence["votes"], d.kept) for d in explain(r)]
    [(2, True), (3, True), (3, True), (3, True), (2, True), (1, False)]
    >>> explain(r)[5].why, len(directional(r))
    ("1 vote at its window's maximum, 2 needed", 5)
    """
    h = positive(pixel_size, "pixel_size")
    r, th = as_readings(readings, "directional", theta0)
    uam, support = arc_map(r, th, h, with_support=True)
    window, votes = window_maxima(r, uam, th, delta, h)
    need = votes_needed(r, uam, th, tau, share, support=support)
    keep = kept(votes, need)
    return [Decision("directional", k, bool(keep[k]), window[k] if keep[k] else None,
                     f"{_votes_text(int(votes[k]))} at its window's maximum, {need[k]:g} needed",
                     {"window_point": window[k], "votes": int(votes[k]), "needed": float(need[k]),
                      "support": int(support[k])})
            for k in range(len(r))]


__all__ = ["votes_needed", "kept", "explain", "DELTA", "TAU", "RELATIVE", "SHARE", "TAU_MIN", "MAX_DOI_SAMPLES", "VARIANTS",
           "doi_samples", "directional", "arc_support", "window_maxima"]
