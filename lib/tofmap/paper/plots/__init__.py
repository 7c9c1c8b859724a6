"""The paper's figures: one helper module per part of the story, one `save_figure`.

- `sonar`: the transducer's beam, scenes, echo paths, provenance maps (Figure 3's top row);
- `methods`: arcs, the arc map, the methods' windows and points;
- `results`: Figure 3 and the experiments' error maps and distance distributions;
- `studies`, `fits`, `ensemble`: the Section 5 studies, goodness of fit, the seed ensemble;
- `explorer`, `reading_explorer`: the interactive Figure 1 and the reading explorer.

The house style, the colours and the map drawings are the tool's (`tofmap.plotting`,
re-exported here); `save_figure` writes every figure into the project's `figures/` folder, as
a PNG at `SAVE_DPI` and its SVG twin (`plotting.TWINS`), both at the figure's fixed size.
"""
from __future__ import annotations

from pathlib import Path

from ...plotting import (COLORS, DPI, METHOD_COLORS, SAVE_DPI, SIZES, STYLE, TWINS, label_axes,
                         new_figure, panel_letter, style, use_style, write_figure)
from ..paths import figures_dir


def save_figure(fig, name: str, directory: Path | str | None = None) -> Path:
    """Write `fig` as figures/NAME.png at `SAVE_DPI` and its twin figures/NAME.svg, at the
    figure's own size, byte-stable (`plotting.write_figure`); returns the PNG's path.

    `directory` defaults to the project's `figures/` folder (see `tofmap.paper.paths`).

    Examples
    --------
    >>> import tempfile
    >>> import matplotlib.pyplot as plt
    >>> fig, ax = new_figure()
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = save_figure(fig, "example", tmp)
    ...     sorted(p.name for p in path.parent.iterdir())
    ['example.png', 'example.svg']
    >>> plt.close(fig)
    """
    folder = figures_dir() if directory is None else Path(directory)
    folder.mkdir(parents=True, exist_ok=True)
    return write_figure(fig, folder / (name if name.endswith(".png") else f"{name}.png"),
                        twins=TWINS)


__all__ = ["COLORS", "METHOD_COLORS", "SIZES", "DPI", "SAVE_DPI", "STYLE", "use_style", "style",
           "new_figure", "label_axes", "panel_letter", "save_figure"]
