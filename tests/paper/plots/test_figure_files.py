"""Slide-ready figures: every figure the notebooks make, drawn here the notebooks' way on the
committed data/ and small synthetic inputs, has text of at least `FONT_MIN` points, all of it
inside the figure, a legend entry for every labelled artist, and is written by `save_figure`
as a PNG at `SAVE_DPI` at its own size with a byte-stable SVG twin; and every PNG in figures/
has its SVG twin with the same size and no text smaller than `FONT_MIN`.

`test_every_committed_png_has_its_twin` reads figures/ as the notebooks left it: it passes
once the notebooks have been re-executed with this plotting code (their PNGs written before
it have no twin).
"""
import re
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
import pytest  # noqa: E402
from PIL import Image  # noqa: E402

from tests.helpers import ROOT  # noqa: E402
from tofmap import facts, grid, metrics  # noqa: E402
from tofmap.paper import experiments, results  # noqa: E402
from tofmap.paper import plots  # noqa: E402
from tofmap.paper.plots import ensemble as ensemble_plots  # noqa: E402
from tofmap.paper.plots import fits as fit_plots  # noqa: E402
from tofmap.paper.plots import methods as mplots  # noqa: E402
from tofmap.paper.plots import results as result_plots  # noqa: E402
from tofmap.paper.plots import sonar as sp  # noqa: E402
from tofmap.paper.plots import studies as study_plots  # noqa: E402
from tofmap.plotting import (FONT_MIN, SAVE_DPI, drawn_texts, maps, small_texts,  # noqa: E402
                             svg_text_sizes)


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


@pytest.fixture(scope="module")
def runs():
    """The paper's three experiments, loaded from data/ and scored (a second or so)."""
    with plots.style():
        return {k: results.run_experiment(experiments.load(k)) for k in (1, 2, 3)}


# -- the figures, made as the notebooks make them ---------------------------------------------

def _figure1(runs):
    P, Q = np.array([(0.0, 0.5), (4.0, 1.0), (5.5, 1.0)]), np.array([(0.0, 0.0), (4.0, 0.0)])
    fig, ax = plots.new_figure("wide")
    maps.nearest_neighbour_diagram(ax, P, Q, metrics.compare(P, Q))
    ax.set_title("Figure 1(a): P red, Q blue, each point's arrow to its nearest neighbour in "
                 "the other set")
    return fig


def _minimin(runs):
    x = np.linspace(0.0, 2.0, 21)
    reference = np.column_stack([x, np.zeros_like(x)])
    fig, axes = plots.new_figure("wide", 1, 2)
    for ax, m in zip(axes, (np.column_stack([x, 0.02 * np.sin(3 * x)]),
                            np.column_stack([np.full_like(x, 1.0), x - 1.0]))):
        maps.point_sets(ax, m, reference)
        ax.set_title("follows the reference: D = 0.00, E_mean = 0.012")
    return fig


def _beam(runs):
    fig, ax = plots.new_figure("single")
    sp.beam_patterns(ax)
    return fig


def _echoes(runs):
    from tofmap.paper.sim import sonar
    from tofmap.paper.sim.scene import Scene

    wall = {"kind": "segment", "a": (0.5, -0.5), "b": (1.5, 0.5), "material": "painted_wall"}
    top = {"kind": "segment", "a": (-0.5, 1.5), "b": (2.5, 1.5), "material": "painted_wall"}
    fig, axes = plots.new_figure("wide", 1, 2)
    quiet = sonar.SonarParams(timing_noise=0.0, crosstalk_rate=0.0, error_rate=0.0)
    sp.echo_example(axes[0], Scene.from_spec([wall, top]), (0.0, 0.0), 0.0, quiet,
                    title="multipath (order 3)")
    sp.echo_example(axes[1], Scene.from_spec([top]), (0.0, 0.0), np.pi / 2, quiet,
                    title="one wall")
    return fig


def _top_row(runs):
    return sp.figure3_top_row([r.dataset for r in runs.values()])


def _provenance(runs):
    fig, axes = plots.new_figure("wide", 1, 2)
    sp.provenance_map(axes[0], runs[2].dataset)
    sp.provenance_map(axes[1], runs[3].dataset)
    return fig


def _arc_map(runs):
    from tofmap.mapping import arcmap

    readings = runs[1].dataset.readings
    fig, (ax1, ax2) = plots.new_figure("wide", 1, 2)
    mplots.draw_arcs(ax1, readings.echoes())
    mplots.draw_sensors(ax1, readings.echoes())
    mplots.draw_points(ax1, runs[1].dataset.laser, "laser", size=1)
    ax1.legend(loc="lower left")
    mplots.draw_arc_map(ax2, arcmap.arc_map(readings))
    return fig


def _dm_windows(runs):
    from tofmap.mapping import arcmap, directional

    readings = runs[1].dataset.readings
    some = readings.echoes()[np.arange(0, int(readings.echo.sum()), 9)]
    fig, ax = plots.new_figure("single")
    mplots.draw_arc_map(ax, arcmap.arc_map(readings))
    mplots.draw_doi_windows(ax, some)
    mplots.draw_points(ax, directional(some, tau=1), 3, size=25,
                       label="DM point of these readings (tau = 1)")
    ax.legend(loc="lower left")
    ax.set_title("DM windows along the lines of sight")
    return fig


def _three_maps(runs):
    """Notebook 03's three maps: no legend of its own (`save_figure` adds one)."""
    res = runs[1]
    fig, axes = plots.new_figure("wide", 1, 3, sharex=True, sharey=True)
    for ax, m in zip(axes, facts.METHOD_NUMBERS):
        mplots.draw_points(ax, res.dataset.laser, "laser", size=1)
        mplots.draw_points(ax, res.maps[m], m, size=8)
        mplots.draw_sensors(ax, res.dataset.readings, size=4)
        ax.set_title(facts.method(m).title)
        ax.set_aspect("equal")
        ax.set_xlabel("x (m)")
    axes[0].set_ylabel("y (m)")
    return fig


def _sweep(runs):
    fig, axes = plots.new_figure("wide", 1, 4)
    for ax, name in zip(axes, ("ATM gamma_min (deg)", "DM share (relative rule)",
                               "DM tau (fixed rule)", "DM delta (cm)")):
        mplots.sweep_plot(ax, [0, 5, 10, 15], [1.2, 1.1, 1.3, 1.6], [140, 130, 120, 90],
                          xlabel=name, color=plots.COLORS["method3"])
    return fig


def _reading_explorer(runs):
    from tofmap.paper.plots import reading_explorer

    readings = runs[1].dataset.readings
    ex = reading_explorer.ReadingExplorer(readings, reading_explorer.disputed_echo(readings))
    return ex.picture(hint=False)


def _reference(runs):
    fig, ax = plots.new_figure("single")
    result_plots.draw_reference(ax, runs[3])
    ax.legend(loc="best", markerscale=6)
    return fig


def _figure3(runs):
    return result_plots.figure3(list(runs.values()))


def _column(runs):
    return result_plots.experiment_column(runs[2])


def _cdfs(runs):
    return result_plots.distance_distributions(runs[3])


def _error_maps(runs):
    return result_plots.error_maps(runs[3])


def _seed_spread(runs):
    from tofmap.paper import ensemble

    ens, paper = ensemble.load_ensemble(), results.paper_tables()
    fig, axes = plots.new_figure("wide", 1, 2)
    ensemble_plots.seed_spread(axes[0], ens, paper, "e_mean", "E_mean")
    ensemble_plots.seed_spread(axes[1], ens, paper, "hausdorff", "H")
    return fig


def _coverage(runs):
    from tofmap.paper import calibration

    coverage = pd.read_csv(ROOT / "data" / "calibration_coverage.csv")
    paper = results.paper_tables()
    fig, axes = plots.new_figure("grid", 3, 2)
    for row, (name, k, _) in zip(axes, calibration.SWEEPS):
        fit = calibration.coverage_fit(coverage[coverage.material == name])
        theirs = paper[paper.experiment == k].set_index("method")["h_qp"].to_dict()
        best = calibration.best_value(fit)
        ensemble_plots.coverage_fit(row[0], fit, theirs, best, f"{name}: experiment {k}")
        ensemble_plots.misfit(row[1], fit, best, f"{name}: misfit")
    return fig


def _corner_rate(runs):
    fig, ax = plots.new_figure("single")
    rates = np.linspace(0.0, 3.0, 7)
    ensemble_plots.clean_probability(ax, rates, np.exp(-rates), 0.33, 0.5, 0.2, hpq=7.28)
    return fig


def _study_curves():
    rows = []
    for case, methods in (("experiment 1", (1, 2, 3)), ("synthetic L-room", ("ideal",))):
        for m in methods:
            for x in (0.0, 0.1, 0.2):
                rows.append({"case": case, "method": m, "shift_m": x,
                             **{c: 1.0 + 10 * x for c, _ in study_plots.CRITERIA}})
    return pd.DataFrame(rows)


def _criteria_grid(runs):
    curves = _study_curves()
    bd = pd.DataFrame({c: [0.1, np.nan, np.nan, 0.2] for c, _ in study_plots.CRITERIA},
                      index=pd.MultiIndex.from_tuples([("experiment 1", 1), ("experiment 1", 2),
                                                       ("experiment 1", 3),
                                                       ("synthetic L-room", "ideal")]))
    return study_plots.criteria_grid(curves, "shift_m", xlabel="shift (cm)", scale=100,
                                     breakdowns=bd, title="map P translated")


def _alignment(runs):
    ev = runs[2].evaluations[1]
    return study_plots.alignment_figure(ev, ev, title="experiment 2, method 1")


def _fits(runs):
    from tofmap.scoring import fitting

    laser = runs[2].dataset.laser
    laser_fit = fitting.polynomial_fit(laser, 9)
    maps2 = {m: grid.pixel_centres(runs[2].evaluations[m].P) for m in facts.METHOD_NUMBERS}
    shown = {m: {"LS, all map points": fitting.polynomial_fit(p, 9)} for m, p in maps2.items()}
    return fit_plots.polynomial_fits_figure(laser, laser_fit, maps2, shown)


def _order_sweep(runs):
    orders = pd.Index(range(1, 8), name="order")
    df = pd.DataFrame({c: np.linspace(3.0, 1.0, 7) for c in fit_plots.SWEEP_CURVES}, index=orders)
    return fit_plots.order_sweep_figure({"laser points": df, "method 2 map": df})


def _walls(runs):
    from tofmap.scoring import fitting

    laser = runs[3].dataset.laser
    walls = [fitting.polynomial_fit(np.column_stack([np.linspace(0, 4, 50), np.full(50, 0.1)]), 1)]
    maps3 = {m: grid.pixel_centres(runs[3].evaluations[m].P) for m in facts.METHOD_NUMBERS}
    return fit_plots.wall_fits_figure(laser, walls, maps3, {m: [(walls[0], None)] for m in maps3})


def _circles(runs):
    from tofmap.scoring import fitting

    t = np.linspace(-np.pi, 0, 60)
    pts = np.column_stack([3.9 + 0.15 * np.cos(t), 1.8 + 0.15 * np.sin(t)])
    fit = fitting.circle_fit(pts)
    return fit_plots.circle_fits_figure(pts, fit, {m: pts for m in facts.METHOD_NUMBERS},
                                        {m: fit for m in facts.METHOD_NUMBERS}, (3.9, 1.8), 0.15)


def _comparison(runs):
    ev = runs[3].evaluations[3]
    return maps.comparison_figure(ev.P, ev.Q, ev.errors, labels=("DM map", "laser"))


FIGURES = {f.__name__.lstrip("_"): f for f in (
    _figure1, _minimin, _beam, _echoes, _top_row, _provenance, _arc_map, _dm_windows,
    _three_maps, _sweep, _reading_explorer, _reference, _figure3, _column, _cdfs, _error_maps,
    _seed_spread, _coverage, _corner_rate, _criteria_grid, _alignment, _fits, _order_sweep,
    _walls, _circles, _comparison)}


def _labels_without_key(fig):
    """Labels of drawn artists that neither a legend of `fig` nor their panel's title names."""
    keys = {t.get_text() for leg in fig.legends for t in leg.get_texts()}
    for ax in fig.axes:
        if ax.get_legend() is not None:
            keys |= {t.get_text() for t in ax.get_legend().get_texts()}
    return sorted({label for ax in fig.axes for label in ax.get_legend_handles_labels()[1]
                   if label not in keys and label not in ax.get_title()})


def _outside(fig, texts):
    """Those of `texts` that reach outside `fig` (by more than half a pixel)."""
    box = fig.bbox
    out = []
    for t in texts:
        e = t.get_window_extent()
        if e.x0 < box.x0 - 0.5 or e.x1 > box.x1 + 0.5 or e.y0 < box.y0 - 0.5 or e.y1 > box.y1 + 0.5:
            out.append(t.get_text())
    return out


@pytest.mark.parametrize("name", FIGURES)
def test_every_figure_is_legible_whole_and_explained(name, runs):
    from tofmap.plotting import legend_if_missing

    with plots.style():
        fig = FIGURES[name](runs)
        legend_if_missing(fig)  # as `save_figure` does before writing
        texts = drawn_texts(fig)
    assert [(t.get_text(), t.get_fontsize()) for t in texts if t.get_fontsize() < FONT_MIN] == []
    assert _outside(fig, texts) == [], f"{name}: text outside the figure"
    assert _labels_without_key(fig) == [], f"{name}: labelled artists no legend names"


@pytest.mark.parametrize("name", ["three_maps", "reading_explorer", "sweep"])
def test_save_figure_writes_the_png_at_its_size_and_dpi_and_its_twin(name, runs, tmp_path):
    with plots.style():
        fig = FIGURES[name](runs)
        png = plots.save_figure(fig, name, tmp_path)
    width, height = fig.get_size_inches() * SAVE_DPI
    with Image.open(png) as image:
        assert image.size == (round(width), round(height))  # its own size, never cropped
        assert min(image.info["dpi"]) >= SAVE_DPI - 0.5
    svg = png.with_suffix(".svg").read_text()
    sizes = svg_text_sizes(svg)
    assert sizes and [t for t, size in sizes if size < FONT_MIN] == []
    if name == "three_maps":  # drawn with labels and no legend: save_figure added one
        assert [t.get_text() for t in fig.legends[0].get_texts()][:2] == [
            "laser", "method 1: point marking"]


@pytest.mark.parametrize("name", ["error_maps", "beam"])
def test_the_twins_are_byte_stable(name, runs, tmp_path):
    """Written twice, from two drawings: the same bytes (an image inside the SVG, mathtext)."""
    make = (lambda r: result_plots.error_maps(r[1])) if name == "error_maps" else FIGURES[name]
    written = []
    for k in range(2):
        with plots.style():
            png = plots.save_figure(make(runs), name, tmp_path / str(k))
        written.append((png.read_bytes(), png.with_suffix(".svg").read_bytes()))
    assert written[0] == written[1]
    assert b"<dc:date>" not in written[0][1]
    if name == "error_maps":  # the corner's thousands of laser pixels: an image, not markers
        assert b"<image" in written[0][1]


def test_small_text_is_found():
    fig, ax = plots.new_figure()
    ax.set_title("a title")
    ax.text(0.5, 0.5, "too small", fontsize=6)
    assert small_texts(fig) == [("too small", 6.0)]


def test_a_ring_is_drawn_at_distinct_poses_and_counted(runs):
    """Experiment 3's loop ends where it starts: the rings drawn are all different places,
    and the legend says how many."""
    d = runs[3].dataset
    picked = sp.ring_poses(d)
    places = np.round(np.asarray(d.poses)[picked, :2], 2)
    assert len(np.unique(places, axis=0)) == len(picked) == sp.RING_POSES
    fig, ax = plots.new_figure()
    sp.draw_sensor_positions(ax, d)
    labels = ax.get_legend_handles_labels()[1]
    assert f"ring of 16 sensors at {len(picked)} of {len(d.poses)} poses" in labels
    rings = [line for line in ax.lines if line.get_linestyle() == "-"]
    assert len(rings) == len(picked)


def test_sensors_never_look_like_method_3():
    assert plots.COLORS["sensors"] != plots.METHOD_COLORS[3]
    assert sp.SENSOR_MARK["marker"] != "."


def test_figure3_map_panels_hold_every_pixel_and_circle_the_farthest(runs):
    fig = result_plots.figure3(list(runs.values()))
    axes = np.asarray(fig.axes[:12]).reshape(4, 3)
    for col, res in zip(axes.T, runs.values()):
        for ax, m in zip(col[1:], facts.METHOD_NUMBERS):
            pts = grid.pixel_centres(res.evaluations[m].P)
            (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
            assert ((pts[:, 0] > x0) & (pts[:, 0] < x1) & (pts[:, 1] > y0) & (pts[:, 1] < y1)).all()
            circled = ax.collections[-1].get_offsets()[0]
            far = pts[np.argmax(res.evaluations[m].errors.d_p)]
            np.testing.assert_allclose(circled, far)
        assert not any(ax.child_axes for ax in col)  # no insets
    # each top panel is framed by the rule of `column_frames`: on the scene alone when the maps
    # reach more than ZOOM_RATIO times as far, else on the maps' frame
    for ax, res in zip(axes[0], runs.values()):
        top, full = result_plots.column_frames(res)
        np.testing.assert_allclose([*ax.get_xlim(), *ax.get_ylim()], top)
        spans = lambda b: np.array([b[1] - b[0], b[3] - b[2]])  # noqa: E731
        if not np.allclose(top, full):  # framed on the scene: the maps reach that much farther
            assert (spans(full) / spans(top)).max() > result_plots.ZOOM_RATIO


def test_error_maps_draw_the_reference_beneath_on_a_log_scale(runs):
    from matplotlib.colors import SymLogNorm

    fig = result_plots.error_maps(runs[3])
    for ax in fig.axes[:3]:
        ref = ax.lines[0]
        assert ref.get_zorder() < ax.collections[0].get_zorder()
        assert isinstance(ax.collections[0].norm, SymLogNorm)
    bar = fig.axes[-1]
    assert "log above" in bar.get_xlabel()


# -- the committed figures ---------------------------------------------------------------------

FIGURES_DIR = ROOT / "figures"
SVG_SIZE = re.compile(r'<svg[^>]*\bwidth="([0-9.]+)pt" height="([0-9.]+)pt"')


def test_every_committed_png_has_its_twin():
    """Every PNG of figures/: an SVG twin of the same size, the PNG at `SAVE_DPI` or more, no
    text in the twin under `FONT_MIN` points. Passes once the notebooks have been re-executed
    with this plotting code."""
    pngs = sorted(FIGURES_DIR.glob("*.png"))
    assert pngs
    problems = []
    for png in pngs:
        twin = png.with_suffix(".svg")
        if not twin.is_file():
            problems.append(f"{png.name}: no {twin.name}")
            continue
        svg = twin.read_text()
        w_pt, h_pt = (float(v) for v in SVG_SIZE.search(svg).groups())
        with Image.open(png) as image:
            dpi = min(image.info.get("dpi", (0, 0)))
            size = image.size
        if dpi < SAVE_DPI - 0.5:
            problems.append(f"{png.name}: {dpi:.0f} dpi")
        if size != (round(w_pt / 72 * dpi), round(h_pt / 72 * dpi)):
            problems.append(f"{png.name}: {size} px, its twin {w_pt:g} x {h_pt:g} pt")
        small = [f"{t!r} {s:g} pt" for t, s in svg_text_sizes(svg) if s < FONT_MIN]
        if small:
            problems.append(f"{png.name}: {', '.join(small[:3])}")
    assert problems == [], "\n".join(problems)


def test_figure_names_are_plain():
    """No stray twin: every SVG of figures/ has its PNG."""
    for svg in FIGURES_DIR.glob("*.svg"):
        assert Path(svg).with_suffix(".png").is_file(), svg.name
