"""User-facing errors: bad input that the CLIs report as one line and exit code 2.

Every package raises these (or a subclass), so this module imports nothing of parkzero's.
"""

from __future__ import annotations

import os


class ParkzeroError(Exception):
    """Base of every error caused by input (a file, a config value, a checkpoint), not by a bug."""


class ConfigError(ParkzeroError, ValueError):
    """An invalid configuration value; the message names the setting."""


class UnusableFileError(ParkzeroError, RuntimeError):
    """A file that cannot be used (corrupt, truncated, of another format); the message names it."""

    def __init__(self, path: str | os.PathLike, problem: str) -> None:
        self.path = str(path)
        self.problem = problem
        super().__init__(f"{self.path}: {problem}")
