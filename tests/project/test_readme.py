"""The README's examples run: its Python snippets, and every `tofmap ...` command line.

The snippets and commands are read from README.md when the tests run (never copied here), so
an edit of the README is tested as it stands. Each runs in a fresh temporary folder where the
input files it names are first written:

- a Python snippet's free names (used, never assigned or imported, not builtins) are point
  maps in metres, e.g. ``my_map_m`` and ``reference_m``: a noisy wall and its true line; the
  map files its string literals name (``"my_map.csv"``, ``"laser.ply"``) are such maps, written
  in the format of their extension;
- ``tofmap compare A B`` gets two such maps, written in the format of each file's extension
  (3-D, the wall at z = 0.5 m, when the line names a LiDAR cloud: PCD, LAS/LAZ, E57);
- ``tofmap map READINGS`` gets sonar readings of a wall: a readings CSV, or a sonar log
  (YAML manifest and its CSV tables) for ``.yaml``;
- ``tofmap bag2log BAG`` and ``tofmap bag2laser BAG`` get a short synthetic Pioneer bag
  (`tofmap.paper.sim.synthbag`);
- files named after ``--out`` or ``--plot`` are outputs, and must exist after the command.

The command lines of one fenced block run in turn in one folder, as a user would type them:
a file that an earlier line wrote is used as it is, not made again. They run as the README
says to run them: in a fresh shell that has sourced the project's ``.venv/bin/activate`` (so
``tofmap`` is the one on that PATH), when the project has its ``.venv``.
"""
from __future__ import annotations

import ast
import builtins
import re
import shlex
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from tofmap import io
from tofmap.io import readings_csv, sonarlog
from tofmap.readings import Readings

from tests.helpers import DEADLINE

README = Path(__file__).resolve().parents[2] / "README.md"
FENCE = re.compile(r"^```([\w+-]*)[ \t]*\n(.*?)^```[ \t]*$", re.S | re.M)
#: Extensions of LiDAR clouds: a command line that names one gets 3-D maps.
LIDAR_SUFFIXES = (".pcd", ".las", ".laz", ".e57")
#: Options whose value names a file the command writes.
OUTPUT_OPTIONS = {"--out", "--plot"}


def _blocks(language: str | None):
    """The README's fenced blocks in `language` (None: every block), as (line, text)."""
    text = README.read_text(encoding="utf-8")
    return [(text[:m.start()].count("\n") + 1, m.group(2)) for m in FENCE.finditer(text)
            if language is None or m.group(1) == language]


def python_snippets():
    return [pytest.param(code, id=f"README.md:{line}") for line, code in _blocks("python")]


def command_blocks():
    """Each fenced block's `tofmap` command lines, as lists of words, with the block's line."""
    found = []
    for line, block in _blocks(None):
        rows = [shlex.split(row, comments=True) for row in block.splitlines()]
        rows = [words for words in rows if words and words[0] == "tofmap"]
        if rows:
            found.append(pytest.param(rows, id=f"README.md:{line}"))
    return found


# -- the inputs --------------------------------------------------------------------------

def wall_map(seed: int, noise: float = 0.01) -> np.ndarray:
    """A 1 m wall at y = 1 m seen with `noise` metres of scatter, in metres."""
    rng = np.random.default_rng(seed)
    x = np.arange(-0.5, 0.5, 0.01)
    return np.column_stack([x, 1.0 + rng.normal(0.0, noise, x.size)])


def wall_readings(seed: int = 0) -> Readings:
    """Three transducers 22.5 deg apart driving along a wall 1 m away, every 5 cm."""
    rng = np.random.default_rng(seed)
    x = np.repeat(np.arange(-0.5, 0.51, 0.05), 3)
    los = np.tile(np.radians([67.5, 90.0, 112.5]), x.size // 3)
    r = 1.0 / np.sin(los) + rng.normal(0.0, 0.003, x.size)  # to the wall along each line of sight
    return Readings(np.column_stack([x, np.zeros_like(x)]), los, r)


def write_readings(path: Path) -> None:
    readings = wall_readings()
    if path.suffix.lower() in (".yaml", ".yml"):
        t = np.arange(len(readings) // 3, dtype=float)
        poses = pd.DataFrame({"t": t, "x": readings.sensor_xy[::3, 0], "y": 0.0, "theta": 0.0})
        mountings = pd.DataFrame({"sensor_id": [0, 1, 2], "x": 0.0, "y": 0.0,
                                  "angle": readings.los[:3]})
        ranges = pd.DataFrame({"t": np.repeat(t, 3), "sensor_id": np.tile([0, 1, 2], t.size),
                               "range": readings.range})
        sonarlog.write_log(path, poses, mountings, ranges)
    else:
        readings_csv.write_readings(readings, path)


def prepare(words: list[str], folder: Path) -> list[Path]:
    """Write the inputs of one command line in `folder`; return the outputs it should make."""
    sub, args = words[1], words[2:]
    outputs, inputs = [], []
    skip = False
    for k, a in enumerate(args):
        if skip:
            skip = False
            continue
        if a in OUTPUT_OPTIONS and k + 1 < len(args):
            outputs.append(folder / args[k + 1])
            skip = True
        elif not a.startswith("-") and Path(a).suffix and not re.fullmatch(r"[\d.e+-]+", a):
            inputs.append(folder / a)
    for k, path in enumerate(inputs):
        if path.exists():           # written by an earlier line of the same block
            continue
        if sub in ("bag2log", "bag2laser"):
            from tofmap.paper.sim.synthbag import write_pioneer_bag

            write_pioneer_bag(path, duration=20.0)
        elif sub == "compare":
            points = wall_map(seed=k, noise=0.01 * (1 - k))
            if any(p.suffix.lower() in LIDAR_SUFFIXES for p in inputs):  # LiDAR clouds: 3-D
                points = np.column_stack([points, np.full(len(points), 0.5)])
            io.write_map(path, points)
        elif sub == "map":
            write_readings(path)
        else:
            pytest.fail(f"the README runs `tofmap {sub}` on {path.name}: teach "
                        "tests/project/test_readme.py which input file that command needs")
    return outputs


# -- the tests ---------------------------------------------------------------------------

def test_the_readme_has_examples():
    assert python_snippets(), "README.md has no ```python block"
    assert command_blocks(), "README.md has no `tofmap ...` command line"


def free_names(code: str) -> set[str]:
    """Names the snippet reads but never binds (assignment, import, loop, def)."""
    tree = ast.parse(code)
    bound, used = set(), set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Name):
            (bound if isinstance(node.ctx, (ast.Store, ast.Del)) else used).add(node.id)
        elif isinstance(node, ast.alias):
            bound.add((node.asname or node.name).split(".")[0])
        elif isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            bound.add(node.name)
        elif isinstance(node, ast.arg):
            bound.add(node.arg)
    return used - bound - set(dir(builtins))


MAP_SUFFIXES = (".csv", ".txt", ".npy", ".ply", ".yaml", ".pcd")


def map_files(code: str) -> list[str]:
    """The map files a snippet's string literals name."""
    return sorted({n.value for n in ast.walk(ast.parse(code)) if isinstance(n, ast.Constant)
                   and isinstance(n.value, str) and n.value.lower().endswith(MAP_SUFFIXES)})


@pytest.mark.parametrize("code", python_snippets())
def test_python_snippet_runs(code, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    for k, name in enumerate(map_files(code)):
        io.write_map(tmp_path / name, wall_map(seed=k, noise=0.01 * (1 - k % 2)))
    namespace = {name: wall_map(seed=k) for k, name in enumerate(sorted(free_names(code)))}
    exec(compile(code, "README.md", "exec"), namespace)
    printed = capsys.readouterr().out
    assert "Traceback" not in printed


ACTIVATE = README.parent / ".venv" / "bin" / "activate"


def as_typed(words: list[str]) -> list[str]:
    """The command as a user runs it after `make`: a fresh shell that sources the project's
    .venv/bin/activate (PATH otherwise the system's), or this interpreter's ``-m tofmap``
    where the project has no .venv."""
    if not ACTIVATE.is_file():
        return [sys.executable, "-m", "tofmap", *words[1:]]
    return ["env", "-i", f"HOME={Path.home()}", "PATH=/usr/local/bin:/usr/bin:/bin", "bash", "--noprofile",
            "--norc", "-c", f". {shlex.quote(str(ACTIVATE))} && {shlex.join(words)}"]


@pytest.mark.parametrize("block", command_blocks())
def test_command_lines_run(block, tmp_path):
    for words in block:
        outputs = prepare(words, tmp_path)
        out = subprocess.run(as_typed(words), cwd=tmp_path,
                             capture_output=True, text=True, timeout=DEADLINE)
        assert out.returncode == 0, f"{shlex.join(words)} exited {out.returncode}:\n{out.stderr}"
        assert "Traceback" not in out.stderr
        for path in outputs:
            assert path.exists(), f"{shlex.join(words)} did not write {path.name}"


def test_input_makers_cover_the_readme_formats(tmp_path):
    # the makers write files that the readers accept: a broken maker would hide a README error
    for name in ("a.csv", "a.ply", "a.yaml", "a.npy"):
        io.write_map(tmp_path / name, wall_map(0))
        assert len(io.read_map(tmp_path / name)) > 10
    write_readings(tmp_path / "log.yaml")
    assert len(sonarlog.read_log(tmp_path / "log.yaml").to_readings()) == len(wall_readings())


def test_the_readme_tables_are_the_committed_ensembles():
    """Every table of results in the README is what the committed data give, to the digit."""
    from tofmap.paper import ensemble, results, robustness, tables, variants, verdicts

    text = README.read_text(encoding="utf-8")
    ens, paper = ensemble.load_ensemble(), results.paper_tables()
    for criterion in ("e_mean", "h_pq", "h_qp", "e_median"):
        assert tables.markdown_table(ens, paper, criterion) in text, criterion
    runs, draws, _ = robustness.load()
    var = variants.load_variants()
    table = verdicts.verdict_table(tables.conclusion_shares(ens), robustness.summary(runs),
                                   robustness.effects(runs, draws),
                                   tables.variant_shares(var[var.variant.isin(verdicts.SOURCED_VARIANTS)]))
    claims = results.conclusions(paper)["claim"]
    assert verdicts.markdown(table, claims) in text
