"""Static HTML pages of the executed notebooks that need no internet (`make html`).

    python tools/build_html.py --out build/html notebooks/*.ipynb

Each notebook becomes OUT/NAME.html as stored (nothing is run), and OUT/index.html lists them.
nbconvert's own pages fetch MathJax, require.js and the widget manager from CDNs, so offline
their maths stays raw LaTeX and a widget's cell stays empty. These pages fetch nothing:

- MathJax 2 (the `jupyter-server-mathjax` package, pinned) is copied to OUT/mathjax/ and the
  pages load it from there (`MATHJAX`);
- a widget output is shown by the next form it carries, not by its view: the explorers store
  a still picture of themselves (image/png) beside it, so the pages show that picture, and
  neither require.js nor the widget manager is loaded (the template in html_template/);
- figures get alt text from their cell's metadata ("alt") or their output's ("alt" under
  "image/png"); a figure with none gets nbconvert's placeholder, and is counted on the line
  this script prints per page, instead of nbconvert's warning.

Copy or zip OUT as a whole: the pages find MathJax beside them.
"""
from __future__ import annotations

import argparse
import html
import logging
import shutil
from pathlib import Path

import nbformat
from nbconvert import HTMLExporter
from traitlets.config import Config

TEMPLATES = Path(__file__).resolve().with_name("html_template")
#: Where the pages load MathJax from, relative to them, and its configuration (the one of
#: the copy's config/ folder).
MATHJAX = "mathjax/MathJax.js?config=TeX-AMS-MML_HTMLorMML-full,Safe"
WIDGET_VIEW = "application/vnd.jupyter.widget-view+json"
#: nbconvert's text for a figure without alt text.
NO_ALT = "No description has been provided for this image"


def mathjax_files() -> Path:
    """The folder of MathJax 2 that jupyter-server-mathjax installs."""
    import jupyter_server_mathjax

    return Path(jupyter_server_mathjax.__file__).parent / "static"


def exporter() -> HTMLExporter:
    """nbconvert's HTML exporter with the offline template, local MathJax, no widget views."""
    config = Config()
    config.HTMLExporter.extra_template_basedirs = [str(TEMPLATES)]
    config.HTMLExporter.template_name = "offline"
    config.HTMLExporter.mathjax_url = MATHJAX
    priority = HTMLExporter().default_config.NbConvertBase.display_data_priority
    config.NbConvertBase.display_data_priority = [t for t in priority if t != WIDGET_VIEW]
    # nbconvert warns "Alternative text is missing on N image(s)" per page: `build` counts them
    quiet = logging.getLogger("tofmap.build_html")
    quiet.setLevel(logging.ERROR)
    return HTMLExporter(config=config, log=quiet)


def title(nb, fallback: str) -> str:
    """The notebook's first markdown heading, without its #s."""
    for cell in nb.cells:
        if cell.cell_type == "markdown":
            for line in cell.source.splitlines():
                if line.startswith("#"):
                    return line.lstrip("#").strip()
    return fallback


def build(notebooks, out: Path) -> list[Path]:
    """Write one page per notebook, the index and the MathJax copy into `out`; print one line
    per page (its figures, and how many have no alt text)."""
    out.mkdir(parents=True, exist_ok=True)
    target = out / "mathjax"
    if not (target / "MathJax.js").is_file():
        shutil.copytree(mathjax_files(), target, dirs_exist_ok=True)
    html_exporter = exporter()
    pages, rows = [], []
    for path in map(Path, notebooks):
        nb = nbformat.read(path, as_version=4)
        body, _ = html_exporter.from_notebook_node(
            nb, resources={"metadata": {"name": path.stem, "path": str(path.parent)}})
        page = out / f"{path.stem}.html"
        page.write_text(body, encoding="utf-8")
        pages.append(page)
        figures, missing = body.count("<img "), body.count(f'alt="{NO_ALT}"')
        print(f"{page}: {figures} figures" + (f", {missing} without alt text" if missing else ""))
        rows.append(f'<li><a href="{page.name}">{html.escape(title(nb, path.stem))}</a></li>')
    (out / "index.html").write_text(
        '<!DOCTYPE html>\n<html lang="en">\n<head><meta charset="utf-8"><title>tofmap notebooks'
        '</title></head>\n<body>\n<h1>tofmap: the notebooks</h1>\n<ol>\n' + "\n".join(rows)
        + "\n</ol>\n</body>\n</html>\n", encoding="utf-8")
    return pages


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description="Static HTML pages that need no internet.")
    parser.add_argument("notebooks", nargs="+", type=Path)
    parser.add_argument("--out", type=Path, default=Path("build/html"))
    args = parser.parse_args(argv)
    build(args.notebooks, args.out)
    print(f"open {args.out / 'index.html'} (figures without alt text: docs/notebooks.md)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
