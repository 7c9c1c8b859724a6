"""Power-of-two scaling that keeps the alignment's sums of products in the float range.

The rigid fit of `tofmap.scoring.align` sums products of coordinates, and its RMS distances
sum squares: beyond 2^500 (about 3e150) they overflow (a map near 1e154 got a NaN rotation,
near 1e200 an IndexError), below 2^-400 they underflow to 0. Multiplying by a power of two is
exact in floating point, so the same operations at a moderate scale give the answer; inputs
in the usual range are left as they are, bit for bit (as `tofmap.neighbours` does for the
distances).
"""
from __future__ import annotations

import numpy as np

#: The magnitudes (exclusive) outside which coordinates are scaled first.
HUGE, TINY = 2.0**500, 2.0**-400


def exponent(*arrays) -> int:
    """0 when every |x| of `arrays` lies in [`TINY`, `HUGE`) (or is 0); else the power k of
    two with the largest |x| in [2^(k-1), 2^k).

    Examples
    --------
    >>> exponent(np.array([1.0, -3e6])), exponent(np.array([1e200])), exponent(np.array([1e-200]))
    (0, 665, -664)
    """
    top = max((float(np.abs(a).max(initial=0.0)) for a in arrays), default=0.0)
    return int(np.frexp(top)[1]) if top >= HUGE or 0 < top < TINY else 0


def scaled(*arrays):
    """The arrays as floats times 2^-k, and k (`exponent`); unchanged when k = 0.

    Examples
    --------
    >>> A, B, k = scaled([[1e200, 0.0]], [[0.0, 2e200]])
    >>> k, float(np.ldexp(A, k)[0, 0]) == 1e200
    (666, True)
    """
    arrays = [np.asarray(a, dtype=float) for a in arrays]
    k = exponent(*arrays)
    return (*(np.ldexp(a, -k) if k else a for a in arrays), k)


def rms(rows) -> float:
    """Root mean square of the lengths of the rows of `rows`, exact at any scale.

    Examples
    --------
    >>> rms(np.array([[3 * 2.0**700, 4 * 2.0**700]])) == 5 * 2.0**700  # squares: inf
    True
    """
    rows, k = scaled(rows)
    return float(np.ldexp(np.sqrt(np.mean(np.sum(rows ** 2, axis=1))), k))


__all__ = ["HUGE", "TINY", "exponent", "scaled", "rms"]
