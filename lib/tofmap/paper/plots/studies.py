"""Figures of the Section 5 studies (`tofmap.studies`): each criterion against the setting
studied, one row of panels per case, one line per method, breakdown points marked."""
from __future__ import annotations

import numpy as np

from ...facts import TABLE_CRITERIA
from ...plotting import COLORS, METHOD_COLORS, new_figure
from ...plotting.maps import error_colorbar, error_map, error_norm, mark_worst

#: The criteria drawn: the five of Tables 1-3, as (key, label).
CRITERIA = tuple((c.key, c.label) for c in TABLE_CRITERIA)


#: How each method's curve is drawn: earlier methods wider and paler underneath, so that where
#: two methods give the same values (ATM equals point marking at the corner) both stay visible.
LINE_STYLES = {1: dict(lw=3.2, alpha=0.55, marker="o", ms=5),
               2: dict(lw=1.8, alpha=0.9, marker="s", ms=3.5),
               3: dict(lw=1.0, alpha=1.0, marker="^", ms=3.5)}


def _colour(method):
    return METHOD_COLORS.get(method, COLORS["grey"])


def _style(method):
    return LINE_STYLES.get(method, dict(lw=1.2, alpha=1.0, marker="o", ms=3))


def breakdown_label(rule=None) -> str:
    """The legend entry of the breakdown circles; `rule` = (factor, offset) of
    `studies.breakdown_table` (default: its defaults)."""
    if rule is None:
        import inspect

        from ..studies import breakdown_table

        sig = inspect.signature(breakdown_table).parameters
        rule = (sig["factor"].default, sig["offset"].default)
    factor, offset = rule
    more = f" + {offset:g} px" if offset else ""
    return f"breakdown: first setting past {factor:g} × the undisturbed value{more}"


def _label(method):
    return f"method {method}" if isinstance(method, (int, np.integer)) else str(method)


def criteria_grid(curves, x: str, *, xlabel: str, scale: float = 1.0, breakdowns=None,
                  title: str | None = None, breakdown_rule=None):
    """Every criterion (columns) against `x` for every case (rows), one line per method.

    Parameters
    ----------
    curves : long DataFrame with columns case, method, `x` and the criteria (pixels), as the
        study functions of `tofmap.studies` return.
    scale : factor applied to `x` on the axis (e.g. 100 to draw metres as cm).
    breakdowns : optional DataFrame indexed by (case, method) with one column per criterion
        (`studies.breakdown_table`); each finite breakdown point is drawn as an open circle,
        explained in the legend by `breakdown_label(breakdown_rule)`.
    breakdown_rule : (factor, offset) passed to `studies.breakdown_table`; default the rule
        the table records (``breakdowns.attrs["breakdown_rule"]``), else its defaults, so
        that the legend states the rule the circles were found by.

    Methods are drawn widest first (`LINE_STYLES`), so identical curves stay visible.
    """
    cases = list(dict.fromkeys(curves["case"]))
    fig, axes = new_figure("grid", len(cases), len(CRITERIA), squeeze=False)
    for i, case in enumerate(cases):
        g = curves[curves["case"] == case]
        for j, (col, name) in enumerate(CRITERIA):
            ax = axes[i, j]
            for method, h in g.groupby("method", sort=False):
                h = h.sort_values(x)
                ax.plot(h[x] * scale, h[col], "-", color=_colour(method), label=_label(method),
                        **_style(method))
                if breakdowns is not None and (case, method) in breakdowns.index:
                    b = breakdowns.loc[(case, method), col]
                    if np.isfinite(b):
                        yb = float(h.loc[np.isclose(h[x], b), col].iloc[0])
                        ax.plot([b * scale], [yb], "o", ms=10, mfc="none", mew=1.3,
                                color=_colour(method), clip_on=False)
            if i == 0:
                ax.set_title(name)
            if j == 0:
                ax.set_ylabel(f"{case}\n(pixels)")
            if i == len(cases) - 1 and j == len(CRITERIA) // 2:
                ax.set_xlabel(xlabel)
            ax.set_ylim(bottom=0)
    # every method of every row (the ideal map's grey line is only in its own case's row)
    named = {}
    for ax in axes.ravel():
        for handle, label in zip(*ax.get_legend_handles_labels()):
            named.setdefault(label, handle)
    handles, labels = list(named.values()), list(named.keys())
    if breakdowns is not None:
        from matplotlib.lines import Line2D

        handles.append(Line2D([], [], ls="none", marker="o", ms=10, mfc="none", mew=1.3,
                              color="0.3"))
        rule = breakdown_rule or breakdowns.attrs.get("breakdown_rule")
        labels.append(breakdown_label(rule))
    fig.legend(handles, labels, loc="outside lower center", ncol=len(labels), fontsize=8)
    if title:
        fig.suptitle(title)
    return fig


def alignment_figure(ev_before, ev_after, *, title: str = ""):
    """Two panels: a map's pixels coloured by their error before and after its ICP
    alignment to the reference (grey pixels), the pixel that sets h(P,Q) circled.
    `ev_before`, `ev_after` are `evaluation.Evaluation`s; drawn in metres, one colour
    scale linear to the smallest error and logarithmic above (`plotting.maps.error_norm`)."""
    from ...grid import pixel_centres

    fig, axes = new_figure("wide", 1, 2, sharex=True, sharey=True)
    norm = error_norm([ev_before.errors.d_p, ev_after.errors.d_p])
    for ax, ev, name in ((axes[0], ev_before, "before"), (axes[1], ev_after, "after")):
        P, Q = pixel_centres(ev.P, ev.pixel_size), pixel_centres(ev.Q, ev.pixel_size)
        ax.scatter(Q[:, 0], Q[:, 1], s=1, color="0.7", label="reference Q")
        art = error_map(ax, P, ev.errors.d_p, norm=norm, size=10, label="map P")
        mark_worst(ax, P, ev.errors.d_p, label="sets h(P,Q)")
        ax.set_title(f"{name} ICP: E_mean {ev.errors.e_mean:.2f} px, "
                     f"H {ev.errors.hausdorff:.1f} px")
        ax.set_xlabel("x (m)")
        ax.legend(loc="best", fontsize=8)
    axes[0].set_ylabel("y (m)")
    error_colorbar(fig, art, what="error", ax=axes)
    if title:
        fig.suptitle(title)
    return fig


__all__ = ["CRITERIA", "LINE_STYLES", "breakdown_label", "criteria_grid", "alignment_figure"]
