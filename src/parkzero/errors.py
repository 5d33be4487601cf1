"""User-facing errors: bad input that the CLIs report as one line and exit code 2."""

from __future__ import annotations


class ParkzeroError(Exception):
    """Base of every error caused by input (a file, a config value, a checkpoint), not by a bug."""
