"""``obscurances compare A.npz B.npz``: error metrics of two frames' maps (the library:
:mod:`obscurances.compare`)."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from ..compare import compare_maps, format_table, load_maps, to_json, write_figures


def add_parser(subparsers) -> argparse.ArgumentParser:
    """The ``compare`` subcommand: ``obscurances compare A.npz B.npz [--out DIR]``."""
    p = subparsers.add_parser(
        "compare",
        help="error metrics (MAE, RMSE, PSNR, SSIM, bias) of two maps.npz / reference.npz",
        description="Compare the maps of A against B over the pixels covered in both: a table "
        "per map on a terminal, JSON otherwise (or with --json); with --out also write A | B | "
        "error figures. Every error is A - B: bias = mean(A - B) is positive where A is "
        "brighter (more open, less occluded) than B.",
    )
    p.add_argument("a", metavar="A.npz", help="first frame, e.g. an SSO render's maps.npz")
    p.add_argument("b", metavar="B.npz", help="second frame, e.g. reference.npz")
    p.add_argument("--out", metavar="DIR", default=None, help="write <map>_compare.png here")
    p.add_argument("--json", action="store_true", help="print JSON on a terminal too")
    return p


def run(args: argparse.Namespace, echo: Callable[[str], None] = print) -> int:
    a = load_maps(args.a, "A")
    b = load_maps(args.b, "B")
    metrics = compare_maps(a, b)
    extra = {"a": str(args.a), "b": str(args.b)}
    for label, src in (("a_spp", a), ("b_spp", b)):
        if "spp" in src:
            extra[label] = int(np.asarray(src["spp"]))
    if args.out:
        paths = write_figures(a, b, args.out, labels=(Path(args.a).stem, Path(args.b).stem))
        extra["figures"] = [str(p) for p in paths]
    if getattr(args, "json", False) or not _isatty(sys.stdout):
        echo(to_json(metrics, **extra))
    else:
        echo(format_table(metrics) + "".join(f"\nfigure: {p}" for p in extra.get("figures", [])))
    return 0


def _isatty(stream: Any) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):
        return False
