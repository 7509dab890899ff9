"""Golden images of the built-in scenes, pinned to Mesa llvmpipe.

Tolerance: a pixel differs when any channel is more than 3/255 off; at most 0.5 % of pixels may
differ (rasterisation ties and fp16 rounding on other Mesa versions). On another GL renderer the
images are still rendered but not compared, since sampling on a GPU is bit-different.
Regenerate with ``pytest --regenerate-goldens`` after an intended change, and say why in the
commit.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from obscurances import SSOSettings, render_scene
from obscurances.output import images

from .conftest import assert_images_close

GOLDEN = Path(__file__).parent / "golden"
SIZE = (160, 120)
CASES = {"default": "final", "wall": "obscurance", "cornell": "bleeding", "city": "final"}


@pytest.mark.parametrize("scene", sorted(CASES))
def test_golden_image(renderer, regenerate, scene):
    key = CASES[scene]
    maps = render_scene(scene, size=SIZE, settings=SSOSettings(seed=0), renderer=renderer)
    actual = images(maps)[key]
    path = GOLDEN / f"{scene}_{key}.png"
    if regenerate:
        GOLDEN.mkdir(exist_ok=True)
        Image.fromarray(actual).save(path)
        pytest.skip(f"regenerated {path.name}")
    if "llvmpipe" not in renderer.ctx.info["GL_RENDERER"]:
        pytest.skip(f"goldens are pinned to llvmpipe, this is {renderer.ctx.info['GL_RENDERER']}")
    assert path.exists(), f"{path} is missing: run pytest --regenerate-goldens"
    expected = np.asarray(Image.open(path))
    assert_images_close(f"golden_{scene}_{key}", actual, expected, 3, 0.005)
