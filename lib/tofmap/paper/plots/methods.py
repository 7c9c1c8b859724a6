"""Drawing helpers for the arc map and the three mapping methods (notebook 03).

Each helper draws on a given matplotlib Axes and returns the artist it made; colours are
the paper's Figure 3 (`COLORS`: method 1 blue, 2 magenta, 3 green; the sensors dark green
triangles, never method 3's green dots). Maps are drawn in metres, their axes labelled so.
"""
from __future__ import annotations

import numpy as np
from matplotlib.collections import LineCollection

from ... import facts
from ...mapping.arcmap import ArcMap
from ...mapping.arcs import arc_points
from ...plotting import COLORS, METHOD_COLORS, label_axes
from ...readings import beam_of


def draw_arcs(ax, readings, theta0: float | None = None, *, color=None, lw: float = 0.6,
              alpha: float = 0.5, label=None):
    """Every reading's arc (radius = range, +-theta0 about the line of sight)."""
    lines = LineCollection(arc_points(readings, theta0, n=41), colors=color or COLORS["grey"],
                           linewidths=lw, alpha=alpha, label=label)
    ax.add_collection(lines)
    ax.autoscale_view()
    ax.set_aspect("equal")
    return lines


def draw_sensors(ax, readings, *, size: float = 8, label="sensors"):
    """Distinct transducer positions, as dark green triangles (`size`: their area, points^2)."""
    xy = np.unique(np.round(readings.sensor_xy, 6), axis=0)
    return ax.scatter(xy[:, 0], xy[:, 1], s=size, marker="^", color=COLORS["sensors"], label=label,
                      zorder=3, linewidths=0)


def draw_arc_map(ax, uam: ArcMap, *, cmap="viridis", colorbar: bool = True):
    """The vote grid of an arc map, zero-vote pixels left blank; axes in metres."""
    v = np.ma.masked_equal(uam.dense().T, 0)
    im = ax.imshow(v, origin="lower", extent=uam.extent(), cmap=cmap, interpolation="nearest")
    ax.set_aspect("equal")
    label_axes(ax)
    if colorbar:
        ax.figure.colorbar(im, ax=ax, label="votes (arcs through the pixel)", shrink=0.8)
    return im


def draw_points(ax, points, method=None, *, color=None, size: float = 6, label=None, marker="o"):
    """Map points of one method (coloured by its number) or of the laser ('laser')."""
    P = np.asarray(points, dtype=float).reshape(-1, 2)
    if color is None:
        color = COLORS["laser"] if method == "laser" else METHOD_COLORS.get(method, "k")
    if label is None:
        label = "laser" if method == "laser" else facts.method(method).title if method else None
    return ax.scatter(P[:, 0], P[:, 1], s=size, color=color, marker=marker, label=label, zorder=4,
                      linewidths=0)


def draw_doi_windows(ax, readings, theta0: float | None = None, delta: float = 0.02, *,
                     lw: float = 2.5):
    """Each reading's line of sight (thin) and its DM search window along it (thick)."""
    s, u, r = readings.sensor_xy, readings.directions, readings.range
    t0, t1 = np.maximum(r - delta, 0), r / np.cos(beam_of(readings, theta0)) + delta
    ax.add_collection(LineCollection(np.stack([s, s + t1[:, None] * u], axis=1), colors="k",
                                     linewidths=0.5, linestyles="dotted", label="line of sight (DOI)"))
    win = LineCollection(np.stack([s + t0[:, None] * u, s + t1[:, None] * u], axis=1),
                         colors=COLORS["method3"], linewidths=lw, label="DM window")
    ax.add_collection(win)
    ax.autoscale_view()
    label_axes(ax)
    return win


def sweep_plot(ax, values, e_mean, n_points=None, *, xlabel: str, color=None, label=None):
    """E_mean (pixels, left axis) and optionally the number of map points (right axis)
    against a swept parameter."""
    line, = ax.plot(values, e_mean, "o-", color=color, label=label)
    ax.set_xlabel(xlabel)
    ax.set_ylabel("E_mean (pixels), solid", color=line.get_color())
    if n_points is not None:
        ax2 = ax.twinx()
        ax2.plot(values, n_points, "s--", color=COLORS["grey"], alpha=0.7)  # named by its axis
        ax2.set_ylabel("map points (count), dashed", color=COLORS["grey"])
        ax2.grid(False)
    return line


__all__ = ["draw_arcs", "draw_sensors", "draw_arc_map", "draw_points", "draw_doi_windows",
           "sweep_plot"]
