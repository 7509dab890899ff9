"""Bit-identity check for refactors: every built-in scene rendered through the command line with
settings frozen in a file, and the SHA-256 of every array it writes.

    python benchmarks/bitident.py --record benchmarks/bitident/hashes.json   # before a change
    python benchmarks/bitident.py --check benchmarks/bitident/hashes.json    # after it

The settings come from ``benchmarks/bitident/settings.toml`` (``SSOSettings()`` of the commit the
baseline was recorded at, f9b8da4, written by ``--freeze``), so a later change of the defaults
does not count as a difference; the ``settings`` array (their JSON) is compared on the frozen
keys only, since settings added later appear in it with their defaults. To record against an
older commit: ``git worktree add ../base REV`` and run ``--record`` with
``PYTHONPATH=../base/src`` (the renders run in subprocesses that inherit it).

Besides ``render`` of every scene: one ``render --frames 3`` (temporal
accumulation), one ``reference`` (16 rays per pixel) and one ``animate`` into PNG frames, whose
pixels are hashed. A run is a few tens of seconds on llvmpipe.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
from PIL import Image

HERE = Path(__file__).resolve().parent / "bitident"
SETTINGS = HERE / "settings.toml"
SIZE = "160x120"


def _run(*args: str) -> None:
    subprocess.run([sys.executable, "-m", "obscurances", *args], check=True, capture_output=True)


def _frozen_keys(data, frozen):
    """``data`` with only the keys ``frozen`` has (recursively): settings added after the
    baseline keep their defaults and do not count as a difference."""
    if isinstance(data, dict) and isinstance(frozen, dict):
        return {k: _frozen_keys(data[k], frozen[k]) for k in frozen if k in data}
    return data


def _hash(name: str, array: np.ndarray) -> str:
    if name == "settings":  # the settings as JSON: compared on the frozen keys
        frozen = json.loads((HERE / "settings.json").read_text())
        text = json.dumps(_frozen_keys(json.loads(str(array)), frozen), sort_keys=True)
        return hashlib.sha256(text.encode()).hexdigest()
    return hashlib.sha256(np.ascontiguousarray(array).tobytes()).hexdigest()


def _npz_hashes(path: Path) -> dict[str, str]:
    with np.load(path) as data:
        return {k: _hash(k, data[k]) for k in sorted(data.files)}


def _scenes() -> list[str]:
    from obscurances import builtin

    return list(builtin.names())


def record() -> dict[str, dict[str, str]]:
    """Hashes of every run, keyed by a label of the run."""
    common = ["--size", SIZE, "--settings", str(SETTINGS)]
    out: dict[str, dict[str, str]] = {}
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        for name in _scenes():
            _run("render", name, *common, "--out", str(root / name))
            out[f"render {name}"] = _npz_hashes(root / name / "maps.npz")
        _run("render", "default", *common, "--frames", "3", "--temporal", "--out", str(root / "t"))
        out["render default --frames 3 --temporal"] = _npz_hashes(root / "t" / "maps.npz")
        _run("reference", "cornell", *common, "--spp", "16", "--out", str(root / "ref"))
        out["reference cornell --spp 16"] = _npz_hashes(root / "ref" / "reference.npz")
        frames = root / "anim"
        _run("animate", "slide", *common, "--frames", "3", "--out", str(frames) + "/")
        out["animate slide --frames 3"] = {
            p.name: hashlib.sha256(np.asarray(Image.open(p)).tobytes()).hexdigest()
            for p in sorted(frames.glob("*.png"))
        }
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    g = p.add_mutually_exclusive_group(required=True)
    g.add_argument("--freeze", action="store_true", help="write settings.toml from SSOSettings()")
    g.add_argument("--record", metavar="JSON", help="write the hashes")
    g.add_argument("--check", metavar="JSON", help="compare with recorded hashes")
    args = p.parse_args(argv)
    if args.freeze:
        from obscurances.settings import SSOSettings
        from obscurances.settings_io import save_settings

        HERE.mkdir(exist_ok=True)
        save_settings(SSOSettings(), SETTINGS)
        (HERE / "settings.json").write_text(json.dumps(SSOSettings().to_dict(), indent=2) + "\n")
        return 0
    hashes = record()
    if args.record:
        Path(args.record).write_text(json.dumps(hashes, indent=1, sort_keys=True) + "\n")
        print(
            f"{sum(len(v) for v in hashes.values())} arrays in {len(hashes)} runs -> {args.record}"
        )
        return 0
    want = json.loads(Path(args.check).read_text())
    bad = [
        f"{run}: {k}"
        for run in sorted(set(want) | set(hashes))
        for k in sorted(set(want.get(run, {})) | set(hashes.get(run, {})))
        if want.get(run, {}).get(k) != hashes.get(run, {}).get(k)
    ]
    for line in bad:
        print("differs:", line)
    n = sum(len(v) for v in want.values())
    print(f"{n - len(bad)} of {n} arrays bit-identical" if bad else f"all {n} arrays bit-identical")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
