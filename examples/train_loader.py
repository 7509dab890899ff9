"""Train a small network on an ``obscurances dataset`` folder through a PyTorch DataLoader.

    pip install torch==2.13.0 'obscurances[learn]'      # CPU torch (see docs/dataset.md)
    obscurances dataset manifest.toml --out data/
    python examples/train_loader.py data/ --epochs 5 --batch 4 --workers 2

The DataLoader example of docs/dataset.md, run: :class:`obscurances.dataset.SampleFolder` is a
map-style dataset (``len`` and indexing) over the folder's samples, ``.npz`` files or WebDataset
shards alike; the loader batches its dicts of arrays into dicts of tensors, (B, H, W, C) and
(B, H, W). A tiny convolutional network learns the ray-traced obscurance (``ref_obscurance``)
from the G-buffer (position, normal, albedo: 9 channels) with an L1 loss over covered pixels.
Prints one JSON line: the samples, the batch shapes and the mean loss of every epoch.
Every size must match within a batch (one ``sizes`` entry in the manifest, or --batch 1).
"""

from __future__ import annotations

import argparse
import json
import sys

import torch
from torch.utils.data import DataLoader

from obscurances.dataset import SampleFolder
from obscurances.errors import ObscuranceError

NAMES = ["position", "normal", "albedo", "mask", "ref_obscurance"]


def network() -> torch.nn.Module:
    return torch.nn.Sequential(
        torch.nn.Conv2d(9, 16, 3, padding=1),
        torch.nn.ReLU(),
        torch.nn.Conv2d(16, 1, 3, padding=1),
    )


def train(folder: str, epochs: int, batch: int, workers: int, seed: int) -> dict:
    torch.manual_seed(seed)
    data = SampleFolder(folder, names=NAMES)
    loader = DataLoader(
        data,
        batch_size=batch,
        shuffle=True,
        num_workers=workers,
        persistent_workers=workers > 0,  # started once, not once an epoch
        generator=torch.Generator().manual_seed(seed),
    )
    net = network()
    opt = torch.optim.Adam(net.parameters(), lr=1e-2)
    losses, shapes = [], {}
    for _ in range(epochs):
        total, count = 0.0, 0
        for b in loader:
            x = torch.cat([b["position"], b["normal"], b["albedo"]], dim=-1)
            x = x.permute(0, 3, 1, 2)  # (B, 9, H, W)
            y = b["ref_obscurance"][:, None]  # (B, 1, H, W)
            m = b["mask"][:, None]
            shapes = {"x": list(x.shape), "y": list(y.shape)}
            pred = torch.sigmoid(net(x))
            loss = ((pred - y).abs() * m).sum() / m.sum().clamp(min=1.0)
            opt.zero_grad()
            loss.backward()
            opt.step()
            total, count = total + float(loss), count + 1
        losses.append(total / max(count, 1))
    return {
        "samples": len(data),
        "batches_per_epoch": len(loader),
        "shapes": shapes,
        "losses": losses,
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("data", help="a folder written by 'obscurances dataset'")
    p.add_argument("--epochs", type=int, default=5)
    p.add_argument("--batch", type=int, default=4)
    p.add_argument("--workers", type=int, default=2, help="DataLoader worker processes")
    p.add_argument("--seed", type=int, default=0)
    a = p.parse_args(argv)
    torch.set_num_threads(1)  # the loader's workers and the dataset run beside it
    try:
        result = train(a.data, a.epochs, a.batch, a.workers, a.seed)
    except ObscuranceError as exc:  # not a dataset folder, an array it does not hold
        print(f"train_loader.py: error: {exc}", file=sys.stderr)
        return 2
    print(json.dumps(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
