"""The pages of `make html` work offline: maths rendered, the explorers shown as their still
pictures, and nothing fetched from the internet.

The pages of notebooks 01 (maths and the Figure 1 explorer) and 03 (the reading explorer) are
built with `tools/build_html.py` into a temporary folder, then opened from file:// in headless
Chromium cut off the network (`tools/chromium.py`: host names resolve to nothing and the page's
network is emulated as disconnected), which records every request the pages make. Chromium is
Debian's (`make test` installs it as root when it is missing); without it the browser tests
skip and say why, and the checks of the pages' HTML still run.
"""
from __future__ import annotations

import importlib.util
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PAGES = ("01_error_criterion", "03_mapping_methods")


def _tool(name):
    spec = importlib.util.spec_from_file_location(f"tofmap_tools_{name}", ROOT / "tools" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


build_html = _tool("build_html")
chromium = _tool("chromium")


@pytest.fixture(scope="module")
def pages(tmp_path_factory):
    out = tmp_path_factory.mktemp("html")
    build_html.build([ROOT / "notebooks" / f"{name}.ipynb" for name in PAGES], out)
    return {name: out / f"{name}.html" for name in PAGES}


@pytest.fixture(scope="module")
def browser():
    if chromium.find_chromium() is None:
        pytest.skip("no Chromium on PATH: the offline page tests need Debian's chromium "
                    "(`make test` installs it as root with apt-get; or apt-get install chromium)")
    with chromium.Browser(offline=True) as b:
        yield b


def _open(browser, page: Path) -> None:
    """Open `page` unless it is open already (its requests are still the record of its load)."""
    if browser.evaluate("location.href") == page.as_uri():
        return
    browser.open(page.as_uri())
    # MathJax typesets after the load event: wait until its queue is empty
    browser.wait_for("window.MathJax && MathJax.Hub && MathJax.Hub.queue.pending === 0 "
                     "&& !MathJax.Hub.queue.running")


# -- the pages as written ------------------------------------------------------------------

@pytest.mark.parametrize("name", PAGES)
def test_pages_load_nothing_from_the_internet_and_no_widget_manager(pages, name):
    text = pages[name].read_text(encoding="utf-8")
    sources = re.findall(r'<(?:script|link|img)\b[^>]*\b(?:src|href)="([^"]+)"', text)
    assert any(s.startswith("mathjax/MathJax.js") for s in sources)
    assert not [s for s in sources if re.match(r"(https?:)?//", s)]
    assert "application/vnd.jupyter.widget-view+json" not in text  # the picture instead
    assert (pages[name].parent / "mathjax" / "MathJax.js").is_file()


@pytest.mark.parametrize("name", PAGES)
def test_every_figure_of_these_pages_has_alt_text(pages, name):
    text = pages[name].read_text(encoding="utf-8")
    alts = re.findall(r'<img\b[^>]*\balt="([^"]*)"', text)
    assert len(alts) == text.count("<img ") >= 3
    assert build_html.NO_ALT not in alts and all(alts)


def test_the_index_links_every_page(pages):
    index = (pages[PAGES[0]].parent / "index.html").read_text(encoding="utf-8")
    assert all(f'href="{name}.html"' in index for name in PAGES)
    assert "The error criterion" in index


# -- the pages in a browser with the network off ---------------------------------------------

def test_maths_are_rendered_offline(pages, browser):
    _open(browser, pages["01_error_criterion"])
    rendered = browser.evaluate("document.querySelectorAll('.jp-MarkdownCell .MathJax').length")
    assert rendered >= 20  # notebook 01's markdown holds a few dozen formulas
    assert browser.evaluate("document.querySelectorAll('.MathJax_Error, merror').length") == 0
    assert browser.evaluate("MathJax.OutputJax['HTML-CSS'].fontInUse") == "STIX-Web"
    text = browser.evaluate("Array.from(document.querySelectorAll('.jp-MarkdownCell'))"
                            ".map(c => c.innerText).join(' ')")
    for raw in ("\\mathcal", "\\operatorname", "$d_P", "\\frac"):  # the LaTeX, unrendered
        assert raw not in text
    assert not browser.remote_requests()


@pytest.mark.parametrize("name, explorer", [("01_error_criterion", "Figure 1 explorer"),
                                            ("03_mapping_methods", "reading explorer")])
def test_explorers_show_their_still_picture_offline(pages, browser, name, explorer):
    _open(browser, pages[name])
    shown = browser.evaluate(
        "Array.from(document.images).filter(i => i.alt.startsWith('Still picture of the "
        f"{explorer}')).map(i => [i.complete, i.naturalWidth, i.naturalHeight, "
        "i.getBoundingClientRect().width])")
    assert len(shown) == 1
    complete, width, height, drawn = shown[0]
    assert complete and width >= 600 and height >= 400 and drawn > 0  # decoded and laid out
    assert "Loading widget" not in browser.evaluate("document.body.innerText")
    assert not browser.remote_requests()


def test_the_request_log_sees_a_page_that_would_go_online(tmp_path, browser):
    """The check above can fail: a page asking the internet for an image is caught."""
    page = tmp_path / "online.html"
    page.write_text('<!DOCTYPE html><html><body><img alt="x" src="https://tofmap.invalid/x.png">'
                    "</body></html>", encoding="utf-8")
    browser.open(page.as_uri())
    browser.wait_for("document.images[0].complete")
    assert browser.remote_requests() == ["https://tofmap.invalid/x.png"]
    assert browser.evaluate("document.images[0].naturalWidth") == 0  # and it got nothing
