"""User-facing errors.

Every mistake a user can make (a missing model, an impossible size, no GL driver...) is raised as
:class:`ObscuranceError` with one sentence naming the problem and the fix. The CLI prints that
sentence on one stderr line and exits with :data:`EXIT_USER_ERROR`; library users catch it.
"""

from __future__ import annotations

EXIT_USER_ERROR = 2


class ObscuranceError(Exception):
    """A problem with the user's input or environment, with the fix in the message."""

    def __init__(self, problem: str, fix: str | None = None):
        self.problem = problem
        self.fix = fix
        super().__init__(problem if not fix else f"{problem}; {fix}")


class ModelError(ObscuranceError):
    """A model file that is missing, unreadable, empty or holds invalid geometry."""


class SettingsError(ObscuranceError):
    """A setting outside its documented range."""


class GLUnavailableError(ObscuranceError):
    """No OpenGL 4.5 context could be created."""
