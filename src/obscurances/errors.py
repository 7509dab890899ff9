"""User-facing errors.

Every mistake a user can make (a missing model, an impossible size, no GL driver...) is raised as
:class:`ObscuranceError` with one sentence naming the problem and the fix. The CLI prints that
sentence on one stderr line and exits with :data:`EXIT_USER_ERROR`; library users catch it.
"""

from __future__ import annotations

import os
import re

EXIT_USER_ERROR = 2
EXIT_INTERRUPTED = 130

# A message stays one readable line whatever it quotes: control characters are escaped, a run
# of more than RUN_LIMIT characters without a space (a 100 MB TOML string, a long token) keeps
# its two ends, and the whole text is cut at LINE_LIMIT.
RUN_LIMIT = 120
LINE_LIMIT = 480
_CONTROL = {c: f"\\x{c:02x}" for c in range(32)} | {10: "\\n", 13: "\\r", 9: "\\t", 127: "\\x7f"}
_LONG_RUN = re.compile(rf"\S{{{RUN_LIMIT + 1},}}")


def one_line(text: str) -> str:
    """``text`` as one bounded line (see :data:`RUN_LIMIT`, :data:`LINE_LIMIT`)."""
    text = str(text)
    if len(text) > 16 * LINE_LIMIT:  # cut a huge text before scanning it
        text = f"{text[: 8 * LINE_LIMIT]} {text[-LINE_LIMIT:]}"
    text = text.translate(_CONTROL)
    text = _LONG_RUN.sub(lambda m: f"{m.group()[: RUN_LIMIT // 2]}...{m.group()[-40:]}", text)
    return text if len(text) <= LINE_LIMIT else text[: LINE_LIMIT - 3] + "..."


def display(path: str | os.PathLike) -> str:
    """A path as printable text: bytes that are not UTF-8 (kept by Python as surrogates) become
    ``\\xNN`` escapes, so a message shows the name and can always be printed."""
    text = os.fsdecode(os.fspath(path))
    return text.encode("utf-8", "surrogateescape").decode("utf-8", "backslashreplace")


class ObscuranceError(Exception):
    """A problem with the user's input or environment, with the fix in the message.

    The message is always one line (:func:`one_line`), whatever the problem quotes.
    """

    def __init__(self, problem: str, fix: str | None = None):
        self.problem = one_line(display(problem))
        self.fix = one_line(display(fix)) if fix else fix
        text = self.problem if not self.fix else f"{self.problem}; {self.fix}"
        super().__init__(one_line(text))


class ModelError(ObscuranceError):
    """A model file that is missing, unreadable, empty or holds invalid geometry."""


class SettingsError(ObscuranceError):
    """A setting outside its documented range."""


class GLUnavailableError(ObscuranceError):
    """No OpenGL 4.5 context could be created."""
