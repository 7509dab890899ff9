"""Shared fixtures. This is the only place tests create a GL context (through obscurances.gl).

* ``ctx``: one headless EGL context for the session; every test that uses it is checked for
  ``GL_NO_ERROR`` before and after.
* ``renderer``: a session :class:`~obscurances.Renderer` on that context.
* ``diffs``: where image comparisons write their diff images on failure (``tests/diffs``).
* ``--regenerate-goldens`` rewrites the golden images instead of comparing.
"""

from __future__ import annotations

import os
import struct
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from obscurances.gl import create_context, make_current
from obscurances.renderer import Renderer

DIFF_DIR = Path(__file__).parent / "diffs"


def pytest_addoption(parser: pytest.Parser) -> None:
    parser.addoption(
        "--regenerate-goldens",
        action="store_true",
        help="rewrite tests/golden/*.png from the current renderer",
    )


@pytest.fixture(scope="session")
def _ctx():
    ctx = create_context()
    yield ctx
    ctx.release()


@pytest.fixture
def ctx(_ctx):
    make_current(_ctx)
    assert _ctx.error == "GL_NO_ERROR"
    yield _ctx
    make_current(_ctx)
    assert _ctx.error == "GL_NO_ERROR"


@pytest.fixture(scope="session")
def _renderer(_ctx):
    return Renderer(_ctx)


@pytest.fixture
def renderer(_renderer, ctx):
    return _renderer


@pytest.fixture(scope="session")
def regenerate(request) -> bool:
    return bool(request.config.getoption("--regenerate-goldens"))


def write_diff(name: str, actual: np.ndarray, expected: np.ndarray) -> Path:
    """Write actual | expected | magnified |diff| | signed diff (128 = equal) as one PNG."""
    DIFF_DIR.mkdir(exist_ok=True)

    def rgb(a: np.ndarray) -> np.ndarray:
        a = np.asarray(a, np.float32)
        if a.ndim == 2:
            a = a[:, :, None]
        if a.shape[2] == 1:
            a = np.repeat(a, 3, axis=2)
        return a[:, :, :3]

    act, exp = rgb(actual), rgb(expected)
    if act.max() > 1.5 or exp.max() > 1.5:  # uint8 images
        act, exp = act / 255.0, exp / 255.0
    diff = act - exp
    mag = np.clip(np.abs(diff) * 10.0, 0, 1) ** 0.5
    signed = np.clip(0.5 + diff * 5.0, 0, 1)
    row = np.concatenate([np.clip(act, 0, 1), np.clip(exp, 0, 1), mag, signed], axis=1)
    path = DIFF_DIR / f"{name}.png"
    Image.fromarray(np.round(row * 255).astype(np.uint8)).save(path)
    return path


def assert_images_close(
    name: str,
    actual: np.ndarray,
    expected: np.ndarray,
    atol: float,
    max_fraction: float = 0.0,
    mask: np.ndarray | None = None,
) -> None:
    """Pass when at most ``max_fraction`` of the (masked) pixels differ by more than ``atol``
    in any channel; otherwise write a diff image and fail with the numbers."""
    a, e = np.asarray(actual, np.float64), np.asarray(expected, np.float64)
    assert a.shape == e.shape, f"{name}: shape {a.shape} != {e.shape}"
    err = np.abs(a - e)
    if err.ndim == 3:
        err = err.max(axis=2)
    sel = np.ones(err.shape, bool) if mask is None else np.asarray(mask, bool)
    bad = (err > atol) & sel
    fraction = bad.sum() / max(1, sel.sum())
    if fraction > max_fraction:
        path = write_diff(name, actual, expected)
        pytest.fail(
            f"{name}: {fraction:.4%} of pixels differ by more than {atol:g} "
            f"(allowed {max_fraction:.4%}); max error {err[sel].max():.3g}; diff: {path}"
        )


def on_terminal(*args: str, stream: str = "stdout", timeout: float = 300) -> str:
    """What ``obscurances ARGS`` writes to ``stream`` ("stdout" or "stderr") when that stream
    is a terminal (a pty 120 columns wide), as text; the command must exit 0."""
    import fcntl
    import pty
    import termios

    leader, follower = pty.openpty()
    fcntl.ioctl(follower, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 120, 0, 0))
    other = "stderr" if stream == "stdout" else "stdout"
    proc = subprocess.Popen(
        [sys.executable, "-m", "obscurances", *args],
        **{stream: follower, other: subprocess.PIPE},
        env={**os.environ, "COLUMNS": "120"},
    )
    os.close(follower)
    chunks = []
    while True:
        try:
            data = os.read(leader, 4096)
        except OSError:  # the follower side closed: the process is done
            break
        if not data:
            break
        chunks.append(data)
    proc.wait(timeout)
    os.close(leader)
    assert proc.returncode == 0, getattr(proc, other).read().decode()
    return b"".join(chunks).decode().replace("\r\n", "\n")
