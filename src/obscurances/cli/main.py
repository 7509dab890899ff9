"""The ``obscurances`` parser and its dispatch: one module of :mod:`obscurances.cli` per command,
each with ``add_parser(subparsers)`` and ``run(args) -> exit status``."""

from __future__ import annotations

import sys
import warnings
from collections.abc import Sequence

from .. import __version__
from ..errors import (
    EXIT_INTERRUPTED,
    EXIT_TERMINATED,
    EXIT_USER_ERROR,
    ObscuranceError,
    Terminated,
    TextureWarning,
    one_line,
)
from . import animate, bench, compare, dataset, reference, render, scenes, view
from .args import Parser

# In the order of `obscurances --help`. The commands import their heavy dependencies (Embree,
# matplotlib, GLFW, ImGui) only when run.
COMMANDS = {
    "render": render,
    "bench": bench,
    "scenes": scenes,
    "reference": reference,
    "compare": compare,
    "view": view,
    "animate": animate,
    "dataset": dataset,
}


def build_parser() -> Parser:
    parser = Parser(
        prog="obscurances",
        description="Screen Space Obscurances (Sunyer et al. "
        "2010): three-frequency image-space obscurances with colour bleeding.",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=Parser)
    for command in COMMANDS.values():
        command.add_parser(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run one command; a user's mistake prints one line on stderr and returns 2 (130 for an
    interrupt)."""
    args = build_parser().parse_args(argv)
    try:
        with warnings.catch_warnings():
            warnings.showwarning = _show_warning
            return COMMANDS[args.command].run(args)
    except ObscuranceError as exc:
        print(f"obscurances: error: {exc}", file=sys.stderr)
        return EXIT_USER_ERROR
    except Terminated:
        print("obscurances: terminated", file=sys.stderr)
        return EXIT_TERMINATED
    except KeyboardInterrupt:
        print("obscurances: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """The package's own warnings (an untextured part under --missing-textures warn) as one
    'obscurances: warning:' line; others as Python shows them."""
    if issubclass(category, TextureWarning):
        print(f"obscurances: warning: {one_line(str(message))}", file=sys.stderr)
    else:
        sys.stderr.write(warnings.formatwarning(message, category, filename, lineno, line))
