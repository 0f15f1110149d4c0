"""GADGET-4 initial conditions in its HDF5 format (``ICFormat 3``; its ``src/io/snap_io.cc``).

GADGET-4's reader (``snap_io::read_header_fields``) takes from ``Header`` the attributes
``NumPart_ThisFile`` (whose length must equal the build's ``NTYPES``: 6 here), ``NumPart_Total``,
``MassTable``, ``Time``, ``Redshift``, ``BoxSize`` (one number: a non-cubic periodic box is
``BoxSize`` with ``LONG_X_BITS`` ... in Config.sh) and ``NumFilesPerSnapshot``; from each
``PartType<t>`` the datasets ``Coordinates``, ``Velocities``, ``ParticleIDs``, ``Masses``
(types whose MassTable entry is 0) and, for gas, ``InternalEnergy`` (u, not entropy) and, when
present, ``Density`` and ``SmoothingLength`` (the support radius, its first guess). HDF5
converts the float64 / uint64 datasets written here to the build's precision on reading.
GADGET-4 appends ``.hdf5`` to ``InitCondFile``.

Beside them, attributes GADGET-4 ignores so that hydrotools' readers open the file as one of
ours: ``Header/Code``, ``BoxSizeXYZ``, ``Dimension``, ``NumPart_Total_HighWord``,
``Flag_Entropy_ICs`` = 0 (for GADGET-2-style readers) and a ``Parameters`` group with the unit
system and the run's parameters.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from hydrotools._version import __version__
from hydrotools.io.datasets import atomic_path

#: Particle types of the GADGET-4 builds exported (Config.sh ``NTYPES``).
N_TYPES = 6


def write_gadget4_ics(
    path: str | Path,
    *,
    box: np.ndarray,
    dim: int,
    units: dict[str, float],
    parts: dict[int, dict[str, np.ndarray]],
    parameters: dict[str, Any],
) -> Path:
    """Write GADGET-4 HDF5 initial conditions atomically.

    Parameters
    ----------
    path : str or Path
        The file (``InitCondFile`` + ``.hdf5``).
    box : numpy.ndarray, shape (3,)
        Box lengths [internal units]; ``BoxSize`` is the largest.
    dim : int
    units : dict
        ``UnitLength_in_cm``, ``UnitMass_in_g``, ``UnitVelocity_in_cm_per_s``.
    parts : dict of int to dict
        Particle type -> datasets by GADGET-4 name, in internal units.
    parameters : dict
        The run's parameter set (JSON in ``Parameters``, for hydrotools' readers).
    """
    path = Path(path)
    counts = np.zeros(N_TYPES, dtype=np.uint64)
    for t, fields in parts.items():
        counts[t] = len(fields["Masses"])
    with atomic_path(path) as tmp, h5py.File(tmp, "w") as f:
        h = f.create_group("Header")
        h.attrs["NumPart_ThisFile"] = counts
        h.attrs["NumPart_Total"] = counts
        h.attrs["NumPart_Total_HighWord"] = np.zeros(N_TYPES, dtype=np.uint32)
        h.attrs["MassTable"] = np.zeros(N_TYPES)
        h.attrs["Time"] = 0.0
        h.attrs["Redshift"] = 0.0
        h.attrs["BoxSize"] = float(np.max(box))
        h.attrs["NumFilesPerSnapshot"] = np.int32(1)
        h.attrs["Flag_Entropy_ICs"] = np.int32(0)
        h.attrs["BoxSizeXYZ"] = np.asarray(box, dtype=float)
        h.attrs["Dimension"] = np.int32(dim)
        h.attrs["Code"] = np.bytes_(f"hydrotools {__version__} (GADGET-4 initial conditions)")
        p = f.create_group("Parameters")
        for key in ("UnitLength_in_cm", "UnitMass_in_g", "UnitVelocity_in_cm_per_s"):
            p.attrs[key] = float(units[key])
        p.attrs["ComovingIntegrationOn"] = np.int32(0)
        p.attrs["Periodic"] = np.int32(1)
        p.attrs["hydrotools_parameters"] = json.dumps(parameters, sort_keys=True)
        for t, fields in parts.items():
            g = f.create_group(f"PartType{t}")
            for name, arr in fields.items():
                g.create_dataset(name, data=np.asarray(arr))
    return path
