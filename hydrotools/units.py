"""Units at the API edge: accept plain numbers (documented cgs units) or astropy Quantities."""

from __future__ import annotations

from typing import Any

import astropy.units as u
import numpy as np

from hydrotools.errors import InputError


def to_cgs(value: Any, unit: str, name: str) -> np.ndarray:
    """Convert ``value`` to a float64 array in ``unit``.

    Parameters
    ----------
    value : float, array_like or astropy.units.Quantity
        Plain numbers are taken to be in ``unit`` already.
    unit : str
        Target unit, e.g. ``"cm^-3"``, ``"K"``, ``"erg/g"``.
    name : str
        Name used in the error message.

    Raises
    ------
    InputError
        If a Quantity's units do not convert to ``unit``.
    """
    if isinstance(value, u.Quantity):
        try:
            return np.asarray(value.to_value(unit), dtype=np.float64)
        except u.UnitConversionError:
            raise InputError(
                f"{name} has units of {value.unit}, not convertible to {unit}"
            ) from None
    try:
        return np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a number or array, got {value!r}") from None


def positive_finite(value: Any, unit: str, name: str) -> np.ndarray:
    """:func:`to_cgs` and check that every element is finite and > 0, naming the first bad one."""
    arr = to_cgs(value, unit, name)
    bad = ~(np.isfinite(arr) & (arr > 0))
    if np.any(bad):
        first = arr.flat[int(np.argmax(bad.ravel()))]
        what = "an empty array" if arr.size == 0 else f"{float(first)!r} {unit}"
        raise InputError(f"{name} must be finite and > 0; got {what}")
    if arr.size == 0:
        raise InputError(f"{name} is empty")
    return arr


def flat_broadcast(*arrays: np.ndarray) -> tuple[list[np.ndarray], tuple[int, ...]]:
    """Broadcast arrays together; return contiguous, writable 1-D float64 copies and the shape.

    numba kernels take 1-D arrays; the shape restores the caller's layout afterwards.
    """
    shape = np.broadcast_shapes(*(np.shape(a) for a in arrays))
    flat = [np.array(np.broadcast_to(a, shape), dtype=np.float64).ravel() for a in arrays]
    return flat, shape
