"""Crosstalk of the Nomad's ring: a receiver hearing another transducer's pulse (step 6 of
`sonar.simulate`; docs/model.md section 3).

Two mechanisms, chosen by `SonarParams.crosstalk`:

- ``"sequential"`` (the default): the ring fires one transducer at a time, in the order and at
  the interval its controller is given. Nomadic's client library says of ``conf_sn(rate,
  order)``: "rate -- specifies the firing rate of the sonar in 4 milli-seconds interval; order
  -- specifies the firing sequence of the sonar", and Nomadic's example programs all call
  ``conf_sn(15, order)`` with `NOMADIC_ORDER`: 60 ms between firings, an interleaved order
  [lit]. The pulse of the transducer fired before keeps reverberating; an echo of it that
  reaches the current receiver inside its listening window, above threshold and before the
  receiver's own first echo, is a crosstalk reading. The receiver's time-varying gain runs on
  its own clock, so it compensates the spreading of a path c t at time t after its own
  firing, while the late echo has spread over its whole path L = c t + c k T: its amplitude
  is scaled by (L - c k T) / L [physics]. The first firing at each pose has no predecessor
  (the robot stops to fire its ring at a pose: judgement).
- ``"simultaneous"`` (the model of earlier versions, kept to reproduce them): with
  probability `crosstalk_rate`, a ring neighbour's pulse leaves together with the firing's own
  (`crosstalk_delay` later) and its bistatic echoes compete for the first arrival.

`late_bound` is the largest amplitude any late echo can have, whatever the scene (a lossless
path, on axis at both ends, the largest focusing gain): when it is below the threshold, as at
the documented 60 ms, no late echo can be heard and none is traced.
"""
from __future__ import annotations

import numpy as np

#: Firing order of Nomadic's example programs, ``conf_sn(15, sn_order)`` [lit].
NOMADIC_ORDER = (0, 2, 15, 1, 14, 3, 13, 4, 12, 5, 11, 6, 10, 7, 9, 8)
#: Their firing interval: rate 15 in units of 4 ms, s [lit].
NOMADIC_INTERVAL = 0.060
#: The mechanisms `SonarParams.crosstalk` may name.
MECHANISMS = ("sequential", "simultaneous", "none")


def order_rank(sensor_id, order=NOMADIC_ORDER) -> np.ndarray:
    """Each transducer's place in the firing order (transducers the order leaves out fire
    after it, in ring order).

    Examples
    --------
    >>> order_rank([0, 1, 2, 15]).tolist()
    [0, 3, 1, 2]
    """
    place = {int(s): i for i, s in enumerate(order)}
    sensor_id = np.asarray(sensor_id, np.int64)
    return np.array([place.get(int(s), len(order) + int(s)) for s in sensor_id], np.int64)


def previous_firings(pose_id, sensor_id, order=NOMADIC_ORDER, pulses: int = 1):
    """The firings whose pulses can still be in the air when each firing listens: for each
    firing, the ones fired 1, ..., `pulses` places before it in the firing order at the same
    pose. Returns (rows, earlier, k): firing ``rows[i]`` hears the pulse of firing
    ``earlier[i]``, fired ``k[i]`` intervals before it.

    Examples
    --------
    The front five at one pose fire in the order 0, 2, 15, 1, 14:

    >>> rows, earlier, k = previous_firings([0] * 5, [14, 15, 0, 1, 2])
    >>> [(int(r), int(e)) for r, e in zip(rows, earlier)]   # (who listens, whose pulse)
    [(0, 3), (1, 4), (3, 1), (4, 2)]
    """
    pose_id, sensor_id = np.asarray(pose_id, np.int64), np.asarray(sensor_id, np.int64)
    seq = np.lexsort((order_rank(sensor_id, order), pose_id))     # firing sequence
    rows, earlier, ks = [], [], []
    for k in range(1, int(pulses) + 1):
        same = pose_id[seq[k:]] == pose_id[seq[:-k]] if len(seq) > k else np.zeros(0, bool)
        rows.append(seq[k:][same])
        earlier.append(seq[:-k][same])
        ks.append(np.full(int(same.sum()), k))
    rows, earlier, ks = (np.concatenate(v) if v else np.zeros(0, np.int64) for v in (rows, earlier, ks))
    by_row = np.lexsort((ks, rows))
    return rows[by_row], earlier[by_row], ks[by_row]


def tvg_gain(length, delay, c: float):
    """The receiver's time-varying gain on a late echo relative to its own: it compensates the
    spreading of the path c t heard at time t, while the echo spread over `length` =
    c t + c `delay`; 1 for no delay.

    Examples
    --------
    >>> tvg_gain([30.0, 40.0], 0.06, 343.2).round(3).tolist()
    [0.314, 0.485]
    """
    length = np.asarray(length, float)
    delay = np.asarray(delay, float)
    with np.errstate(divide="ignore", invalid="ignore"):
        g = np.clip((length - c * delay) / length, 0.0, 1.0)
    return np.where(delay > 0, g, 1.0)


def late_bound(params, k: int = 1) -> float:
    """The largest amplitude a late echo of the pulse fired `k` intervals before can have in
    any scene: a lossless path of length L, on axis at both ends, focused by
    `focus_limit`, heard in the window (c k T + 2 r_min <= L <= c k T + 2 r_max), scaled by
    air absorption and `tvg_gain`. Below the threshold, nothing of it can be heard.

    Examples
    --------
    >>> from dataclasses import replace
    >>> from tofmap.paper.sim.sonar_params import SonarParams
    >>> p = SonarParams()                                     # Nomadic's 60 ms
    >>> late_bound(p) < p.threshold, late_bound(replace(p, firing_interval=0.004)) > p.threshold
    (True, True)
    """
    c, delay = params.c, k * params.firing_interval
    length = c * delay + np.linspace(2 * params.r_min, 2 * params.r_max, 2001)
    a = tvg_gain(length, delay, c) * 10 ** (-params.absorption_db_per_m * length / 20)
    return float(params.focus_limit * a.max())


def heard_late(params) -> bool:
    """Whether a late echo can be heard at all under `params` (`late_bound` of any pulse
    followed reaches the threshold)."""
    return params.crosstalk == "sequential" and any(
        late_bound(params, k) >= params.threshold for k in range(1, params.late_pulses + 1))


__all__ = ["NOMADIC_ORDER", "NOMADIC_INTERVAL", "MECHANISMS", "order_rank", "previous_firings",
           "tvg_gain", "late_bound", "heard_late"]
