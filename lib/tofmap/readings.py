"""`Readings`: a batch of sonar range readings, simulated or from a real robot.

A reading is what a time-of-flight sensor reports (Section 3 of Barshan 2008): the
transducer's position, its line of sight (LOS) and the range r = c t0 / 2 of the first echo.
Everything downstream (the arc map and the three mapping methods) needs only these three
quantities, so real robots' readings enter through the same container (`from_frame`; the
files are read by `tofmap.io`: `io.readings_csv`, `io.sonarlog`, `io.rosbag`).

Readings with no echo are kept, marked `echo == False` (their `range` is the sensor's
maximum range), so that a dataset records every firing; `echoes()` is the filter that the
mapping methods apply before they use any reading.

The readings carry the beam's half-angle `theta0` of the transducer that made them, so that
every method and the common-view crop use the beam the readings were taken with (the
simulator sets it from its own temperature-dependent beam; real logs may give it).

A plain container: it imports nothing of the package but the facts, the hardware's default
beam and the checks of `validation`. pandas is imported only where a table is made (`extra`,
`to_frame`, `from_frame`), so that importing the package stays light.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from .facts import PROVENANCES
from .hardware import THETA0
from .validation import FormatError, integer_ids, positive, radians, sonar_metres
from .validation import flags, real_array  # dtype checks (complex, strings, words as booleans)

if TYPE_CHECKING:
    import pandas as pd

#: Columns of the CSV format, in order; further columns are carried along as `extra`.
CSV_COLUMNS = ("sensor_x", "sensor_y", "los_rad", "range_m")
_OPTIONAL = ("echo", "pose_id", "sensor_id", "provenance")


def _parse_echo(values, source: str) -> np.ndarray:
    """The `echo` column as booleans: 1/0, true/false (any case); anything else (NaN, 2,
    "yes") is an error rather than a guess."""
    text = np.char.lower(np.asarray(values).astype(str))
    text = np.char.strip(text)
    true = np.isin(text, ("1", "1.0", "true"))
    false = np.isin(text, ("0", "0.0", "false"))
    bad = ~(true | false)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise ValueError(f"{source}: column 'echo' must hold 1/0 or true/false, got "
                         f"{np.asarray(values)[i]!r} at row {i}")
    return true


@dataclass(frozen=True, eq=False)
class Readings:
    """Sonar readings in a world frame, one row each.

    Parameters
    ----------
    sensor_xy : array_like, shape (n, 2)
        Transducer positions, metres.
    los : array_like, shape (n,)
        Line-of-sight angles, radians, counter-clockwise from the x axis.
    range : array_like, shape (n,)
        Measured ranges r = c t0 / 2, metres; finite and >= 0.
    echo : array_like of bool, shape (n,), optional
        False where the sensor heard no echo (range is then its maximum range).
        Default: all True.
    pose_id, sensor_id : array_like of int, shape (n,), optional
        Which robot pose and which transducer fired; -1 when unknown.
    provenance : array_like of str, shape (n,), optional
        The physical mechanism behind each reading, one of `PROVENANCES`; simulated data
        know it, real data are "unknown".
    extra : pandas.DataFrame, optional
        Further per-reading columns (timestamps, amplitudes ...), carried along unchanged.
    theta0 : float, optional
        Half-angle of the transducers' beam, radians, in (0, pi/2): the arcs' half-width
        (Section 3). None when unknown (the methods then assume the Polaroid 6500's,
        `beam_of`).

    Examples
    --------
    Two echoes, at 2 m along +x and 1 m along +y, and a firing that heard nothing:

    >>> r = Readings([(0.0, 0.0), (0.0, 0.0), (1.0, 0.0)], [0.0, np.pi / 2, np.pi / 2],
    ...              [2.0, 1.0, 5.0], echo=[True, True, False])
    >>> r, r.echoes(), r[1:].range.tolist()
    (Readings(n=3, echoes=2), Readings(n=2, echoes=2), [1.0, 5.0])
    >>> r.los_points.round(4).tolist()
    [[2.0, 0.0], [0.0, 1.0], [1.0, 5.0]]
    """

    sensor_xy: np.ndarray
    los: np.ndarray
    range: np.ndarray
    echo: np.ndarray | None = None
    pose_id: np.ndarray | None = None
    sensor_id: np.ndarray | None = None
    provenance: np.ndarray | None = None
    extra: pd.DataFrame | None = field(default=None, repr=False)
    theta0: float | None = None

    def __post_init__(self):
        xy = real_array(self.sensor_xy, "Readings: sensor_xy")
        if xy.ndim == 1 and xy.size == 0:
            xy = xy.reshape(0, 2)
        if xy.ndim != 2 or xy.shape[1] != 2:
            raise ValueError(f"Readings: sensor_xy must have shape (n, 2), got {xy.shape}")
        n = len(xy)
        los = self._column(self.los, n, "los", float)
        rng = self._column(self.range, n, "range", float)
        if not np.isfinite(xy).all():
            raise ValueError("Readings: sensor_xy has NaN or infinite values")
        if not np.isfinite(los).all():
            raise ValueError("Readings: los has NaN or infinite values")
        if not np.isfinite(rng).all():
            i = int(np.flatnonzero(~np.isfinite(rng))[0])
            raise ValueError(f"Readings: range has NaN or infinite values (first at row {i})")
        if (rng < 0).any():
            i = int(np.flatnonzero(rng < 0)[0])
            raise ValueError(f"Readings: range must be >= 0, got {rng[i]} at row {i}")
        with np.errstate(over="ignore", invalid="ignore"):
            far = xy + rng[:, None] * np.column_stack([np.cos(los), np.sin(los)])
        if not np.isfinite(far).all():
            i = int(np.flatnonzero(~np.isfinite(far).all(axis=1))[0])
            raise ValueError(f"Readings: the echo of row {i} lies at infinity (sensor position plus "
                             "range overflows); coordinates and ranges must be metres")
        echo = np.ones(n, bool) if self.echo is None else self._column(self.echo, n, "echo", bool)
        pose = np.full(n, -1) if self.pose_id is None else self._column(self.pose_id, n, "pose_id", int)
        sens = np.full(n, -1) if self.sensor_id is None else self._column(self.sensor_id, n, "sensor_id", int)
        prov = (np.full(n, "unknown", dtype=object) if self.provenance is None
                else self._column(self.provenance, n, "provenance", object).astype(str).astype(object))
        unknown = set(prov) - set(PROVENANCES)
        if unknown:
            raise ValueError(f"Readings: unknown provenance {sorted(unknown)}; use one of {PROVENANCES}")
        theta0 = None if self.theta0 is None else half_angle(self.theta0, "Readings: theta0")
        extra = None
        if self.extra is not None:
            import pandas as pd

            extra = pd.DataFrame(self.extra).reset_index(drop=True)
            if len(extra) != n:
                raise ValueError(f"Readings: extra has {len(extra)} rows, expected {n}")
        for name, value in (("sensor_xy", xy), ("los", los), ("range", rng), ("echo", echo),
                            ("pose_id", pose), ("sensor_id", sens), ("provenance", prov),
                            ("extra", extra), ("theta0", theta0)):
            if isinstance(value, np.ndarray):
                value.setflags(write=False)
            object.__setattr__(self, name, value)

    @staticmethod
    def _column(values, n, name, dtype):
        arr = np.asarray(values)
        if arr.shape != (n,):
            raise ValueError(f"Readings: {name} must have shape ({n},), got {arr.shape}")
        if dtype is int:
            if arr.size and not np.issubdtype(arr.dtype, np.integer) and (
                    not np.all(np.isfinite(arr.astype(float))) or np.any(arr != np.round(arr))):
                raise ValueError(f"Readings: {name} must hold integers")
            return arr.astype(np.int64)
        if dtype is bool:
            return flags(arr, f"Readings: {name}")
        if dtype is float:
            return real_array(arr, f"Readings: {name}")
        return arr

    # -- size and selection ------------------------------------------------------------
    def __len__(self) -> int:
        return len(self.range)

    def __getitem__(self, index) -> Readings:
        """Rows selected by a boolean mask, an index array or a slice."""
        if isinstance(index, (int, np.integer)):
            index = [index]
        idx = np.arange(len(self))[index]
        return self.replace(self.sensor_xy[idx], self.los[idx], self.range[idx], self.echo[idx],
                            self.pose_id[idx], self.sensor_id[idx], self.provenance[idx],
                            None if self.extra is None else self.extra.iloc[idx])

    def replace(self, sensor_xy=None, los=None, range=None, echo=None, pose_id=None,
                sensor_id=None, provenance=None, extra=None) -> Readings:
        """The same readings (same theta0) with the given columns replaced.

        Examples
        --------
        >>> r = Readings([(0.0, 0.0)], [0.0], [2.0], theta0=0.2).replace(range=[3.0])
        >>> r.range.tolist(), r.theta0
        ([3.0], 0.2)
        """
        def pick(new, old):
            return old if new is None else new
        return Readings(pick(sensor_xy, self.sensor_xy), pick(los, self.los),
                        pick(range, self.range), pick(echo, self.echo),
                        pick(pose_id, self.pose_id), pick(sensor_id, self.sensor_id),
                        pick(provenance, self.provenance), pick(extra, self.extra),
                        theta0=self.theta0)

    def echoes(self) -> Readings:
        """The readings that heard an echo: the filter every mapping method applies.

        Examples
        --------
        >>> r = Readings([(0.0, 0.0), (0.0, 0.0)], [0.0, 1.0], [2.0, 5.0], echo=[True, False])
        >>> r.echoes().range.tolist(), r.echoes().los.tolist()
        ([2.0], [0.0])
        """
        return self[self.echo]

    @property
    def directions(self) -> np.ndarray:
        """Unit vectors along each line of sight, shape (n, 2)."""
        return np.column_stack([np.cos(self.los), np.sin(self.los)])

    @property
    def los_points(self) -> np.ndarray:
        """The point on each line of sight at the measured range, shape (n, 2)."""
        return self.sensor_xy + self.range[:, None] * self.directions

    @staticmethod
    def concat(parts) -> Readings:
        """One `Readings` holding the rows of every part, in order; the parts must agree on
        theta0 (parts with theta0 None take the others').

        Examples
        --------
        >>> a = Readings([(0.0, 0.0)], [0.0], [1.0], theta0=0.2)
        >>> both = Readings.concat([a, Readings([(1.0, 0.0)], [0.0], [2.0])])
        >>> both.range.tolist(), both.sensor_xy.tolist(), both.theta0
        ([1.0, 2.0], [[0.0, 0.0], [1.0, 0.0]], 0.2)
        """
        parts = list(parts)
        if not parts:
            raise ValueError("Readings.concat: nothing to concatenate")
        beams = {p.theta0 for p in parts} - {None}
        if len(beams) > 1:
            raise ValueError(f"Readings.concat: the parts have different theta0 {sorted(beams)}")
        extras = [p.extra for p in parts]
        extra = None
        if not any(e is None for e in extras):
            import pandas as pd

            extra = pd.concat(extras, ignore_index=True)
        return Readings(
            np.concatenate([p.sensor_xy for p in parts]), np.concatenate([p.los for p in parts]),
            np.concatenate([p.range for p in parts]), np.concatenate([p.echo for p in parts]),
            np.concatenate([p.pose_id for p in parts]), np.concatenate([p.sensor_id for p in parts]),
            np.concatenate([p.provenance for p in parts]), extra,
            theta0=beams.pop() if beams else None)

    # -- tables and files --------------------------------------------------------------
    def to_frame(self) -> pd.DataFrame:
        """A DataFrame with the CSV columns first, then echo, ids, provenance, extras.

        Examples
        --------
        >>> df = Readings([(0.0, 1.0)], [0.0], [2.0], sensor_id=[3]).to_frame()
        >>> df.columns.tolist()
        ['sensor_x', 'sensor_y', 'los_rad', 'range_m', 'echo', 'pose_id', 'sensor_id', 'provenance']
        >>> df[["range_m", "sensor_id", "provenance"]].to_dict("list")
        {'range_m': [2.0], 'sensor_id': [3], 'provenance': ['unknown']}
        """
        import pandas as pd

        df = pd.DataFrame({
            "sensor_x": self.sensor_xy[:, 0], "sensor_y": self.sensor_xy[:, 1],
            "los_rad": self.los, "range_m": self.range, "echo": self.echo,
            "pose_id": self.pose_id, "sensor_id": self.sensor_id,
            "provenance": pd.array(self.provenance, dtype=object),
        })
        if self.extra is not None:
            df = pd.concat([df, self.extra.reset_index(drop=True)], axis=1)
        return df

    @classmethod
    def from_frame(cls, df: pd.DataFrame, source: str = "table", theta0: float | None = None
                   ) -> Readings:
        """Readings from a table with at least the columns `CSV_COLUMNS`.

        Checked as well as parsed: a non-numeric cell is named with its row, angles beyond
        2 pi (degrees) and a median range above 50 m (millimetres) are `UnitError`s, a
        `sensor_id` of 0.7 is an error, never truncated.

        Examples
        --------
        >>> import pandas as pd
        >>> df = pd.DataFrame({"sensor_x": [0.0, 0.1], "sensor_y": [0.0, 0.0], "los_rad": [0.0, 1.5],
        ...                    "range_m": [1.5, 2.0], "echo": ["true", "0"], "stamp": [12.5, 12.6]})
        >>> r = Readings.from_frame(df, theta0=0.2)
        >>> r, r.echo.tolist(), r.extra.columns.tolist()  # a further column rides along
        (Readings(n=2, echoes=1, theta0=11.46 deg), [True, False], ['stamp'])
        >>> Readings.from_frame(df.assign(los_rad=[0.0, 90.0]), source="log.csv")
        Traceback (most recent call last):
        ...
        tofmap.errors.UnitError: log.csv: column 'los_rad' holds angles up to 90, beyond 2 pi: ...
        """
        import pandas as pd

        missing = [c for c in CSV_COLUMNS if c not in df.columns]
        if missing:
            raise FormatError(f"{source}: missing column(s) {missing}; expected {list(CSV_COLUMNS)}")
        for c in CSV_COLUMNS:
            if len(df) and not pd.api.types.is_numeric_dtype(df[c]):
                bad = pd.to_numeric(df[c], errors="coerce").isna().to_numpy() & df[c].notna().to_numpy()
                i = int(np.flatnonzero(bad)[0]) if bad.any() else 0
                raise FormatError(f"{source}: column {c!r} has the non-numeric value "
                                  f"{df[c].iloc[i]!r} (data row {i + 1})")
        radians(df["los_rad"].to_numpy(float), f"{source}: column 'los_rad'", unwrapped=True)
        sonar_metres(df["range_m"].to_numpy(float), f"{source}: column 'range_m'")
        opt = {c: df[c].to_numpy() for c in _OPTIONAL if c in df.columns}
        if "echo" in opt:
            opt["echo"] = _parse_echo(opt["echo"], source)
        for c in ("pose_id", "sensor_id"):
            if c in opt:
                opt[c] = integer_ids(opt[c], f"{source}: column {c!r}")
        rest = [c for c in df.columns if c not in CSV_COLUMNS + _OPTIONAL]
        try:
            return cls(df[["sensor_x", "sensor_y"]].to_numpy(float), df["los_rad"].to_numpy(float),
                       df["range_m"].to_numpy(float), extra=df[rest] if rest else None,
                       theta0=theta0, **opt)
        except ValueError as exc:
            raise FormatError(f"{source}: {str(exc).removeprefix('Readings: ')}") from None

    def with_max_range(self, max_range: float) -> Readings:
        """The same readings with every range >= `max_range` marked no echo (range set to
        `max_range`): what a sensor reports when it hears nothing.

        Examples
        --------
        >>> r = Readings([(0.0, 0.0), (0.0, 0.0)], [0.0, 1.0], [2.0, 7.0]).with_max_range(5.0)
        >>> r.range.tolist(), r.echo.tolist()
        ([2.0, 5.0], [True, False])
        """
        m = positive(max_range, "max_range")
        far = self.range >= m
        return self.replace(range=np.where(far, m, self.range), echo=self.echo & ~far)

    def __repr__(self) -> str:
        beam = "" if self.theta0 is None else f", theta0={np.degrees(self.theta0):.2f} deg"
        return f"Readings(n={len(self)}, echoes={int(self.echo.sum())}{beam})"


def half_angle(value, name: str = "theta0") -> float:
    """A beam half-angle as a float in (0, pi/2) radians, or ValueError (degrees are the
    usual mistake, so the message says so).

    Examples
    --------
    >>> half_angle(0.2), half_angle(1)
    (0.2, 1.0)
    >>> half_angle(15, "sonar.yaml: theta0")  # the name starts the message
    Traceback (most recent call last):
    ...
    ValueError: sonar.yaml: theta0 must lie in (0, pi/2) radians, got 15.0 (859.4 deg); is it in degrees?
    """
    t = positive(value, name)
    if t >= np.pi / 2:
        raise ValueError(f"{name} must lie in (0, pi/2) radians, got {t!r} "
                         f"({np.degrees(t):.1f} deg); is it in degrees?")
    return t


def wrap(angle):
    """Angles wrapped to [-pi, pi).

    Examples
    --------
    >>> wrap([np.pi, 3 * np.pi / 2, -np.pi / 2, 0.5]).round(4).tolist()  # pi itself becomes -pi
    [-3.1416, -1.5708, -1.5708, 0.5]
    """
    return (np.asarray(angle, dtype=float) + np.pi) % (2 * np.pi) - np.pi


def beam_of(readings: Readings, theta0=None) -> float:
    """The half-angle to use for `readings`: `theta0` if given, else the readings' own
    (`Readings.theta0`), else the Polaroid 6500's at 20 deg C (`tofmap.hardware.THETA0`).

    Examples
    --------
    >>> r = Readings([[0.0, 0.0]], [np.pi / 2], [1.0])
    >>> beam_of(r) == THETA0, beam_of(r, 0.3)
    (True, 0.3)
    >>> beam_of(Readings([[0.0, 0.0]], [np.pi / 2], [1.0], theta0=0.25))
    0.25
    """
    if theta0 is None:
        theta0 = readings.theta0 if readings.theta0 is not None else THETA0
    return half_angle(theta0)
