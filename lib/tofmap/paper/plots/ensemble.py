"""Figures of the calibration (notebook 11) and of the seed ensemble (notebook 07).

Each helper draws on given matplotlib Axes; colours are the paper's (`METHOD_COLORS`).
"""
from __future__ import annotations

import numpy as np
from ... import facts
from ...plotting import COLORS, METHOD_COLORS, readable_log_axis


def _plain_log(ax, axis="both"):
    """Log axes labelled with plain numbers, at least two labels each
    (`plotting.readable_log_axis`)."""
    for a in ([ax.xaxis, ax.yaxis] if axis == "both" else [getattr(ax, f"{axis}axis")]):
        readable_log_axis(a)


def coverage_fit(ax, fit, paper_hqp: dict, chosen: float, title: str = ""):
    """h(Q,P) (median over seeds) of each method against the roughness tried, the paper's
    values as dashed lines, the chosen roughness as a vertical line (`calibration.coverage_fit`)."""
    x = fit.index.to_numpy(float)
    for m in facts.METHODS:
        col = f"h(Q,P) m{m.number}"
        ax.plot(x, fit[col], "o-", color=METHOD_COLORS[m.number], label=m.label, ms=4)
        ax.axhline(paper_hqp[m.number], color=METHOD_COLORS[m.number], ls="--", lw=0.8)
    ax.axvline(chosen, color="k", lw=0.8, label=f"chosen {chosen:g} mm")
    ax.set_xscale("log")
    ax.set_yscale("log")
    _plain_log(ax)
    ax.set_xlabel("rms roughness (mm)")
    ax.set_ylabel("h(Q,P), median over seeds (px)")
    ax.set_title(title)
    ax.legend(loc="upper right")
    return ax


def misfit(ax, fit, chosen: float, title: str = ""):
    """The coverage misfit against the roughness, the chosen value marked."""
    x = fit.index.to_numpy(float)
    ax.plot(x, fit["misfit"], "o-", color="k", ms=4)
    ax.axvline(chosen, color="k", lw=0.8)
    ax.set_xscale("log")
    _plain_log(ax, "x")
    ax.set_xlabel("rms roughness (mm)")
    ax.set_ylabel("sum of ln(ours / paper)^2")
    ax.set_title(title)
    return ax


def clean_probability(ax, rates, probability, chosen: float, target: float, earlier=None,
                      hpq: float | None = None):
    """P(clean corner run) against the noise-trigger rate, the calibrated rate marked; with
    `earlier`, the earlier model's probability as a horizontal line. `hpq`: the corner
    evidence, cm (default `calibration.corner_hpq`)."""
    from ..calibration import corner_hpq

    hpq = corner_hpq() if hpq is None else hpq
    ax.plot(rates, probability, "-", color=COLORS["method1"], label="this model")
    ax.axvline(chosen, color="k", lw=0.8, label=f"calibrated: {chosen:.2f} / s")
    ax.axhline(target, color=COLORS["grey"], lw=0.8, ls=":")
    if earlier is not None:
        ax.axhline(earlier, color=COLORS["laser"], lw=0.8, ls="--",
                   label=f"earlier model: {earlier:.2f}")
    ax.set_xlabel("noise triggers per second of listening")
    ax.set_ylabel(f"P(no reading more than {hpq:g} cm off)")
    ax.set_ylim(0, 1)
    ax.legend(loc="upper right")
    return ax


def seed_spread(ax, df, paper, criterion: str, label: str):
    """Each cell's values over seeds (dots), its median (bar) and the paper's value (red
    cross), cells grouped by experiment, methods in their colours, on a log scale."""
    cells = sorted(set(zip(df.experiment, df.method)))
    rng = np.random.default_rng(0)                    # fixed jitter: the figure is stable
    for i, (k, m) in enumerate(cells):
        v = df[(df.experiment == k) & (df.method == m)][criterion].to_numpy(float)
        x = i + rng.uniform(-0.15, 0.15, len(v))
        ax.scatter(x, v, s=8, color=METHOD_COLORS[m], alpha=0.6)
        ax.plot([i - 0.3, i + 0.3], [np.median(v)] * 2, color="k", lw=1.5)
        p = paper[(paper.experiment == k) & (paper.method == m)][criterion]
        if len(p):
            ax.scatter([i], [float(p.iloc[0])], marker="x", s=60, color=COLORS["laser"], zorder=5)
    ax.set_xticks(range(len(cells)), [f"m{m}" for _, m in cells])
    for j in range(1, len(cells)):
        if cells[j][0] != cells[j - 1][0]:
            ax.axvline(j - 0.5, color=COLORS["grey"], lw=0.8)
    for k in sorted({k for k, _ in cells}):
        idx = [i for i, (kk, _) in enumerate(cells) if kk == k]
        ax.text(np.mean(idx), 1.01, f"experiment {k}", transform=ax.get_xaxis_transform(),
                ha="center", va="bottom", fontsize=8)
    ax.set_yscale("log")
    _plain_log(ax, "y")
    ax.set_ylabel(f"{label} (px)")
    ax.set_title(f"{label}: each seed (dots), median (bar), the paper (red x)", pad=14)
    return ax


__all__ = ["coverage_fit", "misfit", "clean_probability", "seed_spread"]
