"""The harness of the hostile-input tests (test_hostile_inputs, test_hostile_contents).

Each case makes its own files in a fresh folder and returns the library call and the command
line that must fail; `check_api` and `check_cli` assert, for both: the exception type (the
API) or exit status 2 (the command), a one-line message naming the file (or the option), no
traceback, and every file that existed before byte-identical afterwards (and no file added).
A deadline turns a hang into a failure.
"""
import hashlib
import os
import signal
import stat
import struct
import zlib
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from tofmap import cli
from tofmap.io import sonarlog

READINGS = "sensor_x,sensor_y,los_rad,range_m\n0,0,0,1\n0,0,0.1,1\n"


@contextmanager
def deadline(seconds):
    """Fail instead of hanging: SIGALRM interrupts a blocked read or a long loop."""
    def alarm(signum, frame):
        raise TimeoutError(f"no answer within {seconds} s")

    old = signal.signal(signal.SIGALRM, alarm)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)


def snapshot(folder: Path) -> dict:
    """Every entry under `folder`: kind, permission bits and, for files, a SHA-256."""
    out = {}
    for root, dirs, files in os.walk(folder):
        for name in dirs + files:
            p = Path(root) / name
            st = p.lstat()
            digest = None
            if stat.S_ISREG(st.st_mode):
                digest = hashlib.sha256(p.read_bytes()).hexdigest()
            out[str(p.relative_to(folder))] = (stat.S_IFMT(st.st_mode), stat.S_IMODE(st.st_mode), digest)
    return out


class Cases(dict):
    """The cases of one test module: name -> (make, error, needle, xfail reason)."""

    def case(self, error, needle, xfail=None):
        """Register a case: `error` raised by the API, `needle` in both messages."""
        def register(make):
            self[make.__name__] = (make, error, needle, xfail)
            return make
        return register

    def params(self):
        return [pytest.param(name, marks=pytest.mark.xfail(reason=x, strict=False)) if x else name
                for name, (_, _, _, x) in self.items()]


@pytest.fixture
def folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    return tmp_path


def check_api(cases, name, folder, monkeypatch):
    make, error, needle, _ = cases[name]
    api, _ = make(folder, monkeypatch)
    before = snapshot(folder)
    with deadline(60), pytest.raises(error) as info:
        api()
    message = str(info.value)
    assert "\n" not in message and needle in message and "Traceback" not in message
    assert snapshot(folder) == before


def check_cli(cases, name, folder, monkeypatch, capsys):
    make, _, needle, _ = cases[name]
    _, args = make(folder, monkeypatch)
    before = snapshot(folder)
    with deadline(60):
        status = cli.main([str(a) for a in args])
    out, err = capsys.readouterr()
    assert status == 2 and out == ""
    assert err.startswith("tofmap: error: ") and err.count("\n") == 1, err
    assert needle in err and "Traceback" not in err
    assert snapshot(folder) == before


def two_runs(cases, after=None):
    """The two tests of every case of `cases`, through the API (`check_api`) and the command
    line (`check_cli`), as test functions for a module to bind to its test names; `after`
    (the case's folder) checks more once each has run."""
    @pytest.mark.parametrize("name", cases.params())
    def api(name, folder, monkeypatch):
        check_api(cases, name, folder, monkeypatch)
        if after:
            after(folder)

    @pytest.mark.parametrize("name", cases.params())
    def command(name, folder, monkeypatch, capsys):
        check_cli(cases, name, folder, monkeypatch, capsys)
        if after:
            after(folder)
    return api, command


# -- files the cases share -------------------------------------------------------------
def good_map(folder, name="b.csv"):
    (folder / name).write_text("x,y\n0,0\n1,1\n")


def npy_with_header(path, shape, descr="<f8", data=b"\0" * 64):
    hdr = f"{{'descr': '{descr}', 'fortran_order': False, 'shape': {shape}, }}".encode()
    hdr += b" " * (118 - len(hdr)) + b"\n"
    path.write_bytes(b"\x93NUMPY\x01\x00" + struct.pack("<H", len(hdr)) + hdr + data)


def ply(path, count, body="1 2\n", fmt="ascii", prop="float"):
    path.write_bytes(f"ply\nformat {fmt} 1.0\nelement vertex {count}\nproperty {prop} x\n"
                     f"property {prop} y\nend_header\n".encode() + body.encode("latin-1"))


def ros_map(folder, image_name, image_bytes, extra=""):
    (folder / image_name).write_bytes(image_bytes)
    (folder / "m.yaml").write_text(f"image: {image_name}\nresolution: 0.05\norigin: [0, 0, 0]\n{extra}")
    good_map(folder)


def png_header(width, height, data=b"\0" * 100):
    def chunk(kind, body):
        return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body))
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0))
            + chunk(b"IDAT", zlib.compress(data)) + chunk(b"IEND", b""))


def small_log(folder, **manifest):
    poses = pd.DataFrame({"t": np.arange(5.0), "x": np.linspace(0, 1, 5), "y": 0.0, "theta": 0.0})
    mounts = pd.DataFrame({"sensor_id": [0, 1], "x": [0.1, 0.1], "y": [0.05, -0.05],
                           "angle": [0.3, -0.3]})
    ranges = pd.DataFrame({"t": np.arange(0.5, 4, 0.5), "sensor_id": [0, 1, 0, 1, 0, 1, 0],
                           "range": [1.0, 1.1, 1.2, 1.3, 1.4, 1.5, 1.6]})
    path = sonarlog.write_log(folder / "run.yaml", poses, mounts, ranges, max_range=6.5)
    if manifest:
        text = path.read_text()
        for key, value in manifest.items():
            lines = [ln for ln in text.splitlines() if not ln.startswith(f"{key}:")]
            text = "\n".join(lines + [f"{key}: {value}"]) + "\n"
        path.write_text(text)
    return path
