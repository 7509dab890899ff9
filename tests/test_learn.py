"""Training on the datasets (issue 24): the PyTorch DataLoader example of docs/dataset.md
(examples/train_loader.py) run for real, as a user runs it, on a small dataset.

torch is the ``learn`` extra (``pip install torch==2.13.0``: the CPU build); the tests skip with
the reason when it is absent.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from obscurances.dataset import run_dataset

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "train_loader.py"
TORCH = "torch is not installed (pip install torch==2.13.0, the CPU build; the learn extra)"
SMALL = """
spp = 8
sizes = ["64x48"]
holds = ["gbuffer", "reference"]
[[models]]
builtin = "cornell"
[[models]]
builtin = "bump"
[[views]]
kind = "orbit"
count = 3
"""


@pytest.fixture(scope="module")
def small_dataset(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("learn")
    (folder / "m.toml").write_text(SMALL)
    summary = run_dataset(folder / "m.toml", folder / "data", engine="process", progress=False)
    assert summary.written == 6
    return folder / "data"


def test_the_dataloader_example_trains_on_a_small_dataset(small_dataset):
    pytest.importorskip("torch", reason=TORCH)
    args = ["--epochs", "8", "--batch", "2", "--workers", "2", "--seed", "1"]
    r = subprocess.run(
        [sys.executable, str(EXAMPLE), str(small_dataset), *args],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.returncode == 0, r.stderr[-2000:]
    out = json.loads(r.stdout.strip().splitlines()[-1])
    assert (out["samples"], out["batches_per_epoch"]) == (6, 3)
    assert out["shapes"] == {"x": [2, 9, 48, 64], "y": [2, 1, 48, 64]}
    losses = out["losses"]
    assert len(losses) == 8 and all(np.isfinite(losses))
    assert losses[-1] < 0.8 * losses[0]  # it learns: the L1 loss falls by a fifth at least


def test_the_example_names_a_folder_that_is_not_a_dataset(tmp_path):
    pytest.importorskip("torch", reason=TORCH)
    r = subprocess.run(
        [sys.executable, str(EXAMPLE), str(tmp_path)], capture_output=True, text=True, timeout=300
    )
    assert r.returncode == 2
    assert r.stderr.count("\n") == 1 and "has no index.jsonl" in r.stderr
