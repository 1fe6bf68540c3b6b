"""Exceptions of the sweep engine."""

from __future__ import annotations

__all__ = ["SweepError"]


class SweepError(ValueError):
    """A sweep (file or dict) that cannot run, found before any run starts.

    Parameters
    ----------
    message : str
        What is wrong and what would be valid (the nearest valid name).
    where : str, optional
        ``"file.toml:12"``; prefixed to the message.
    """

    def __init__(self, message: str, where: str | None = None) -> None:
        self.where = where
        self.reason = message
        super().__init__(f"{where}: {message}" if where else message)
