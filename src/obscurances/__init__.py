"""Screen Space Obscurances (Sunyer, Gumbau, Chover, Sbert, 2010) on OpenGL 4.5 via moderngl.

Three frequency bands of image-space obscurances with colour bleeding, recomputed every frame
from a G-buffer. Start with :func:`render_scene` (a scene or model in, maps out) or
:func:`compute_obscurances` (your own G-buffer in).
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

__version__ = "0.1.0"

# The names below are imported on first use (PEP 562), so that `import obscurances` is quick
# and the command line's own handler is in place before NumPy and moderngl load: a Ctrl-C
# during those imports then ends in one line and exit status 130, not a traceback (issue 14).
_EXPORTS = {
    "compute_obscurances": "api",
    "frame_camera": "api",
    "render_scene": "api",
    "Camera": "camera",
    "ObscuranceError": "errors",
    "Maps": "maps",
    "Renderer": "renderer",
    "MeshPart": "scene",
    "Scene": "scene",
    "BandSettings": "settings",
    "Combine": "settings",
    "Estimator": "settings",
    "Pattern": "settings",
    "SSOSettings": "settings",
    "Transfer": "settings",
}
__all__ = [
    "BandSettings",
    "Camera",
    "Combine",
    "Estimator",
    "Maps",
    "MeshPart",
    "ObscuranceError",
    "Pattern",
    "Renderer",
    "SSOSettings",
    "Scene",
    "Transfer",
    "compute_obscurances",
    "frame_camera",
    "render_scene",
]

if TYPE_CHECKING:
    from .api import compute_obscurances, frame_camera, render_scene
    from .camera import Camera
    from .errors import ObscuranceError
    from .maps import Maps
    from .renderer import Renderer
    from .scene import MeshPart, Scene
    from .settings import BandSettings, Combine, Estimator, Pattern, SSOSettings, Transfer


def __getattr__(name: str):
    if name in _EXPORTS:
        value = getattr(importlib.import_module(f".{_EXPORTS[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'obscurances' has no attribute '{name}'")


def __dir__() -> list[str]:
    return sorted({*globals(), *_EXPORTS})
