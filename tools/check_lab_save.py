"""Does JupyterLab rewrite a notebook when it is opened and saved? (`make check-lab-save`)

    python tools/check_lab_save.py notebooks/01_error_criterion.ipynb ...

For each notebook: a copy is opened in JupyterLab (started here, headless, on a free local
port, with its own settings and the .venv's kernel spec, as `make lab` runs it) in headless
Chromium; once its kernel is idle, the script says which form each widget output is shown in,
presses Ctrl+S, waits for the server to write the file and compares its bytes with the
original. Prints one line per notebook and exits 1 if any file changed. It takes about 20 s a
notebook, so `make test` does not run it; run it after upgrading JupyterLab, ipykernel or the
widgets (docs/notebooks.md, "Saving changes nothing you did not change").
"""
from __future__ import annotations

import argparse
import difflib
import json
import os
import shutil
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from chromium import LOCAL, Browser  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
#: What each widget output is shown as, read from the page: the MIME type JupyterLab chose.
SHOWN = ("Array.from(document.querySelectorAll('.jp-OutputArea-output'))"
         ".map(e => e.getAttribute('data-mime-type') || (e.querySelector('.jupyter-widgets') ? "
         "'widget' : 'other'))")


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def start_lab(folder: Path, port: int) -> subprocess.Popen:
    env = dict(os.environ, JUPYTER_CONFIG_DIR=str(folder / "config"),
               JUPYTERLAB_SETTINGS_DIR=str(folder / "settings"),
               JUPYTERLAB_WORKSPACES_DIR=str(folder / "workspaces"),
               JUPYTER_RUNTIME_DIR=str(folder / "runtime"),
               JUPYTER_PATH=str(Path(sys.prefix) / "share" / "jupyter"))
    args = [sys.executable, "-m", "jupyter", "lab", "--no-browser", "--ip", "127.0.0.1",
            f"--port={port}", f"--ServerApp.root_dir={folder / 'nb'}",
            "--IdentityProvider.token=", "--ServerApp.password=",
            "--ServerApp.disable_check_xsrf=True"]
    if os.geteuid() == 0:
        args.append("--allow-root")
    log = open(folder / "lab.log", "w")  # noqa: SIM115 (kept open while the server runs)
    lab = subprocess.Popen(args, env=env, stdout=log, stderr=subprocess.STDOUT)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        try:
            LOCAL.open(f"http://127.0.0.1:{port}/api/status", timeout=2).close()
            return lab
        except OSError:
            time.sleep(0.5)
    lab.terminate()
    raise RuntimeError(f"JupyterLab did not start: see {folder / 'lab.log'}")


def kernel_idle(port: int, name: str, timeout: float = 60) -> None:
    """Wait until the server's session of notebook `name` has a kernel that is idle."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        with LOCAL.open(f"http://127.0.0.1:{port}/api/sessions", timeout=5) as r:
            sessions = json.load(r)
        if any(s["path"] == name and (s.get("kernel") or {}).get("execution_state") == "idle"
               for s in sessions):
            return
        time.sleep(0.5)
    raise RuntimeError(f"{name}: its kernel did not start")


def save_in_lab(browser: Browser, port: int, path: Path) -> list[str]:
    """Open `path` (inside the server's folder), wait for its kernel, press Ctrl+S and wait
    for the file to be written; return how its outputs are shown."""
    before = path.stat().st_mtime_ns
    browser.open(f"http://127.0.0.1:{port}/lab/tree/{path.name}?reset")
    browser.wait_for("document.querySelector('.jp-Notebook .jp-Cell') !== null", timeout=60)
    kernel_idle(port, path.name)
    time.sleep(2)  # the page has the kernel's info (and has updated the metadata) by then
    shown = browser.evaluate(SHOWN)
    for kind in ("rawKeyDown", "keyUp"):
        browser.send("Input.dispatchKeyEvent", type=kind, modifiers=2, key="s", code="KeyS",
                     windowsVirtualKeyCode=83, nativeVirtualKeyCode=83)
    deadline = time.monotonic() + 30
    while path.stat().st_mtime_ns == before:
        if time.monotonic() > deadline:
            raise RuntimeError(f"{path.name}: JupyterLab did not save it")
        time.sleep(0.2)
    time.sleep(0.5)  # the write is atomic, but let it finish
    return shown


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description="Open and save notebooks in JupyterLab.")
    parser.add_argument("notebooks", nargs="+", type=Path)
    args = parser.parse_args(argv)
    folder = Path(tempfile.mkdtemp(prefix="tofmap-lab-save-"))
    (folder / "nb").mkdir()
    port = free_port()
    lab = start_lab(folder, port)
    changed = 0
    try:
        with Browser(offline=False, width=1280, height=1000, timeout=90) as browser:
            for original in args.notebooks:
                copy = folder / "nb" / original.name
                shutil.copyfile(original, copy)
                shown = save_in_lab(browser, port, copy)
                same = copy.read_bytes() == original.read_bytes()
                changed += not same
                kinds = ", ".join(f"{shown.count(k)} {k}" for k in sorted(set(shown)))
                print(f"{original}: {'unchanged' if same else 'REWRITTEN'} by a save "
                      f"(the outputs JupyterLab has drawn, as: {kinds})", flush=True)
                if not same:
                    diff = difflib.unified_diff(original.read_text().splitlines(),
                                                copy.read_text().splitlines(), lineterm="", n=1)
                    print("\n".join(list(diff)[:40]))
    finally:
        lab.terminate()
        lab.wait(30)
        shutil.rmtree(folder, ignore_errors=True)
    return 1 if changed else 0


if __name__ == "__main__":
    raise SystemExit(main())
