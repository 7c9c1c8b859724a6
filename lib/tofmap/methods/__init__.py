"""The three mapping methods of Barshan (2008), Section 3, one signature:
`method(readings, **params) -> (N, 2)` map points in metres.

1. `point_marking`: one point on the line of sight at the measured range.
2. `atm`: the Arc-Transversal Median algorithm (Choset et al. 2003).
3. `directional`: directional processing of the arc map (Barshan 2007).

Each applies the `Readings.echoes` filter first and raises ValueError when nothing is left.
`METHODS` maps the paper's numbers (1, 2, 3) and the names to the functions.
"""
from .atm import GAMMA_MIN, atm
from .directional import DELTA, TAU, directional
from .point_marking import point_marking

METHODS = {1: point_marking, 2: atm, 3: directional,
           "point_marking": point_marking, "atm": atm, "directional": directional}

__all__ = ["point_marking", "atm", "directional", "METHODS", "GAMMA_MIN", "DELTA", "TAU"]
