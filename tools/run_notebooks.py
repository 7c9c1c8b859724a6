"""Execute notebooks in place (used by `make reproduce`).

Each notebook runs in its own folder with the `python3` kernel. What is stored is what
JupyterLab would store, so that neither a re-run nor a save from JupyterLab rewrites a file
where its outputs did not change (docs/notebooks.md):

- no cell timing metadata;
- no widget state in the notebook's metadata: JupyterLab shows a saved widget output as its
  still picture or its text until the cell runs, and writes the state's floats back as
  integers (``33.0`` as ``33``) on save; the outputs keep their widget views (fixed ids);
- the kernel talks to nbclient over IPC (Unix sockets), not TCP, so ipykernel has no reason
  to warn "Kernel is running over TCP without encryption";
- a cell's consecutive prints are merged into one output (`coalesce_streams`).

The notebooks do not depend on each other (each reads data/ and writes its own figures), so
they run two at a time (`--jobs`), one kernel per core of the 2-core machine this project
is built on.
"""
import argparse
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import nbformat
from nbclient import NotebookClient
from traitlets.config import Config


def kernel_config(folder: str) -> Config:
    """The kernel manager's settings: IPC transport, its sockets in `folder` (one folder per
    kernel: two kernels started at once in one folder would pick the same socket names)."""
    return Config({"KernelManager": {"transport": "ipc", "ip": str(Path(folder) / "kernel")}})


def coalesce_streams(nb) -> None:
    """Merge each cell's consecutive stdout (stderr) outputs into one: how a kernel's prints
    are split into messages depends on timing, and the stored notebook must not."""
    for cell in nb.cells:
        merged = []
        for out in cell.get("outputs", []):
            if (out.output_type == "stream" and merged and merged[-1].output_type == "stream"
                    and merged[-1].name == out.name):
                merged[-1].text += out.text
            else:
                merged.append(out)
        if "outputs" in cell:
            cell.outputs = merged


def run(path: Path) -> float:
    nb = nbformat.read(path, as_version=4)
    start = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="tofmap-kernel-") as sockets:
        NotebookClient(nb, timeout=600, kernel_name="python3", record_timing=False,
                       store_widget_state=False, config=kernel_config(sockets),
                       resources={"metadata": {"path": str(path.parent)}}).execute()
    nb.metadata.pop("widgets", None)  # a state stored by an earlier run
    coalesce_streams(nb)
    nbformat.write(nb, path)
    return time.perf_counter() - start


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description="Execute notebooks in place.")
    parser.add_argument("notebooks", nargs="+", type=Path)
    parser.add_argument("--jobs", type=int, default=2, help="notebooks run at once (default 2)")
    args = parser.parse_args(argv)
    # the longest first, so that the two workers finish together
    order = sorted(args.notebooks, key=lambda p: -p.stat().st_size)
    with ProcessPoolExecutor(max(1, args.jobs)) as pool:
        for path, seconds in zip(order, pool.map(run, order)):
            print(f"{path}: {seconds:.1f} s", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
