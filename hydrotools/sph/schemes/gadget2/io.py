"""GADGET-2's snapshot fields (SWIFT's ``hydro_io.h``): what the scheme writes per gas
particle, and reads back to restart."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from hydrotools.sph.schemes.gadget2.hydro import entropy, internal_energy

if TYPE_CHECKING:
    from hydrotools.sph.particles import Particles, SPHParams


def snapshot_fields(p: Particles, params: SPHParams) -> dict[str, np.ndarray]:
    """The scheme's PartType0 datasets: the thermal state (InternalEnergy, Entropy, Pressure,
    the thermal variable itself) and the force state of the last step (computed with the
    predicted v and A, so that a restart continues exactly as the uninterrupted run would)."""
    return {
        "InternalEnergy": internal_energy(p.thermal, p.rho, params),
        "Entropy": entropy(p.thermal, p.P, p.rho, params),
        "Pressure": p.P,
        "thermal_variable": p.thermal,
        "ThermalRate": p.dthermal,
        "GradHFactor": p.f_grad,
        "BalsaraFactor": p.balsara,
    }


#: the dataset of the thermal variable, which a restart needs
THERMAL = "thermal_variable"


def read_force_state(p: Particles, gas: dict) -> None:
    """The scheme's part of the force state from a snapshot's PartType0 ``gas`` (in place;
    the engine reads Acceleration, SignalVelocity, Density, ...)."""
    p.dthermal = np.array(gas["ThermalRate"], dtype=float)
    p.P = np.array(gas["Pressure"], dtype=float)
    if "GradHFactor" in gas:
        p.f_grad = np.array(gas["GradHFactor"], dtype=float)
        p.balsara = np.array(gas["BalsaraFactor"], dtype=float)
