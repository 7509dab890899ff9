"""``obscurances compare A.npz B.npz``: error metrics of two frames' maps.

The parser and runner still live in :mod:`obscurances.compare` (issue 14 moves them here).
"""

from __future__ import annotations

import argparse


def add_parser(sub: argparse._SubParsersAction) -> None:
    from ..compare import add_compare_parser

    add_compare_parser(sub)


def run(args: argparse.Namespace) -> int:
    from ..compare import run_compare

    return run_compare(args)
