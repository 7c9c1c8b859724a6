"""Execute notebooks in place (used by `make reproduce`).

Each notebook runs in its own folder with the `python3` kernel; cell timing metadata is
not recorded, so a re-run changes a notebook's file only where its outputs change.
"""
import sys
import time
from pathlib import Path

import nbformat
from nbclient import NotebookClient


def run(path: Path) -> float:
    nb = nbformat.read(path, as_version=4)
    start = time.perf_counter()
    NotebookClient(nb, timeout=600, kernel_name="python3", record_timing=False,
                   resources={"metadata": {"path": str(path.parent)}}).execute()
    nbformat.write(nb, path)
    return time.perf_counter() - start


if __name__ == "__main__":
    for name in sys.argv[1:]:
        seconds = run(Path(name))
        print(f"{name}: {seconds:.1f} s")
