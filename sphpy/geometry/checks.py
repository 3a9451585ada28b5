"""Argument checks shared by the geometry: points and positive numbers, failing with a ValueError that names them."""

from __future__ import annotations

import math

import numpy as np


def point(name: str, value, dim: int = 2) -> np.ndarray:
    """`value` as a float64 point of `dim` finite coordinates."""
    try:
        p = np.asarray(value, dtype=np.float64).ravel()
    except (TypeError, ValueError):
        raise ValueError(f"{name} = {value!r}: expected {dim} numbers") from None
    if p.size != dim or not np.all(np.isfinite(p)):
        raise ValueError(f"{name} = {value!r}: expected {dim} finite numbers")
    return p


def positive(name: str, value) -> float:
    """`value` as a float, if it is a positive, finite number (not a bool)."""
    if (
        isinstance(value, bool)
        or not isinstance(value, (int, float, np.integer, np.floating))
        or not (value > 0 and math.isfinite(value))
    ):
        raise ValueError(f"{name} = {value!r}: must be a positive, finite number")
    return float(value)


def layer_count(layers, *, allow_none: bool = True) -> None:
    """Check a number of boundary layers: a whole number >= 1 (or None, to fill the inside)."""
    if layers is None and allow_none:
        return
    if isinstance(layers, bool) or not isinstance(layers, (int, np.integer)) or layers < 1:
        raise ValueError(
            f"layers = {layers!r}: expected a whole number >= 1"
            + (", or None to fill the inside" if allow_none else "")
        )
