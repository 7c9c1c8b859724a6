"""Every public function and class of the tool has a runnable example in its docstring.

The promise (docs/architecture.md): a numpydoc ``Examples`` section with ``>>>`` doctests,
which ``pytest --doctest-modules lib/tofmap`` runs. This test checks that the examples exist;
running them is the doctest run's job. What is checked:

- the modules: every module of the tool under lib/tofmap, read from the files (a new module is
  checked without being listed here), but the reproduction (`tofmap.paper` and its
  submodules), ``python -m tofmap`` (`tofmap.__main__`) and the command line (`tofmap.cli`
  and its submodules), whose examples are the README's command lines, which
  tests/project/test_readme.py runs;
- in each module, its public functions and classes: the names of its ``__all__``, or without
  one the names that do not start with ``_``, defined in that module (a name a module imports
  is checked where it is defined); exception and warning classes are exempt;
- a function or class needs a ``>>>`` line in its own docstring;
- each public method of such a class (defined in the class, not starting with ``_``, not a
  property) needs one in its own docstring, or a call ``.name(`` in the class's examples.
"""
from __future__ import annotations

import functools
import importlib
import inspect
import re
import types

import pytest

from tests.helpers import ROOT

LIB = ROOT / "lib"

#: Not the tool's library API: the reproduction, ``python -m tofmap``, and the command line
#: (its examples are the README's command lines, run by tests/project/test_readme.py).
EXEMPT = ("tofmap.paper", "tofmap.__main__", "tofmap.cli")

EXAMPLE = re.compile(r"^\s*>>>", re.M)


def module_names() -> list[str]:
    """Every module of the package, from the files under lib/tofmap."""
    names = []
    for path in sorted((LIB / "tofmap").rglob("*.py")):
        parts = list(path.relative_to(LIB).with_suffix("").parts)
        names.append(".".join(parts[:-1] if parts[-1] == "__init__" else parts))
    return names


def exempt(name: str) -> bool:
    return any(name == e or name.startswith(e + ".") for e in EXEMPT)


#: The tool's modules whose examples this test checks.
TOOL = [name for name in module_names() if not exempt(name)]


def public(module: types.ModuleType):
    """(name, object) of the module's public functions and classes defined in it."""
    names = getattr(module, "__all__", None)
    if names is None:
        names = [n for n in vars(module) if not n.startswith("_")]
    for name in names:
        obj = getattr(module, name)
        if not (inspect.isclass(obj) or inspect.isroutine(obj)):
            continue  # data: constants, tables, registries
        if getattr(obj, "__module__", None) != module.__name__:
            continue  # imported: checked where it is defined
        if inspect.isclass(obj) and issubclass(obj, (BaseException, Warning)):
            continue
        yield name, obj


def methods(cls: type):
    """(name, function) of the public methods defined in the class (properties excluded)."""
    for name, raw in vars(cls).items():
        if name.startswith("_") or isinstance(raw, (property, functools.cached_property)):
            continue
        func = raw.__func__ if isinstance(raw, (staticmethod, classmethod)) else raw
        if inspect.isroutine(func):
            yield name, func


def example_code(doc: str | None) -> str:
    """The code of a docstring's examples: its ``>>>`` and ``...`` lines."""
    lines = (line.strip() for line in (doc or "").splitlines())
    return "\n".join(line for line in lines if line.startswith((">>>", "...")))


def missing_examples(module: types.ModuleType) -> list[str]:
    """The public functions, classes ("Name") and methods ("Name.method") of `module` that no
    example shows."""
    missing = []
    for name, obj in public(module):
        if not EXAMPLE.search(obj.__doc__ or ""):
            missing.append(name)
        if inspect.isclass(obj):
            calls = example_code(obj.__doc__)
            missing += [f"{name}.{m}" for m, func in methods(obj)
                        if not EXAMPLE.search(func.__doc__ or "") and f".{m}(" not in calls]
    return missing


@pytest.mark.parametrize("name", TOOL)
def test_every_public_function_has_an_example(name):
    missing = missing_examples(importlib.import_module(name))
    assert not missing, (f"{name}: no `>>>` example shows {', '.join(missing)}; add a numpydoc "
                         "Examples section (a method may instead be called in its class's)")


SYNTHETIC = '''
from os.path import join          # imported: not this module's


def twice(x):
    """Twice x.

    Examples
    --------
    >>> twice(2)
    4
    """
    return 2 * x


def thrice(x):
    """Three times x, with no example."""
    return 3 * x


def _helper():
    return None


class NoInput(ValueError):
    """An exception: exempt."""


class Box:
    """A box.

    Examples
    --------
    >>> Box().used()
    1
    """

    def used(self):
        return 1

    def shown(self):
        """Shown by its own example.

        >>> Box().shown()
        2
        """
        return 2

    def unused(self):
        return 3

    @property
    def size(self):
        return 0

    @staticmethod
    def make():
        return Box()

    def _private(self):
        return 4
'''


def synthetic_module(source: str, all_=None) -> types.ModuleType:
    module = types.ModuleType("tofmap.synthetic")
    exec(compile(source, "<tofmap.synthetic>", "exec"), module.__dict__)
    if all_ is not None:
        module.__all__ = all_
    return module


def test_the_check_finds_a_function_without_an_example():
    one = synthetic_module('def thrice(x):\n    """Three times x."""\n    return 3 * x\n')
    assert missing_examples(one) == ["thrice"]
    assert missing_examples(synthetic_module(SYNTHETIC)) == ["thrice", "Box.unused", "Box.make"]
    # with __all__, only the names it lists are public
    assert missing_examples(synthetic_module(SYNTHETIC, ["twice", "Box"])) == ["Box.unused",
                                                                              "Box.make"]
    assert missing_examples(synthetic_module(SYNTHETIC, ["twice", "NoInput", "join"])) == []
