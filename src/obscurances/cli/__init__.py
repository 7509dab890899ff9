"""The ``obscurances`` command line: a thin shell over the package, one module per command
(:mod:`.render`, :mod:`.bench`, :mod:`.scenes`, :mod:`.reference`, :mod:`.compare`, :mod:`.view`,
:mod:`.animate`, :mod:`.dataset`), the flags they share in :mod:`.args`, the parser and the
commands' table in :mod:`.main`, and :func:`main`. Nothing outside this package reads
argparse's namespaces.
"""

from __future__ import annotations

import contextlib
import signal
import sys
import threading
import types
from collections.abc import Sequence
from typing import TYPE_CHECKING

from ..errors import (
    EXIT_INTERRUPTED,  # os and re only: imported before any interrupt handler
    EXIT_TERMINATED,
    Terminated,
    raise_terminated,
)

__all__ = ["add_scene_arguments", "build_parser", "main", "scene_and_camera", "settings_from_args"]

if TYPE_CHECKING:
    from .args import add_scene_arguments, scene_and_camera, settings_from_args
    from .main import build_parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run one command (:func:`obscurances.cli.main.main`). The commands, NumPy and moderngl
    are imported in here, after this handler is in place: a Ctrl-C at any moment, their
    imports included, prints one line and returns 130, never a traceback (issue 14)."""
    for stream in (sys.stdout, sys.stderr):  # a path that is not UTF-8 prints as \xNN escapes
        with contextlib.suppress(AttributeError, ValueError):
            stream.reconfigure(errors="backslashreplace")
    try:
        _terminate_as_exception()
        from .main import main as run

        return run(argv)
    except Terminated:
        _ignore(signal.SIGTERM)
        exec("pass", {})  # see below
        print("obscurances: terminated", file=sys.stderr)
        return EXIT_TERMINATED
    except KeyboardInterrupt:
        with contextlib.suppress(ValueError):  # from now on the process only ends
            signal.signal(signal.SIGINT, signal.SIG_IGN)
        # CPython notes an interrupt that ends a string exec (dataclasses and namedtuple build
        # their methods so, at import: run_eval_code_obj) and, under `python -m`, has the
        # process kill itself by SIGINT at exit though the interrupt was handled; a string exec
        # that ends normally clears the note (Modules/main.c, Py_RunMain).
        exec("pass", {})
        print("obscurances: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED


class _Face(types.ModuleType):
    """This package's module type: importing the submodule :mod:`.main` binds it to the
    package's attribute ``main`` (the import system does so for every submodule), which would
    hide the function :func:`main` from ``from obscurances.cli import main`` once anything
    imported ``obscurances.cli.main``; that one binding is refused, so ``main`` stays the
    function whatever was imported first (the module stays in ``sys.modules``)."""

    def __setattr__(self, name: str, value: object) -> None:
        if name == "main" and isinstance(value, types.ModuleType):
            return
        super().__setattr__(name, value)


sys.modules[__name__].__class__ = _Face


def _terminate_as_exception() -> None:
    """SIGTERM raises :class:`~obscurances.errors.Terminated` from now on (issue 23: it ended
    the process with -15 in most phases and with 130 'interrupted' while writing)."""
    if threading.current_thread() is threading.main_thread():
        with contextlib.suppress(ValueError, OSError):
            signal.signal(signal.SIGTERM, raise_terminated)


def _ignore(signum: int) -> None:
    with contextlib.suppress(ValueError, OSError):  # from now on the process only ends
        signal.signal(signum, signal.SIG_IGN)


def __getattr__(name: str):  # the shared flags and the parser, imported on first use
    if name in ("add_scene_arguments", "scene_and_camera", "settings_from_args"):
        from . import args

        return getattr(args, name)
    if name == "build_parser":
        from .main import build_parser

        return build_parser
    raise AttributeError(f"module 'obscurances.cli' has no attribute '{name}'")
