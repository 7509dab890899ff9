"""Optional dependencies: one line naming the extra to install when one is missing.

The core install (``pip install obscurances``) renders and writes maps; the extras add the rest:

==========  =======================================  ==========================================
extra       packages                                 for
==========  =======================================  ==========================================
reference   embreex, scikit-image, matplotlib        ``reference``, ``compare`` (SSIM, figures)
viewer      glfw, imgui-bundle                       ``view``
video       imageio, imageio-ffmpeg                  ``animate`` to MP4
dataset     ray[default]                             ``dataset`` on Ray (else in one process)
==========  =======================================  ==========================================

Call :func:`require` where a feature first needs its module, instead of a bare import.
"""

from __future__ import annotations

import importlib
from types import ModuleType

from .errors import ObscuranceError

#: The PyPI package that provides an importable top-level module, for the message.
PACKAGES = {
    "embreex": "embreex",
    "skimage": "scikit-image",
    "matplotlib": "matplotlib",
    "glfw": "glfw",
    "imgui_bundle": "imgui-bundle",
    "imageio": "imageio",
    "imageio_ffmpeg": "imageio-ffmpeg",
}


def require(module: str, extra: str, what: str) -> ModuleType:
    """``importlib.import_module(module)``, or an :class:`ObscuranceError` naming the package and
    the extra: "``what`` needs scikit-image, which is not installed", "pip install
    'obscurances[reference]'"."""
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        top = module.split(".")[0]
        missing = (exc.name or top).split(".")[0]
        package = PACKAGES.get(missing, missing)
        raise ObscuranceError(
            f"{what} needs {package}, which is not installed",
            f"install the '{extra}' extra: pip install 'obscurances[{extra}]'",
        ) from None
