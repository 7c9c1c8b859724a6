"""Figures of map errors: nearest-neighbour diagrams (Figure 1), maps coloured by each
point's error, the two directed distance distributions, and the points that set h(P, Q)."""
from __future__ import annotations

import numpy as np
from matplotlib.lines import Line2D
from matplotlib.ticker import FuncFormatter

from . import COLORS, label_axes


def _xy(points):
    pts = np.asarray(points, dtype=float)
    return pts[:, 0], pts[:, 1]


def nearest_neighbour_diagram(ax, P, Q, errors, *, labels=("P", "Q"), annotate=True,
                              unit="arbitrary units"):
    """Figure 1 of the paper: P red, Q blue, an arrow from every point to its nearest
    neighbour in the other set (red: d_P, P to Q; blue: d_Q, Q to P), labelled with the
    distance; the legend names the points and both kinds of arrow.

    Examples
    --------
    Figure 1(a): five arrows, each labelled with its distance (P's three first):

    >>> import matplotlib.pyplot as plt
    >>> from tofmap.metrics import compare
    >>> from tofmap.plotting import new_figure
    >>> P, Q = [(0.0, 0.5), (4.0, 1.0), (5.5, 1.0)], [(0.0, 0.0), (4.0, 0.0)]
    >>> fig, ax = new_figure()
    >>> ax = nearest_neighbour_diagram(ax, P, Q, compare(P, Q))
    >>> [t.get_text() for t in ax.texts if t.get_text()[:1].isdigit()]
    ['0.50', '1.00', '1.80', '0.50', '1.00']
    >>> plt.close(fig)
    """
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
    # P above Q and smaller, so that a point of P on a point of Q (Figure 1(b)) shows both
    ax.scatter(*_xy(P), s=30, color=COLORS["P"], zorder=4, label=labels[0])
    ax.scatter(*_xy(Q), s=60, color=COLORS["Q"], marker="s", zorder=3, label=labels[1])
    for name, pts, colour, off in ((labels[0].lower(), P, COLORS["P"], (6, 6)),
                                   (labels[1].lower(), Q, COLORS["Q"], (6, -12))):
        for i, p in enumerate(pts, start=1):
            ax.annotate(f"${name}_{{{i}}}$", p, xytext=off, textcoords="offset points",
                        color=colour, fontsize=9)
    arrows = [Line2D([], [], color=COLORS["P"], lw=1.0, marker=">", ms=5,
                     label=f"{labels[0]} to its nearest neighbour in {labels[1]}: $d_P$"),
              Line2D([], [], color=COLORS["Q"], lw=1.0, marker=">", ms=5,
                     label=f"{labels[1]} to its nearest neighbour in {labels[0]}: $d_Q$")]
    handles, names = ax.get_legend_handles_labels()
    both = np.vstack([P, Q])
    pad = 0.1 * span  # room for the distance labels beside the outermost arrows
    ax.set_xlim(both[:, 0].min() - pad, both[:, 0].max() + pad)
    ax.set_aspect("equal")
    label_axes(ax, unit)
    ax.legend(handles + arrows, names + [a.get_label() for a in arrows], loc="best")
    return ax


def point_sets(ax, P, Q, *, labels=("P (map)", "Q (reference)"), unit="arbitrary units",
               ms=4):
    """Two point sets in Figure 1's colours: P red dots, Q blue squares.

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> from tofmap.plotting import new_figure
    >>> fig, ax = new_figure()
    >>> ax = point_sets(ax, [(0, 0), (1, 1)], [(0, 0), (1, 0), (2, 0)])  # Q drawn first
    >>> [len(line.get_xdata()) for line in ax.lines], [t.get_text() for t in ax.get_legend().texts]
    ([3, 2], ['Q (reference)', 'P (map)'])
    >>> plt.close(fig)
    """
    ax.plot(*_xy(Q), "s", color=COLORS["Q"], ms=ms, label=labels[1])
    ax.plot(*_xy(P), "o", color=COLORS["P"], ms=ms, label=labels[0])
    ax.set_aspect("equal")
    label_axes(ax, unit)
    ax.legend(loc="upper left")
    return ax


def error_map(ax, points, d, *, vmax=None, cmap="viridis", label=None, size=6, marker="o",
              norm=None):
    """Scatter `points` coloured by their nearest-neighbour error `d`; returns the artist
    (pass it to `fig.colorbar`). The colour scale is linear from 0 to `vmax`, or `norm`
    (e.g. `error_norm`, logarithmic above the smallest error, for a map with far outliers).

    Examples
    --------
    The points are drawn in order of error, the worst last (on top):

    >>> import matplotlib.pyplot as plt
    >>> from tofmap.plotting import new_figure
    >>> fig, ax = new_figure()
    >>> art = error_map(ax, [(0, 0), (1, 0), (2, 0)], [2.0, 0.0, 1.0], vmax=4.0)
    >>> art.get_offsets()[:, 0].tolist(), art.get_array().tolist(), art.get_clim()
    ([1.0, 2.0, 0.0], [0.0, 1.0, 2.0], (0.0, 4.0))
    >>> plt.close(fig)
    """
    x, y = _xy(points)
    order = np.argsort(d, kind="stable")  # draw the worst points last, on top
    scale = {"norm": norm} if norm is not None else {"vmin": 0, "vmax": vmax}
    art = ax.scatter(x[order], y[order], c=np.asarray(d)[order], s=size, cmap=cmap,
                     marker=marker, label=label, linewidths=0, **scale)
    ax.set_aspect("equal")
    return art


def linear_threshold(distances) -> float:
    """The smallest non-zero distance of `distances` (arrays), rounded down to a power of
    ten (1 when none is positive): where a distance axis or colour scale turns from linear,
    which keeps the exact matches at 0, to logarithmic.

    Examples
    --------
    >>> linear_threshold(([0.0, 0.03, 2.0], [0.5])), linear_threshold([[0.0, 1.0, 1.41]])
    (0.01, 1.0)
    """
    d = np.concatenate([np.ravel(x) for x in distances])
    positive = d[d > 0]
    return float(10.0 ** np.floor(np.log10(positive.min()))) if positive.size else 1.0


def error_norm(distances, vmax=None):
    """A colour scale for errors: linear from 0 to `linear_threshold`, logarithmic above it
    to `vmax` (default the largest distance), so that a map's small errors keep distinct
    colours beside a few far outliers. `distances`: arrays of errors.

    Examples
    --------
    Pixel errors: linear to 1 px, then 1, 10 and 100 px a decade apart each:

    >>> norm = error_norm([[0.0, 1.0, 2.0, 400.0]])
    >>> norm.linthresh, norm.vmin, norm.vmax
    (1.0, 0.0, 400.0)
    >>> [round(float(norm(v)), 2) for v in (0, 1, 10, 100, 400)]
    [0.0, 0.3, 0.57, 0.84, 1.0]
    """
    from matplotlib.colors import SymLogNorm

    d = np.concatenate([np.ravel(x) for x in distances])
    top = float(d.max()) if vmax is None else float(vmax)
    lin = linear_threshold(distances)
    return SymLogNorm(linthresh=lin, linscale=1.0, vmin=0.0, vmax=max(top, 2 * lin), base=10)


def error_colorbar(fig, art, *, unit="pixels", what="distance", **kwargs):
    """A colour bar for `error_map`'s artist, its label stating the scale (linear, or
    logarithmic above a threshold: `error_norm`), its ticks plain numbers. `kwargs` go to
    `fig.colorbar` (``ax``, ``orientation``, ``shrink``...).

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> from tofmap.plotting import new_figure
    >>> fig, ax = new_figure()
    >>> art = error_map(ax, [(0, 0), (1, 0)], [0.0, 300.0], norm=error_norm([[1.0, 300.0]]))
    >>> error_colorbar(fig, art, ax=ax).ax.get_ylabel()
    'distance (pixels): linear to 1, log above'
    >>> plt.close(fig)
    """
    from matplotlib.colors import SymLogNorm

    bar = fig.colorbar(art, **kwargs)
    label = f"{what} ({unit})"
    if isinstance(art.norm, SymLogNorm):
        label += f": linear to {art.norm.linthresh:g}, log above"
        bar.formatter = FuncFormatter(lambda v, _: f"{v:g}")
        bar.minorticks_off()
        bar.update_ticks()
    bar.set_label(label)
    return bar


def mark_worst(ax, points, d, k=1, *, colour="k", label="sets h"):
    """Circle the k points with the largest error (k = 1: the point that sets the directed
    Hausdorff distance).

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> from tofmap.plotting import new_figure
    >>> fig, ax = new_figure()
    >>> mark_worst(ax, [(0, 0), (1, 0), (2, 0)], [2.0, 0.0, 3.0], k=2).tolist()
    [2, 0]
    >>> ax.collections[0].get_offsets().tolist()  # the circles
    [[2.0, 0.0], [0.0, 0.0]]
    >>> plt.close(fig)
    """
    d = np.asarray(d)
    worst = np.argsort(-d, kind="stable")[:k]
    pts = np.asarray(points, float)[worst]
    ax.scatter(pts[:, 0], pts[:, 1], s=160, facecolors="none", edgecolors=colour,
               linewidths=1.5, label=label, zorder=4)
    return worst


def log_distance_axis(ax, distances) -> float:
    """A symmetric-log x axis for distances: linear below the smallest non-zero distance
    (rounded down to a power of ten, `linear_threshold`, so exact matches at 0 stay on the
    axis), logarithmic above, so that a curve of small errors is not squeezed against a few
    large ones. Returns the linear threshold.

    Examples
    --------
    The smallest non-zero distance is 0.03, so the axis is linear below 0.01:

    >>> import matplotlib.pyplot as plt
    >>> from tofmap.plotting import new_figure
    >>> fig, ax = new_figure()
    >>> float(log_distance_axis(ax, ([0.0, 0.03, 2.0], [0.5])))
    0.01
    >>> ax.get_xscale(), [float(v) for v in ax.get_xlim()]  # up to 1.6 times the largest
    ('symlog', [0.0, 3.2])
    >>> plt.close(fig)
    """
    d = np.concatenate([np.ravel(x) for x in distances])
    lin = linear_threshold(distances)
    ax.set_xscale("symlog", linthresh=lin, linscale=0.5)
    ax.set_xlim(left=0, right=max(float(d.max()) * 1.6, 10 * lin))
    ax.xaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    return lin


def _cdf_keys():
    """Legend keys of the marks `distance_cdf` draws on both curves."""
    grey = "0.35"
    return [Line2D([], [], color=grey, ls="--", lw=1, label="mean (E_mean: their average)"),
            Line2D([], [], color=grey, ls=":", lw=1, label="median (E_median)"),
            Line2D([], [], color=grey, ls="none", marker="v", ms=6, label="maximum (h)")]


def distance_cdf(ax, errors, *, labels=("P", "Q"), colours=None, unit="pixels", log=True,
                 legend: dict | None = None):
    """Empirical CDFs of d_P and d_Q, each direction's mean (dashed), median (dotted) and
    maximum (a triangle at the top) marked and named in the legend; a symmetric-log
    distance axis unless `log` is False (`log_distance_axis`: its label says where the scale
    turns from linear to log). `legend` overrides the legend's keywords (default: inside,
    lower right).

    Examples
    --------
    d_P = 0, 0, 2: P's curve steps up by a third at 0, 0 and 2:

    >>> import matplotlib.pyplot as plt
    >>> from tofmap.metrics import compare
    >>> from tofmap.plotting import new_figure
    >>> fig, ax = new_figure()
    >>> ax = distance_cdf(ax, compare([(0, 0), (1, 0), (3, 0)], [(0, 0), (1, 0)]), log=False)
    >>> ax.lines[0].get_xdata().tolist(), ax.lines[0].get_ydata().round(4).tolist()
    ([0.0, 0.0, 2.0], [0.3333, 0.6667, 1.0])
    >>> [t.get_text() for t in ax.get_legend().texts][:3]
    ['P to Q', 'Q to P', 'mean (E_mean: their average)']
    >>> plt.close(fig)
    """
    colours = colours or (COLORS["P"], COLORS["Q"])
    for d, name, colour, other in ((errors.d_p, labels[0], colours[0], labels[1]),
                                   (errors.d_q, labels[1], colours[1], labels[0])):
        s = np.sort(d)
        y = np.arange(1, s.size + 1) / s.size
        ax.step(s, y, where="post", color=colour, label=f"{name} to {other}")
        ax.axvline(s.mean(), color=colour, ls="--", lw=1)
        ax.axvline(np.median(s), color=colour, ls=":", lw=1)
        ax.plot([s[-1]], [1.0], marker="v", color=colour, ms=8, clip_on=False)
    xlabel = f"nearest-neighbour distance ({unit})"
    if log:
        lin = log_distance_axis(ax, (errors.d_p, errors.d_q))
        xlabel += f"\nlinear to {lin:g}, log above"
    ax.set_xlabel(xlabel)
    ax.set_ylabel("fraction of points")
    ax.set_ylim(0, 1.05)
    ax.set_title("distance CDFs")
    keys = _cdf_keys()
    handles, names = ax.get_legend_handles_labels()
    ax.legend(handles + keys, names + [k.get_label() for k in keys],
              **({"loc": "lower right", "fontsize": 8} | (legend or {})))
    return ax


def comparison_figure(P, Q, errors, labels=("A", "B"), unit="pixels"):
    """Three panels: map A coloured by each point's distance to B (B drawn grey beneath),
    map B coloured by its distance to A (A grey beneath), the point that sets each directed
    Hausdorff distance circled; then the two directed distance CDFs on a log axis. One
    colour scale, 0 to H, under the maps, linear up to the smallest error and logarithmic
    above (`error_norm`), so that a few far points do not paint the rest one colour; axes in
    `unit` (pixels or metres). Every legend
    sits below its panels, outside the frames, so that none hides a point of a dense map.

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> from tofmap.metrics import compare
    >>> P, Q = [(0.0, 0.5), (4.0, 1.0), (5.5, 1.0)], [(0.0, 0.0), (4.0, 0.0)]  # Figure 1(a)
    >>> fig = comparison_figure(P, Q, compare(P, Q), labels=("sonar", "laser"), unit="m")
    >>> [ax.get_title() for ax in fig.axes if ax.get_title()]
    ['sonar: distance to laser', 'laser: distance to sonar', 'distance CDFs']
    >>> fig.get_suptitle()
    'E_mean 0.925, E_median 0.875, h(sonar, laser) 1.8, h(laser, sonar) 1, H 1.8 (m)'
    >>> plt.close(fig)
    """
    import matplotlib.pyplot as plt

    from . import DPI, SIZES, style

    with style():
        fig = plt.figure(figsize=SIZES["wide"], dpi=DPI, layout="constrained")
        # the maps and the CDF in sub-figures of their own, so that the CDF's legend below it
        # does not push the maps up
        left, right = fig.subfigures(1, 2, width_ratios=[2, 1.15], wspace=0.02)
        axes = [*left.subplots(1, 2), right.subplots()]
    P, Q = np.asarray(P, float)[:, :2], np.asarray(Q, float)[:, :2]
    norm = error_norm((errors.d_p, errors.d_q), vmax=max(errors.hausdorff, 1e-12))
    both = np.vstack([P, Q])
    lo, hi = both.min(axis=0), both.max(axis=0)
    margin = 0.08 * max(float((hi - lo).max()), 1e-9)
    a, b = labels
    for ax, (pts, other, d, name, other_name) in zip(axes[:2], (
            (P, Q, errors.d_p, a, b), (Q, P, errors.d_q, b, a))):
        ax.scatter(other[:, 0], other[:, 1], s=14, marker="s", facecolors="none",
                   edgecolors="0.65", linewidths=0.6)
        art = error_map(ax, pts, d, norm=norm, size=10)
        mark_worst(ax, pts, d, label=None)  # named by the legend's keys below
        ax.set_xlim(lo[0] - margin, hi[0] + margin)
        ax.set_ylim(lo[1] - margin, hi[1] + margin)
        label_axes(ax, unit, y=ax is axes[0])
        ax.set_title(f"{name}: distance to {other_name}")
    error_colorbar(left, art, unit=unit, what="nearest-neighbour distance", ax=axes[:2],
                   orientation="horizontal", shrink=0.8, aspect=40)
    keys = [Line2D([], [], ls="none", marker="o", ms=4, color=art.cmap(0.35),
                   label="a map's points, coloured by distance"),
            Line2D([], [], ls="none", marker="s", ms=5, mfc="none", mec="0.65",
                   label="the other map, beneath"),
            Line2D([], [], ls="none", marker="o", ms=11, mfc="none", mec="k", mew=1.5,
                   label="circled: the farthest point, which sets h")]
    left.legend(handles=keys, loc="outside lower center", ncols=2, fontsize=8, frameon=False,
                columnspacing=1.0)
    distance_cdf(axes[2], errors, labels=labels, unit=unit,
                 legend={"loc": "upper center", "bbox_to_anchor": (0.5, -0.25), "ncols": 1,
                         "fontsize": 8, "frameon": False})
    fig.suptitle(f"E_mean {errors.e_mean:.3g}, E_median {errors.e_median:.3g}, "
                 f"h({a}, {b}) {errors.h_pq:.3g}, h({b}, {a}) {errors.h_qp:.3g}, "
                 f"H {errors.hausdorff:.3g} ({unit})")
    # one layout pass ahead: the equal-aspect maps settle only on the second (else a tall map's
    # title can run into the figure's on the first save)
    fig.draw_without_rendering()
    return fig
