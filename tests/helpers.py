"""What every test folder shares (imported as `tests.helpers`)."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

#: The project's checkout: README.md, docs/, data/, lib/.
ROOT = Path(__file__).resolve().parents[1]
#: Deadline of a command a test runs: only there to catch a hang, never a measure of speed
#: (a slow or busy machine must pass), so it is generous.
DEADLINE = 900


def run_tofmap(*args, cwd=None, timeout: float = DEADLINE) -> subprocess.CompletedProcess:
    """Run the `tofmap` command (``python -m tofmap ARGS``) as a user would, text captured."""
    return subprocess.run([sys.executable, "-m", "tofmap", *map(str, args)], capture_output=True,
                          text=True, cwd=cwd, timeout=timeout)


def run_on_terminal(*args, cwd=None, timeout: float = DEADLINE) -> tuple[int, str, str]:
    """Run `tofmap ARGS` with stderr on a pseudo-terminal (where progress bars are drawn) and
    stdout on a pipe: (exit status, stdout, what the terminal showed)."""
    import fcntl
    import pty
    import struct
    import termios

    master, slave = pty.openpty()
    # a terminal of 24 x 100 (a new pty has 0 rows, where tqdm shows nothing)
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 100, 0, 0))
    proc = subprocess.Popen([sys.executable, "-m", "tofmap", *map(str, args)], cwd=cwd,
                            stdout=subprocess.PIPE, stderr=slave, env={**os.environ, "COLUMNS": "100"})
    os.close(slave)
    seen = b""
    while True:
        try:
            chunk = os.read(master, 4096)
        except OSError:  # the child closed the terminal
            break
        if not chunk:
            break
        seen += chunk
    out = proc.stdout.read()
    proc.wait(timeout=timeout)
    os.close(master)
    return proc.returncode, out.decode(), seen.decode(errors="replace")
