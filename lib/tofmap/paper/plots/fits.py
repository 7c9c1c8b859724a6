"""Figures of fitted curves (Section 2, cases (ii) and (iii) of Barshan 2008): polynomials on
experiment 2's maps, an order sweep, line fits to the room's walls and circles on the cylinder.
Drawing only: every fit and number comes from `tofmap.fitting`."""
from __future__ import annotations

import numpy as np

from ... import facts
from ...plotting import COLORS, METHOD_COLORS, new_figure, readable_log_axis

#: How the order-sweep curves are drawn: column -> (label, colour, line style).
SWEEP_CURVES = {
    "e_mean": ("E_mean, points vs own fit (iii)", "0.2", "-"),
    "mean_d_p": ("mean d_P, points to fit", "0.5", ":"),
    "held_out_mean": ("held-out points to fit", "#ff7f0e", "-"),
    "truth_e_mean": ("E_mean, fit vs true surface", COLORS["method3"], "-"),
    "truth_hausdorff": ("H, fit vs true surface", COLORS["method3"], "--"),
}


def draw_fit(ax, fit, color, label=None, lw=1.2, ls="-", step=0.002):
    """Draw a fitted curve (any fit with `.sample(step)`) as a line."""
    s = fit.sample(step)
    ax.plot(s[:, 0], s[:, 1], ls, color=color, lw=lw, label=label)
    return ax


def _dots(ax, points, color, label=None, ms=2):
    pts = np.asarray(points, float)
    ax.plot(pts[:, 0], pts[:, 1], ".", ms=ms, color=color, label=label)


def polynomial_fits_figure(laser, laser_fit, maps, fits, ylim=(0.6, 1.5)):
    """One panel per method: its map points, the 9th-order fits to them (`fits[m]`: label ->
    fit) and the laser's fit (red dashed), over the laser points (grey). The y range is cut to
    the cardboard's neighbourhood, so the least-squares curve's swings leave the panel."""
    fig, axes = new_figure("wide", 1, len(maps), sharey=True)
    axes = np.atleast_1d(axes)
    styles = [("-", 1.0, 0.55), ("-", 1.6, 1.0)]
    for ax, (m, pts) in zip(axes, maps.items()):
        _dots(ax, laser, "0.8", "laser points", ms=1)
        _dots(ax, pts, METHOD_COLORS[m], "map points", ms=4)
        for (label, fit), (ls, lw, alpha) in zip(fits[m].items(), styles):
            c = METHOD_COLORS[m] if alpha < 1 else "k"
            draw_fit(ax, fit, c, label, lw=lw, ls=ls)
        draw_fit(ax, laser_fit, COLORS["laser"], "laser fit", lw=1.2, ls="--")
        ax.set_ylim(*ylim)
        ax.set_xlim(-1.5, 1.5)
        ax.set_title(facts.method(m).title)
        ax.set_xlabel("x (m)")
    axes[0].set_ylabel("y (m)")
    axes[0].legend(loc="upper left", fontsize=8, markerscale=3)
    return fig


def order_sweep_figure(sweeps, columns=("e_mean", "mean_d_p", "held_out_mean", "truth_e_mean",
                                         "truth_hausdorff"), mark=9, unit="pixels"):
    """One panel per sweep (`sweeps`: title -> `fitting.order_sweep` DataFrame): the criteria
    against the polynomial order on a log axis labelled in plain numbers
    (`plotting.readable_log_axis`), the
    paper's order `mark` dashed; one legend for all panels, under them."""
    fig, axes = new_figure("wide", 1, len(sweeps))
    axes = np.atleast_1d(axes)
    for ax, (title, df) in zip(axes, sweeps.items()):
        for col in columns:
            if col not in df:
                continue
            label, color, ls = SWEEP_CURVES[col]
            y = df[col].to_numpy(float)
            ax.plot(df.index, np.where(y > 0, y, np.nan), ls, marker="o", ms=3, color=color,
                    label=label)
        ax.axvline(mark, color=COLORS["laser"], ls="--", lw=1, label=f"order {mark} (paper)")
        ax.set_yscale("log")
        readable_log_axis(ax.yaxis)
        ax.set_xlabel("polynomial order")
        ax.set_ylabel(f"error ({unit})")
        ax.set_xticks(list(df.index)[::2])
        ax.set_title(title)
    handles, labels = axes[0].get_legend_handles_labels()
    # long handles, so that a dashed curve's legend line shows its dashes between the markers
    fig.legend(handles, labels, loc="outside lower center", ncol=3, fontsize=8,
               handlelength=4.5)
    return fig


def wall_fits_figure(laser, walls, maps, wall_fits):
    """One panel per method: its map (method colour), the laser's wall lines (red) and the
    lines refitted to the method's points near each wall (black)."""
    fig, axes = new_figure("wide", 1, len(maps), sharey=True)
    axes = np.atleast_1d(axes)
    for ax, (m, pts) in zip(axes, maps.items()):
        _dots(ax, laser, "0.85", "laser points", ms=1)
        _dots(ax, pts, METHOD_COLORS[m], "map points", ms=2)
        for k, w in enumerate(walls):
            draw_fit(ax, w, COLORS["laser"], "laser walls" if k == 0 else None, lw=2.5)
        drawn = False
        for fit, _ in wall_fits[m]:
            if fit is not None:
                draw_fit(ax, fit, "k", None if drawn else "method's wall fits", lw=1.0)
                drawn = True
        ax.set_aspect("equal")
        ax.set_xlim(-0.6, 4.8)
        ax.set_ylim(-0.6, 4.2)
        ax.set_title(facts.method(m).title)
        ax.set_xlabel("x (m)")
    axes[0].set_ylabel("y (m)")
    axes[0].legend(loc="center", fontsize=8, markerscale=3)
    return fig


def circle_fits_figure(laser, laser_fit, maps, circle_fits, centre, radius, half_width=0.32):
    """The cylinder: the true circle (grey), the laser points and the circle fitted to them
    (red), each method's points near it and its fitted circle (method colour, dashed). The
    title says where the points stand: placed by odometry (the robot's believed poses, as
    the data hold them), not at the true poses."""
    fig, ax = new_figure("square")
    a = np.linspace(0, 2 * np.pi, 721)
    c = np.asarray(centre, float)
    ax.plot(c[0] + radius * np.cos(a), c[1] + radius * np.sin(a), "-", color="0.6", lw=4,
            alpha=0.5, label=f"true cylinder, R = {100 * radius:.0f} cm")
    _dots(ax, laser, COLORS["laser"], "laser points", ms=1)
    s = laser_fit.sample(0.002, full=True)
    ax.plot(s[:, 0], s[:, 1], "-", color=COLORS["laser"], lw=1,
            label=f"laser fit, R = {100 * laser_fit.radius:.1f} cm")
    for m, pts in maps.items():
        _dots(ax, pts, METHOD_COLORS[m], None, ms=4)
        f = circle_fits[m]
        s = f.sample(0.002, full=True)
        ax.plot(s[:, 0], s[:, 1], "--", color=METHOD_COLORS[m], lw=1,
                label=f"method {m} fit, R = {100 * f.radius:.1f} cm")
    ax.set_xlim(c[0] - half_width, c[0] + half_width)
    ax.set_ylim(c[1] - half_width, c[1] + half_width)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title("the cylinder: laser and maps placed by odometry (believed poses)")
    ax.legend(loc="lower left", fontsize=8, markerscale=3)
    return fig


__all__ = ["draw_fit", "polynomial_fits_figure", "order_sweep_figure", "wall_fits_figure",
           "circle_fits_figure"]
