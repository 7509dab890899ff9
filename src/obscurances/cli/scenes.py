"""``obscurances scenes``: the built-in scenes, one a line."""

from __future__ import annotations

import argparse


def add_parser(sub: argparse._SubParsersAction) -> None:
    sub.add_parser("scenes", help="list the built-in scenes")


def run(args: argparse.Namespace) -> int:
    from .. import builtin

    for name in builtin.names():
        print(f"{name:10s} {builtin.describe(name)}")
    return 0
