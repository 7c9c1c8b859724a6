"""YAML read safely: no Python objects, and no alias bombs.

A manifest, a ROS map's YAML or a ROS 2 bag's ``metadata.yaml`` is a few dozen values; YAML
lets a small file stand for a huge value through aliases (``*name``): 576 bytes can alias
1e8 strings, which cost gigabytes and minutes once walked, compared or printed. So the
document is composed first (a graph in which an alias is one node, whatever it stands for),
its expanded size counted on that graph, and only a document within `YAML_VALUES` values is
built (`load_yaml`, `read_yaml`).
"""
from __future__ import annotations

from pathlib import Path

from .files import need, read_text_file, shown


#: Values a YAML document may expand to through its aliases (``*name``): a 576-byte file
#: can alias 1e8 strings (a "billion laughs"), which cost gigabytes once walked or printed.
#: A manifest or a map's YAML holds a few dozen values and needs no alias at all.
YAML_VALUES = 100_000


def _yaml_expansion(node, bound: int):
    """The values `node` stands for once every alias is expanded, counted on the composed
    graph (each node once, by identity) without expanding it; stops past `bound`. None for a
    document that refers to itself (``&a [*a]``), which has no finite expansion."""
    sizes, busy, stack = {}, set(), [(node, False)]
    while stack:
        here, done = stack.pop()
        key = id(here)
        if done:
            busy.discard(key)
            children = here.value if isinstance(here.value, list) else []
            total = 1
            for child in children:
                for c in (child if isinstance(child, tuple) else (child,)):
                    total += sizes[id(c)]
            sizes[key] = min(total, bound + 1)
            continue
        if key in sizes:
            continue
        if key in busy:
            return None
        busy.add(key)
        stack.append((here, True))
        if isinstance(here.value, list):
            for child in here.value:
                for c in (child if isinstance(child, tuple) else (child,)):
                    if id(c) not in sizes:
                        if id(c) in busy:
                            return None
                        stack.append((c, False))
    return sizes[id(node)]


def load_yaml(text: str, path, what: str = "YAML file"):
    """The value of a YAML document, read safely (`yaml.SafeLoader`: no Python objects), its
    aliases counted on the composed graph before anything is built from it: a document that
    would expand past `YAML_VALUES` values, or refers to itself, is a FormatError naming
    `path`.

    Examples
    --------
    >>> load_yaml("a: &x [1, 2]\\nb: *x\\n", "ok.yaml")
    {'a': [1, 2], 'b': [1, 2]}
    >>> bomb = "a: &a [x, x, x, x, x, x, x, x, x, x]\\n" + "".join(
    ...     f"{k}: &{k} [*{j}, *{j}, *{j}, *{j}, *{j}, *{j}, *{j}, *{j}, *{j}, *{j}]\\n"
    ...     for j, k in zip("abcdefg", "bcdefgh"))
    >>> load_yaml(bomb, "bomb.yaml")
    Traceback (most recent call last):
        ...
    tofmap.validation.FormatError: bomb.yaml: its aliases expand to more than 100,000 values ...
    """
    from ..validation import FormatError

    yaml = need("yaml", path)
    loader = yaml.SafeLoader(text)
    try:
        node = loader.get_single_node()
        if node is None:
            return None
        size = _yaml_expansion(node, YAML_VALUES)
        if size is None:
            raise FormatError(f"{shown(path)}: not a readable {what} (an alias refers to the value "
                              "that holds it)")
        if size > YAML_VALUES:
            raise FormatError(f"{shown(path)}: its aliases expand to more than {YAML_VALUES:,} "
                              f"values (a YAML bomb?); not read")
        return loader.construct_document(node)
    except (yaml.YAMLError, RecursionError, ValueError, TypeError, OverflowError) as exc:
        if isinstance(exc, FormatError):
            raise
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        from ..validation import brief

        raise FormatError(f"{shown(path)}: not a readable {what} ({shown(brief(first)[1:-1])})") from None
    finally:
        loader.dispose()


def read_yaml(path, what: str = "YAML file") -> dict:
    """A YAML file that must hold a mapping, read safely (`load_yaml`: no Python objects, no
    alias bombs); errors name the file."""
    from ..validation import FormatError

    path = Path(path)
    need("yaml", path)
    meta = load_yaml(read_text_file(path), path, what)
    if meta is None:
        raise FormatError(f"{shown(path)}: the file is empty")
    if not isinstance(meta, dict):
        raise FormatError(f"{shown(path)}: expected a {what} holding a mapping, got "
                          f"{type(meta).__name__}")
    return meta


__all__ = ["YAML_VALUES", "load_yaml", "read_yaml"]
