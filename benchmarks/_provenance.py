"""The provenance helpers' old home: they live in toolkit.py now (standard library only, as
here). Kept for the scripts that still import this name; import from toolkit."""

from toolkit import MODELS, ROOT, git_state, loadavg, machine, shown, shown_command

__all__ = ["MODELS", "ROOT", "git_state", "loadavg", "machine", "shown", "shown_command"]
