"""Section 5 of Barshan (2008), measured: how the criteria respond to localisation error,
outliers, range noise and partial views.

The paper discusses these limits but never measures them. Each function here returns a
DataFrame, one row per setting, with every criterion (in pixels) so that a notebook can draw
the curves; `breakdown` reads off where a curve leaves its baseline.
"""
from __future__ import annotations

from typing import Callable, Iterable

import numpy as np
import pandas as pd

from .evaluation import View, evaluate_map
from .readings import Readings
from .validation import as_points

COLUMNS = ("e_mean", "e_median", "h_pq", "h_qp", "hausdorff")


def rotation(deg: float) -> np.ndarray:
    a = np.deg2rad(deg)
    return np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])


def _rows(settings: Iterable, make_pair: Callable, name: str, pixel_size: float) -> pd.DataFrame:
    rows = []
    for value in settings:
        P, Q = make_pair(value)
        ev = evaluate_map(P, Q, pixel_size)
        rows.append({name: value, **{c: getattr(ev.errors, c) for c in COLUMNS}})
    return pd.DataFrame(rows)


def shift_curve(P, Q, shifts, direction=(1.0, 0.0), pixel_size: float = 0.01) -> pd.DataFrame:
    """Criteria of P translated by each shift (metres) along `direction`, against Q.

    A localisation error in position moves the whole map; pixelisation follows the move.
    """
    P, Q = as_points(P, "P"), as_points(Q, "Q")
    u = np.asarray(direction, float)
    u = u / np.linalg.norm(u)
    return _rows(shifts, lambda s: (P + s * u, Q), "shift_m", pixel_size)


def rotation_curve(P, Q, angles_deg, centre, pixel_size: float = 0.01) -> pd.DataFrame:
    """Criteria of P rotated by each angle (degrees) about `centre` (e.g. the robot's start)."""
    P, Q = as_points(P, "P"), as_points(Q, "Q")
    c = np.asarray(centre, float)
    return _rows(angles_deg, lambda a: ((P - c) @ rotation(a).T + c, Q), "angle_deg", pixel_size)


def sector_curve(P, Q, centre, heading, half_angles_deg, pixel_size: float = 0.01) -> pd.DataFrame:
    """Partial views: Q cropped to a sector of each half-angle about `heading` seen from
    `centre`, P left whole (the mapping sensor saw more than the reference)."""
    P, Q = as_points(P, "P"), as_points(Q, "Q")

    def pair(half):
        keep = View(np.asarray([centre], float), np.array([heading]), np.deg2rad(half)).contains(Q)
        if not keep.any():
            raise ValueError(f"the sector of half-angle {half} deg holds no point of Q")
        return P, Q[keep]

    return _rows(half_angles_deg, pair, "half_angle_deg", pixel_size)


def noisy_readings(readings: Readings, sigma: float, rng: np.random.Generator) -> Readings:
    """The readings with zero-mean Gaussian noise of std `sigma` (metres) added to each range
    (clipped at 0, a range cannot be negative)."""
    if sigma < 0:
        raise ValueError(f"sigma must be >= 0, got {sigma}")
    noisy = np.maximum(readings.range + rng.normal(0.0, sigma, len(readings)), 0.0)
    return Readings(readings.sensor_xy, readings.los, noisy, readings.echo, readings.pose_id,
                    readings.sensor_id, readings.provenance, readings.extra)


def with_outliers(clean: Readings, outliers: Readings, fraction: float,
                  rng: np.random.Generator) -> Readings:
    """`clean` with a share `fraction` of its readings replaced by readings drawn without
    replacement from `outliers` (e.g. simulated multipath and crosstalk readings)."""
    if not 0.0 <= fraction < 1.0:
        raise ValueError(f"fraction must lie in [0, 1), got {fraction}")
    k = int(round(fraction * len(clean)))
    if k > len(outliers):
        raise ValueError(f"{k} outlier readings needed, only {len(outliers)} available")
    replaced = rng.choice(len(clean), size=k, replace=False)
    keep = np.ones(len(clean), bool)
    keep[replaced] = False
    extra = outliers[np.sort(rng.choice(len(outliers), size=k, replace=False))]
    return Readings.concat([clean[keep], extra])


def method_curve(variants: Iterable[tuple[float, Readings]], method: Callable, reference,
                 name: str, pixel_size: float = 0.01, **params) -> pd.DataFrame:
    """Criteria of `method`'s map of each readings variant against `reference` (metres)."""
    rows = []
    for value, readings in variants:
        ev = evaluate_map(method(readings, **params), reference, pixel_size)
        rows.append({name: value, "n_p": ev.errors.n_p,
                     **{c: getattr(ev.errors, c) for c in COLUMNS}})
    return pd.DataFrame(rows)


def breakdown(curve: pd.DataFrame, x: str, y: str, factor: float = 2.0, offset: float = 1.0):
    """The first setting `x` where `y` exceeds factor * (baseline) + offset, the baseline being
    its value at the first setting; None if it never does. A measured "breakdown point"."""
    base = float(curve[y].iloc[0])
    over = curve[curve[y] > factor * base + offset]
    return None if over.empty else float(over[x].iloc[0])
