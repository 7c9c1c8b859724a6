"""Tests of tofmap.paper.plots: the Figure 1 explorer's logic and widgets, and what the figures
promise a reader (labelled axes, legend entries, panel letters, markers inside the frame)."""
import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from tofmap import metrics  # noqa: E402
from tofmap.paper.plots import explorer, new_figure, results, studies  # noqa: E402
from tofmap.paper.plots.explorer import Figure1Points  # noqa: E402
from tofmap.plotting import maps  # noqa: E402

P1A = [(0.0, 0.5), (4.0, 1.0), (5.5, 1.0)]
Q1A = [(0.0, 0.0), (4.0, 0.0)]


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


# -- the explorer's point sets ------------------------------------------------------------

def test_points_start_as_figure_1a():
    pts = Figure1Points(P1A, Q1A)
    assert pts.names() == ["p1", "p2", "p3", "q1", "q2"]
    e = pts.errors()
    assert e.e_mean == pytest.approx((0.5 + 1.0 + np.hypot(1.5, 1.0)) / 6 + (0.5 + 1.0) / 4)


def test_an_outlier_sets_h_and_moves_e_mean_by_its_share():
    pts = Figure1Points(P1A, Q1A)
    before = pts.errors()
    pts.add("P", (5.5, 4.0))  # nearest in Q: q2 at (4, 0)
    d = np.hypot(1.5, 4.0)
    after = pts.errors()
    assert after.h_pq == pytest.approx(d) and after.hausdorff == pytest.approx(d)
    # the first term of eq. (3) becomes the mean of four distances; the second is unchanged
    assert after.e_mean == pytest.approx((3 * before.mean_pq + d) / 4 / 2 + before.mean_qp / 2)
    assert after.h_qp == before.h_qp


def test_move_add_remove_keep_names_and_sets():
    pts = Figure1Points(P1A, Q1A)
    pts.move("q2", (4.0, 1.0))
    assert pts.errors().d_p[1] == 0.0
    assert pts.add("Q", (9, 9)) == "q3"
    pts.remove("p1")
    assert pts.names() == ["p1", "p2", "q1", "q2", "q3"]
    np.testing.assert_array_equal(pts.get("p1"), (4.0, 1.0))


@pytest.mark.parametrize("bad", ["p9", "r1", "q0"])
def test_unknown_point_names_are_refused(bad):
    with pytest.raises(ValueError, match="no point"):
        Figure1Points(P1A, Q1A).get(bad)


def test_the_last_point_of_a_set_stays():
    pts = Figure1Points([(0, 0)], Q1A)
    with pytest.raises(ValueError, match="at least one point"):
        pts.remove("p1")


def test_non_finite_points_are_refused():
    with pytest.raises(ValueError, match="finite"):
        Figure1Points([(0, np.nan)], Q1A)
    with pytest.raises(ValueError, match="finite"):
        Figure1Points(P1A, Q1A).move("p1", (np.inf, 0))


def test_a_press_picks_the_point_under_it():
    fig, ax = new_figure()
    ax.set_xlim(-1, 7)
    ax.set_ylim(-1, 2)
    pts = Figure1Points(P1A, Q1A)
    at = ax.transData.transform([(5.5, 1.0)])[0]
    assert pts.nearest(at + (3, -2), ax.transData) == "p3"
    assert pts.nearest(at + (200, 0), ax.transData) is None


def test_table_lists_every_distance_and_criterion():
    t = Figure1Points(P1A, Q1A).table()
    assert list(t.index[:5]) == ["d_P of p1", "d_P of p2", "d_P of p3", "d_Q of q1", "d_Q of q2"]
    assert t.loc["H (5)", "value"] == pytest.approx(1.803)


def test_drawn_explorer_has_labelled_axes_and_criteria_title():
    fig, ax = new_figure()
    pts = Figure1Points(P1A, Q1A)
    frame = explorer.default_frame(pts.P, pts.Q)
    explorer.draw_explorer(ax, pts, frame, "p3")
    assert ax.get_xlabel() and ax.get_ylabel()
    assert "E_mean 0.925" in ax.get_title() and "H 1.803" in ax.get_title()
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "chosen: p3" in labels and any("d_P" in s for s in labels)
    assert (ax.get_xlim(), ax.get_ylim()) == (tuple(frame[:2]), tuple(frame[2:]))


# -- the explorer's widgets ---------------------------------------------------------------

def test_widgets_move_points_and_update_the_table():
    ex = explorer.figure1_explorer(P1A, Q1A)
    assert ex.choose.options == ("p1", "p2", "p3", "q1", "q2")
    ex.choose.value = "p3"
    assert (ex.x.value, ex.y.value) == (5.5, 1.0)
    ex.x.value = 4.0
    np.testing.assert_array_equal(ex.points.get("p3"), (4.0, 1.0))
    # p3 on p2, 1 above q2: d_P = 0.5, 1, 1 and d_Q = 0.5, 1, so E_mean = (5/6 + 3/4) / 2
    assert "<td>0.792</td>" in ex.table.value and ex.summary().endswith("H 1.000")
    ex.add_outlier()
    assert ex.choose.value == "p4" and len(ex.points.P) == 4
    ex.reset()
    assert ex.summary().endswith("H 1.803")


def test_a_slider_snapping_to_its_step_does_not_move_the_point():
    ex = explorer.figure1_explorer([(0.013, 0.5), (4, 1)], Q1A)
    ex.x.value = 0.0  # what a browser sends back after snapping 0.013 to the 0.05 grid
    np.testing.assert_array_equal(ex.points.get("p1"), (0.013, 0.5))
    ex.x.value = 0.05  # one step: a move
    np.testing.assert_array_equal(ex.points.get("p1"), (0.05, 0.5))


def test_the_frame_is_on_the_slider_grid():
    frame = np.array(explorer.default_frame(P1A, Q1A))
    np.testing.assert_allclose(frame / explorer.STEP, np.round(frame / explorer.STEP), atol=1e-9)


def test_explorer_text_form_is_the_fixed_summary():
    ex = explorer.figure1_explorer(P1A, Q1A)
    bundle = ex._repr_mimebundle_()
    assert bundle["text/plain"] == ex.summary() == repr(ex)
    assert "E_mean 0.925, E_median 0.875, h(P,Q) 1.803, h(Q,P) 1.000, H 1.803" in ex.summary()
    assert bundle["application/vnd.jupyter.widget-view+json"]["model_id"].startswith(
        "tofmap-figure1-")


def test_every_widget_gets_a_counted_model_id():
    ex = explorer.figure1_explorer(P1A, Q1A)
    ids = [w.model_id for w in (ex.widget, ex.choose, ex.x, ex.y, ex.table, ex.canvas,
                                ex.choose.layout, ex.x.style, ex.manager.toolbar)]
    assert all(i.startswith("tofmap-figure1-") for i in ids)
    assert len(set(ids)) == len(ids)


def test_fixed_ids_stop_at_the_end_of_the_block():
    import ipywidgets as w

    with explorer.fixed_model_ids("test-ids"):
        inside = w.Button()
    outside = w.Button()
    assert inside.model_id.startswith("test-ids-")
    assert not outside.model_id.startswith("test-ids-")


def test_the_explorer_leaves_pyplot_inline():
    backend = matplotlib.get_backend()
    explorer.figure1_explorer(P1A, Q1A)
    assert matplotlib.get_backend() == backend


# -- what the figures promise -------------------------------------------------------------

def _labelled(ax):
    return bool(ax.get_xlabel()) and bool(ax.get_ylabel())


def test_figure1_legend_names_both_kinds_of_arrow():
    fig, ax = new_figure()
    maps.nearest_neighbour_diagram(ax, P1A, Q1A, metrics.compare(P1A, Q1A))
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert any("$d_P$" in s for s in labels) and any("$d_Q$" in s for s in labels)
    assert _labelled(ax)


def test_comparison_figure_labels_units_and_uses_a_log_cdf():
    P = np.array([[0, 0], [1, 0], [2, 0], [50, 40]])
    Q = np.array([[0, 0], [1, 0], [2, 1]])
    fig = maps.comparison_figure(P, Q, metrics.compare(P, Q), labels=("map", "ref"))
    ax_a, ax_b, ax_cdf = fig.axes[:3]
    assert ax_a.get_xlabel() == "x (pixels)" and ax_a.get_ylabel() == "y (pixels)"
    assert ax_cdf.get_xscale() == "symlog"
    assert "pixels" in ax_cdf.get_xlabel()
    cdf_labels = [t.get_text() for t in ax_cdf.get_legend().get_texts()]
    assert any("median" in s for s in cdf_labels) and any("maximum" in s for s in cdf_labels)
    # every point of both maps inside the map panels' frames
    for ax in (ax_a, ax_b):
        (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
        both = np.vstack([P, Q])
        assert (both[:, 0] > x0).all() and (both[:, 0] < x1).all()
        assert (both[:, 1] > y0).all() and (both[:, 1] < y1).all()


def test_log_distance_axis_keeps_zero_on_the_axis():
    fig, ax = new_figure()
    lin = maps.log_distance_axis(ax, [np.array([0.0, 0.02, 3.0])])
    assert lin == pytest.approx(0.01) and ax.get_xlim()[0] == 0


def test_breakdown_label_states_the_rule():
    assert studies.breakdown_label() == (
        "breakdown: first setting past 2 × the undisturbed value + 1 px")
    assert studies.breakdown_label((2, 0)).endswith("the undisturbed value")


def test_heavier_lines_for_earlier_methods():
    widths = [studies.LINE_STYLES[m]["lw"] for m in (1, 2, 3)]
    assert widths == sorted(widths, reverse=True)


class _Eval:
    def __init__(self, P, Q):
        self.P, self.Q, self.pixel_size = np.asarray(P), np.asarray(Q), 0.01
        self.errors = metrics.compare(self.P, self.Q)


class _Readings:
    def __init__(self, xy):
        self.sensor_xy = np.asarray(xy, float)
        self.pose_id = np.zeros(len(xy), int)


class _Dataset:
    def __init__(self, experiment, laser, sensors):
        self.experiment, self.laser = experiment, np.asarray(laser, float)
        self.readings = _Readings(sensors)
        self.poses = np.zeros((1, 3))


class _Result:
    """A small stand-in of `results.ExperimentResult`: a corner, its maps, one far outlier."""

    def __init__(self, outlier=(400, 500)):
        t = np.linspace(0, 1, 50)
        laser = np.column_stack([t - 0.5, 1 - np.abs(t - 0.5)])
        self.dataset = _Dataset(1, laser, [(0.0, 0.1), (0.1, 0.1)])
        self.reference = self.dataset.laser
        Q = np.unique(np.floor(laser / 0.01).astype(int), axis=0)
        P = np.vstack([Q[::3], [outlier]])
        self.evaluations = {m: _Eval(P, Q) for m in (1, 2, 3)}


def test_far_outliers_stay_in_the_map_frame_and_the_top_panel_frames_the_scene():
    res = _Result()
    top, frame = results.column_frames(res)
    assert top[1] - top[0] < 2 and top[3] - top[2] < 2.5  # the corner, not the outlier
    outlier = (np.array([400, 500]) + 0.5) * 0.01
    assert frame[0] < outlier[0] < frame[1] and frame[2] < outlier[1] < frame[3]


def test_one_frame_for_the_column_without_far_outliers():
    top, frame = results.column_frames(_Result(outlier=(10, 60)))
    np.testing.assert_array_equal(top, frame)


def test_column_panels_are_lettered_labelled_and_titled_without_pixel_counts():
    fig = results.experiment_column(_Result())
    panels = fig.axes[:4]
    titles = [ax.get_title() for ax in panels]
    for letter, title in zip("abcd", titles):
        assert f"({letter})" in title
        assert " px" not in title
    assert "N1 = 18" in titles[1]
    assert all(_labelled(ax) for ax in panels)
    assert not any(ax.child_axes for ax in panels)  # no insets: the outlier is in the panel
    legend = [t.get_text() for t in fig.legends[0].get_texts()]
    assert "laser" in legend and results.FARTHEST in legend


def test_figure3_letters_run_down_the_columns():
    fig = results.figure3([_Result()])
    assert [ax.get_title()[:14] for ax in fig.axes[:4]] == [r"$\bf{(a)}$ exp", r"$\bf{(b)}$ met",
                                                           r"$\bf{(c)}$ met", r"$\bf{(d)}$ met"]


def test_map_panels_draw_only_what_is_inside_the_frame_unclipped():
    fig, ax = new_figure()
    box = np.array([-1.0, 1.0, -1.0, 2.0])
    results.draw_map(ax, _Result(), 1, box=box)
    line = ax.get_lines()[0]
    xy = np.column_stack(line.get_data())
    assert not line.get_clip_on()
    assert (xy[:, 0] <= 1.0).all() and (xy[:, 1] <= 2.0).all()


def test_without_the_notebooks_extra_the_explorer_says_what_to_install(monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "ipympl", None)  # as if ipympl were not installed
    monkeypatch.setitem(sys.modules, "ipympl.backend_nbagg", None)
    with pytest.raises(ImportError, match=r"pip install 'tofmap\[notebooks\]'"):
        explorer.figure1_explorer(P1A, Q1A)
