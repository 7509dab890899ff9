"""Screen Space Obscurances in a Jupyter notebook, on a machine with or without a display.

Rooms: :mod:`.widget` (:class:`Viewer`, the live viewer: an anywidget whose frames the kernel
renders headless through EGL and the cell shows; drags orbit, pan and zoom), :mod:`.session`
(:class:`LiveSession`: the camera, settings and view the user steers, and the worker thread that
renders the newest request only), :mod:`.form` (every setting's control, made from its
declaration). ``widget.js`` and ``widget.css`` are the browser side.

A frame's maps show themselves without this package: a :class:`~obscurances.maps.Maps` in a cell
is its panel, ``maps.show("mid")`` one map with its colour scale, and
:func:`obscurances.compare.compare` the A | B | error figure.

Needs the ``notebook`` extra (``pip install 'obscurances[notebook]'``: anywidget); no display.
"""

from .session import Frame, LiveSession, ReferenceFrame
from .widget import Viewer

__all__ = ["Frame", "LiveSession", "ReferenceFrame", "Viewer"]
