"""The reading explorer of notebook 03: move one reading, see what each method makes of it.

A teaching companion to Section 3 of Barshan (2008). One echo of a set of readings is chosen;
sliders change its range and its line of sight, and the panel redraws its arc among the
others, with what each method keeps of it: point marking its line-of-sight point (method 1),
ATM the crossing or median it moves to, or nothing when it has exactly two crossings
(method 2), directional processing its window's maximum if that has enough votes of the arc
map (method 3). The other readings stay as they are, so the choices follow from how the moved
arc meets them.

`OneReading` (the logic, plain numpy, tested without a notebook) asks the methods themselves
what they keep and why (`tofmap.mapping.explain`: ATM's counting rule on the arc's crossings,
directional processing's window maximum and vote threshold), so it can never drift from them. `ReadingExplorer` wires it to ipywidgets and an ipympl
canvas, with the same fixed widget ids as the Figure 1 explorer (`explorer.fixed_model_ids`),
so the executed notebook is byte-stable; like it, its output is the live widget, a still
picture (`explorer.TextForm`) and a line of text, all that nbval compares (`OneReading.summary`).
`disputed_echo` finds a reading worth starting on: one the methods disagree about, where a
step of a slider changes what they keep (`moves_table` lists what the first steps do).
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from ... import facts
from ...mapping import explain
from ...mapping.directional import DELTA
from ...plotting import COLORS, METHOD_COLORS, label_axes, style
from ...mapping.arcs import points_on_arcs
from .explorer import TextForm, fixed_model_ids, widget_canvas, widgets

#: How far the sliders move the reading: range (m) and line of sight (deg) either way.
RANGE_SPAN, ANGLE_SPAN = 0.5, 30.0


class OneReading:
    """A set of readings with one echo chosen (`k`, its index among the echoes) that can be
    moved: `set(range_m, los_rad)`; `fate()` says what each method keeps of it.

    Examples
    --------
    >>> from tofmap import Readings
    >>> r = Readings(np.zeros((3, 2)) + [[0, 0], [0.05, 0], [0.1, 0]], np.full(3, np.pi / 2),
    ...              [1.0, 1.0, 1.0], theta0=0.2)
    >>> one = OneReading(r, 1)
    >>> f = one.fate()
    >>> f["method 1"]["point"].round(3).tolist()
    [0.05, 1.0]
    >>> f["method 2"]["crossings"], f["method 2"]["kept"]    # two crossings: ATM ignores it
    (2, False)
    >>> one.set(1.3, np.pi / 2); one.fate()["method 2"]["crossings"]
    0
    """

    def __init__(self, readings, k: int = 0):
        rows = np.flatnonzero(readings.echo)
        if not 0 <= int(k) < len(rows):
            raise ValueError(f"k must choose one of the {len(rows)} echoes, got {k!r}")
        self.readings, self.k, self.row = readings, int(k), int(rows[int(k)])
        self.start = (float(readings.range[self.row]), float(readings.los[self.row]))
        self.range, self.los = self.start

    def set(self, range_m: float, los_rad: float) -> None:
        """Move the chosen reading: its measured range (m, > 0) and line of sight (rad)."""
        if not (np.isfinite(range_m) and range_m > 0 and np.isfinite(los_rad)):
            raise ValueError(f"range must be > 0 and angles finite, got {range_m!r}, {los_rad!r}")
        self.range, self.los = float(range_m), float(los_rad)

    def moved(self):
        """The readings with the chosen one moved."""
        rng, los = self.readings.range.copy(), self.readings.los.copy()
        rng[self.row], los[self.row] = self.range, self.los
        return self.readings.replace(range=rng, los=los)

    def fate(self) -> dict:
        """Per method: the point it keeps of the chosen reading (None: nothing) and why, as the
        method itself explains it (`tofmap.mapping.explain`)."""
        echoes = self.moved().echoes()
        return {f"method {m.number}": explain(m.number, echoes)[self.k].as_dict()
                for m in facts.METHODS}

    def summary(self) -> str:
        """One line, fixed decimals: the reading and what each method keeps (text form)."""
        f = self.fate()
        parts = []
        for m in facts.METHODS:
            p = f[f"method {m.number}"]["point"]
            parts.append(f"{m.short}: " + ("nothing" if p is None else f"({p[0]:.3f}, {p[1]:.3f})"))
        return (f"echo {self.k}: range {self.range:.3f} m, line of sight "
                f"{np.degrees(self.los):.1f} deg; " + "; ".join(parts))


def draw_one_reading(ax, one: OneReading, frame=None):
    """Redraw the panel: every arc (grey), the chosen one (black) with its crossings, and the
    point each method keeps (method colours; an open marker: what it would have been)."""
    from .methods import draw_arcs, draw_doi_windows

    ax.clear()
    moved = one.moved()
    echoes = moved.echoes()
    chosen = echoes[one.k]
    draw_arcs(ax, echoes, alpha=0.25, label="other arcs")
    arc = draw_arcs(ax, chosen, color="k", lw=2.4, alpha=1.0, label="the chosen arc")
    arc.set_zorder(4)
    draw_doi_windows(ax, chosen, delta=DELTA, lw=2.0)
    f = one.fate()
    crossings = points_on_arcs(chosen, f["method 2"]["crossing_angles"][None])[0]
    if len(crossings):
        ax.scatter(crossings[:, 0], crossings[:, 1], s=60, marker="|", color=COLORS["method2"],
                   zorder=5, label=f"its crossings ({len(crossings)})")
    shown = {1: f["method 1"]["point"], 2: f["method 2"]["point"], 3: f["method 3"]["point"]}
    for m, size in ((1, 90), (2, 60), (3, 36)):
        p = shown[m]
        if p is not None:
            ax.scatter(*p, s=size, color=METHOD_COLORS[m], zorder=6, label=f"{facts.method(m).title} keeps")
    if shown[3] is None:
        p = f["method 3"]["window_point"]
        ax.scatter(*p, s=36, facecolors="none", edgecolors=METHOD_COLORS[3], zorder=6,
                   label="method 3: below its vote threshold")
    ax.scatter(*chosen.sensor_xy[0], s=30, marker="s", color=COLORS["sensors"], zorder=6,
               label="its transducer")
    if frame is not None:
        ax.set_xlim(frame[0], frame[1])
        ax.set_ylim(frame[2], frame[3])
    ax.set_aspect("equal")
    label_axes(ax, "m")
    ax.set_title(f"ATM: {f['method 2']['why']}\nDM: {f['method 3']['why']}", fontsize=8)
    # a figure legend under the panel: the constrained layout keeps it inside the figure
    figure = ax.figure
    for old in list(figure.legends):
        old.remove()
    figure.legend(*ax.get_legend_handles_labels(), loc="outside lower center", ncol=3, fontsize=8)
    return ax


def disputed_echo(readings) -> int:
    """The first echo the methods disagree about: ATM ignores it (exactly two crossings) and
    directional processing keeps it; 0 if there is none. Such an arc lies among others, so a
    small move changes its crossings or its votes, and with them what the methods keep.

    Examples
    --------
    >>> from tofmap import Readings
    >>> xy = [[0.6, 0], [0, 0], [0.05, 0], [0.1, 0]]   # one arc alone, then three that cross
    >>> r = Readings(xy, np.full(4, np.pi / 2), [1.0] * 4, theta0=0.2)
    >>> [d.why for d in explain(2, r)][:2]
    ['no crossing: its mid-point, as method 1', 'two crossings: ignored']
    >>> disputed_echo(r)
    1
    """
    echoes = readings.echoes()
    atm_says, dm_says = explain(2, echoes), explain(3, echoes)
    for k, (a, d) in enumerate(zip(atm_says, dm_says)):
        if a.as_dict()["crossings"] == 2 and not a.kept and d.kept:
            return k
    return 0


def moves_table(one: OneReading, ranges_mm=(-5.0, 5.0), turns_deg=(-2.0, 2.0)) -> pd.DataFrame:
    """What ATM and directional processing make of the chosen reading as measured and after
    each small move (range in mm, line of sight in deg; one at a time): their own words
    (`tofmap.mapping.explain`). The reading is put back as it was.

    Examples
    --------
    >>> from tofmap import Readings
    >>> r = Readings(np.zeros((3, 2)) + [[0, 0], [0.05, 0], [0.1, 0]], np.full(3, np.pi / 2),
    ...              [1.0, 1.0, 1.0], theta0=0.2)
    >>> moves_table(OneReading(r, 1), ranges_mm=(300.0,), turns_deg=())["ATM"].tolist()
    ['two crossings: ignored', 'no crossing: its mid-point, as method 1']
    """
    start = (one.range, one.los)
    rows = {"as measured": start}
    rows.update({f"range {d:+.0f} mm": (start[0] + d / 1000, start[1]) for d in ranges_mm})
    rows.update({f"turn {t:+.0f} deg": (start[0], start[1] + np.radians(t)) for t in turns_deg})
    table = {}
    try:
        for name, (rng, los) in rows.items():
            one.set(rng, los)
            f = one.fate()
            table[name] = {"ATM": f["method 2"]["why"], "DM": f["method 3"]["why"]}
    finally:
        one.set(*start)
    return pd.DataFrame(table).T


def _frame(one: OneReading, pad: float = 0.15):
    pts = np.vstack([one.readings.echoes().los_points, one.readings.sensor_xy])
    lo, hi = pts.min(axis=0) - pad, pts.max(axis=0) + pad
    return (lo[0], hi[0], lo[1], hi[1])


class ReadingExplorer(TextForm):
    """The widget: range and angle sliders for the chosen echo, and the panel. Display it as
    a cell's value (JupyterLab); its text form is `OneReading.summary`."""

    #: The scenes' frames are about 1.4 times as wide as high: "wide" would leave half of the
    #: figure blank beside the map, and 750 px fit JupyterLab's output area beside its file
    #: browser; the legend goes under the map.
    size = (7.5, 5.2)
    what = "the reading"

    def __init__(self, readings, k: int = 0):
        w = widgets("the reading explorer")
        self.one = OneReading(readings, k)
        self.frame = _frame(self.one)
        r0, a0 = self.one.start
        with fixed_model_ids("tofmap-reading"), style():
            self.figure, self.ax, self.canvas, self.manager = widget_canvas(self.size)
            self.range = w.FloatSlider(value=r0, min=max(r0 - RANGE_SPAN, 0.05), max=r0 + RANGE_SPAN,
                                       step=0.005, description="range (m)", readout_format=".3f")
            self.angle = w.FloatSlider(value=0.0, min=-ANGLE_SPAN, max=ANGLE_SPAN, step=0.5,
                                       description="turn (deg)")
            self.text = w.HTML()
            self.widget = w.VBox([w.HBox([self.range, self.angle]), self.canvas, self.text])
        self.range.observe(lambda _: self.update(), names="value")
        self.angle.observe(lambda _: self.update(), names="value")
        self.update()

    def draw(self, ax) -> None:
        draw_one_reading(ax, self.one, self.frame)

    def update(self):
        self.one.set(self.range.value, self.one.start[1] + np.radians(self.angle.value))
        with style():
            self.draw(self.ax)
        self.text.value = self.one.summary()
        self.canvas.draw_idle()

    def summary(self) -> str:
        return ("Reading explorer (run this cell in JupyterLab to move the reading). "
                + self.one.summary())


__all__ = ["OneReading", "ReadingExplorer", "draw_one_reading", "disputed_echo", "moves_table",
           "RANGE_SPAN", "ANGLE_SPAN"]
