"""The parameters of the simulated Polaroid 6500 sonar (`sonar.simulate`), each with its reason.

Every value and its source is in docs/model.md (sections 1-3).
"""
from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from ...hardware import F0, PULSE_CYCLES, RATED_RANGE, SENSUS200_MAX_RANGE, SENSUS200_MIN_RANGE, T_ROOM
from . import beam
from .crosstalk import MECHANISMS, NOMADIC_INTERVAL, NOMADIC_ORDER

#: Noise triggers per second of listening [calibrated on the corner run's evidence, 440 corner
#: runs, notebook 11; docs/model.md sections 3 and 5]: the rule (the rate at which a clean corner
#: run is as likely as not) gives 0, because even without noise triggers few corner runs are
#: clean; the evidence allows up to `calibration.rate_bound` (the model ensemble's range).
TRIGGER_RATE = 0.0


@dataclass(frozen=True)
class SonarParams:
    """Physical parameters of the simulated sonar; each with its reason.

    n_rays : 121
        Rays across the main lobe (+-theta0): 0.2 deg apart, so the ray nearest a plane's
        normal is mis-aligned by at most 0.2 deg, well inside the narrowest lobe (1 deg).
    n_side_rays : 21
        Rays across each first side lobe (12.2-22.8 deg), 0.5 deg apart: a side lobe's echo
        is heard only when it is strong, i.e. close to a mirror direction, and 0.25 deg of
        mis-alignment costs at most 3 % of a 2-deg lobe's peak.
    side_lobes : True
        Trace the first side lobe too (`beam.pattern`): 17.6 dB down one way, it carries a
        neighbour's pulse or a focused echo past the threshold (Cao & Borenstein 2002
        measured Polaroid sonars hearing flat walls through their side lobes).
    max_order : 3
        Specular bounces traced (higher orders are weaker than the threshold after three
        reflection losses and long paths in a room this size).
    r_min : 0.15 m
        The Nomad Sensus 200 / Polaroid ranging module blanks the receiver while the
        transducer rings after transmission: nothing closer than 6 in is reported.
    r_max : 6.48 m
        The Sensus 200 reports 6 to 255 in; "no echo" returns this range. It is the end of
        the listening window: an echo detected later is not heard, however strong.
    temperature_c : 20
        Laboratory air; sets c (beam.speed_of_sound) and theta0.
    absorption_db_per_m : 1.6
        Atmospheric absorption at 50 kHz, 20 deg C, about 40 % relative humidity [lit: ISO
        9613-1 gives 1.3-1.8 dB/m].
    threshold : 10^(-1.6 * 2 * 10.7 / 20) = 0.0194
        Detection threshold as an amplitude relative to an ideal plane at normal incidence
        and zero range. With spreading cancelled by the receiver's time-varying gain (the
        6500 module raises its gain in 16 steps during the listening window), the
        threshold is the level at which a normal plane is still detected at the
        Polaroid's rated maximum range of 10.7 m [lit: Polaroid 6500 data sheet].
    rise_time : 16 / f0 = 324 us
        Envelope rise time of the received burst: the 6500 sends 16 cycles [lit: data
        sheet] and its receiver is matched to them, so the envelope rises over one pulse
        length to its peak; an echo of amplitude a crosses the threshold
        rise_time * threshold / a after it arrives (late detection of weak echoes: 1 mm for
        a head-on wall at 1 m, up to 5.6 cm of range for an echo at threshold).
    pulse_cycles : 16
        Length of the transmitted burst [lit: data sheet]; its half length in range,
        c T / 2 = 5.6 cm, is the range cell over which a rough surface's backscatter adds
        up (`echoes.diffuse_amplitude`).
    backscatter : 1.0
        Scale of the rough-surface term: 1 = the materials' roughness as documented, 0 =
        no rough-surface echo at all (the specular-only model).
    speckle : True
        Rayleigh amplitude fluctuation of rough-surface echoes from firing to firing.
    range_scale : 1.0
        Ratio of the range reported to the true one, for the whole run: the speed of
        sound the module assumes against the true one, and its clock. The data sheet's
        "typical absolute accuracy +-1 % of the reading" is drawn once per run by
        `experiments.generate` (sd 0.5 %, so that +-1 % covers 95 % of runs).
    timing_noise : 1 / (4 f0) = 5.1 us
        The detector fires on a carrier cycle after the envelope crosses the threshold,
        uncertain by about a quarter period (0.9 mm of range) [recon].
    edge_gain : 0.1
        Diffraction from a vertical edge relative to a plane at 1 m (-20 dB), falling as
        1/sqrt(r) relative to a plane because the diffracted wave spreads from a line
        [lit: Kuc & Siegel 1987 treat edges as much weaker reflectors; value recon].
    crosstalk : "sequential"
        How another transducer's pulse reaches a receiver (`crosstalk`). "sequential": the
        ring fires one transducer at a time, `firing_interval` apart in `firing_order`, and
        the late echoes of the previous pulses compete with the firing's own [lit: Nomadic's
        client library and example programs]; "simultaneous": the model of earlier versions
        (a ring neighbour's pulse in the air at the same time, `crosstalk_rate`); "none".
    firing_interval : 0.060 s
        Time between two firings of the ring: Nomadic's examples call ``conf_sn(15, order)``,
        "the firing rate of the sonar in 4 milli-seconds interval" [lit].
    firing_order : `crosstalk.NOMADIC_ORDER`
        The sequence the transducers fire in (Nomadic's examples: 0, 2, 15, 1, 14, 3, 13, ...).
    late_pulses : 1
        Earlier pulses followed: the one before (1), or the two before (2).
    late_max_order : 6
        Specular bounces traced for late echoes, whose paths are long (c T = 21 m at 60 ms).
    crosstalk_rate : 0.05
        "simultaneous" only: the probability that a ring neighbour's pulse is in the air
        during a firing (earlier versions: 1 firing in 20 [recon, no source]).
    crosstalk_delay : 0 s
        "simultaneous" only: the neighbour's firing time relative to the receiver's own.
    diffuse_max_order : None
        The last bounce whose surface's rough-surface echo is traced: None, every bounce (the
        physics, docs/model.md 2.2); 1, the first surface only (the model before the
        later-bounce echo was added, kept to measure what that change did).
    trigger_rate : TRIGGER_RATE per second
        Rate of noise triggers (motor and electrical interference, ultrasound from outside,
        the ring's own earlier pulses) during listening, a Poisson process in time: a firing
        whose first echo comes at t is falsely triggered earlier with probability
        1 - exp(-rate (t - t_blank)). Calibrated on the corner run's evidence (notebook 11,
        docs/model.md section 3).
    error_rate : 0.0
        The older model of erroneous readings: the share of firings triggered by noise at a
        uniformly random time in the listening window (0.02 in `SPECULAR_MODEL`).
    focus_limit : 3.0
        Largest focusing gain of a concave surface: a finite aperture and the surface's
        height bound the caustic [recon].
    """

    n_rays: int = 121
    n_side_rays: int = 21
    side_lobes: bool = True
    max_order: int = 3
    r_min: float = SENSUS200_MIN_RANGE
    r_max: float = SENSUS200_MAX_RANGE
    temperature_c: float = T_ROOM
    absorption_db_per_m: float = 1.6
    threshold: float = float(10 ** (-1.6 * 2 * RATED_RANGE / 20))
    rise_time: float = PULSE_CYCLES / F0
    timing_noise: float = 1.0 / (4.0 * F0)
    pulse_cycles: int = PULSE_CYCLES
    backscatter: float = 1.0
    speckle: bool = True
    range_scale: float = 1.0
    edge_gain: float = 0.1
    crosstalk: str = "sequential"
    firing_interval: float = NOMADIC_INTERVAL
    firing_order: tuple = NOMADIC_ORDER
    late_pulses: int = 1
    late_max_order: int = 6
    crosstalk_rate: float = 0.05
    crosstalk_delay: float = 0.0
    diffuse_max_order: int | None = None
    trigger_rate: float = TRIGGER_RATE
    error_rate: float = 0.0
    focus_limit: float = 3.0

    def __post_init__(self):
        for name in ("n_rays", "n_side_rays"):
            v = getattr(self, name)
            if int(v) != v or v < 1:
                raise ValueError(f"SonarParams: {name} must be a positive integer, got {v}")
        if int(self.max_order) != self.max_order or not 1 <= self.max_order <= 6:
            raise ValueError(f"SonarParams: max_order must be an integer in 1..6, got {self.max_order}")
        if not (np.isfinite(self.r_min) and self.r_min >= 0):
            raise ValueError(f"SonarParams: r_min must be a finite range >= 0 m, got {self.r_min}")
        if not (np.isfinite(self.r_max) and self.r_max > self.r_min):
            raise ValueError(f"SonarParams: r_max must be finite and > r_min = {self.r_min} m, got {self.r_max}")
        for name in ("absorption_db_per_m", "rise_time", "timing_noise", "edge_gain", "crosstalk_delay",
                     "backscatter", "trigger_rate"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v >= 0):
                raise ValueError(f"SonarParams: {name} must be finite and >= 0, got {v}")
        if not (0 < self.threshold < 1):
            raise ValueError(f"SonarParams: threshold must lie in (0, 1), got {self.threshold}")
        for name in ("crosstalk_rate", "error_rate"):
            v = getattr(self, name)
            if not 0 <= v <= 1:
                raise ValueError(f"SonarParams: {name} must be a probability in [0, 1], got {v}")
        if not self.focus_limit >= 1:
            raise ValueError(f"SonarParams: focus_limit must be >= 1, got {self.focus_limit}")
        if int(self.pulse_cycles) != self.pulse_cycles or self.pulse_cycles < 1:
            raise ValueError(f"SonarParams: pulse_cycles must be a positive integer, got {self.pulse_cycles}")
        if not (np.isfinite(self.range_scale) and 0.5 < self.range_scale < 2.0):
            raise ValueError(f"SonarParams: range_scale must lie in (0.5, 2), got {self.range_scale}")
        if self.crosstalk not in MECHANISMS:
            raise ValueError(f"SonarParams: crosstalk must be one of {MECHANISMS}, got {self.crosstalk!r}")
        if not (np.isfinite(self.firing_interval) and self.firing_interval > 0):
            raise ValueError(f"SonarParams: firing_interval must be a positive time (s), got "
                             f"{self.firing_interval}")
        order = tuple(int(s) for s in self.firing_order)
        if len(set(order)) != len(order) or any(not 0 <= s < 64 for s in order):
            raise ValueError(f"SonarParams: firing_order must list distinct transducer ids, got "
                             f"{self.firing_order}")
        object.__setattr__(self, "firing_order", order)
        for name, hi in (("late_pulses", 4), ("late_max_order", 8)):
            v = getattr(self, name)
            if int(v) != v or not 1 <= v <= hi:
                raise ValueError(f"SonarParams: {name} must be an integer in 1..{hi}, got {v}")
        d = self.diffuse_max_order
        if d is not None and (int(d) != d or not 1 <= d <= 6):
            raise ValueError(f"SonarParams: diffuse_max_order must be None or an integer in 1..6, got {d}")

    @property
    def c(self) -> float:
        return beam.speed_of_sound(self.temperature_c)

    @property
    def theta0(self) -> float:
        return beam.theta0(self.c)

    def as_dict(self) -> dict:
        return {k: float(v) if isinstance(v, float) else list(v) if isinstance(v, tuple) else v
                for k, v in asdict(self).items()}


#: The specular-only model of earlier versions, kept as a comparison: no rough-surface echo
#: and no speckle, no side lobes, a 4-cycle envelope rise, no Poisson noise triggers but 2 % of
#: firings triggered at a uniformly random time in the listening window, and simultaneous
#: crosstalk. These seven settings, not `backscatter=0` alone, reproduce it exactly
#: (tests/paper/sim/test_backscatter.py).
SPECULAR_MODEL = SonarParams(side_lobes=False, rise_time=4.0 / F0, backscatter=0.0,
                             speckle=False, trigger_rate=0.0, error_rate=0.02,
                             crosstalk="simultaneous")


__all__ = ["TRIGGER_RATE", "SonarParams", "SPECULAR_MODEL"]
