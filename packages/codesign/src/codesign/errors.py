"""The errors codesign reports as one line (the CLI prints their message, no traceback)."""

from __future__ import annotations


class ConfigError(ValueError):
    """A run setting is missing, unknown or out of range (the message names it)."""


class StoreError(RuntimeError):
    """A run folder cannot be created, opened or continued (the message says why)."""


class WorkerError(RuntimeError):
    """A worker failed: the message is one line, ``details`` the worker's traceback."""

    def __init__(self, message: str, details: str = "") -> None:
        super().__init__(message)
        self.details = details
