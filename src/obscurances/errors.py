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
# SIGTERM: 128 + 15, what a shell reports for a process its default action ended, so a run
# terminated in any phase (an import, a render, a write's rollback) gives the same status.
EXIT_TERMINATED = 143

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
    """A setting outside its documented range.

    ``key`` names the setting to blame where there is one (``"low.dmax"``, ``"bleeding"``, the
    TOML key); the problem and the fix then hold ``{setting}`` where its name goes. The message
    names the command-line flag (``--low-dmax``); each other front end words it in its own
    vocabulary with :meth:`worded` (a settings file its keys, the viewer its labels).
    """

    def __init__(self, problem: str, fix: str | None = None, key: str | None = None):
        self.key = key
        self.template = (problem, fix)
        super().__init__(*self._fill(flag_of))

    def _fill(self, name) -> tuple[str, str | None]:
        problem, fix = self.template
        if self.key is None:
            return problem, fix
        n = name(self.key)
        return problem.replace("{setting}", n), fix.replace("{setting}", n) if fix else fix

    def worded(self, name) -> SettingsError:
        """This error with the setting named by ``name(key)`` (e.g. ``lambda k: k``)."""
        if self.key is None:
            return self
        return SettingsError(*self._fill(name))


def flag_of(key: str) -> str:
    """The command-line flag of a settings key: ``flag_of("low.dmax") == "--low-dmax"``."""
    return "--" + key.replace(".", "-").replace("_", "-")


class GLUnavailableError(ObscuranceError):
    """No OpenGL 4.5 context could be created."""


class TextureWarning(UserWarning):
    """A texture that could not be used, drawn untextured because the user asked for it
    (``--missing-textures warn``); the CLI prints it as one ``obscurances: warning:`` line."""


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised where a Ctrl-C would be so the same cleanups run (a write rolled back,
    a staging folder removed); the CLI prints 'obscurances: terminated' and exits
    :data:`EXIT_TERMINATED`."""


def raise_terminated(signum, frame) -> None:
    """The SIGTERM handler of the CLI (and of a write's rollback): raise :class:`Terminated`.
    One function, so code that must keep a signal (loaders.interrupts_kept) can tell it."""
    raise Terminated
