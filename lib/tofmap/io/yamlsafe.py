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

from ..validation import FormatError, clip
from .files import existing, need, read_text_file, shown


#: Values that the aliases (``*name``) of a YAML document may add to it once expanded: a
#: 576-byte file can alias 1e8 strings (a "billion laughs"), which cost gigabytes once
#: walked or printed. A manifest or a map's YAML holds a few dozen values and needs no alias.
YAML_VALUES = 100_000
#: Largest YAML file read, bytes: 4 MiB. A manifest or a map's YAML is under a kilobyte, a
#: ROS 2 bag's metadata.yaml tens of kilobytes; YAML parses at about a megabyte a second.
YAML_BYTES = 4 * 1024**2


def _yaml_expansion(node):
    """(values `node` stands for once every alias is expanded, distinct nodes), counted on
    the composed graph, each node once (by identity), without expanding anything; None for a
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
            sizes[key] = total  # (an exact integer, however large)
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
    return sizes[id(node)], len(sizes)


def load_yaml(text: str, path, what: str = "YAML file"):
    """The value of a YAML document, read safely (`yaml.SafeLoader`: no Python objects), its
    aliases counted on the composed graph before anything is built from it: a document whose
    aliases would add more than `YAML_VALUES` values, or that refers to itself, is a
    FormatError naming `path`.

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
    tofmap.errors.FormatError: bomb.yaml: its aliases expand it by 123,456,770 values, more than 100,000 ...
    """
    yaml = need("yaml", path)
    # libyaml's parser when PyYAML has it (five times faster), with the same safe constructor
    loader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)(text)
    try:
        node = loader.get_single_node()
        if node is None:
            return None
        counts = _yaml_expansion(node)
        if counts is None:
            raise FormatError(f"{shown(path)}: not a readable {what} (an alias refers to the value "
                              "that holds it)")
        added = counts[0] - counts[1]
        if added > YAML_VALUES:
            shown_added = f"{added:,}" if added < 10**15 else f"about 1e{len(str(added)) - 1}"
            raise FormatError(f"{shown(path)}: its aliases expand it by {shown_added} values, more "
                              f"than {YAML_VALUES:,} (a YAML bomb?); not read")
        return loader.construct_document(node)
    except (yaml.YAMLError, RecursionError, ValueError, TypeError, OverflowError) as exc:
        if isinstance(exc, FormatError):
            raise
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise FormatError(f"{shown(path)}: not a readable {what} ({shown(clip(first))})") from None
    finally:
        loader.dispose()


def read_yaml(path, what: str = "YAML file") -> dict:
    """A YAML file that must hold a mapping, read safely (`load_yaml`: no Python objects, no
    alias bombs, at most `YAML_BYTES`); errors name the file.

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     _ = (Path(tmp) / "m.yaml").write_text("image: m.pgm\\nresolution: 0.05\\n")
    ...     read_yaml(Path(tmp) / "m.yaml")
    {'image': 'm.pgm', 'resolution': 0.05}
    """
    path = Path(path)
    need("yaml", path)
    size = existing(path).stat().st_size
    if size > YAML_BYTES:
        raise FormatError(f"{shown(path)}: {size / 1e6:.1f} MB, more than the {YAML_BYTES / 1e6:.1f} "
                          f"MB a {what} may hold; not read")
    meta = load_yaml(read_text_file(path), path, what)
    if meta is None:
        raise FormatError(f"{shown(path)}: the file is empty")
    if not isinstance(meta, dict):
        raise FormatError(f"{shown(path)}: expected a {what} holding a mapping, got "
                          f"{type(meta).__name__}")
    return meta


__all__ = ["YAML_VALUES", "YAML_BYTES", "load_yaml", "read_yaml"]
