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


#: GADGET's default internal units: kpc, 1e10 Msun, km/s [cgs]
GADGET_LENGTH_CM = 3.085678e21
GADGET_MASS_G = 1.989e43
GADGET_VELOCITY_CM_S = 1e5


class UnitSystem:
    """An SPH run's internal units, given by length, mass and velocity in cgs (GADGET's
    ``UnitLength_in_cm``, ``UnitMass_in_g``, ``UnitVelocity_in_cm_per_s``); every other unit
    follows from them. The one place where internal quantities become cgs and back.

    Parameters
    ----------
    length, mass, velocity : float
        The unit length [cm], mass [g] and velocity [cm s^-1]; each finite and > 0.

    Raises
    ------
    InputError
        Naming the entry that is zero, negative or not finite.
    """

    def __init__(
        self,
        length: float = GADGET_LENGTH_CM,
        mass: float = GADGET_MASS_G,
        velocity: float = GADGET_VELOCITY_CM_S,
    ):
        for name, v in (("length", length), ("mass", mass), ("velocity", velocity)):
            if not (np.isfinite(v) and v > 0):
                raise InputError(f"unit {name} must be finite and > 0, got {v!r}")
        self.length = float(length)
        self.mass = float(mass)
        self.velocity = float(velocity)

    @property
    def time(self) -> float:
        """Unit time [s] = length / velocity."""
        return self.length / self.velocity

    @property
    def density(self) -> float:
        """Unit density [g cm^-3] = mass / length^3."""
        return self.mass / self.length**3

    @property
    def specific_energy(self) -> float:
        """Unit specific energy [erg g^-1] = velocity^2."""
        return self.velocity**2

    @property
    def energy(self) -> float:
        """Unit energy [erg] = mass velocity^2."""
        return self.mass * self.velocity**2

    def gadget_attributes(self) -> dict[str, float]:
        """The unit attributes GADGET-4 writes into a snapshot's ``Parameters`` group."""
        return {
            "UnitLength_in_cm": self.length,
            "UnitMass_in_g": self.mass,
            "UnitVelocity_in_cm_per_s": self.velocity,
        }


def time_label(attrs: dict) -> str:
    """When a ``post`` dataset is, with units: ``a = 0.4989, z = 1.004`` for a comoving
    snapshot, else ``t = 1 Gyr (1.023 in file units)`` (physical seconds ``time_s`` in the
    readable unit, then the stored time); the bare stored time when
    its unit is unknown."""
    if attrs.get("comoving"):
        return f"a = {attrs.get('scale_factor', 0):.4g}, z = {attrs.get('redshift', 0):.4g}"
    t = float(attrs.get("time", 0.0))
    if "time_s" not in attrs:
        return f"t = {t:.4g}"
    from hydrotools.constants import YEAR

    seconds = float(attrs["time_s"])
    units = ((1e9 * YEAR, "Gyr"), (1e6 * YEAR, "Myr"), (1e3 * YEAR, "kyr"), (YEAR, "yr"))
    scale, name = next(((s, n) for s, n in units if abs(seconds) >= s), (1.0, "s"))
    with_unit = f"t = {seconds / scale:.4g} {name}"
    return with_unit if np.isclose(seconds / scale, t) else f"{with_unit} ({t:.4g} in file units)"
