"""``obscurances view``: Screen Space Obscurances live in a window, every setting on a panel.

Rooms: :mod:`.app` (the window, the GL context and the frame loop: :class:`Viewer`),
:mod:`.controls` (orbit, pan, zoom and fly), :mod:`.modes` (what the window shows and the display
pass ``view.frag``), :mod:`.panel` (the ImGui panel and overlay), :mod:`.replay` (scripted runs),
:mod:`.capture` (screenshots and F12) and :mod:`.reference` (a reference frame for the compare
views). The command line's flags are
read in :mod:`obscurances.cli.view`; :class:`Viewer` takes plain arguments.

Controls: left drag orbits, middle or shift + left drag pans, the wheel zooms, the right button
held flies (mouse to look, W A S D to move, Q E down and up, shift faster); F frames the scene,
F5 reloads the shaders from disk (``OBSCURANCES_SHADER_DIR`` points at a folder that replaces the
package's), F12 writes the window and the frame's maps, P pauses ``--animate``, H hides the
panel, Esc quits. Dropping a model file on the window loads it.

Headless use (tests, screenshots): ``--frames N --screenshot FILE.png [--hide-ui]`` renders N
frames, writes what the window shows and exits; ``--replay FILE.json`` applies scripted events
(see :func:`load_replay`) at given frames.

Needs the ``viewer`` extra (``pip install 'obscurances[viewer]'``: glfw and imgui-bundle) and a
display; under a headless X server run ``xvfb-run -s '-screen 0 1280x1024x24' obscurances view``.
"""

from .app import NO_DISPLAY, Viewer
from .controls import ViewCamera, camera_from_matrices
from .modes import VIEW_DEFINES, VIEW_MODES, ViewMode
from .reference import ReferenceMaps
from .replay import load_replay

__all__ = [
    "NO_DISPLAY",
    "VIEW_DEFINES",
    "VIEW_MODES",
    "ReferenceMaps",
    "ViewCamera",
    "ViewMode",
    "Viewer",
    "camera_from_matrices",
    "load_replay",
]
