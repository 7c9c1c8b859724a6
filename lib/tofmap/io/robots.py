"""Mounting presets of common robots, and mountings from a file, checked for units.

A sonar reading means something only with its transducer's pose on the robot (Section 3 of
Barshan 2008). A preset (`ROBOTS`, `robot`) gives, for one robot and its driver, every
transducer's mounting (x forward, y left, angle counter-clockwise, m and rad), the beam's
half-angle theta0, the value the driver reports when it hears no echo, and whether the
driver republishes stale values; each with its source:

- ``pioneer3dx`` (the front ring of 8, ids 0-7) and ``pioneer3dx-16`` (front and rear
  rings): the Pioneer 3-DX as in ARIA's robot parameter file ``p3dx.p`` (MobileRobots;
  ``SonarUnit`` lines, mm and deg), the geometry the RosAria driver uses.
- ``pioneer2dx`` (8): the Pioneer 2-DX as in the p2os driver's ``robot_params.cpp``
  (generated from the Saphira parameter files; p2os gives its ``p3dx`` the same numbers).
- ``nomad200`` (16): the Nomad 200 ring of the paper's experiments (`tofmap.hardware`: 16
  transducers 22.5 deg apart at 0.229 m from the turret centre).

The Pioneer drivers: p2os publishes all sonar ranges every cycle (``SIP::FillStandard``) but
refreshes only those the firmware fired since (``SIP::ParseStandard``), so most values are
stale repeats, dropped by default (``republishes``); ARIA reports a range of 0 to 5000 mm
(RosAria's ``getRange`` comment), so 5.0 m is "no echo". The Pioneer transducers' beam is not
given by either driver: the Polaroid 6500's theta0 (`tofmap.hardware.THETA0`, 12.2 deg) is
assumed for them [recon: Pioneers use 50 kHz Polaroid-type electrostatic transducers].
The Nomad 200's Sensus 200 reports 6 to 255 in, and 255 in (6.48 m) means no echo
(`tofmap.hardware.SENSUS200_MAX_RANGE`).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from .. import hardware as hw
from ..validation import FormatError, UnitError, brief, integer_ids
from .files import shown
from .text import read_table

#: Largest plausible offset of a transducer from the robot's centre, m: the largest common
#: research robots are about 1 m across, so 2 m is surely another unit (millimetres).
MOUNT_REACH = 2.0


@dataclass(frozen=True)
class Robot:
    """A robot's sonar ring and its driver's habits (see the module docstring).

    Examples
    --------
    >>> p3dx = robot("pioneer3dx")
    >>> len(p3dx.mountings), round(float(np.degrees(p3dx.theta0)), 1), p3dx.max_range, p3dx.republishes
    (8, 12.2, 5.0, True)
    """

    name: str
    description: str
    mountings: tuple        # (sensor_id, x m, y m, angle rad) per transducer
    theta0: float           # beam half-angle, rad
    max_range: float        # the driver's no-echo value, m (readings >= it are no echo)
    republishes: bool       # the driver republishes stale values: drop repeats by default
    source: str
    laser_mount: tuple | None = None   # the laser's (x m, y m, angle rad), when documented
    laser_source: str = ""

    def laser(self):
        """(the laser's mounting (x, y, angle; m, m, rad), where it comes from), or None when
        the preset documents no laser.

        Examples
        --------
        >>> robot("pioneer3dx").laser()
        ((0.018, 0.0, 0.0), 'robot preset pioneer3dx (ARIA p3dx.p: LaserX 18, LaserY 0, LaserTh 0)')
        >>> robot("nomad200").laser() is None
        True
        """
        if self.laser_mount is None:
            return None
        return tuple(self.laser_mount), f"robot preset {self.name} ({self.laser_source})"

    def table(self) -> pd.DataFrame:
        """The mountings as a table with columns sensor_id, x, y, angle (m, rad).

        Examples
        --------
        The first two of the Pioneer 3-DX's front ring (ARIA: 69, 136 mm, 90 deg; 114, 119 mm,
        50 deg):

        >>> robot("pioneer3dx").table().head(2).round(4).to_dict("list")
        {'sensor_id': [0, 1], 'x': [0.069, 0.114], 'y': [0.136, 0.119], 'angle': [1.5708, 0.8727]}
        """
        return pd.DataFrame(list(self.mountings), columns=["sensor_id", "x", "y", "angle"]).astype(
            {"sensor_id": np.int64})


def _mm_deg(rows):
    return tuple((i, x / 1000.0, y / 1000.0, float(np.radians(a))) for i, (x, y, a) in enumerate(rows))


def _nomad():
    a = hw.nomad200_sensor_angle(np.arange(hw.NOMAD200_RING_SIZE))
    r = hw.NOMAD200_RING_RADIUS
    rows = tuple((int(k), float(r * np.cos(a[k])), float(r * np.sin(a[k])), float(a[k]))
                 for k in range(hw.NOMAD200_RING_SIZE))
    return Robot("nomad200", "Nomad 200, 16 Polaroid transducers 22.5 deg apart", rows, hw.THETA0,
                 hw.SENSUS200_MAX_RANGE, False, "tofmap.hardware (Nomad 200 manual: the ring, "
                 "the Sensus 200's 255 in no-echo value)")


def _pioneers():
    aria = "ARIA p3dx.p (SonarUnit lines); p2os sip.cpp (republishes); RosAria getRange (0-5000 mm)"
    p3dx, p2dx = hw.PIONEER3DX_SONARS_MM_DEG, hw.PIONEER2DX_SONARS_MM_DEG
    laser = {"laser_mount": _mm_deg([hw.PIONEER3DX_LASER_MM_DEG])[0][1:],
             "laser_source": "ARIA p3dx.p: LaserX {}, LaserY {}, LaserTh {}".format(
                 *hw.PIONEER3DX_LASER_MM_DEG)}
    return [Robot("pioneer3dx", "Pioneer 3-DX front ring, 8 sonars at +90 ... -90 deg",
                  _mm_deg(p3dx[:8]), hw.THETA0, hw.PIONEER_MAX_RANGE, True, aria, **laser),
            Robot("pioneer3dx-16", "Pioneer 3-DX front and rear rings, 16 sonars",
                  _mm_deg(p3dx), hw.THETA0, hw.PIONEER_MAX_RANGE, True, aria, **laser),
            Robot("pioneer2dx", "Pioneer 2-DX front ring, 8 sonars at +90 ... -90 deg",
                  _mm_deg(p2dx), hw.THETA0, hw.PIONEER_MAX_RANGE, True,
                  "p2os robot_params.cpp (p2dx_params); p2os sip.cpp (republishes)")]


def robots() -> dict:
    """Every preset by name.

    Examples
    --------
    >>> {name: len(r.mountings) for name, r in sorted(robots().items())}
    {'nomad200': 16, 'pioneer2dx': 8, 'pioneer3dx': 8, 'pioneer3dx-16': 16}
    """
    return {r.name: r for r in [*_pioneers(), _nomad()]}


#: Preset names (the values are built on first use; `robot(name)`).
ROBOTS = ("pioneer3dx", "pioneer3dx-16", "pioneer2dx", "nomad200")


def robot(name: str) -> Robot:
    """The preset `name` (one of `ROBOTS`), or ValueError listing them.

    See Also
    --------
    rosbag.read_sonar_bag : takes a preset's mountings, beam, no-echo value and habits.

    Examples
    --------
    >>> robot("pioneer2dx").description
    'Pioneer 2-DX front ring, 8 sonars at +90 ... -90 deg'
    >>> robot("roomba")
    Traceback (most recent call last):
        ...
    ValueError: --robot: unknown robot 'roomba'; use one of pioneer3dx, pioneer3dx-16, pioneer2dx, nomad200
    """
    presets = robots()
    if name not in presets:
        raise ValueError(f"--robot: unknown robot {brief(name)}; use one of {', '.join(ROBOTS)}")
    return presets[name]


def check_mountings(table: pd.DataFrame, source: str = "mountings") -> pd.DataFrame:
    """Mountings checked for units: an angle beyond 2 pi is degrees (use the angle unit deg),
    an offset beyond `MOUNT_REACH` is millimetres; ids must be distinct integers.

    Examples
    --------
    >>> ring = pd.DataFrame({"sensor_id": [0, 1], "x": [69.0, 114.0], "y": [136.0, 119.0],
    ...                      "angle": [1.5708, 0.8727]})
    >>> check_mountings(ring)
    Traceback (most recent call last):
        ...
    tofmap.errors.UnitError: mountings: a transducer 136 from the robot's centre, more than 2 m: millimetres, not metres?
    >>> check_mountings(ring.assign(x=ring["x"] / 1000, y=ring["y"] / 1000))["x"].tolist()
    [0.069, 0.114]
    """
    ids = integer_ids(table["sensor_id"], f"{source}: sensor_id")
    if len(np.unique(ids)) != len(ids):
        raise FormatError(f"{source}: a sensor_id is listed twice")
    xy = table[["x", "y"]].to_numpy(float)
    angle = table["angle"].to_numpy(float)
    if not (np.isfinite(xy).all() and np.isfinite(angle).all()):
        raise FormatError(f"{source}: mountings must be finite numbers")
    if np.abs(angle).max(initial=0) > 2 * np.pi + 1e-9:
        raise UnitError(f"{source}: mounting angles up to {np.abs(angle).max():g}, beyond 2 pi: "
                        "degrees, not radians? (use --angle-unit deg)")
    if np.abs(xy).max(initial=0) > MOUNT_REACH:
        raise UnitError(f"{source}: a transducer {np.abs(xy).max():g} from the robot's centre, more "
                        f"than {MOUNT_REACH:g} m: millimetres, not metres?")
    return pd.DataFrame({"sensor_id": ids, "x": xy[:, 0], "y": xy[:, 1], "angle": angle})


def read_mountings(path, angle_unit: str = "rad") -> pd.DataFrame:
    """Mountings from a CSV with columns ``sensor_id, x_m, y_m, angle`` (``x, y`` also
    accepted), positions in metres, angles in `angle_unit` ("rad" or "deg").

    See Also
    --------
    check_mountings : the unit checks applied.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> tmp = tempfile.TemporaryDirectory()
    >>> path = Path(tmp.name) / "ring.csv"
    >>> _ = path.write_text("sensor_id,x_m,y_m,angle\\n0,0.069,0.136,90\\n1,0.114,0.119,50\\n")
    >>> read_mountings(path, angle_unit="deg").round(4).to_dict("list")
    {'sensor_id': [0, 1], 'x': [0.069, 0.114], 'y': [0.136, 0.119], 'angle': [1.5708, 0.8727]}
    >>> read_mountings(path)
    Traceback (most recent call last):
        ...
    tofmap.errors.UnitError: .../ring.csv: mounting angles up to 90, beyond 2 pi: degrees, not radians? ...
    >>> tmp.cleanup()
    """
    if angle_unit not in ("rad", "deg"):
        raise ValueError(f"--angle-unit: use rad or deg, got {brief(angle_unit)}")
    df = read_table(path, "mountings table")
    aliases = {"x_m": "x", "y_m": "y", "angle_rad": "angle", "angle_deg": "angle"}
    for name in ("x", "y", "angle"):
        both = [c for c in df.columns if c == name or aliases.get(c) == name]
        if len(both) > 1:  # renamed alike, one would hide the other
            raise FormatError(f"{shown(path)}: the columns {', '.join(both)} all give the "
                              f"mounting's {name}; keep one")
    df = df.rename(columns=aliases)
    missing = [c for c in ("sensor_id", "x", "y", "angle") if c not in df.columns]
    if missing:
        raise FormatError(f"{shown(path)}: missing column(s) {missing}; expected sensor_id, x_m, y_m, "
                          "angle")
    for c in ("x", "y", "angle"):
        values = pd.to_numeric(df[c], errors="coerce")
        if values.isna().any():
            i = int(np.flatnonzero(values.isna().to_numpy())[0])
            raise FormatError(f"{shown(path)}: column {c!r} has the non-numeric value "
                              f"{brief(df[c].iloc[i])} (row {i + 1})")
        df[c] = values.astype(float)
    if angle_unit == "deg":
        df["angle"] = np.radians(df["angle"])
    return check_mountings(df, shown(path))


__all__ = ["Robot", "ROBOTS", "robots", "robot", "check_mountings", "read_mountings",
           "MOUNT_REACH"]
