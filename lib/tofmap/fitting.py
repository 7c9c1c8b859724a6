"""Curves fitted to map points, for the criterion's case (iii): goodness of fit.

Section 2 of Barshan (2008): "when curves or shapes (e.g., lines, polynomials, snakes ...) are
fitted to the map points, the criterion ... enables us to make an assessment of goodness of
fit", treating the fitted curve as a finite set of points. Each fit here returns an object
that samples its curve densely (`sample`), so that `metrics.compare(points, fit.sample())`
measures the fit. The paper's experiment 2 reference is a 9th-order polynomial fitted to the
laser points (`polynomial_fit`).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.polynomial import Polynomial
from scipy.optimize import least_squares

from .validation import as_points, positive


@dataclass(frozen=True, eq=False)
class PolynomialFit:
    """y = p(x) (or x = p(y) when `axis` = "y"), least squares, on [lo, hi] of the data."""

    polynomial: Polynomial
    lo: float
    hi: float
    axis: str = "x"

    @property
    def order(self) -> int:
        return self.polynomial.degree()

    def sample(self, step: float = 0.001) -> np.ndarray:
        """Points of the curve every `step` along the independent axis over the data's span."""
        step = positive(step, "step")
        t = np.linspace(self.lo, self.hi, max(2, int(np.ceil((self.hi - self.lo) / step)) + 1))
        v = self.polynomial(t)
        return np.column_stack([t, v] if self.axis == "x" else [v, t])

    def residuals(self, points) -> np.ndarray:
        """Vertical (along the dependent axis) residuals of points."""
        pts = as_points(points)
        i, j = (0, 1) if self.axis == "x" else (1, 0)
        return pts[:, j] - self.polynomial(pts[:, i])


def polynomial_fit(points, order: int, axis: str = "x") -> PolynomialFit:
    """Least-squares polynomial of the given order through 2-D points.

    The fit is made in numpy's scaled domain (`Polynomial.fit`), which keeps a 9th-order fit
    well conditioned over metre-scale data.
    """
    pts = as_points(points)
    if pts.shape[1] != 2:
        raise ValueError("polynomial_fit works on 2-D points")
    if axis not in ("x", "y"):
        raise ValueError(f"axis must be 'x' or 'y', got {axis!r}")
    order = int(order)
    if order < 0:
        raise ValueError(f"order must be >= 0, got {order}")
    i, j = (0, 1) if axis == "x" else (1, 0)
    if len(np.unique(pts[:, i])) <= order:
        raise ValueError(f"{len(pts)} points with {len(np.unique(pts[:, i]))} distinct abscissae "
                         f"cannot fix a polynomial of order {order}")
    poly = Polynomial.fit(pts[:, i], pts[:, j], order)
    return PolynomialFit(poly, float(pts[:, i].min()), float(pts[:, i].max()), axis)


@dataclass(frozen=True, eq=False)
class LineFit:
    """A straight segment: the total-least-squares line through the points, between the
    extreme projections of the points on it."""

    point: np.ndarray      # a point on the line (the centroid)
    direction: np.ndarray  # unit vector along it
    lo: float
    hi: float

    def sample(self, step: float = 0.001) -> np.ndarray:
        step = positive(step, "step")
        t = np.linspace(self.lo, self.hi, max(2, int(np.ceil((self.hi - self.lo) / step)) + 1))
        return self.point + t[:, None] * self.direction

    def distances(self, points) -> np.ndarray:
        """Perpendicular distances of points to the (infinite) line."""
        v = as_points(points) - self.point
        return np.abs(v[:, 0] * self.direction[1] - v[:, 1] * self.direction[0])


def line_fit(points) -> LineFit:
    """Total-least-squares (orthogonal) line fit: the principal axis of the points."""
    pts = as_points(points, min_points=2)
    c = pts.mean(axis=0)
    _, _, Vt = np.linalg.svd(pts - c, full_matrices=False)
    u = Vt[0]
    t = (pts - c) @ u
    return LineFit(c, u, float(t.min()), float(t.max()))


@dataclass(frozen=True, eq=False)
class CircleFit:
    """A circle (centre, radius) fitted to points, and the arc of it that they span."""

    centre: np.ndarray
    radius: float
    start: float  # angles of the arc covered by the data, radians, start < end
    end: float

    def sample(self, step: float = 0.001, full: bool = False) -> np.ndarray:
        """Points every `step` (arc length) along the fitted arc, or the whole circle."""
        step = positive(step, "step")
        a0, a1 = (0.0, 2 * np.pi) if full else (self.start, self.end)
        n = max(2, int(np.ceil(self.radius * (a1 - a0) / step)) + 1)
        a = np.linspace(a0, a1, n)
        return self.centre + self.radius * np.column_stack([np.cos(a), np.sin(a)])

    def distances(self, points) -> np.ndarray:
        return np.abs(np.linalg.norm(as_points(points) - self.centre, axis=1) - self.radius)


def circle_fit(points) -> CircleFit:
    """Geometric least-squares circle: the algebraic (Kasa) fit refined by minimising the
    orthogonal distances (Levenberg-Marquardt), robust for short arcs."""
    pts = as_points(points, min_points=3)
    if pts.shape[1] != 2:
        raise ValueError("circle_fit works on 2-D points")
    x, y = pts[:, 0], pts[:, 1]
    A = np.column_stack([x, y, np.ones_like(x)])
    sol, *_ = np.linalg.lstsq(A, x**2 + y**2, rcond=None)
    c0 = sol[:2] / 2
    r0 = np.sqrt(max(sol[2] + c0 @ c0, 1e-300))
    res = least_squares(lambda p: np.hypot(x - p[0], y - p[1]) - p[2],
                        np.r_[c0, r0], method="lm")
    centre, radius = res.x[:2], abs(float(res.x[2]))
    ang = np.arctan2(y - centre[1], x - centre[0])
    # the arc spanned by the data: the complement of the largest angular gap
    order = np.sort(ang)
    gaps = np.diff(np.r_[order, order[0] + 2 * np.pi])
    k = int(np.argmax(gaps))
    start = order[(k + 1) % len(order)]
    end = order[k] + (2 * np.pi if k + 1 < len(order) else 0.0)
    if end <= start:
        end += 2 * np.pi
    return CircleFit(centre, radius, float(start), float(end))
