"""The notebooks are stored as JupyterLab would save them, so that opening one in `make lab`
and saving it changes no byte (docs/notebooks.md), and as `tools/run_notebooks.py` writes them.

What JupyterLab 4.6 writes on save is the kernel spec of the kernel it runs (name, display
name, language), the kernel's `language_info`, and the widget state only when asked to; what
it rewrites is a display name that differs from its kernel spec's and the floats of a stored
widget state (``33.0`` becomes ``33``). So the notebooks hold no widget state, and the
project's kernel spec (`make venv`) has the notebooks' display name.
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))
KERNELSPEC = {"display_name": "Python 3", "language": "python", "name": "python3"}


def _nb(path):
    return json.loads(path.read_text(encoding="utf-8"))


def test_there_are_notebooks():
    assert len(NOTEBOOKS) >= 3


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_notebook_metadata_is_what_jupyterlab_saves(path):
    from ipykernel.ipkernel import IPythonKernel

    nb = _nb(path)
    assert (nb["nbformat"], nb["nbformat_minor"]) == (4, 5)
    assert set(nb["metadata"]) == {"kernelspec", "language_info"}, "no widget state, nothing else"
    assert nb["metadata"]["kernelspec"] == KERNELSPEC
    info = dict(nb["metadata"]["language_info"])
    version = info.pop("version")
    expected = dict(IPythonKernel.language_info)
    expected.pop("version")
    assert info == expected
    assert version.split(".")[:2] == [str(v) for v in sys.version_info[:2]]


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_cells_carry_no_timing_or_interface_state(path):
    for cell in _nb(path)["cells"]:
        assert not set(cell["metadata"]) & {"execution", "scrolled", "collapsed", "jupyter"}


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_the_file_is_written_as_nbformat_writes_it(path):
    """JupyterLab's server writes with nbformat: the same JSON layout, byte for byte (its v4
    writer, without the schema validation that nbformat.write adds)."""
    import nbformat
    from nbformat.v4 import nbjson

    text = path.read_text(encoding="utf-8")
    assert nbjson.writes(nbformat.from_dict(json.loads(text))) + "\n" == text


def test_the_project_kernel_spec_has_the_notebooks_display_name():
    """`make venv` installs it (`ipykernel install --sys-prefix`); `make lab` runs it."""
    from jupyter_client.kernelspec import KernelSpecManager

    spec = KernelSpecManager().get_kernel_spec("python3")
    assert Path(spec.resource_dir).is_relative_to(Path(sys.prefix)), spec.resource_dir
    assert {"display_name": spec.display_name, "language": spec.language,
            "name": "python3"} == KERNELSPEC, "rebuild the kernel spec: make venv"
