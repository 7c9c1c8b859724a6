"""The hardware the project knows, each fact defined once: the transducer and the sonar rings.

Section 3 of Barshan (2008): the Polaroid 6500 transducer works at f0 = 49.4 kHz with an
aperture of radius a = 2.0 cm, so its half-beamwidth is theta0 = asin(0.61 c / (a f0)) =
12.2 deg; a reading is the range r = c t0 / 2 of the first echo. Section 4: the robot is a
Nomad 200 with a ring of 16 of these transducers. The Pioneer rings are those of the robots
whose logs users bring (`tofmap.io.robots` turns them into presets).

Both layers read these facts: the tool's methods take the beam's half-angle from here when
readings do not carry one, the presets build their mountings from here, and the simulator
builds its transducer and robot on them. This module imports nothing of the package but
`validation`. Every value's source is in docs/model.md.

>>> round(float(np.degrees(THETA0)), 2), round(C, 1)
(12.23, 343.2)
>>> len(NOMAD200_RING), NOMAD200_RING[1]  # transducer 1 looks 22.5 deg left of the front
(16, 22.5)
"""
from __future__ import annotations

import numpy as np

from .validation import positive

# -- the Polaroid 6500 transducer and its ranging module ------------------------------------
#: Resonance frequency of the Polaroid 6500 transducer, Hz [paper, Section 3].
F0 = 49.4e3
#: Aperture radius of the Polaroid 6500 transducer, m [paper, Section 3].
A = 0.02
#: Cycles in one transmitted burst [lit: Polaroid 6500 ranging module data sheet].
PULSE_CYCLES = 16
#: Rated maximum range of the Polaroid 6500 ranging module, m [lit: data sheet, 35 ft].
RATED_RANGE = 10.7
#: Room temperature assumed throughout, deg C (a laboratory; the paper does not state it).
T_ROOM = 20.0


def speed_of_sound(temperature_c: float = T_ROOM) -> float:
    """Speed of sound in dry air, c = 331.3 sqrt(1 + T / 273.15) m/s.

    The ideal-gas law for air [lit]; about 343.2 m/s at 20 deg C.

    Parameters
    ----------
    temperature_c : float
        Air temperature, deg C; must be above absolute zero.

    Examples
    --------
    >>> round(speed_of_sound(20.0), 2), round(speed_of_sound(0.0), 1)
    (343.21, 331.3)
    """
    try:
        t = float(temperature_c)
    except (TypeError, ValueError):
        raise ValueError(f"temperature_c must be a number, got {temperature_c!r}") from None
    if not np.isfinite(t) or t <= -273.15:
        raise ValueError(f"temperature_c must be finite and above -273.15 deg C, got {temperature_c!r}")
    return 331.3 * float(np.sqrt(1.0 + t / 273.15))


#: Speed of sound at `T_ROOM`, m/s.
C = speed_of_sound()


def theta0(c: float | None = None, f0: float = F0, a: float = A) -> float:
    """Half-beamwidth theta0 = asin(0.61 c / (a f0)), radians (Section 3 of the paper).

    The angle of the first null of a circular piston's far-field pattern (0.61 = 3.83 / 2 pi,
    the first zero of J1 over 2 pi).

    Parameters
    ----------
    c : float, optional
        Speed of sound, m/s; default `speed_of_sound()` at 20 deg C.
    f0 : float
        Transducer frequency, Hz.
    a : float
        Aperture radius, m.

    Raises
    ------
    ValueError
        When an input is not a finite positive number, or when 0.61 c / (a f0) >= 1 (the
        aperture is too small for the wavelength: the beam has no null, theta0 is undefined).

    Examples
    --------
    >>> round(float(np.degrees(theta0())), 2), round(float(np.degrees(theta0(speed_of_sound(35.0)))), 2)
    (12.23, 12.55)
    """
    c = C if c is None else positive(c, "c (speed of sound)")
    f0 = positive(f0, "f0 (frequency)")
    a = positive(a, "a (aperture radius)")
    s = 0.61 * c / (a * f0)
    if s >= 1.0:
        raise ValueError(
            f"theta0: 0.61 c / (a f0) = {s:.3f} >= 1, so the beam has no first null "
            f"(aperture a = {a} m too small for wavelength c / f0 = {c / f0:.4f} m)")
    return float(np.arcsin(s))


#: Half-beamwidth at 20 deg C, radians (about 12.2 deg): the beam assumed for readings that
#: do not carry their own (`tofmap.readings.beam_of`).
THETA0 = theta0()

# -- the Nomad 200 of the paper's experiments -----------------------------------------------
#: Transducers on the Nomad 200 turret [lit: Nomad 200 manual, 16 sonars 22.5 deg apart].
NOMAD200_RING_SIZE = 16
#: Ring radius, m [recon]: the Nomad 200 turret is 18 in (45.7 cm) across and the
#: transducers sit at its rim, so 0.229 m; no drawing with the exact value was found.
NOMAD200_RING_RADIUS = 0.229
#: Each transducer's angle from the turret's front, deg (k = 0 the front, counter-clockwise).
NOMAD200_RING = tuple(22.5 * k for k in range(NOMAD200_RING_SIZE))
#: The Sensus 200 sonar system reports 6 to 255 in: nothing closer than 6 in (the receiver is
#: blanked while the transducer rings), and 255 in, 6.48 m, means no echo [lit: Nomad 200
#: manual].
SENSUS200_MIN_RANGE = 0.15
SENSUS200_MAX_RANGE = 6.48


def nomad200_sensor_angle(sensor_id) -> np.ndarray:
    """Angle of the Nomad 200's transducer k relative to the turret heading, rad, in (-pi, pi].

    Examples
    --------
    >>> np.degrees(nomad200_sensor_angle([0, 1, 8, 15])).round(1).tolist()
    [0.0, 22.5, 180.0, -22.5]
    """
    k = np.asarray(sensor_id)
    if np.any((k < 0) | (k >= NOMAD200_RING_SIZE)):
        raise ValueError(f"sensor ids must lie in 0..{NOMAD200_RING_SIZE - 1}")
    a = k * (2 * np.pi / NOMAD200_RING_SIZE)
    return np.where(a > np.pi, a - 2 * np.pi, a)


# -- the Pioneer rings ------------------------------------------------------------------------
#: Pioneer 3-DX sonars as ARIA's robot parameter file ``p3dx.p`` gives them (MobileRobots;
#: ``SonarUnit <n> <x mm> <y mm> <heading deg>``): the front ring (0-7), then the rear (8-15).
PIONEER3DX_SONARS_MM_DEG = (
    (69, 136, 90), (114, 119, 50), (148, 78, 30), (166, 27, 10), (166, -27, -10),
    (148, -78, -30), (114, -119, -50), (69, -136, -90), (-157, -136, -90),
    (-203, -119, -130), (-237, -78, -150), (-255, -27, -170), (-255, 27, 170),
    (-237, 78, 150), (-203, 119, 130), (-157, 136, 90))
#: Pioneer 2-DX front ring as the p2os driver's ``robot_params.cpp`` gives it (p2dx_params,
#: generated from the Saphira parameter files): {x mm, y mm, heading deg}.
PIONEER2DX_SONARS_MM_DEG = (
    (115, 130, 90), (155, 115, 50), (190, 80, 30), (210, 25, 10), (210, -25, -10),
    (190, -80, -30), (155, -115, -50), (115, -130, -90))
#: ARIA reports a sonar range of 0 to 5000 mm (RosAria's ``getRange``): 5.0 m means no echo.
PIONEER_MAX_RANGE = 5.0
#: The Pioneer 3-DX's laser (the SICK LMS200 of its laser option) as ARIA's ``p3dx.p`` gives
#: it (``Section Laser parameters``: ``LaserX 18``, ``LaserY 0``, ``LaserTh 0``): x mm,
#: y mm, heading deg in the robot frame.
PIONEER3DX_LASER_MM_DEG = (18, 0, 0)

__all__ = ["F0", "A", "PULSE_CYCLES", "RATED_RANGE", "T_ROOM", "speed_of_sound", "C", "theta0",
           "THETA0", "NOMAD200_RING_SIZE", "NOMAD200_RING_RADIUS", "NOMAD200_RING",
           "SENSUS200_MIN_RANGE", "SENSUS200_MAX_RANGE", "nomad200_sensor_angle",
           "PIONEER3DX_SONARS_MM_DEG", "PIONEER2DX_SONARS_MM_DEG", "PIONEER_MAX_RANGE",
           "PIONEER3DX_LASER_MM_DEG"]
