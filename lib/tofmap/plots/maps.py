"""Figures of map errors: nearest-neighbour diagrams (Figure 1), maps coloured by each
point's error, the two directed distance distributions, and the points that set h(P, Q)."""
from __future__ import annotations

import numpy as np

from . import COLORS, new_figure


def _xy(points):
    pts = np.asarray(points, dtype=float)
    return pts[:, 0], pts[:, 1]


def nearest_neighbour_diagram(ax, P, Q, errors, *, labels=("P", "Q"), annotate=True):
    """Figure 1 of the paper: P red, Q blue, an arrow from every point to its nearest
    neighbour in the other set, labelled with the distance."""
    P, Q = np.asarray(P, float), np.asarray(Q, float)
    span = float(np.ptp(np.vstack([P, Q]), axis=0).max()) or 1.0
    for src, dst, nn, d, colour in ((P, Q, errors.nn_p, errors.d_p, COLORS["P"]),
                                    (Q, P, errors.nn_q, errors.d_q, COLORS["Q"])):
        for i, (a, j) in enumerate(zip(src, nn)):
            b = dst[j]
            ax.annotate("", xy=b, xytext=a,
                        arrowprops=dict(arrowstyle="->", color=colour, lw=1.0, alpha=0.7,
                                        shrinkA=4, shrinkB=4))
            if annotate and d[i] > 0:
                # label beside the arrow, on its left: P->Q and Q->P labels fall on opposite sides
                u = (b - a) / d[i]
                at = (a + b) / 2 + 0.04 * span * np.array([-u[1], u[0]])
                ax.text(at[0], at[1], f"{d[i]:.2f}", color=colour, fontsize=8,
                        ha="center", va="center")
    ax.scatter(*_xy(P), s=40, color=COLORS["P"], zorder=3, label=labels[0])
    ax.scatter(*_xy(Q), s=40, color=COLORS["Q"], marker="s", zorder=3, label=labels[1])
    for name, pts, colour, off in ((labels[0].lower(), P, COLORS["P"], (6, 6)),
                                   (labels[1].lower(), Q, COLORS["Q"], (6, -12))):
        for i, p in enumerate(pts, start=1):
            ax.annotate(f"${name}_{i}$", p, xytext=off, textcoords="offset points",
                        color=colour, fontsize=9)
    ax.set_aspect("equal")
    ax.legend(loc="best")
    return ax


def error_map(ax, points, d, *, vmax=None, cmap="viridis", label=None, size=6, marker="o"):
    """Scatter `points` coloured by their nearest-neighbour error `d`; returns the artist
    (pass it to `fig.colorbar`)."""
    x, y = _xy(points)
    order = np.argsort(d, kind="stable")  # draw the worst points last, on top
    art = ax.scatter(x[order], y[order], c=np.asarray(d)[order], s=size, cmap=cmap,
                     vmin=0, vmax=vmax, marker=marker, label=label, linewidths=0)
    ax.set_aspect("equal")
    return art


def mark_worst(ax, points, d, k=1, *, colour="k", label="sets h"):
    """Circle the k points with the largest error (k = 1: the point that sets the directed
    Hausdorff distance)."""
    d = np.asarray(d)
    worst = np.argsort(-d, kind="stable")[:k]
    pts = np.asarray(points, float)[worst]
    ax.scatter(pts[:, 0], pts[:, 1], s=160, facecolors="none", edgecolors=colour,
               linewidths=1.5, label=label, zorder=4)
    return worst


def distance_cdf(ax, errors, *, labels=("P", "Q"), colours=None, unit="pixels"):
    """Empirical CDFs of d_p and d_q with each direction's mean (dashed), median (dotted)
    and maximum (a marker at the top) marked."""
    colours = colours or (COLORS["P"], COLORS["Q"])
    for d, name, colour, other in ((errors.d_p, labels[0], colours[0], labels[1]),
                                   (errors.d_q, labels[1], colours[1], labels[0])):
        s = np.sort(d)
        y = np.arange(1, s.size + 1) / s.size
        ax.step(s, y, where="post", color=colour, label=f"{name} to {other}")
        ax.axvline(s.mean(), color=colour, ls="--", lw=1)
        ax.axvline(np.median(s), color=colour, ls=":", lw=1)
        ax.plot([s[-1]], [1.0], marker="v", color=colour, ms=8)
    ax.set_xlabel(f"nearest-neighbour distance ({unit})")
    ax.set_ylabel("fraction of points")
    ax.set_ylim(0, 1.05)
    ax.set_title("distance CDF: dashed mean, dotted median, marker max")
    ax.legend(loc="lower right")
    return ax


def comparison_figure(P, Q, errors, labels=("A", "B"), unit="pixels"):
    """Two panels: both maps coloured by their nearest-neighbour error (worst point of each
    circled), and the two directed distance CDFs."""
    fig, (ax_map, ax_cdf) = new_figure("wide", 1, 2)
    P, Q = np.asarray(P, float), np.asarray(Q, float)
    vmax = max(errors.hausdorff, 1e-12)
    art = error_map(ax_map, P[:, :2], errors.d_p, vmax=vmax, label=labels[0], marker="o")
    error_map(ax_map, Q[:, :2], errors.d_q, vmax=vmax, label=labels[1], marker="s")
    mark_worst(ax_map, P[:, :2], errors.d_p, label=f"sets h({labels[0]},{labels[1]})")
    mark_worst(ax_map, Q[:, :2], errors.d_q, colour=COLORS["laser"],
               label=f"sets h({labels[1]},{labels[0]})")
    fig.colorbar(art, ax=ax_map, label=f"error ({unit})")
    ax_map.legend(loc="best")
    ax_map.set_title(f"E_mean {errors.e_mean:.3g}, H {errors.hausdorff:.3g} {unit}")
    distance_cdf(ax_cdf, errors, labels=labels, unit=unit)
    return fig
