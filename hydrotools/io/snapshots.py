"""GADGET-4-format HDF5 snapshots of SPH runs, written atomically, read back for restarts.

Layout (what GADGET-4 writes and yt, pynbody and swiftsimio-style readers expect):

* ``Header`` attributes: ``NumPart_ThisFile``, ``NumPart_Total``, ``NumPart_Total_HighWord``,
  ``MassTable``, ``Time``, ``Redshift``, ``BoxSize``, ``NumFilesPerSnapshot``, ``Flag_*``,
  ``Omega0``, ``OmegaLambda``, ``HubbleParam``, ``Dimension``;
* ``Parameters`` attributes: ``UnitLength_in_cm``, ``UnitMass_in_g``,
  ``UnitVelocity_in_cm_per_s`` (readers take the units from here), ``ComovingIntegrationOn``
  = 0, ``Periodic``, and the run's parameter set as JSON (``hydrotools_parameters``);
* ``Units`` attributes (SWIFT style) with the same units in cgs;
* ``PartType0``: ``Coordinates``, ``Velocities``, ``Masses``, ``ParticleIDs``,
  ``InternalEnergy``, ``Density``, ``SmoothingLength`` (the kernel support radius, GADGET's
  convention), ``Entropy`` (A = P / rho^gamma), ``Pressure`` — float64, so a restart continues
  bit for bit.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from hydrotools._version import __version__
from hydrotools.errors import DataFileError
from hydrotools.io.datasets import atomic_path


def write_snapshot(
    path: str | Path,
    *,
    time: float,
    box: np.ndarray,
    periodic: bool,
    dim: int,
    units: dict[str, float],
    gas: dict[str, np.ndarray],
    parameters: dict[str, Any],
    stars: dict[str, np.ndarray] | None = None,
) -> Path:
    """Write one snapshot atomically.

    Parameters
    ----------
    path : str or Path
    time : float
        Simulation time in internal units.
    box : numpy.ndarray, shape (3,)
        Box lengths (internal units); ``BoxSize`` is the first (GADGET boxes are cubic).
    periodic : bool
    dim : int
    units : dict
        ``UnitLength_in_cm``, ``UnitMass_in_g``, ``UnitVelocity_in_cm_per_s``.
    gas : dict of str to numpy.ndarray
        PartType0 datasets (Coordinates (N, 3), Velocities, Masses, ParticleIDs, ...).
    parameters : dict
        The run's parameter set, stored as JSON.
    stars : dict of str to numpy.ndarray, optional
        PartType4 datasets (Coordinates, Velocities, Masses, ParticleIDs,
        StellarFormationTime); written (possibly empty) when given.
    """
    path = Path(path)
    n = len(gas["Masses"])
    n_star = 0 if stars is None else len(stars["Masses"])
    with atomic_path(path) as tmp:
        with h5py.File(tmp, "w") as f:
            h = f.create_group("Header")
            counts = np.array([n, 0, 0, 0, n_star, 0], dtype=np.uint64)
            h.attrs["NumPart_ThisFile"] = counts
            h.attrs["NumPart_Total"] = counts
            h.attrs["NumPart_Total_HighWord"] = np.zeros(6, dtype=np.uint32)
            h.attrs["MassTable"] = np.zeros(6)
            h.attrs["Time"] = float(time)
            h.attrs["Redshift"] = 0.0
            h.attrs["BoxSize"] = float(box[0])
            h.attrs["BoxSizeXYZ"] = np.asarray(box, dtype=float)
            h.attrs["NumFilesPerSnapshot"] = np.int32(1)
            h.attrs["Omega0"] = 0.0
            h.attrs["OmegaLambda"] = 0.0
            h.attrs["HubbleParam"] = 1.0
            h.attrs["Flag_Entropy_ICs"] = np.int32(0)
            h.attrs["Flag_DoublePrecision"] = np.int32(1)
            h.attrs["Dimension"] = np.int32(dim)
            h.attrs["Code"] = np.bytes_(f"hydrotools {__version__}")
            p = f.create_group("Parameters")
            for key in ("UnitLength_in_cm", "UnitMass_in_g", "UnitVelocity_in_cm_per_s"):
                p.attrs[key] = float(units[key])
            p.attrs["ComovingIntegrationOn"] = np.int32(0)
            p.attrs["Periodic"] = np.int32(periodic)
            p.attrs["hydrotools_parameters"] = json.dumps(parameters, sort_keys=True)
            u = f.create_group("Units")
            L, M, V = (
                float(units[k])
                for k in ("UnitLength_in_cm", "UnitMass_in_g", "UnitVelocity_in_cm_per_s")
            )
            u.attrs["Unit length in cgs (U_L)"] = L
            u.attrs["Unit mass in cgs (U_M)"] = M
            u.attrs["Unit time in cgs (U_t)"] = L / V
            u.attrs["Unit current in cgs (U_I)"] = 1.0
            u.attrs["Unit temperature in cgs (U_T)"] = 1.0
            g = f.create_group("PartType0")
            for name, arr in gas.items():
                g.create_dataset(name, data=arr)
            if stars is not None:
                g4 = f.create_group("PartType4")
                for name, arr in stars.items():
                    g4.create_dataset(name, data=arr)
    return path


def read_snapshot(path: str | Path) -> dict[str, Any]:
    """Read a GADGET-format HDF5 snapshot (ours, GADGET-4's or SWIFT's) into plain arrays.

    Returns
    -------
    dict
        ``time``, ``box`` (3,), ``periodic``, ``dim``, ``units`` (the three cgs factors),
        ``parameters`` (dict; empty for other codes' files), ``gas`` and ``stars`` (PartType0
        and PartType4: name -> array; empty when absent).
    """
    path = Path(path)
    if not path.is_file():
        raise DataFileError(f"snapshot {path} does not exist")
    try:
        with h5py.File(path, "r") as f:
            h = f["Header"].attrs
            box = np.atleast_1d(np.asarray(h.get("BoxSizeXYZ", h["BoxSize"]), dtype=float))
            if box.size == 1:
                box = np.repeat(box, 3)
            units = {}
            for key, swift in (
                ("UnitLength_in_cm", "Unit length in cgs (U_L)"),
                ("UnitMass_in_g", "Unit mass in cgs (U_M)"),
                ("UnitVelocity_in_cm_per_s", None),
            ):
                if "Parameters" in f and key in f["Parameters"].attrs:
                    units[key] = float(np.asarray(f["Parameters"].attrs[key]).ravel()[0])
                elif "Units" in f and swift is not None:
                    units[key] = float(np.asarray(f["Units"].attrs[swift]).ravel()[0])
            if "UnitVelocity_in_cm_per_s" not in units and "Units" in f:
                ua = f["Units"].attrs
                units["UnitVelocity_in_cm_per_s"] = float(
                    np.asarray(ua["Unit length in cgs (U_L)"]).ravel()[0]
                    / np.asarray(ua["Unit time in cgs (U_t)"]).ravel()[0]
                )
            params = {}
            periodic = True
            if "Parameters" in f:
                pa = f["Parameters"].attrs
                if "hydrotools_parameters" in pa:
                    params = json.loads(pa["hydrotools_parameters"])
                periodic = bool(int(np.asarray(pa.get("Periodic", 1)).ravel()[0]))
            gas, stars = (
                {name: ds[...] for name, ds in f[group].items()} if group in f else {}
                for group in ("PartType0", "PartType4")
            )
            return {
                "time": float(np.asarray(h["Time"]).ravel()[0]),
                "box": box,
                "periodic": periodic,
                "dim": int(np.asarray(h.get("Dimension", 3)).ravel()[0]),
                "units": units,
                "parameters": params,
                "gas": gas,
                "stars": stars,
            }
    except (OSError, KeyError) as exc:
        raise DataFileError(f"cannot read {path} as a GADGET-format snapshot: {exc}") from None
