"""Acoustic (and optical) properties of the surfaces in the scenes.

A surface answers a sonar in two ways (docs/model.md, section 2): a mirror echo from the
point where its normal faces the transducer (`reflectance`, `lobe`), and a weak rough-surface
backscatter from every point of it that the beam insonifies (`roughness`). The share of the
reflected energy that the roughness scatters out of the mirror direction is the Rayleigh /
Kirchhoff result s = 1 - exp(-(2 k sigma)^2) for an rms height sigma at wavenumber k
(`scattering`); the simulator spreads it over the half-space by Lambert's law
(`echoes.diffuse_amplitude`). Every value, with its source, is listed in docs/model.md.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...validation import positive


@dataclass(frozen=True)
class Material:
    """Acoustic (and optical) properties of a surface.

    Parameters
    ----------
    name : str
    reflectance : float in (0, 1]
        Amplitude reflection coefficient at 49.4 kHz.
    lobe : float, radians
        Width (standard deviation) of the specular reflection lobe: a perfectly smooth
        mirror has lobe -> 0; waviness over centimetres to metres widens it.
    laser_visible : bool
        False for surfaces the structured-light laser cannot see (glass; Section 4 of
        the paper).
    reason : str
        The physical grounds of the values.
    roughness : float, m
        Rms height of the surface's roughness on scales below a few wavelengths (the
        wavelength is 7 mm at 49.4 kHz); it sets the rough-surface backscatter
        (`scattering`). 0: a perfect mirror.
    """

    name: str
    reflectance: float
    lobe: float
    laser_visible: bool = True
    reason: str = ""
    roughness: float = 0.0

    def __post_init__(self):
        if not (0.0 < float(self.reflectance) <= 1.0):
            raise ValueError(f"Material {self.name!r}: reflectance must lie in (0, 1], got {self.reflectance}")
        positive(self.lobe, f"Material {self.name!r}: lobe")
        if not (np.isfinite(self.roughness) and 0.0 <= self.roughness < 0.01):
            raise ValueError(f"Material {self.name!r}: roughness must be an rms height in [0, 0.01) m, "
                             f"got {self.roughness}")

    def scattering(self, wavenumber: float) -> float:
        """Share s of the reflected energy scattered out of the mirror direction at normal
        incidence, s = 1 - exp(-(2 k sigma)^2) (Rayleigh parameter of the Kirchhoff
        approximation; Beckmann & Spizzichino 1963, Ogilvy 1991)."""
        return float(1.0 - np.exp(-(2.0 * positive(wavenumber, "wavenumber") * self.roughness) ** 2))


#: Rms roughness heights (m) of the surfaces (docs/model.md, section 2.3): the painted wall's,
#: the cardboard's and the smooth wood's calibrated on coverage, the paper's h(Q,P), on 50
#: seeds per value tried (notebook 11, data/calibration_coverage.csv); the others from their
#: make-up.
ROUGHNESS = {
    "painted_wall": 0.15e-3,
    "smooth_wood": 0.05e-3,
    "cardboard": 0.6e-3,
    "window_shade": 0.5e-3,
    "glass": 0.0,
    "metal": 0.02e-3,
}

#: The materials of the three experiments (docs/model.md, section 2.3).
MATERIALS = {
    "smooth_wood": Material(
        "smooth_wood", 0.98, np.radians(1.0), True,
        "hard varnished wood: impedance far above air's, so nearly total reflection; a planed, "
        "varnished face is smooth far below the 7 mm wavelength, so a mirror lobe limited only "
        "by panel flatness (1 deg) and a weak backscatter",
        ROUGHNESS["smooth_wood"]),
    "painted_wall": Material(
        "painted_wall", 0.98, np.radians(2.0), True,
        "plaster/concrete: total reflection; wall waviness of a few mm over metres widens the "
        "lobe slightly (2 deg); the paint's orange-peel texture on plaster gives a rough-surface "
        "backscatter",
        ROUGHNESS["painted_wall"]),
    "cardboard": Material(
        "cardboard", 0.90, np.radians(3.0), True,
        "thin light cardboard flexes and transmits a little (0.9); bent by hand, it ripples "
        "(3 deg lobe); the roughness its coverage asks for (0.3 mm) is more than a paper face "
        "has: a sheet bent by hand creases and ripples at the wavelength scale, as corrugated "
        "board does (flutes 3-8 mm apart)",
        ROUGHNESS["cardboard"]),
    "window_shade": Material(
        "window_shade", 0.80, np.radians(10.0), True,
        "vertical slats 15 cm wide hang freely, each tilted a few deg (about +-5 deg) from the "
        "shade plane, so mirror directions spread by twice that (10 deg); gaps between slats "
        "let some sound through (0.8); the slats' woven face is rough at the millimetre scale, "
        "and their edges diffract (edge points every 15 cm in the room's scene)",
        ROUGHNESS["window_shade"]),
    "glass": Material(
        "glass", 0.99, np.radians(0.5), False,
        "window glass: optically flat and acoustically hard; invisible to the structured-light "
        "laser (the paper notes that it fails on glass)",
        ROUGHNESS["glass"]),
    "metal": Material(
        "metal", 0.99, np.radians(1.0), True,
        "sheet-metal cabinet: hard and flat, painted smooth",
        ROUGHNESS["metal"]),
}


def material(m) -> Material:
    if isinstance(m, Material):
        return m
    if m not in MATERIALS:
        raise ValueError(f"unknown material {m!r}; use one of {sorted(MATERIALS)} or a Material")
    return MATERIALS[m]


__all__ = ["Material", "MATERIALS", "ROUGHNESS", "material"]
