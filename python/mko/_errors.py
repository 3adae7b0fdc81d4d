"""The exceptions and the warning category of mko (raised by the compiled module too)."""

__all__ = [
    "MkoError",
    "ModelError",
    "FileFormatError",
    "ShapeError",
    "SettingsError",
    "TrialError",
    "MkoWarning",
]


class MkoError(Exception):
    """Base class of every error mko raises (a missing file raises ``FileNotFoundError``)."""


class ModelError(MkoError, ValueError):
    """The model description is inconsistent; the message names the body, joint or item."""


class FileFormatError(MkoError, ValueError):
    """A file is malformed; the message names the file and, where known, the line."""


class ShapeError(MkoError, ValueError):
    """An array has the wrong shape or dtype, or holds a value it may not (NaN, inf)."""


class SettingsError(MkoError, ValueError):
    """A solver, synthesis or file setting is out of its domain; the message names it."""


class TrialError(MkoError, ValueError):
    """The trial cannot be solved (no model marker has data, no frame was solved, ...)."""


class MkoWarning(UserWarning):
    """Something the user should know about a solve: unmatched markers, capped threads..."""
