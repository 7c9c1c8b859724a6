"""The `tofmap` command: score your own maps with the criteria of Barshan (2008).

    tofmap compare MAP_A MAP_B [--pixel SIZE] [--method M] [--crop] [--align [--trim T]]
                   [--tau T ...] [--format table|json|csv] [--plot OUT.png]
    tofmap map READINGS.csv|LOG.yaml --method point_marking|atm|directional [--max-range M]
                   [--out MAP.csv]
    tofmap bag2log BAG [--robot NAME | --mountings FILE | --mount ID=X,Y,ANGLE ...] --out LOG.yaml
    tofmap bag2laser BAG [--robot NAME | --laser-mount X,Y,ANGLE] [--laser-delay S] --out REF.csv
    tofmap rank REF [MAP ...] [--sonar LOG [--method M ...]] [--crop] [--pixel SIZE] [--tau T]
    tofmap reproduce [--out DIR]

One module per subcommand (`compare`, `mapping`, `bag`, `laser`, `rank`), each with its `add_parser`
and `run`; `reproduce` is the reproduction's (`tofmap.paper.reproduce`), found through the
entry points of `COMMANDS_GROUP`, so that the tool imports nothing of the reproduction. Errors a user can act on (a missing or malformed file, a bad option, an input
over a limit) print one line, ``tofmap: error: FILE: problem``, on stderr and exit with
status 2, never a traceback. Every file a command writes, named or sidecar, is checked
before the work starts (`tofmap.io.files.OutputPlan`) and written atomically, so a failed
run leaves every existing file as it was.
"""
from __future__ import annotations

import argparse
import sys

from .. import __version__
from . import bag, compare, laser, mapping, rank
from .common import EXIT_ERROR, FORMATTER, limits_of
from .common import clip, guard  # bounded error lines; signals, stdout, failed imports


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (exit 2) instead of usage + error."""

    def error(self, message):
        self.exit(EXIT_ERROR, f"tofmap: error: {message} (see '{self.prog} --help')\n")


#: The entry-point group through which other packages add subcommands (`tofmap reproduce`
#: comes from the reproduction, `tofmap.paper.reproduce`, declared in pyproject.toml): each
#: entry point names a module with `add_parser(sub)`, whose parser sets `run`.
COMMANDS_GROUP = "tofmap.commands"


def _plugins() -> dict:
    """{name: entry point} of the subcommands other packages add; none is imported here."""
    from importlib.metadata import entry_points

    return {ep.name: ep for ep in sorted(entry_points(group=COMMANDS_GROUP), key=lambda e: e.name)}


def _command_word(argv) -> str | None:
    """The subcommand named on the command line (its first word that is not an option)."""
    return next((a for a in argv if not a.startswith("-")), None)


def build_parser(argv=None) -> argparse.ArgumentParser:
    """The `tofmap` parser. A plugin's module is imported only when its subcommand is the one
    run (``tofmap reproduce`` imports the reproduction; ``tofmap compare`` does not): the
    others get a placeholder that names them in ``--help``."""
    parser = _Parser(prog="tofmap", formatter_class=FORMATTER,
                     description="Objective error criteria for point maps (Barshan, Sensors 2008).",
                     epilog="example: tofmap compare sonar.ply laser.ply --pixel 0.01")
    parser.add_argument("--version", action="version", version=f"tofmap {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    for command in (compare, mapping, bag, laser, rank):
        command.add_parser(sub)
    chosen = _command_word(sys.argv[1:] if argv is None else argv)
    for name, ep in _plugins().items():
        try:
            if name == chosen:
                ep.load().add_parser(sub)
                continue
        except ImportError:  # a plugin whose package is absent or broken: the tool works on
            continue
        sub.add_parser(name, help=f"(from {ep.value.split('.')[0]}: see 'tofmap {name} --help')")
    return parser


# -- entry point -----------------------------------------------------------------------
def _one_line(exc) -> str:
    from ..io.files import shown

    if isinstance(exc, MemoryError):
        text = ("out of memory: the input is too large for this machine (the --max-* limits bound "
                "what one input may cost; lower them, or use a smaller input)")
    elif isinstance(exc, OSError) and exc.filename:  # raised by the OS, not by tofmap
        text = f"{exc.filename}: {exc.strerror or exc}"
    else:
        text = str(exc) or type(exc).__name__
    # one line, whatever the library's message held; bytes from files printed escaped
    return clip(shown(" ".join(text.split())))


def _warning_lines(caught) -> list[str]:
    """The library's own warnings (`InputWarning`), once each, as one line each; numpy's and
    Pillow's warnings are not for the user of a command."""
    from ..io.files import shown
    from ..validation import InputWarning

    lines = []
    for w in caught:
        if issubclass(w.category, InputWarning):
            kind = "note" if w.category.__name__ == "Note" else "warning"
            line = f"tofmap: {kind}: {shown(' '.join(str(w.message).split()))}"
            if line not in lines:
                lines.append(line)
    return lines


def main(argv=None) -> int:
    """Run the `tofmap` command with `argv` (default: sys.argv[1:]); return the exit status.

    Exit 0 on success (the library's warnings on stderr, one line each), 2 with one line
    ``tofmap: error: FILE: problem`` on any input problem (nothing else on stderr, no
    traceback), 130 when interrupted."""
    import warnings

    from ..io import limits
    from ..progress import silenced

    parser = build_parser(argv)
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help, --version, usage errors (already printed)
        return int(exc.code or 0) if isinstance(exc.code, int) else EXIT_ERROR
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            with limits(**limits_of(args)), silenced(getattr(args, "quiet", False)):
                status = args.run(args)
        except (ValueError, OSError, MemoryError) as exc:  # FileNotFoundError is an OSError
            print(f"tofmap: error: {_one_line(exc)}", file=sys.stderr)
            return EXIT_ERROR
        except KeyboardInterrupt:
            print("tofmap: interrupted", file=sys.stderr)
            return 130
    for line in _warning_lines(caught):
        print(line, file=sys.stderr)
    return status


main = guard(main)  # hook: tofmap.cli.common.guard


__all__ = ["main", "build_parser"]
