"""What the explorers show where they cannot run: a still picture of the start that says to
run the cell, byte-stable, with every label inside the figure; and the reading explorer's
start, a reading where one step of a slider changes what a method keeps."""
import base64
import io

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from PIL import Image  # noqa: E402

from tofmap import Readings  # noqa: E402
from tofmap.paper.plots import explorer, reading_explorer as rx  # noqa: E402

P1A = [(0.0, 0.5), (4.0, 1.0), (5.5, 1.0)]
Q1A = [(0.0, 0.0), (4.0, 0.0)]


def wall_readings(seed: int) -> Readings:
    """Three transducers 22.5 deg apart driving along a wall 1 m away, every 5 cm, 3 mm noise."""
    rng = np.random.default_rng(seed)
    x = np.repeat(np.arange(-0.5, 0.51, 0.05), 3)
    los = np.tile(np.radians([67.5, 90.0, 112.5]), x.size // 3)
    r = 1.0 / np.sin(los) + rng.normal(0.0, 0.003, x.size)
    return Readings(np.column_stack([x, np.zeros_like(x)]), los, r)


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


@pytest.fixture(scope="module")
def explorers():
    return {"figure1": explorer.figure1_explorer(P1A, Q1A),
            "reading": rx.ReadingExplorer(wall_readings(0), rx.disputed_echo(wall_readings(0)))}


@pytest.fixture(scope="module")
def bundles(explorers):
    """Each explorer's output, made twice (drawing a picture takes a fraction of a second)."""
    return {k: (ex._repr_mimebundle_(), ex._repr_mimebundle_()) for k, ex in explorers.items()}


def _inside(figure):
    """Every text and legend of `figure`, drawn, lies inside it (to half a pixel)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    canvas = FigureCanvasAgg(figure)
    canvas.draw()
    renderer = canvas.get_renderer()
    box = figure.bbox
    artists = list(figure.legends) + [t for t in figure.findobj(matplotlib.text.Text)
                                      if t.get_text() and t.get_visible()]
    for artist in artists:
        extent = artist.get_window_extent(renderer)
        assert (extent.x0 >= box.x0 - 0.5 and extent.x1 <= box.x1 + 0.5
                and extent.y0 >= box.y0 - 0.5 and extent.y1 <= box.y1 + 0.5), artist
    return len(artists)


@pytest.mark.parametrize("which", ["figure1", "reading"])
def test_the_output_carries_a_picture_beside_the_widget_and_the_text(explorers, bundles, which):
    ex, (bundle, _) = explorers[which], bundles[which]
    assert set(bundle) == {"application/vnd.jupyter.widget-view+json", "image/png", "text/plain"}
    picture = Image.open(io.BytesIO(base64.b64decode(bundle["image/png"])))
    width, height = np.array(explorer.inches(ex.size)) * explorer.DPI
    assert picture.size == (int(width), int(height))
    assert bundle["text/plain"].startswith(("Figure 1 explorer (run this cell in JupyterLab",
                                            "Reading explorer (run this cell in JupyterLab"))


@pytest.mark.parametrize("which", ["figure1", "reading"])
def test_the_picture_says_to_run_the_cell_and_is_byte_stable(explorers, bundles, which):
    ex = explorers[which]
    assert ex.picture().get_suptitle() == explorer.HINT.format(what=ex.what)
    assert "run this cell" in ex.picture().get_suptitle()
    assert ex.picture(hint=False).get_suptitle() == ""
    first, second = (base64.b64decode(b["image/png"]) for b in bundles[which])
    assert first == second
    assert b"Software" not in first and b"matplotlib" not in first


def test_the_picture_is_what_the_widget_draws(explorers):
    ex = explorers["reading"]
    still = ex.picture().axes[0]
    assert still.get_title() == ex.ax.get_title()
    assert still.get_legend_handles_labels()[1] == ex.ax.get_legend_handles_labels()[1]
    assert (still.get_xlim(), still.get_ylim()) == (ex.ax.get_xlim(), ex.ax.get_ylim())


def test_pictures_stay_out_of_pyplot(explorers):
    before = plt.get_fignums()
    explorers["figure1"].png()
    assert plt.get_fignums() == before


@pytest.mark.parametrize("which", ["figure1", "reading"])
def test_legends_and_labels_lie_inside_the_picture(explorers, which):
    assert _inside(explorers[which].picture()) >= 5


def test_the_reading_explorers_legend_is_a_figure_legend_redrawn_once(explorers):
    ex = explorers["reading"]
    ex.range.value = ex.range.value + 0.01   # a redraw
    assert len(ex.figure.legends) == 1 and ex.ax.get_legend() is None
    assert _inside(ex.picture()) >= 5


@pytest.mark.parametrize("seed", range(4))
def test_one_slider_step_from_the_disputed_echo_changes_what_a_method_keeps(seed):
    readings = wall_readings(seed)
    k = rx.disputed_echo(readings)
    one = rx.OneReading(readings, k)
    start = one.fate()
    assert start["method 2"]["crossings"] == 2 and not start["method 2"]["kept"]
    assert start["method 3"]["kept"]
    r0, a0 = one.start
    changed = []
    for rng, los in ((r0 - 0.005, a0), (r0 + 0.005, a0), (r0, a0 - np.radians(2)),
                     (r0, a0 + np.radians(2))):
        one.set(rng, los)
        f = one.fate()
        changed.append(f["method 2"]["kept"] != start["method 2"]["kept"]
                       or f["method 3"]["kept"] != start["method 3"]["kept"])
    assert any(changed)


def test_the_moves_table_puts_the_reading_back():
    readings = wall_readings(0)
    one = rx.OneReading(readings, rx.disputed_echo(readings))
    table = rx.moves_table(one)
    assert list(table.index) == ["as measured", "range -5 mm", "range +5 mm", "turn -2 deg",
                                 "turn +2 deg"]
    assert (one.range, one.los) == one.start
    assert table.loc["as measured", "ATM"] == "two crossings: ignored"


def test_without_a_disputed_echo_the_explorer_starts_on_the_first():
    r = Readings([[0.0, 0.0], [3.0, 0.0]], [np.pi / 2] * 2, [1.0, 1.0], theta0=0.2)  # apart
    assert rx.disputed_echo(r) == 0


@pytest.mark.parametrize("which", ["figure1", "reading"])
def test_the_live_canvas_fits_jupyterlabs_output_area(explorers, which):
    """JupyterLab 4.6's output area is about 830 px wide in a 1280 px window with the file
    browser open (measured in headless Chromium); a wider canvas is cut off on the right, as
    the reading explorer's legend was on a "wide" (1000 px) canvas."""
    ex = explorers[which]
    width = ex.figure.get_size_inches()[0] * ex.figure.dpi
    assert width <= 800
