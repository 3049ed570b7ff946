"""Exception types raised by iksolve: every user-facing failure is one of these."""

from __future__ import annotations

from pathlib import Path


class IKError(Exception):
    """Base class of every error iksolve raises on purpose."""


class ModelError(IKError, ValueError):
    """A model is malformed: bad joint parameters, unknown names, limits with lower > upper."""


class InputError(IKError, ValueError):
    """An argument of a call is wrong (shape, NaN, unknown name); the message names the argument."""


class FormatError(ModelError):
    """A file cannot be read; carries the file and, where known, the 1-based line.

    Attributes:
        path: the file that failed, or None for in-memory text.
        line: 1-based line number of the offending token, or None.
        reason: the message without the location prefix.
    """

    def __init__(self, reason: str, path: str | Path | None = None, line: int | None = None):
        self.path = None if path is None else str(path)
        self.line = line
        self.reason = reason
        where = self.path or "<text>"
        if line is not None:
            where = f"{where}:{line}"
        super().__init__(f"{where}: {reason}")


class IKWarning(UserWarning):
    """Something was adjusted rather than refused (e.g. a start outside the joint limits)."""
