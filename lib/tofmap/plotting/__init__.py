"""Drawing maps and their errors, in one house style with the paper's colours.

The tool's figures (`tofmap compare --plot`: both maps coloured by error, the distance CDFs)
and every figure of the reproduction (`tofmap.paper.plots`) share this style: fixed sizes,
text of at least `FONT_MIN` points, the colours of the paper's Figure 3, and `write_figure`,
which writes a figure at `SAVE_DPI` (and, asked, its SVG twin) with no timestamp or random id
in the file, so that re-running a notebook rewrites the same bytes.

- `maps`: nearest-neighbour diagrams, maps coloured by error, distance CDFs, and the
  comparison figure of `tofmap compare --plot`.
"""
from __future__ import annotations

import html
import re
from contextlib import contextmanager
from pathlib import Path

import matplotlib as mpl
import matplotlib.pyplot as plt
import numpy as np

from ..facts import METHODS

#: Colours of the paper's Figure 3 (laser red, sensors green, methods blue / magenta / green:
#: `facts.METHODS`), and of Figure 1 (P red, Q blue). The sensors' green is darker than method
#: 3's, and the sensors are drawn with markers of their own, so that the two never look alike.
METHOD_COLORS = {m.number: m.colour for m in METHODS}
COLORS = {
    "laser": "#d62728",
    "sensors": "#0b4d1f",
    **{f"method{n}": c for n, c in METHOD_COLORS.items()},
    "P": "#d62728",
    "Q": "#1f4fd6",
    "grey": "#7f7f7f",
}

#: Fixed figure sizes (inches); figures are written at these sizes, never cropped to their
#: contents, so that a text's size in points is its size on the page or slide.
SIZES = {"single": (6.0, 4.5), "wide": (10.0, 4.5), "square": (5.5, 5.5), "grid": (10.0, 12.0)}
#: Resolution on screen (notebooks) and of the written PNG files (a slide or a page).
DPI = 100
SAVE_DPI = 200
#: The smallest text (points) in a figure; sub- and superscripts of mathematics excepted.
FONT_MIN = 8.0
#: The twins `save_figure` writes beside every PNG: the same figure as vector graphics.
TWINS = (".svg",)
#: In a twin, a set of more points than this is drawn as an image (at `SAVE_DPI`), so that a
#: figure of laser scans stays a small file; axes, text, lines and smaller sets stay vector.
RASTER_POINTS = 1000

STYLE = {
    "figure.dpi": DPI,
    "savefig.dpi": SAVE_DPI,
    "figure.figsize": SIZES["single"],
    "font.size": 10,
    "axes.titlesize": 10,
    "axes.labelsize": 10,
    "legend.fontsize": 8,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "image.cmap": "viridis",
    "svg.hashsalt": "tofmap",   # fixed ids in SVG files
    "svg.fonttype": "none",     # text stays text in SVG: editable on a slide, its size checkable
    # a long line drops the vertices that change nothing drawn (matplotlib's 1/9 px rule), so
    # that a sampled curve stays small in an SVG; markers are never dropped
    "path.simplify": True,
}


def use_style() -> None:
    """Apply the house style to matplotlib's global rcParams (notebooks call it once).

    Examples
    --------
    >>> with mpl.rc_context():  # here inside a context, so that the global style comes back
    ...     use_style()
    ...     mpl.rcParams["figure.dpi"], mpl.rcParams["svg.hashsalt"]
    (100.0, 'tofmap')
    """
    mpl.rcParams.update(STYLE)


@contextmanager
def style():
    """The house style for the figures made inside the block.

    Examples
    --------
    >>> with style():
    ...     mpl.rcParams["axes.grid"], mpl.rcParams["legend.fontsize"]
    (True, 8.0)
    """
    with mpl.rc_context(STYLE):
        yield


def new_figure(size: str = "single", nrows: int = 1, ncols: int = 1, **kwargs):
    """A figure of one of the fixed `SIZES` with its axes, in the house style.

    Examples
    --------
    >>> fig, axes = new_figure("wide", 1, 2)
    >>> fig.get_size_inches().tolist(), fig.dpi, axes.shape
    ([10.0, 4.5], 100, (2,))
    >>> plt.close(fig)
    """
    with style():
        fig, axes = plt.subplots(nrows, ncols, figsize=SIZES[size], dpi=DPI,
                                 layout="constrained", **kwargs)
    return fig, axes


def label_axes(ax, unit: str = "m", *, x: bool = True, y: bool = True) -> None:
    """Label a map's axes "x (unit)" and "y (unit)" (`x`, `y` False: leave that one).

    Examples
    --------
    >>> fig, ax = new_figure()
    >>> label_axes(ax, "pixels", y=False)
    >>> ax.get_xlabel(), ax.get_ylabel()
    ('x (pixels)', '')
    >>> plt.close(fig)
    """
    if x:
        ax.set_xlabel(f"x ({unit})")
    if y:
        ax.set_ylabel(f"y ({unit})")


def panel_letter(ax, letter: str) -> None:
    """Put the paper's panel letter, a bold "(a)", in front of the panel's title.

    Examples
    --------
    >>> fig, ax = new_figure()
    >>> _ = ax.set_title("method 1")
    >>> panel_letter(ax, "b")
    >>> print(ax.get_title())
    $\\bf{(b)}$ method 1
    >>> plt.close(fig)
    """
    title = ax.get_title()
    ax.set_title(rf"$\bf{{({letter})}}$ {title}".rstrip())


def write_figure(fig, path: Path | str, *, twins: tuple[str, ...] = ()) -> Path:
    """Write `fig` as the PNG file `path` at `SAVE_DPI` and at its own size (never cropped),
    byte-stable (no software or date in the file); with `twins` (e.g. `TWINS`), the same
    figure beside it under each suffix, SVG with fixed ids and no date, its text kept as text
    and its sets of more than `RASTER_POINTS` points drawn as images. Before writing, a
    figure whose labelled artists no legend names gets one legend under its panels
    (`legend_if_missing`). Returns the PNG's path.

    Examples
    --------
    >>> import tempfile
    >>> from PIL import Image
    >>> fig, ax = new_figure()
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = write_figure(fig, Path(tmp) / "one.png", twins=TWINS)
    ...     svg = path.with_suffix(".svg").read_text()
    ...     Image.open(path).size, svg.count("<dc:date>"), 'width="432pt"' in svg
    ((1200, 900), 0, True)
    >>> plt.close(fig)
    """
    path = Path(path)
    legend_if_missing(fig)
    with mpl.rc_context({"svg.hashsalt": STYLE["svg.hashsalt"],
                         "svg.fonttype": STYLE["svg.fonttype"]}):
        fig.savefig(path, format="png", dpi=SAVE_DPI, metadata={"Software": None})
        if twins:
            dense = [a for a in _point_sets(fig) if not a.get_rasterized()]
            try:
                for artist in dense:
                    artist.set_rasterized(True)
                for suffix in twins:
                    meta = {"Date": None} if suffix == ".svg" else {"CreationDate": None}
                    fig.savefig(path.with_suffix(suffix), format=suffix.lstrip("."), dpi=SAVE_DPI,
                                metadata=meta)
            finally:
                for artist in dense:
                    artist.set_rasterized(False)
    return path


def _point_sets(fig):
    """The marker lines and scatters of `fig` with more than `RASTER_POINTS` points."""
    from matplotlib.collections import PathCollection
    from matplotlib.lines import Line2D

    for artist in fig.findobj(lambda a: isinstance(a, (Line2D, PathCollection))):
        if isinstance(artist, Line2D):
            n = len(artist.get_xdata()) if artist.get_marker() not in ("None", "", " ", None) else 0
        else:
            n = len(artist.get_offsets())
        if n > RASTER_POINTS:
            yield artist


def legend_if_missing(fig) -> None:
    """Give `fig` one legend under its panels, naming every labelled artist, when it has
    labelled artists and no legend at all (no drawn key goes unexplained).

    Examples
    --------
    >>> fig, axes = new_figure("wide", 1, 2)
    >>> _ = axes[0].plot([0, 1], [0, 1], label="laser")
    >>> _ = axes[1].plot([0, 1], [1, 0], label="method 1")
    >>> legend_if_missing(fig)
    >>> [t.get_text() for t in fig.legends[0].get_texts()]
    ['laser', 'method 1']
    >>> plt.close(fig)
    """
    axes = [a for ax in fig.axes for a in (ax, *ax.child_axes)]
    if fig.legends or any(ax.get_legend() is not None for ax in axes):
        return
    named = {}
    for ax in axes:
        for handle, label in zip(*ax.get_legend_handles_labels()):
            named.setdefault(label, handle)
    if named:
        constrained = type(fig.get_layout_engine()).__name__ == "ConstrainedLayoutEngine"
        legible_keys(fig.legend(named.values(), named.keys(), ncols=min(len(named), 5),
                                loc="outside lower center" if constrained else "lower center"))


def legible_keys(legend, ms: float = 6.0):
    """Draw the markers of `legend`'s keys at least `ms` points across (a map's 1-point dots
    would be specks in the legend), whatever their size in the panels; returns `legend`.

    Examples
    --------
    >>> fig, ax = new_figure()
    >>> _ = ax.plot([0, 1], [0, 1], ".", ms=1, label="laser")
    >>> [h.get_markersize() for h in legible_keys(ax.legend()).legend_handles]
    [6.0]
    >>> plt.close(fig)
    """
    from matplotlib.collections import PathCollection
    from matplotlib.lines import Line2D

    for h in legend.legend_handles:
        if isinstance(h, PathCollection):
            h.set_sizes(np.maximum(h.get_sizes(), ms ** 2))
        elif isinstance(h, Line2D) and h.get_marker() not in ("None", "", " ", None):
            h.set_markersize(max(h.get_markersize(), ms))
    return legend


def legend_below(ax, ncols: int = 2, **kwargs):
    """A legend of `ax` under its x label, outside the frame, so that it covers nothing
    drawn; the constrained layout makes room for it. `kwargs` go to ``ax.legend``.

    Examples
    --------
    >>> fig, ax = new_figure()
    >>> _ = ax.plot([0, 1], [0, 1], label="surfaces")
    >>> _ = ax.set_xlabel("x (m)")
    >>> fig.draw_without_rendering()
    >>> box, frame = legend_below(ax).get_window_extent(), ax.get_window_extent()
    >>> bool(box.y1 < frame.y0)
    True
    >>> plt.close(fig)
    """
    from matplotlib.transforms import ScaledTranslation

    from matplotlib.font_manager import FontProperties

    # below the ticks, their labels and the x label: two lines of text and their pads
    rc = mpl.rcParams
    tick = FontProperties(size=rc["xtick.labelsize"]).get_size_in_points()
    label = FontProperties(size=rc["axes.labelsize"]).get_size_in_points()
    drop = (rc["xtick.major.size"] + rc["xtick.major.pad"] + 1.2 * tick + rc["axes.labelpad"]
            + 1.2 * label + 3) / 72
    anchor = ax.transAxes + ScaledTranslation(0, -drop, ax.figure.dpi_scale_trans)
    return ax.legend(loc="upper center", bbox_to_anchor=(0.5, 0.0), bbox_transform=anchor,
                     ncols=ncols, borderaxespad=0, **kwargs)


def readable_log_axis(axis) -> None:
    """Label a log `axis` (``ax.xaxis``, ``ax.yaxis``) with plain numbers at 1, 2 and 5 per
    decade, or at every digit where that gives fewer than three labels in view, or at evenly
    spaced plain values where even that does not (a range narrower than a factor of about
    two), so that every log axis carries at least two readable labels.

    Examples
    --------
    >>> fig, ax = new_figure()
    >>> _ = ax.plot([1, 2], [3.1, 8.7])
    >>> ax.set_yscale("log")
    >>> readable_log_axis(ax.yaxis)
    >>> lo, hi = ax.get_ylim()
    >>> [f"{v:g}" for v in ax.get_yticks() if lo <= v <= hi]
    ['3', '4', '5', '6', '7', '8', '9']
    >>> plt.close(fig)
    """
    from matplotlib.ticker import FuncFormatter, NullFormatter

    axis.set_major_locator(_ReadableLogLocator())
    axis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    axis.set_minor_formatter(NullFormatter())


class _ReadableLogLocator(mpl.ticker.Locator):
    """Ticks of `readable_log_axis`: the coarsest of 1; 1, 2, 5; every digit per decade that
    puts at least three ticks in view, else plain evenly spaced values."""

    SUBS = ((1.0,), (1.0, 2.0, 5.0), tuple(float(k) for k in range(1, 10)))

    def __call__(self):
        return self.tick_values(*self.axis.get_view_interval())

    def tick_values(self, vmin, vmax):
        from matplotlib.ticker import LogLocator, MaxNLocator

        vmin, vmax = sorted((float(vmin), float(vmax)))
        if vmax <= 0:
            return np.array([])
        vmin = max(vmin, vmax * 1e-12)
        for subs in self.SUBS:
            ticks = LogLocator(base=10, subs=subs, numticks=30).tick_values(vmin, vmax)
            inside = ticks[(ticks >= vmin * (1 - 1e-9)) & (ticks <= vmax * (1 + 1e-9))]
            if len(inside) >= 3:
                return ticks
        ticks = MaxNLocator(nbins=4, steps=[1, 2, 2.5, 5, 10]).tick_values(vmin, vmax)
        return ticks[ticks > 0]


def drawn_texts(fig) -> list:
    """Every text artist `fig` draws, drawn once first: titles, labels, legends, annotations
    and the tick labels of the ticks in view (an axis keeps labels of ticks outside it,
    undrawn), each visible, non-empty and in a visible axes.

    Examples
    --------
    >>> fig, ax = new_figure()
    >>> _ = ax.set_title("a title")
    >>> _ = ax.set_xticks([0.0, 0.5, 1.0, 9.0])
    >>> _ = ax.set_xlim(0, 1)  # 9 is outside the view now: its label is not drawn
    >>> [t.get_text() for t in drawn_texts(fig) if t.get_text() in ("0.5", "9.0", "a title")]
    ['0.5', 'a title']
    >>> plt.close(fig)
    """
    from matplotlib.text import Text

    fig.draw_without_rendering()  # tick labels exist, and are placed, once drawn
    undrawn = set()
    for ax in fig.findobj(lambda a: hasattr(a, "_axis_map")):
        for axis in ax._axis_map.values():
            shown = {id(t) for t in axis._update_ticks()}
            for tick in axis.get_major_ticks() + axis.get_minor_ticks():
                if id(tick) not in shown:
                    undrawn |= {id(tick.label1), id(tick.label2)}
    return [t for t in fig.findobj(Text)
            if t.get_text() and t.get_visible() and id(t) not in undrawn
            and (getattr(t, "axes", None) is None or t.axes.get_visible())]


def small_texts(fig, least: float = FONT_MIN) -> list[tuple[str, float]]:
    """(text, size in points) of every text `fig` draws (`drawn_texts`: titles, labels,
    tick labels, legends, annotations, insets) smaller than `least` points.

    Examples
    --------
    >>> fig, ax = new_figure()
    >>> _ = ax.text(0.5, 0.5, "tiny", fontsize=6)
    >>> _ = ax.set_title("fine", fontsize=8)
    >>> small_texts(fig)
    [('tiny', 6.0)]
    >>> plt.close(fig)
    """
    return [(t.get_text(), float(t.get_fontsize())) for t in drawn_texts(fig)
            if t.get_fontsize() < least]


#: The font size (in points: an SVG of matplotlib's has 72 units per inch) of a text element.
_SVG_SIZE = re.compile(r"font-size:\s*([0-9.]+)px")
_SVG_TEXT = re.compile(r"<text\b.*?</text>", re.S)


def svg_text_sizes(svg: str) -> list[tuple[str, float]]:
    """(text, size in points) of every text of an SVG written by `write_figure` (text kept
    as text): a text's size is its largest glyph's, so that the sub- and superscripts of its
    mathematics count as part of it.

    Examples
    --------
    >>> import io
    >>> fig, ax = new_figure()
    >>> _ = ax.set_title(r"beam $\\theta_0$", fontsize=9)
    >>> ax.set_axis_off()
    >>> buffer = io.StringIO()
    >>> with style():
    ...     fig.savefig(buffer, format="svg")
    >>> svg_text_sizes(buffer.getvalue())
    [('beam θ0', 9.0)]
    >>> plt.close(fig)
    """
    found = []
    for block in _SVG_TEXT.findall(svg):
        sizes = [float(v) for v in _SVG_SIZE.findall(block)]
        if sizes:
            words = html.unescape(re.sub(r"<[^>]+>", "", re.sub(r">\n\s*<", "><", block)))
            found.append((words.replace("\xa0", " ").strip(), max(sizes)))
    return found


__all__ = ["COLORS", "METHOD_COLORS", "SIZES", "DPI", "SAVE_DPI", "FONT_MIN", "TWINS",
           "RASTER_POINTS", "STYLE", "use_style", "style", "new_figure", "label_axes", "panel_letter", "write_figure",
           "legend_if_missing", "legible_keys", "legend_below", "readable_log_axis", "drawn_texts", "small_texts", "svg_text_sizes"]
