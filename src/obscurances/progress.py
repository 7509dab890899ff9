"""The one progress bar of the package: tqdm on stderr, drawn only when stderr is a terminal.

Long work (tracing a reference, rendering an animation) shows its rate and the time left; a
pipe or a log file gets nothing, so scripted runs stay quiet.
"""

from __future__ import annotations

import sys
from typing import TextIO

from tqdm import tqdm


def _isatty(stream: TextIO) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):  # no isatty, or a closed stream
        return False


def progress_bar(
    total: int,
    desc: str,
    unit: str,
    *,
    enabled: bool = True,
    unit_scale: bool = False,
    stream: TextIO | None = None,
) -> tqdm:
    """A tqdm bar over ``total`` ``unit`` s on ``stream`` (stderr); disabled unless ``enabled``
    and the stream is a terminal. Advance it with ``bar.update(n)`` and ``bar.close()`` it."""
    stream = stream if stream is not None else sys.stderr
    return tqdm(
        total=max(int(total), 1),
        desc=desc,
        unit=unit,
        unit_scale=unit_scale,
        file=stream,
        disable=not (enabled and _isatty(stream)),
        mininterval=0.2,
        dynamic_ncols=True,
    )
