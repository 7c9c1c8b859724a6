"""The Figure 1 explorer: move the points of P and Q, add outliers, watch the criteria.

A teaching companion to Section 2 of Barshan (2008) and notebook 01. In JupyterLab, drag a
point with the mouse, or pick it in the list and move the x and y sliders; the buttons add an
outlier to P, add a point to Q, remove the chosen point and go back to the start. After every
change the figure redraws the nearest-neighbour links (red: d_P, each point of P to Q; blue:
d_Q, each point of Q to P), and the table gives d_P, d_Q and E_mean (eq. 3), E_median (6),
h(P,Q), h(Q,P) (4), H (5) and D (2), all from `metrics.compare`.

The logic (`Figure1Points`, `draw_explorer`) is plain numpy and matplotlib, tested without a
notebook; `Figure1Explorer` wires it to ipywidgets and an ipympl canvas (the `notebooks`
extra, pinned in environment.txt).

Its output carries three forms (`TextForm`), and each viewer shows the one it can: the live
widget (JupyterLab, once the cell has run in its kernel), a still picture of the start, with
the line "picture only: run this cell in JupyterLab ..." (a saved notebook opened in
JupyterLab before the cell runs, the `make html` pages, any viewer without widgets), and one
line of text (nbval, a terminal). Executed without a browser (nbval, nbclient, `make
reproduce`), it stays stable: the text, the only part nbval compares, is
`Figure1Explorer.summary` (fixed decimals); the picture is drawn without a timestamp; every
widget gets a fixed model id (``tofmap-figure1-0001`` and on, counted per kernel); so
re-executing the notebook writes the same bytes. nbval never compares the widget view nor the
picture (it skips 'application/vnd.jupyter.widget-view+json' and 'image/png').
"""
from __future__ import annotations

import base64
import io
import itertools
from contextlib import contextmanager

import numpy as np
import pandas as pd

from ... import metrics
from ...plotting import DPI, SIZES, label_axes, style
from ...plotting.maps import nearest_neighbour_diagram

#: Where "add an outlier to P" puts the k-th outlier, as a fraction of the frame (then drag it).
OUTLIER_SPOTS = ((0.92, 0.9), (0.08, 0.9), (0.92, 0.12), (0.5, 0.92), (0.08, 0.12))
#: A press closer than this to a point (screen pixels) picks it up.
PICK_RADIUS = 12
#: Step of the x and y sliders; the frame's edges are multiples of it.
STEP = 0.05


class Figure1Points:
    """The two point sets of the explorer, P (map) and Q (reference), each kept non-empty.

    Points are named as in the paper: p1, p2, ... and q1, q2, ...

    Examples
    --------
    >>> pts = Figure1Points([(0.0, 0.5), (4.0, 1.0), (5.5, 1.0)], [(0.0, 0.0), (4.0, 0.0)])
    >>> pts.names()
    ['p1', 'p2', 'p3', 'q1', 'q2']
    >>> round(pts.errors().e_mean, 4)
    0.9255
    >>> pts.move("p3", (4.5, 1.0)); round(pts.errors().h_pq, 4)
    1.118
    >>> pts.add("P", (4.0, 6.0))
    'p4'
    >>> pts.errors().h_pq            # one outlier sets the Hausdorff distance
    6.0
    """

    def __init__(self, P, Q):
        self.P = self._check(P, "P")
        self.Q = self._check(Q, "Q")

    @staticmethod
    def _check(points, name):
        pts = np.array(points, dtype=float).reshape(-1, 2)
        if not len(pts) or not np.isfinite(pts).all():
            raise ValueError(f"{name} needs at least one point with finite x and y")
        return pts

    def copy(self) -> Figure1Points:
        return Figure1Points(self.P, self.Q)

    def names(self) -> list[str]:
        return [f"p{i}" for i in range(1, len(self.P) + 1)] + \
               [f"q{j}" for j in range(1, len(self.Q) + 1)]

    def _where(self, name: str):
        which, k = name[0].upper(), int(name[1:]) - 1
        pts = self.P if which == "P" else self.Q
        if which not in "PQ" or not 0 <= k < len(pts):
            raise ValueError(f"no point {name!r}; the points are {self.names()}")
        return which, k

    def get(self, name: str) -> np.ndarray:
        which, k = self._where(name)
        return (self.P if which == "P" else self.Q)[k].copy()

    def move(self, name: str, xy) -> None:
        which, k = self._where(name)
        (self.P if which == "P" else self.Q)[k] = self._check(xy, name)[0]

    def add(self, which: str, xy) -> str:
        """Add a point to P or Q; returns its name."""
        xy = self._check(xy, which)
        if which.upper() == "P":
            self.P = np.vstack([self.P, xy])
            return f"p{len(self.P)}"
        self.Q = np.vstack([self.Q, xy])
        return f"q{len(self.Q)}"

    def remove(self, name: str) -> None:
        which, k = self._where(name)
        pts = self.P if which == "P" else self.Q
        if len(pts) == 1:
            raise ValueError(f"{which} must keep at least one point")
        if which == "P":
            self.P = np.delete(self.P, k, axis=0)
        else:
            self.Q = np.delete(self.Q, k, axis=0)

    def errors(self):
        return metrics.compare(self.P, self.Q)

    def nearest(self, xy_screen, transform, radius: float = PICK_RADIUS) -> str | None:
        """The point drawn within `radius` screen pixels of `xy_screen` (`transform`: data
        to screen, e.g. ``ax.transData``), or None."""
        pts = np.vstack([self.P, self.Q])
        d = np.hypot(*(transform.transform(pts) - np.asarray(xy_screen, float)).T)
        k = int(np.argmin(d))
        return self.names()[k] if d[k] <= radius else None

    def table(self) -> pd.DataFrame:
        """Every point's nearest-neighbour distance, then the criteria, three decimals."""
        e = self.errors()
        rows = {f"d_P of p{i + 1}": d for i, d in enumerate(e.d_p)}
        rows.update({f"d_Q of q{j + 1}": d for j, d in enumerate(e.d_q)})
        rows.update({"E_mean (3)": e.e_mean, "E_median (6)": e.e_median, "h(P,Q) (4)": e.h_pq,
                     "h(Q,P) (4)": e.h_qp, "H (5)": e.hausdorff, "minimin D (2)": e.minimin})
        return pd.DataFrame({"value": rows}).round(3)


def summary(points: Figure1Points) -> str:
    """One line of the criteria, fixed decimals (the explorer's text form)."""
    e = points.errors()
    return (f"P: {len(points.P)} points, Q: {len(points.Q)} points; E_mean {e.e_mean:.3f}, "
            f"E_median {e.e_median:.3f}, h(P,Q) {e.h_pq:.3f}, h(Q,P) {e.h_qp:.3f}, "
            f"H {e.hausdorff:.3f}")


def default_frame(P, Q, pad: float = 0.35):
    """(x0, x1, y0, y1) around both sets with room to move points and add outliers."""
    both = np.vstack([np.asarray(P, float), np.asarray(Q, float)])
    lo, hi = both.min(axis=0), both.max(axis=0)
    m = pad * max(float((hi - lo).max()), 1.0)
    out = np.array([lo[0] - m, hi[0] + m, lo[1] - m, hi[1] + 2 * m]) / STEP
    return tuple(float(v) * STEP for v in (np.floor(out[0]), np.ceil(out[1]), np.floor(out[2]),
                                           np.ceil(out[3])))


def draw_explorer(ax, points: Figure1Points, frame, chosen: str | None = None):
    """Redraw the explorer's panel: Figure 1's diagram of `points` in a fixed `frame`, the
    chosen point ringed, the criteria in the title."""
    ax.clear()
    e = points.errors()
    if chosen is not None:  # drawn first, so that the diagram's legend names it
        xy = points.get(chosen)
        ax.scatter([xy[0]], [xy[1]], s=220, facecolors="none", edgecolors="k", linewidths=1.2,
                   zorder=4, label=f"chosen: {chosen}")
    nearest_neighbour_diagram(ax, points.P, points.Q, e)
    ax.grid(True, alpha=0.3)  # the house grid, also when the canvas draws outside `style`
    ax.set_xlim(frame[0], frame[1])
    ax.set_ylim(frame[2], frame[3])
    label_axes(ax, "arbitrary units")
    ax.set_title(f"E_mean {e.e_mean:.3f}, E_median {e.e_median:.3f}, h(P,Q) {e.h_pq:.3f}, "
                 f"h(Q,P) {e.h_qp:.3f}, H {e.hausdorff:.3f}", fontsize=9)
    return ax


_model_ids = itertools.count(1)


@contextmanager
def fixed_model_ids(prefix: str = "tofmap-figure1"):
    """Give every ipywidgets widget made inside the block the id PREFIX-0001, -0002, ... (one
    count per kernel), instead of a random one, so that an executed notebook is byte-stable."""
    from ipywidgets import Widget

    previous = Widget._widget_construction_callback

    def name(widget):
        if widget._model_id is None:
            widget._model_id = f"{prefix}-{next(_model_ids):04d}"
        if previous is not None:
            previous(widget)

    Widget.on_widget_constructed(name)
    try:
        yield
    finally:
        Widget._widget_construction_callback = previous


def _ipympl():
    """ipympl's canvas and figure manager, without the side effect of importing ipympl,
    which makes itself pyplot's backend (closing every open figure): the notebook's other
    figures stay inline PNGs; only the explorer's own figure gets an interactive canvas."""
    import sys

    import matplotlib

    if "ipympl" not in sys.modules:
        use = matplotlib.use
        matplotlib.use = lambda *args, **kwargs: None
        try:
            import ipympl  # noqa: F401
        finally:
            matplotlib.use = use
    from ipympl.backend_nbagg import Canvas, FigureManager

    return Canvas, FigureManager


def widgets(what: str):
    """The ipywidgets module, or ImportError naming the extra that brings it (with ipympl)."""
    try:
        import ipywidgets
        _ipympl()
    except ImportError as err:  # a plain install without the notebooks extra
        raise ImportError(f"{what} needs ipywidgets and ipympl: "
                          "pip install 'tofmap[notebooks]'") from err
    return ipywidgets


def inches(size) -> tuple[float, float]:
    """A figure size: one of the house `SIZES` by name, or (width, height) in inches."""
    return tuple(SIZES[size]) if isinstance(size, str) else (float(size[0]), float(size[1]))


def widget_canvas(size):
    """(figure, axes, canvas, manager): a figure of `size` (`inches`) on an ipympl canvas,
    with no toolbar, header, footer or resizing (a drag moves a point, not the view).
    Make it inside `fixed_model_ids` and `style`."""
    from matplotlib.figure import Figure

    Canvas, FigureManager = _ipympl()
    figure = Figure(figsize=inches(size), dpi=DPI, layout="constrained")
    ax = figure.add_subplot()
    canvas = Canvas(figure)
    manager = FigureManager(canvas, 0)
    canvas.toolbar_visible = canvas.header_visible = canvas.footer_visible = False
    canvas.resizable = False
    return figure, ax, canvas, manager


#: The line on the still picture: what a reader who sees it has to do.
HINT = "picture only: run this cell in JupyterLab to move {what}"


class TextForm:
    """An explorer's output in three forms, best first: the widget (`self.widget`, live in
    JupyterLab once its cell has run), a still picture of it (image/png, `picture()` with the
    `HINT` line: what JupyterLab shows of a saved output before the cell runs, and the `make
    html` pages) and one line of text (text/plain, `summary()`: nbval, a terminal).

    Subclasses give `summary()`, `draw(ax)` (the panel as it stands), `size` (`inches`) and
    `what` (what the reader moves, for the hint).

    Examples
    --------
    >>> ex = figure1_explorer([(0.0, 0.5), (4.0, 1.0)], [(0.0, 0.0)])
    >>> sorted(ex._repr_mimebundle_())
    ['application/vnd.jupyter.widget-view+json', 'image/png', 'text/plain']
    >>> ex.png() == ex.png(), ex.png()[:4] == b"\\x89PNG"
    (True, True)
    >>> ex.picture().get_suptitle()
    'picture only: run this cell in JupyterLab to move the points'
    """

    size = "single"
    what = "the points"

    def summary(self) -> str:
        raise NotImplementedError

    def draw(self, ax) -> None:
        raise NotImplementedError

    def picture(self, hint: bool = True):
        """The panel as it stands, on a figure of its own outside pyplot (so it is never
        shown twice), with the `HINT` line on top unless `hint` is False."""
        from matplotlib.figure import Figure

        with style():
            figure = Figure(figsize=inches(self.size), dpi=DPI, layout="constrained")
            self.draw(figure.add_subplot())
            if hint:
                figure.suptitle(HINT.format(what=self.what), fontsize=9, style="italic",
                                color="#555555")
        return figure

    def png(self) -> bytes:
        """`picture()` as PNG bytes, byte-stable (no software or date in the file)."""
        buffer = io.BytesIO()
        with style():
            self.picture().savefig(buffer, format="png", dpi=DPI, metadata={"Software": None})
        return buffer.getvalue()

    def _repr_mimebundle_(self, **kwargs):
        bundle = self.widget._repr_mimebundle_(**kwargs)
        bundle["image/png"] = base64.b64encode(self.png()).decode("ascii")
        bundle["text/plain"] = self.summary()
        return bundle

    def __repr__(self):
        return self.summary()


class Figure1Explorer(TextForm):
    """The widget: an ipympl canvas with draggable points, a point list, x and y sliders,
    four buttons and the table of `Figure1Points.table`. Display it as a cell's value."""

    def __init__(self, P, Q, frame=None):
        w = widgets("the Figure 1 explorer")
        self.start = Figure1Points(P, Q)
        self.points = self.start.copy()
        self.frame = tuple(frame or default_frame(self.start.P, self.start.Q))
        self._added = 0
        self._quiet = False
        self._drag = None
        x0, x1, y0, y1 = self.frame
        with fixed_model_ids(), style():
            self.figure, self.ax, self.canvas, self.manager = widget_canvas("single")
            names = self.points.names()
            self.choose = w.Dropdown(options=names, value=names[0], description="point")
            self.x = w.FloatSlider(min=x0, max=x1, step=STEP, description="x")
            self.y = w.FloatSlider(min=y0, max=y1, step=STEP, description="y")
            buttons = [(w.Button(description=text), act) for text, act in (
                ("add an outlier to P", self.add_outlier), ("add a point to Q", self.add_q),
                ("remove the point", self.remove), ("reset", self.reset))]
            self.table = w.HTML()
            self.widget = w.VBox([w.HBox([self.choose, self.x, self.y]),
                                  w.HBox([b for b, _ in buttons]),
                                  w.HBox([self.canvas, self.table])])
        for b, act in buttons:
            b.on_click(lambda _, act=act: act())
        self.choose.observe(lambda _: self._sync_sliders(), names="value")
        self.x.observe(lambda _: self._slid(), names="value")
        self.y.observe(lambda _: self._slid(), names="value")
        self.canvas.mpl_connect("button_press_event", self._press)
        self.canvas.mpl_connect("motion_notify_event", self._motion)
        self.canvas.mpl_connect("button_release_event", self._release)
        self._sync_sliders()

    # -- what the buttons, sliders and mouse do ------------------------------------------
    def add_outlier(self):
        fx, fy = OUTLIER_SPOTS[self._added % len(OUTLIER_SPOTS)]
        self._added += 1
        x0, x1, y0, y1 = self.frame
        self._choose(self.points.add("P", (x0 + fx * (x1 - x0), y0 + fy * (y1 - y0))))

    def add_q(self):
        x0, x1, y0, y1 = self.frame
        self._choose(self.points.add("Q", ((x0 + x1) / 2, y0 + 0.2 * (y1 - y0))))

    def remove(self):
        name = self.choose.value
        try:
            self.points.remove(name)
        except ValueError:  # the last point of a set stays
            return
        self._choose(self.points.names()[0])

    def reset(self):
        self.points = self.start.copy()
        self._added = 0
        self._choose(self.points.names()[0])

    def move(self, name: str, xy):
        """Move a point (what a drag or the sliders do) and redraw."""
        self.points.move(name, xy)
        if name == self.choose.value:
            self._set_sliders(xy)
        self.update()

    def _choose(self, name):
        self._quiet = True
        self.choose.options = self.points.names()
        self.choose.value = name
        self._quiet = False
        self._sync_sliders()

    def _set_sliders(self, xy):
        self._quiet = True
        self.x.value, self.y.value = float(xy[0]), float(xy[1])
        self._quiet = False

    def _sync_sliders(self):
        if self._quiet:
            return
        self._set_sliders(self.points.get(self.choose.value))
        self.update()

    def _slid(self):
        if self._quiet:
            return
        xy = np.array([self.x.value, self.y.value])
        # a browser snaps a slider to its step grid and sends the value back: a change of
        # less than half a step is that echo, not a move (it would shift the point)
        if np.abs(xy - self.points.get(self.choose.value)).max() < STEP / 2:
            return
        self.points.move(self.choose.value, xy)
        self.update()

    def _press(self, event):
        if event.inaxes is self.ax:
            self._drag = self.points.nearest((event.x, event.y), self.ax.transData)
            if self._drag is not None and self._drag != self.choose.value:
                self._choose(self._drag)

    def _motion(self, event):
        if self._drag is not None and event.inaxes is self.ax and event.xdata is not None:
            self.move(self._drag, (event.xdata, event.ydata))

    def _release(self, event):
        self._drag = None

    # -- drawing ---------------------------------------------------------------------------
    def draw(self, ax) -> None:
        draw_explorer(ax, self.points, self.frame, self.choose.value)

    def update(self):
        with style():
            self.draw(self.ax)
        self.table.value = self.points.table().to_html(border=0)
        self.canvas.draw_idle()

    def summary(self) -> str:
        return ("Figure 1 explorer (run this cell in JupyterLab to move the points). "
                + summary(self.points))


def figure1_explorer(P, Q, frame=None) -> Figure1Explorer:
    """The explorer on point sets P and Q (e.g. Figure 1(a)'s); show it as a cell's value."""
    return Figure1Explorer(P, Q, frame)


__all__ = ["Figure1Points", "Figure1Explorer", "figure1_explorer", "draw_explorer", "summary",
           "default_frame", "fixed_model_ids", "TextForm", "HINT", "OUTLIER_SPOTS", "PICK_RADIUS"]
