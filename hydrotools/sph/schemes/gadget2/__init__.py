"""GADGET-2's SPH scheme (Springel 2005; Springel & Hernquist 2002), after SWIFT's
``src/hydro/Gadget2/``: density-entropy SPH with the grad-h terms, the signal-velocity (or
Monaghan) viscosity and the Balsara switch.

* :mod:`.hydro` - the thermal variable (entropy A or energy u: P, u, c and the inverses), the
  particle fields and constants the loops take, and the per-particle hooks (end of density,
  prepare force, end of force, time step);
* :mod:`.iact` - the pair interaction of the force loop;
* :mod:`.io` - the snapshot fields.

Its parameters are :class:`hydrotools.sph.config.SchemeConfig`.
"""

from hydrotools.sph.schemes.gadget2.hydro import (
    ENERGY,
    ENTROPY,
    FORMULATIONS,
    MONAGHAN,
    SIGNAL,
    VISCOSITIES,
    Constants,
    Part,
    Rates,
    constants,
    end_density,
    entropy,
    internal_energy,
    pressure,
    sound_speed,
    thermal_from_energy,
    thermal_from_pressure,
    time_step,
)
from hydrotools.sph.schemes.gadget2.io import THERMAL, read_force_state, snapshot_fields

__all__ = [
    "ENERGY",
    "ENTROPY",
    "FORMULATIONS",
    "MONAGHAN",
    "SIGNAL",
    "THERMAL",
    "VISCOSITIES",
    "Constants",
    "Part",
    "Rates",
    "constants",
    "end_density",
    "entropy",
    "internal_energy",
    "pressure",
    "read_force_state",
    "snapshot_fields",
    "sound_speed",
    "thermal_from_energy",
    "thermal_from_pressure",
    "time_step",
]
