"""``obscurances dataset``: G-buffers, SSO maps and ray-traced references over many models and
views (:func:`obscurances.dataset.run_dataset`; docs/dataset.md)."""

from __future__ import annotations

import argparse

from ..dataset.layouts import LAYOUTS


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "dataset",
        help="render and trace every sample of a manifest into a folder (on Ray when installed)",
        description="Make every sample a MANIFEST.toml names (models x frames x views x sizes x "
        "settings) that DIR does not hold yet: one <key>.npz a sample (or WebDataset tar "
        "shards) and index.jsonl. Runs on "
        "Ray when it is installed (pip install 'obscurances[dataset]'), else in this process. "
        "docs/dataset.md describes the manifest and the samples.",
    )
    p.add_argument("manifest", metavar="MANIFEST.toml", help="the dataset's manifest")
    p.add_argument("--out", required=True, metavar="DIR", help="dataset folder (made if needed)")
    p.add_argument(
        "--workers",
        type=int,
        default=None,
        metavar="N",
        help="Ray workers (one CPU each); default this machine's CPUs, or the cluster's with "
        "--address; in one process: tracing threads",
    )
    p.add_argument(
        "--address",
        default=None,
        metavar="HOST:PORT",
        help="a running Ray cluster ('auto' finds the local one); default a local Ray instance",
    )
    p.add_argument(
        "--format",
        choices=list(LAYOUTS),
        default="npz",
        help="npz: one <key>.npz a sample (default); webdataset: tar shards of --shard-samples "
        "samples, each array a <key>.<name>.npy member (webdataset, ray.data.read_webdataset)",
    )
    p.add_argument(
        "--shard-samples",
        type=int,
        default=64,
        metavar="N",
        help="samples per WebDataset shard (default 64; consecutive samples of the manifest)",
    )
    p.add_argument(
        "--no-ray",
        action="store_true",
        help="run in this process even when Ray is installed",
    )


def run(args: argparse.Namespace) -> int:
    from ..dataset import run_dataset

    summary = run_dataset(
        args.manifest,
        args.out,
        workers=args.workers,
        address=args.address,
        engine="process" if args.no_ray else "auto",
        format=args.format,
        shard_samples=args.shard_samples,
    )
    print(summary.line())
    for model, reason in summary.failures.items():
        print(f"failed: {model}: {reason}")
    return 1 if summary.failed else 0
