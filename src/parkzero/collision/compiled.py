"""Which implementation of the collision kernels runs, and the compiled module itself.

The compiled module (``_kernels.c``, built by ``make setup``) holds stages 1-2 of the prefilter, the
clearance bound (world.py) and the field's construction (distance_field.py); the numpy code beside
each is its reference, equal bit for bit. ``kernels="numpy"``, or ``PARKZERO_COLLISION_KERNELS=numpy``
in the environment, runs the reference instead. A missing or stale build is an ImportError that
says how to build it: no silent fallback.
"""

from __future__ import annotations

import os

try:
    from parkzero.collision import _kernels
except ImportError as err:  # reported when a caller asks for it: see compiled_kernels
    _kernels = None  # type: ignore[assignment]
    _KERNELS_IMPORT_ERROR: ImportError | None = err
else:
    _KERNELS_IMPORT_ERROR = None

# Which implementation a world or field uses when not told.
KERNELS_ENV = "PARKZERO_COLLISION_KERNELS"
KERNELS = ("compiled", "numpy")

# The calling convention this package speaks; a build from another version of _kernels.c is refused.
KERNEL_VERSION = 2


def kernels_choice(kernels: str | None) -> str:
    """The implementation asked for: the argument, else the environment, else compiled."""
    choice = kernels if kernels is not None else os.environ.get(KERNELS_ENV, "compiled")
    if choice not in KERNELS:
        where = "kernels" if kernels is not None else KERNELS_ENV
        raise ValueError(f"{where} must be one of {list(KERNELS)}, got {choice!r}")
    return choice


def compiled_kernels():
    """The compiled module, or an ImportError that says how to build it."""
    how = (
        "build it with `make setup` (or `pip install -e .`; it needs a C compiler and the Python "
        f"headers), or set {KERNELS_ENV}=numpy to run the numpy reference"
    )
    if _kernels is None:
        raise ImportError(
            f"parkzero.collision._kernels (the compiled collision kernels) does not load "
            f"({_KERNELS_IMPORT_ERROR}): {how}"
        ) from _KERNELS_IMPORT_ERROR
    version = getattr(_kernels, "KERNEL_VERSION", None)
    if version != KERNEL_VERSION:
        raise ImportError(
            f"parkzero.collision._kernels is a stale build (version {version}, this code needs "
            f"{KERNEL_VERSION}): {how}"
        )
    return _kernels


__all__ = ["KERNELS", "KERNELS_ENV", "KERNEL_VERSION", "compiled_kernels", "kernels_choice"]
