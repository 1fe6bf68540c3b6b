"""Exceptions of the studies: a caller's mistake (unknown configuration, arm or option) is a
:class:`StudyError`, reported by the command lines as one line without a traceback."""

from __future__ import annotations

__all__ = ["StudyError"]


class StudyError(ValueError):
    """A study was asked for something it does not know (configuration, arm, experiment, option)."""
