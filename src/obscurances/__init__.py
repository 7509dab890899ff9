"""Screen Space Obscurances (Sunyer, Gumbau, Chover, Sbert, 2010) on OpenGL 4.5 via moderngl.

Three frequency bands of image-space obscurances with colour bleeding, recomputed every frame
from a G-buffer. Start with :func:`render_scene` (a scene or model in, maps out) or
:func:`compute_obscurances` (your own G-buffer in).
"""

from __future__ import annotations

__version__ = "0.1.0"

from .api import compute_obscurances, frame_camera, render_scene
from .camera import Camera
from .errors import ObscuranceError
from .renderer import Maps, Renderer
from .scene import MeshPart, Scene
from .settings import BandSettings, Combine, Estimator, Pattern, SSOSettings, Transfer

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
