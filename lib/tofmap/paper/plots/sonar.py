"""Figures of the sonar model: beam patterns, scenes with sensors and laser (Figure 3, top
row), echo paths of single firings, readings coloured by provenance."""
from __future__ import annotations

import numpy as np

from ...facts import PROVENANCES
from ...plotting import COLORS, label_axes, legend_below, legend_if_missing, new_figure
from ..sim import beam

#: Colour of each provenance (`facts.PROVENANCES`: the mechanisms behind readings); a
#: provenance with no colour of its own is drawn grey.
_OWN_COLORS = {"specular": "#1f4fd6", "diffuse": "#9467bd", "corner": "#17becf", "edge": "#ff7f0e",
               "multipath": "#d01fb4", "crosstalk": "#8c564b", "erroneous": "#000000",
               "none": "#bbbbbb", "unknown": "#7f7f7f"}
PROVENANCE_COLORS = {p: _OWN_COLORS.get(p, COLORS["grey"]) for p in PROVENANCES}


def beam_patterns(ax, c=None):
    """Piston directivity (one way, and the round trip D^2) and the Gaussian approximation."""
    th0 = beam.theta0(c)
    th = np.radians(np.linspace(-40, 40, 801))
    ax.plot(np.degrees(th), beam.piston_pattern(th, c), color=COLORS["method1"],
            label=r"piston $|2J_1(x)/x|$, $x = ka\sin\theta$ (one way)")
    ax.plot(np.degrees(th), beam.main_lobe(th, c) ** 2, color=COLORS["method3"],
            label="main lobe, round trip (simulator)")
    ax.plot(np.degrees(th), beam.gaussian_pattern(th, th0), "--", color=COLORS["method2"],
            label=r"Gaussian $\exp(-2\theta^2/\theta_0^2)$")
    for s in (-1, 1):
        ax.axvline(s * np.degrees(th0), color=COLORS["grey"], lw=0.8,
                   label=rf"$\pm\theta_0 = \pm{np.degrees(th0):.1f}^\circ$" if s > 0 else None)
    ax.set_xlabel(r"angle off axis $\theta$ (deg)")
    ax.set_ylabel("relative amplitude")
    ax.legend(loc="upper right")
    return ax


def draw_scene(ax, scene, color="0.25", lw=1.2, label="surfaces"):
    """The scene's surfaces (segments, curves, circles) as lines, named once in the legend."""
    lines, circles = scene.outline()
    for pts in lines:
        ax.plot(pts[:, 0], pts[:, 1], color=color, lw=lw, label=label)
        label = None
    for (cx, cy), r in circles:
        t = np.linspace(0, 2 * np.pi, 120)
        ax.plot(cx + r * np.cos(t), cy + r * np.sin(t), color=color, lw=lw, label=label)
        label = None
    ax.set_aspect("equal")
    label_axes(ax)
    return ax


#: Above this many distinct transducer positions (experiment 3: 16 x 224) the sensors are drawn
#: as the robot's path and the ring at a few poses, not as one dot per position.
MAX_SENSOR_DOTS = 400
#: Poses at which the whole ring is drawn when the path is drawn instead (spread evenly along
#: the run; a pose where the robot stands where an earlier ring is drawn is left out).
RING_POSES = 6
#: How the sensors are drawn: dark green triangles, never method 3's green dots; a ring as a
#: dark green outline through its transducers.
SENSOR_MARK = dict(ls="none", marker="^", ms=2.5, mew=0, color=COLORS["sensors"])


def ring_poses(dataset, k: int = RING_POSES) -> np.ndarray:
    """Up to `k` pose ids, spread evenly along the run, at distinct places (to 1 cm): where
    `draw_sensor_positions` draws the ring.

    Examples
    --------
    A loop of 12 poses that ends where it starts: the 6 poses drawn are all different places.

    >>> from types import SimpleNamespace
    >>> t = np.linspace(0, 2 * np.pi, 12)
    >>> loop = SimpleNamespace(poses=np.column_stack([np.cos(t), np.sin(t), t]))
    >>> ring_poses(loop).tolist()
    [0, 2, 4, 6, 8, 10]
    >>> ring_poses(SimpleNamespace(poses=np.zeros((5, 3)))).tolist()  # standing still: one
    [0]
    """
    poses = np.asarray(dataset.poses, float)
    picked = np.unique(np.linspace(0, len(poses), k, endpoint=False).astype(int))
    _, first = np.unique(np.round(poses[picked, :2], 2), axis=0, return_index=True)
    return picked[np.sort(first)]


def draw_sensor_positions(ax, dataset, label="sensors"):
    """The transducer positions (dark green triangles, `SENSOR_MARK`), or, for a long run,
    the turret's path (thin dashed) and the ring at a few poses (`ring_poses`), each ring an
    outline through its transducers, so that the sensors do not paint over the room; the
    legend counts the rings drawn."""
    xy = np.unique(dataset.readings.sensor_xy, axis=0)
    if len(xy) <= MAX_SENSOR_DOTS:
        ax.plot(xy[:, 0], xy[:, 1], **SENSOR_MARK, label=label)
        return
    poses = np.asarray(dataset.poses, float)
    ax.plot(poses[:, 0], poses[:, 1], "--", lw=0.8, color=COLORS["sensors"], alpha=0.6,
            label="robot path")
    r = dataset.readings
    drawn = ring_poses(dataset)
    for i, p in enumerate(drawn):
        ring = np.unique(r.sensor_xy[r.pose_id == p], axis=0)
        centre = poses[p, :2]
        ring = ring[np.argsort(np.arctan2(*(ring - centre).T[::-1]))]
        closed = np.vstack([ring, ring[:1]])
        ax.plot(closed[:, 0], closed[:, 1], "-", lw=1.0, color=COLORS["sensors"], marker="o",
                ms=2, mfc="white", mew=0.8,
                label=f"ring of {len(ring)} {label} at {len(drawn)} of {len(poses)} poses"
                if i == 0 else None)


def scene_overview(ax, dataset, title=None):
    """Figure 3 top row: laser points (red) and the transducer positions (dark green)."""
    ax.plot(dataset.laser[:, 0], dataset.laser[:, 1], ".", ms=1, color=COLORS["laser"], label="laser")
    draw_sensor_positions(ax, dataset)
    ax.set_aspect("equal")
    label_axes(ax)
    ax.set_title(title or f"experiment {dataset.experiment}: {dataset.meta['name']}")
    return ax


def figure3_top_row(datasets):
    """Figure 3's top row for `datasets` (one panel each, `scene_overview`), one legend under
    the panels, so that none covers a scene."""
    fig, axes = new_figure("wide", 1, len(datasets))
    for ax, d in zip(np.atleast_1d(axes), datasets):
        scene_overview(ax, d)
    legend_if_missing(fig)
    return fig


def echo_example(ax, scene, sensor_xy, los, params, title="", rx_xy=None, rx_los=None):
    """One firing: the scene, the beam wedge, the first detected echo's path and its arc."""
    from ..sim.sonar import echo_paths

    draw_scene(ax, scene)
    th0 = params.theta0
    s = np.asarray(sensor_xy, float)
    for a in (-th0, th0):
        ax.plot([s[0], s[0] + 3 * np.cos(los + a)], [s[1], s[1] + 3 * np.sin(los + a)],
                color=COLORS["sensors"], lw=0.6, ls=":",
                label=r"beam edges, $\pm\theta_0$" if a > 0 else None)
    df = echo_paths(scene, s, los, params, rx_xy, rx_los)
    df = df[df["heard"]]  # only an echo the detector hears makes the reading
    if not len(df):
        ax.text(0.5, 0.9, "no echo", transform=ax.transAxes, ha="center")
    else:
        first = df.iloc[0]
        v = first["vertices"]
        ax.plot(v[:, 0], v[:, 1], "-", color=PROVENANCE_COLORS[first["provenance"]], lw=1.2,
                label=f"{first['provenance']}, order {first['order']}")
        r = first["t_det_range_m"]
        base = np.asarray(s if rx_xy is None else rx_xy, float)
        phi = los if rx_los is None else rx_los
        t = np.linspace(phi - th0, phi + th0, 60)
        ax.plot(base[0] + r * np.cos(t), base[1] + r * np.sin(t), color=COLORS["method1"], lw=2,
                label=f"arc, r = {r:.3f} m")
    ax.plot(*s, "^", color=COLORS["sensors"], ms=7, label="transducer", zorder=5)
    legend_below(ax)
    ax.set_title(title)
    return ax


def provenance_map(ax, dataset):
    """Method-1 points (s + r u) of every echo, coloured by the mechanism behind it."""
    draw_scene(ax, dataset.scene, color="0.6", lw=0.8)
    r = dataset.readings.echoes()
    pts = r.los_points
    for name, col in PROVENANCE_COLORS.items():
        m = r.provenance == name
        if m.any():
            ax.plot(pts[m, 0], pts[m, 1], ".", ms=3, color=col, label=f"{name} ({int(m.sum())})")
    ax.legend(loc="best", markerscale=3)
    ax.set_title(f"experiment {dataset.experiment}: line-of-sight points by provenance")
    return ax


__all__ = ["PROVENANCE_COLORS", "beam_patterns", "draw_scene", "ring_poses", "draw_sensor_positions",
           "scene_overview", "figure3_top_row",
           "echo_example", "provenance_map"]
