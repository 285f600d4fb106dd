"""Checks of user-given numbers; each raises :class:`~canav.errors.InputError` naming the field."""
from __future__ import annotations

import math

from canav.errors import InputError


def finite(value, name: str) -> float:
    """``value`` as a finite float (bools are refused: ``true`` is not a length)."""
    if isinstance(value, bool):
        raise InputError(f"{name}: expected a number, got {value!r}")
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{name}: expected a number, got {value!r}") from None
    if not math.isfinite(v):
        raise InputError(f"{name}: must be finite, got {value!r}")
    return v


def positive(value, name: str) -> float:
    """``value`` as a finite float > 0.

    Examples
    --------
    >>> positive("0.07", "cell_size")
    0.07
    """
    v = finite(value, name)
    if v <= 0:
        raise InputError(f"{name}: must be a positive number, got {value!r}")
    return v


def non_negative(value, name: str) -> float:
    """``value`` as a finite float >= 0."""
    v = finite(value, name)
    if v < 0:
        raise InputError(f"{name}: must be a number >= 0, got {value!r}")
    return v


def positive_int(value, name: str) -> int:
    """``value`` as a whole number > 0 (``1000.0`` is accepted, ``1000.5`` is not)."""
    v = positive(value, name)
    if v != int(v):
        raise InputError(f"{name}: must be a whole number, got {value!r}")
    return int(v)
