"""Figures of Section 4: Figure 3 (laser and sensors, then the three methods' maps), the
distance distributions behind each criterion, and maps coloured by error.

Figure 3 is laid out and lettered as the paper's: one column per experiment, rows laser and
sensors (a, e, i), method 1 (b, f, j), method 2 (c, g, k), method 3 (d, h, l). The three map
panels of a column share one frame that holds every pixel of the three maps, so that the far
outliers that set h(P,Q) and H, and that directional processing removes, stay in view (each
map's farthest pixel circled); where those outliers reach more than `ZOOM_RATIO` times as
far as the scene, the top panel is framed on the scene alone, which the maps' frame would
leave in a corner.
"""
from __future__ import annotations

import numpy as np

from ... import facts
from ...grid import pixel_centres
from ...plotting import COLORS, METHOD_COLORS, label_axes, legible_keys, new_figure, panel_letter
from ...plotting.maps import distance_cdf, error_colorbar, error_map, error_norm, mark_worst
from .sonar import draw_sensor_positions

#: Figure 3's panel letters: column c (experiment c + 1), row r -> LETTERS[4 c + r].
LETTERS = "abcdefghijkl"
#: The top panel gets a frame of its own when the maps span more than this many times the
#: scene (either axis).
ZOOM_RATIO = 2.0
#: The legend entry of the circled pixels.
FARTHEST = "circled: each map's pixel farthest from Q, which sets h(P,Q)"


def _box(pts, frac: float = 0.06, least: float = 0.05):
    """(x0, x1, y0, y1) around `pts`, with a margin of `frac` of the span (at least `least`
    metres) so that markers at the extremes stay inside the frame."""
    pts = np.asarray(pts, float)[:, :2]
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    m = np.maximum(frac * (hi - lo).max(), least)
    return np.array([lo[0] - m, hi[0] + m, lo[1] - m, hi[1] + m])


def _set_box(ax, box):
    ax.set_xlim(box[0], box[1])
    ax.set_ylim(box[2], box[3])


def _sensor_xy(dataset):
    return np.unique(dataset.readings.sensor_xy, axis=0)


#: The sensors of Figure 3's top row (`sonar.draw_sensor_positions`).
draw_sensors = draw_sensor_positions


def draw_reference(ax, result, title=None):
    """Figure 3's top row: the laser points (red), the reference used when it is not the
    laser itself (experiment 2: the 9th-order polynomial, dark line) and the sensors (dark
    green, `sonar.draw_sensor_positions`)."""
    d = result.dataset
    # (points inside the frame: out of the layout's reckoning, which would measure each)
    ax.plot(d.laser[:, 0], d.laser[:, 1], ".", ms=1, color=COLORS["laser"], label="laser",
            in_layout=False)
    if result.reference is not d.laser:
        ax.plot(result.reference[:, 0], result.reference[:, 1], "--", lw=1.0, color="0.1",
                label="9th-order polynomial fitted to the laser (Q)")
    draw_sensors(ax, d)
    ax.set_aspect("equal")
    label_axes(ax)
    ax.set_title(title or f"experiment {d.experiment}: laser and sensors")
    return ax


def _map_points(result, method):
    ev = result.evaluations[method]
    return pixel_centres(ev.P, ev.pixel_size)


def draw_map(ax, result, method, title=None, box=None):
    """One method's evaluated map: the pixels compared (cropped to the common view), in m;
    the title gives N1, the number of map pixels. With a frame `box` (x0, x1, y0, y1), only
    the pixels inside it are drawn, unclipped, so that no marker is cut by the frame."""
    c = _map_points(result, method)
    n = len(c)
    if box is not None:
        c = c[_inside(c, box)]
    ax.plot(c[:, 0], c[:, 1], ".", ms=2, color=METHOD_COLORS[method],
            label=facts.method(method).title, clip_on=box is None, in_layout=box is None)
    ax.set_aspect("equal")
    label_axes(ax)
    ax.set_title(title or f"{facts.method(method).title}, N1 = {n}")
    return ax


def _inside(pts, box):
    return ((pts[:, 0] >= box[0]) & (pts[:, 0] <= box[1]) & (pts[:, 1] >= box[2])
            & (pts[:, 1] <= box[3]))


def _scene_points(result):
    d = result.dataset
    return np.vstack([d.laser[:, :2], _sensor_xy(d), np.asarray(result.reference)[:, :2]])


def _spans(box):
    return np.array([box[1] - box[0], box[3] - box[2]])


def column_frames(result):
    """The frames (x0, x1, y0, y1), in m, of a column of Figure 3: (top, maps).

    maps holds the scene (laser, sensors, reference) and every pixel of the three maps, and
    is shared by the three map panels; top is the same frame, unless the maps reach more than
    `ZOOM_RATIO` times as far as the scene, when it frames the scene alone.
    """
    maps = [_map_points(result, m) for m in result.evaluations]
    scene = _scene_points(result)
    full = _box(np.vstack([scene, *maps]), frac=0.08)
    box = _box(scene, frac=0.1, least=0.1)
    if (_spans(full) / _spans(box)).max() <= ZOOM_RATIO:
        return full, full
    return box, full


def mark_farthest(ax, result, method):
    """Circle the pixel of `method`'s map farthest from the reference Q: the one that sets
    h(P,Q) (Table 2)."""
    ev = result.evaluations[method]
    return mark_worst(ax, _map_points(result, method), ev.errors.d_p, label=FARTHEST)


def _column(axes, result, letters, titles=None):
    """Draw one experiment's four panels: reference, methods 1-3, lettered, the map panels in
    one frame holding every pixel (`column_frames`), each map's farthest pixel circled."""
    top, frame = column_frames(result)
    draw_reference(axes[0], result, title=titles[0] if titles else None)
    _set_box(axes[0], top)
    for k, (ax, m) in enumerate(zip(axes[1:], facts.METHOD_NUMBERS), start=1):
        draw_map(ax, result, m, title=titles[k] if titles else None, box=frame)
        mark_farthest(ax, result, m)
        _set_box(ax, frame)
    for ax, letter in zip(axes, letters):
        panel_letter(ax, letter)


def _figure_legend(fig, axes):
    """One legend under the figure for the top row's laser, sensors and reference and the
    circled pixels (the methods are named in the titles), so that no legend covers a map;
    its markers drawn at a legible size."""
    handles = {}
    for ax in axes:
        for h, label in zip(*ax.get_legend_handles_labels()):
            if not label.startswith("method "):
                handles.setdefault(label, h)
    return legible_keys(fig.legend(handles.values(), handles.keys(), loc="outside lower center",
                                   ncol=min(len(handles), 3), fontsize=8))


def figure3(results):
    """Figure 3 of the paper: one column per experiment; rows laser and sensors, methods 1-3,
    lettered (a)-(l) down the columns as in the paper; axes in metres; every map pixel in its
    panel's frame, the farthest circled (`column_frames`)."""
    fig, axes = new_figure("grid", 4, len(results))
    axes = np.asarray(axes).reshape(4, len(results))
    for c, (col, res) in enumerate(zip(axes.T, results)):
        k = res.dataset.experiment - 1 if res.dataset.experiment <= 3 else c
        _column(col, res, LETTERS[4 * k:4 * k + 4])
    _figure_legend(fig, axes.ravel())
    return fig


def experiment_column(result):
    """One experiment's column of Figure 3, laid out as a row of four panels, with the
    paper's letters for that experiment."""
    fig, axes = new_figure("wide", 1, 4)
    k = result.dataset.experiment - 1
    letters = LETTERS[4 * k:4 * k + 4] if 0 <= k < 3 else "abcd"
    titles = ["laser and sensors"] + [f"{facts.method(m).title}\nN1 = {len(_map_points(result, m))}"
                                        for m in facts.METHOD_NUMBERS]
    _column(axes, result, letters, titles)
    _figure_legend(fig, axes)
    return fig


def distance_distributions(result):
    """Per method, the CDFs of d_P (map to laser) and d_Q (laser to map), in pixels, with
    mean, median and maximum marked: where E_mean, E_median and h come from. One distance
    axis label under the panels says where the axis turns from linear to log."""
    fig, axes = new_figure("wide", 1, 3, sharey=True)
    for ax, m in zip(axes, facts.METHOD_NUMBERS):
        e = result.evaluations[m].errors
        distance_cdf(ax, e, labels=("P", "Q"), colours=(METHOD_COLORS[m], COLORS["laser"]))
        ax.set_title(f"{facts.method(m).title}")
    fig.supxlabel(axes[0].get_xlabel(), fontsize=10)
    for ax in axes:
        ax.set_xlabel("")
        if ax is not axes[0]:
            ax.set_ylabel("")
    return fig


def error_maps(result):
    """Per method, the map's pixels coloured by their distance to the reference Q, on one
    colour scale linear to 1 px and logarithmic above (`plotting.maps.error_norm`), with the
    pixel that sets h(P,Q) circled, over Q (light grey, beneath); axes in metres."""
    fig, axes = new_figure("wide", 1, 3, sharex=True, sharey=True)
    d_p = [result.evaluations[m].errors.d_p for m in facts.METHOD_NUMBERS]
    norm = error_norm(d_p)
    everything = np.vstack([_map_points(result, m) for m in facts.METHOD_NUMBERS]
                           + [pixel_centres(result.evaluations[1].Q)])
    box = _box(everything, frac=0.08)  # room for the circle around an extreme pixel
    for ax, m in zip(axes, facts.METHOD_NUMBERS):
        ev = result.evaluations[m]
        q = pixel_centres(ev.Q, ev.pixel_size)
        p = pixel_centres(ev.P, ev.pixel_size)
        # the reference beneath the map (a line's default zorder would put it on top)
        ax.plot(q[:, 0], q[:, 1], ".", ms=1, color="0.8", zorder=0.5, label="Q (reference)",
                in_layout=False)
        art = error_map(ax, p, ev.errors.d_p, norm=norm, size=8, label="P (map)")
        mark_worst(ax, p, ev.errors.d_p, label="the pixel that sets h(P,Q)")
        ax.set_title(f"{facts.method(m).title}\nh(P,Q) = {ev.errors.h_pq:.1f} px")
        _set_box(ax, box)
        label_axes(ax, y=ax is axes[0])
    # the colour bar under the equal-aspect maps, where the wide figure has room
    error_colorbar(fig, art, what="distance to Q", ax=axes, location="bottom", shrink=0.5,
                   aspect=40)
    handles, labels = axes[0].get_legend_handles_labels()
    legible_keys(fig.legend(handles, labels, loc="outside lower center", ncol=3, fontsize=8))
    return fig
