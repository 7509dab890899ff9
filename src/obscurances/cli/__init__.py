"""The ``obscurances`` command line: a thin shell over the package, one module per command
(:mod:`.render`, :mod:`.bench`, :mod:`.scenes`, :mod:`.reference`, :mod:`.compare`, :mod:`.view`,
:mod:`.animate`), the flags they share in :mod:`.args`, and :func:`main`. Nothing outside this
package reads argparse's namespaces.
"""

from .args import add_scene_arguments, scene_and_camera, settings_from_args
from .main import build_parser, main

__all__ = ["add_scene_arguments", "build_parser", "main", "scene_and_camera", "settings_from_args"]
