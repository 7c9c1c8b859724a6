"""The package keeps its promise: the tool never imports the reproduction, and inside each
layer imports run downwards only (docs/architecture.md).

Every import in lib/tofmap is read from the source: module-level and inside functions, `from
. import x` resolved to the module it names, and `importlib.import_module` with a literal
name; an import_module with a computed name is allowed only where this test can check what
it loads. The rooms below are the layer order, bottom first; a module may import its own room
or a lower one, never a higher one, and the imports between modules may form no circle.
"""
from __future__ import annotations

import ast
import re
import shutil
import tomllib
from pathlib import Path

import pytest

from tests.helpers import ROOT

LIB = ROOT / "lib"

#: The rooms, bottom first: the tool (0-12), then the reproduction (13-18). A module belongs
#: to the room with the longest prefix of its name.
ROOMS = (
    # pure data, error types, input checks, progress
    ("tofmap.facts", "tofmap.errors", "tofmap.validation", "tofmap.progress"),
    ("tofmap.hardware",),                    # the transducer, the robots' rings
    ("tofmap.readings",),                    # the Readings container
    ("tofmap.grid", "tofmap.neighbours", "tofmap.zorder", "tofmap.voxel"),  # pixels, voxels; neighbour engine, Z-order
    ("tofmap.criteria",),                    # eqs. (2)-(6)
    ("tofmap.mapping",),                     # the three methods
    ("tofmap.scoring",),                     # views, align, fitting, evaluate
    ("tofmap.metrics",),                     # the criteria as users call them
    ("tofmap.io",),                          # files, logs, bags
    ("tofmap.tiled",),                       # the criteria tile by tile, on Dask
    ("tofmap.plotting",),                    # house style, maps coloured by error
    ("tofmap.cli",),                         # the tofmap command
    ("tofmap", "tofmap.__main__"),           # the package itself
    ("tofmap.paper.paths",),                 # -- the reproduction --
    ("tofmap.paper.sim",),                   # the simulator, the synthetic bag
    ("tofmap.paper",),                       # experiments, evaluation, tables, studies
    ("tofmap.paper.plots",),                 # figures, explorers
    ("tofmap.paper.narrative",),             # the notebooks' shared cells (tables and figures)
    ("tofmap.paper.reproduce",),             # the `tofmap reproduce` command
)
#: Where the tool ends: rooms below this index are the tool.
TOOL_ROOMS = 13
#: Computed `import_module` calls, and why each is checked: the package's lazy attributes (the
#: names of `_SUBMODULES`, checked to be tool modules), and `io.files.need`, which imports the
#: optional third-party packages its callers name (checked to be literals outside tofmap).
COMPUTED_IMPORTS = {"tofmap": "_SUBMODULES", "tofmap.io.files": "need"}


def module_name(path: Path, lib: Path) -> str:
    parts = list(path.relative_to(lib).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def modules(lib: Path = LIB) -> dict[str, Path]:
    return {module_name(p, lib): p for p in sorted((lib / "tofmap").rglob("*.py"))}


def room(name: str) -> int:
    best, length = None, -1
    for i, prefixes in enumerate(ROOMS):
        for prefix in prefixes:
            if (name == prefix or name.startswith(prefix + ".")) and len(prefix) > length:
                best, length = i, len(prefix)
    assert best is not None, f"{name} is in no room of ROOMS"
    return best


def _resolve(node: ast.ImportFrom, name: str, is_package: bool) -> str:
    if not node.level:
        return node.module
    base = name.split(".") if is_package else name.split(".")[:-1]
    base = base[:len(base) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def imports_of(name: str, path: Path, known: set) -> list[tuple[str, int, str]]:
    """(imported tofmap module, line, how) for every import in the file, at any depth."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    is_package = path.name == "__init__.py"
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [(a.name, node.lineno, "import") for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            target = _resolve(node, name, is_package)
            subs = [f"{target}.{a.name}" for a in node.names if f"{target}.{a.name}" in known]
            # `from pkg import module` imports the module; `from module import name` the module
            found += [(s, node.lineno, "from") for s in subs] or [(target, node.lineno, "from")]
        elif (isinstance(node, ast.Call) and node.args
              and getattr(node.func, "attr", getattr(node.func, "id", None)) == "import_module"):
            arg = node.args[0]
            if isinstance(arg, ast.Constant) and isinstance(arg.value, str):
                target = arg.value
                if target.startswith("."):
                    target = _resolve(ast.ImportFrom(module=target.lstrip(".") or None,
                                                     level=len(target) - len(target.lstrip("."))),
                                      name, is_package)
                found.append((target, node.lineno, "import_module"))
            else:
                found.append(("<computed>", node.lineno, "import_module"))
    return [(t, line, how) for t, line, how in found if t == "<computed>" or t.split(".")[0] == "tofmap"]


def graph(lib: Path = LIB) -> dict[str, list[tuple[str, int, str]]]:
    mods = modules(lib)
    known = set(mods)
    out = {}
    for name, path in mods.items():
        edges = []
        for target, line, how in imports_of(name, path, known):
            if target != "<computed>":
                # a name inside a module (`from tofmap.x import f`) is the module x
                while target not in known and "." in target:
                    target = target.rsplit(".", 1)[0]
            edges.append((target, line, how))
        out[name] = edges
    return out


def violations(lib: Path = LIB) -> list[str]:
    """Every import against the layer order, every computed import not accounted for, and
    every circle, as one line each."""
    g, paths = graph(lib), modules(lib)
    bad = []
    for name, edges in g.items():
        for target, line, _how in edges:
            where = f"{paths[name].relative_to(lib)}:{line}"
            if target == "<computed>":
                if name not in COMPUTED_IMPORTS:
                    bad.append(f"{where}: import_module with a computed name")
                continue
            if target == "tofmap" or target == name:
                continue  # the package itself is imported by every submodule
            if room(target) > room(name):
                layer = "the reproduction" if room(target) >= TOOL_ROOMS > room(name) else "a higher room"
                bad.append(f"{where}: {name} imports {target} ({layer})")
    bad += [f"circle: {' -> '.join(c)}" for c in circles(g)]
    return bad


def circles(g) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan), each a circle."""
    index, low, stack, on, out, counter = {}, {}, [], set(), [], [0]
    edges = {n: sorted({t for t, _, _ in e if t in g and t != n and t != "tofmap"}) for n, e in g.items()}

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in edges[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(edges):
        if v not in index:
            visit(v)
    return out


# -- the package ------------------------------------------------------------------------------
def test_every_module_has_a_room():
    for name in modules():
        room(name)


def test_no_import_runs_against_the_layers_and_none_makes_a_circle():
    assert violations() == []


def test_the_packages_lazy_attributes_are_tool_modules():
    tree = ast.parse((LIB / "tofmap" / "__init__.py").read_text())
    names = next(ast.literal_eval(n.value) for n in tree.body if isinstance(n, ast.Assign)
                 and getattr(n.targets[0], "id", "") == COMPUTED_IMPORTS["tofmap"])
    assert names and all(room(f"tofmap.{n}") < TOOL_ROOMS for n in names)


def test_need_imports_only_third_party_packages():
    calls = []
    for path in (LIB / "tofmap").rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Call) and getattr(node.func, "id", getattr(node.func, "attr", "")) == "need":
                calls.append(node.args[0])
    assert calls and all(isinstance(a, ast.Constant) and not str(a.value).startswith("tofmap")
                         for a in calls)


def test_the_reproduce_command_is_the_only_plugin_and_lives_in_the_reproduction():
    meta = tomllib.loads((ROOT / "pyproject.toml").read_text())
    plugins = meta["project"]["entry-points"]["tofmap.commands"]
    assert plugins == {"reproduce": "tofmap.paper.reproduce"}
    assert room(plugins["reproduce"]) >= TOOL_ROOMS


def test_the_tool_works_without_the_reproduction(monkeypatch, capsys):
    """No plugin installed (a tool-only install): every tool command is there, reproduce is not."""
    import importlib.metadata

    from tofmap import cli

    monkeypatch.setattr(importlib.metadata, "entry_points", lambda group=None: [])
    parser = cli.build_parser()
    commands = parser._subparsers._group_actions[0].choices
    assert set(commands) == {"compare", "map", "bag2log", "bag2laser", "rank"}


def test_architecture_doc_lists_the_rooms_in_order():
    text = (ROOT / "docs" / "architecture.md").read_text()
    text = text[text.index("## Two layers, one rule"):]
    text = text[:text.index("\n\n", text.index("| room |"))]   # the table of rooms
    positions = [text.find(f"| `{prefixes[0]}`") for prefixes in ROOMS]
    assert all(p >= 0 for p in positions), [p[0] for p, i in zip(ROOMS, positions) if i < 0]
    assert positions == sorted(positions)


# -- the test itself ----------------------------------------------------------------------------
@pytest.fixture
def lib_copy(tmp_path):
    shutil.copytree(LIB / "tofmap", tmp_path / "tofmap",
                    ignore=shutil.ignore_patterns("__pycache__", "*.egg-info"))
    return tmp_path


def _append(path: Path, text: str) -> None:
    path.write_text(path.read_text() + text)


@pytest.mark.parametrize("added, expected", [
    # a function-level upward import from the tool into the reproduction
    ("\n\ndef _late():\n    from .paper import experiments\n    return experiments\n",
     r"tofmap\.metrics imports tofmap\.paper\.experiments \(the reproduction\)"),
    # import_module with a literal name
    ("\n\nimport importlib\n_x = importlib.import_module('tofmap.paper.sim.sonar')\n",
     r"tofmap\.metrics imports tofmap\.paper\.sim\.sonar \(the reproduction\)"),
    # within the tool, against the order
    ("\n\nfrom .io import maps\n", r"tofmap\.metrics imports tofmap\.io\.maps \(a higher room\)"),
    # a computed name nobody checks
    ("\n\nimport importlib\n_y = importlib.import_module('tofmap.' + 'paper')\n",
     r"metrics\.py:\d+: import_module with a computed name"),
])
def test_the_layer_test_fails_on_an_added_upward_import(lib_copy, added, expected):
    assert violations(lib_copy) == []
    _append(lib_copy / "tofmap" / "metrics.py", added)
    found = violations(lib_copy)
    assert any(re.search(expected, v) for v in found), found


def test_the_layer_test_fails_on_a_circle_inside_a_room(lib_copy):
    _append(lib_copy / "tofmap" / "mapping" / "arcs.py", "\n\nfrom . import atm\n")
    found = violations(lib_copy)
    assert any(v.startswith("circle:") and "tofmap.mapping.arcs" in v for v in found), found
