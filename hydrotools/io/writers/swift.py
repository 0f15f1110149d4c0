"""Files in SWIFT's layout (Schaller et al. 2024; its ``src/common_io.c``, ``single_io.c``):
hydrotools snapshots that ``swiftsimio.load`` opens, and initial conditions SWIFT reads.

Snapshots (:func:`write_swift_snapshot`, ``snapshot_format: swift`` of an SPH run):

* ``Header``: ``BoxSize`` (3,), ``NumPart_ThisFile`` / ``NumPart_Total`` /
  ``NumPart_Total_HighWord`` / ``MassTable`` over SWIFT's 7 types, ``Time``, ``Redshift``,
  ``Scale-factor``, ``Dimension``, ``NumFilesPerSnapshot``, ``Flag_Entropy_ICs``,
  ``OutputType`` = ``FullVolume``, ``Code`` = ``"SWIFT"`` (what yt's SWIFT frontend asks
  for) and ``WrittenBy`` = ``"hydrotools <version>"`` (how :mod:`hydrotools.io.readers.swift`
  tells ours from SWIFT's own);
* ``Units`` and ``InternalCodeUnits``: ``Unit mass in cgs (U_M)``, ``... length ... (U_L)``,
  ``... time ... (U_t)``, ``... current ... (U_I)``, ``... temperature ... (U_T)``;
* ``Cosmology`` (``Cosmological run`` = 0, ``Scale-factor`` 1, ``Redshift`` 0, ``h`` 1),
  ``HydroScheme`` (``Kernel function``, ``Kernel gamma``, ``Adiabatic index``, ...),
  ``Parameters`` (``InitialConditions:periodic`` and the run's parameter set as JSON,
  ``hydrotools_parameters``), ``Policy`` (``hydro``, ``cosmological integration``) and an
  empty ``SubgridScheme`` (yt's SWIFT frontend reads both);
* ``PartType0`` / ``PartType4`` with SWIFT's plural names (``Densities``,
  ``InternalEnergies``, ``SmoothingLengths``, ``Pressures``, ``Entropies``, ``Masses``,
  ``Coordinates``, ``Velocities``, ``ParticleIDs``, ``StarFormationRates``, ``BirthTimes``);
  every dataset carries SWIFT's unit attributes (``U_M exponent`` ... ``U_I exponent`` as
  float32, ``a-scale exponent``, ``h-scale exponent``, both ``Conversion factor to ... CGS``
  attributes, ``Expression for physical CGS units``, ``Description``, ``Value stored as
  physical``, ``Property can be converted to comoving``) with the values SWIFT writes.
  ``SmoothingLengths`` hold h = H / gamma_K (SWIFT's convention), everything else the run's
  internal units; datasets stay float64 (SWIFT writes float32) so that a run resumes bit for
  bit from them.

Initial conditions (:func:`write_swift_ics`): the layout of SWIFT's example ``makeIC.py``
files, read by ``read_ic_single``: ``Header`` (``BoxSize``, ``NumPart_*`` over 7 types,
``MassTable``, ``Time``, ``NumFilesPerSnapshot`` = 1, ``Flag_Entropy_ICs`` = 0, ``Dimension``),
the ``Units`` group (SWIFT converts from it to its internal units), and ``PartType0``
(``Coordinates``, ``Velocities``, ``Masses``, ``SmoothingLength`` = h, ``InternalEnergy``,
``ParticleIDs``: the singular names SWIFT's ``hydro_read_particles`` asks for).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from hydrotools._version import __version__
from hydrotools.io.datasets import atomic_path

#: SWIFT's particle types (gas, dark matter, background DM, sinks, stars, black holes, nu).
N_TYPES = 7

#: Our (GADGET-4) name -> (SWIFT's snapshot name, exponents of U_M, U_L, U_t, U_T, U_I,
#: a-scale exponent, description). Fields not listed keep their name and carry the units the
#: caller gives (:func:`write_swift_snapshot`'s ``field_units``).
SNAPSHOT_FIELDS: dict[str, tuple[str, tuple[float, ...], float, str]] = {
    "Coordinates": ("Coordinates", (0, 1, 0, 0, 0), 1.0, "Co-moving positions of the particles"),
    "Velocities": ("Velocities", (0, 1, -1, 0, 0), 0.0, "Peculiar velocities of the particles"),
    "Masses": ("Masses", (1, 0, 0, 0, 0), 0.0, "Masses of the particles"),
    "ParticleIDs": ("ParticleIDs", (0, 0, 0, 0, 0), 0.0, "Unique IDs of the particles"),
    "Density": ("Densities", (1, -3, 0, 0, 0), -3.0, "Co-moving mass densities of the particles"),
    "InternalEnergy": (
        "InternalEnergies",
        (0, 2, -2, 0, 0),
        -2.0,
        "Co-moving thermal energies per unit mass of the particles",
    ),
    "SmoothingLength": (
        "SmoothingLengths",
        (0, 1, 0, 0, 0),
        1.0,
        "Co-moving smoothing lengths (FWHM of the kernel) of the particles",
    ),
    "Pressure": ("Pressures", (1, -1, -2, 0, 0), -5.0, "Co-moving pressures of the particles"),
    "StarFormationRate": (
        "StarFormationRates",
        (1, 0, -1, 0, 0),
        0.0,
        "Star formation rates of the particles",
    ),
    "StellarFormationTime": (
        "BirthTimes",
        (0, 0, 1, 0, 0),
        0.0,
        "Times at which the stars were born",
    ),
}

_UNIT_NAMES = ("U_M", "U_L", "U_t", "U_T", "U_I")
_CGS_NAMES = ("g", "cm", "s", "K", "A")


def unit_group_attributes(units: dict[str, float]) -> dict[str, float]:
    """SWIFT's ``Units`` group attributes of a GADGET-style unit system."""
    L, M, V = (
        float(units[k]) for k in ("UnitLength_in_cm", "UnitMass_in_g", "UnitVelocity_in_cm_per_s")
    )
    return {
        "Unit mass in cgs (U_M)": M,
        "Unit length in cgs (U_L)": L,
        "Unit time in cgs (U_t)": L / V,
        "Unit current in cgs (U_I)": 1.0,
        "Unit temperature in cgs (U_T)": 1.0,
    }


def _expression(exps: tuple[float, ...], a_exp: float) -> str:
    """SWIFT's ``Expression for physical CGS units`` (``a^-3 U_M U_L^-3  [ g cm^-3 ]``)."""

    def power(name: str, p: float) -> str:
        if p == 1:
            return name
        return f"{name}^{p:g}" if float(p).is_integer() else f"{name}^{p:.4f}"

    parts = [power(n, p) for n, p in zip(_UNIT_NAMES, exps, strict=True) if p != 0]
    cgs = [power(n, p) for n, p in zip(_CGS_NAMES, exps, strict=True) if p != 0]
    a = [power("a", a_exp)] if a_exp != 0 else []
    if not parts:
        return "[ - ] "
    return " ".join(a + parts) + f"  [ {' '.join(cgs)} ]"


def _unit_attributes(
    ds: h5py.Dataset, exps: tuple[float, ...], a_exp: float, factor: float, description: str
) -> None:
    for name, p in zip(_UNIT_NAMES, exps, strict=True):
        ds.attrs[f"{name} exponent"] = np.array([p], dtype=np.float32)
    ds.attrs["a-scale exponent"] = np.array([a_exp], dtype=np.float32)
    ds.attrs["h-scale exponent"] = np.array([0.0], dtype=np.float32)
    # a = 1 (no cosmology): the factors with and without the a-scaling agree
    ds.attrs["Conversion factor to CGS (not including cosmological corrections)"] = np.array(
        [factor]
    )
    ds.attrs["Conversion factor to physical CGS (including cosmological corrections)"] = np.array(
        [factor]
    )
    ds.attrs["Expression for physical CGS units"] = np.bytes_(_expression(exps, a_exp))
    ds.attrs["Description"] = np.bytes_(description)
    ds.attrs["Value stored as physical"] = np.array([0], dtype=np.uint8)
    ds.attrs["Property can be converted to comoving"] = np.array(
        [int(any(exps) or a_exp != 0)], dtype=np.uint8
    )


def _cgs_factor(units: dict[str, float], exps: tuple[float, ...]) -> float:
    ua = unit_group_attributes(units)
    base = (
        ua["Unit mass in cgs (U_M)"],
        ua["Unit length in cgs (U_L)"],
        ua["Unit time in cgs (U_t)"],
        1.0,
        1.0,
    )
    return float(np.prod([b**p for b, p in zip(base, exps, strict=True)]))


def _header(
    f: h5py.File,
    counts: np.ndarray,
    box: np.ndarray,
    dim: int,
    time: float,
    units: dict[str, float],
) -> h5py.Group:
    h = f.create_group("Header")
    h.attrs["BoxSize"] = np.asarray(box, dtype=float)
    h.attrs["NumPart_ThisFile"] = counts.astype(np.int64)
    h.attrs["NumPart_Total"] = (counts & 0xFFFFFFFF).astype(np.uint32)
    h.attrs["NumPart_Total_HighWord"] = (counts >> 32).astype(np.uint32)
    h.attrs["MassTable"] = np.zeros(N_TYPES)
    h.attrs["Time"] = np.array([float(time)])
    h.attrs["Dimension"] = np.array([dim], dtype=np.int32)
    h.attrs["NumFilesPerSnapshot"] = np.array([1], dtype=np.int32)
    h.attrs["Flag_Entropy_ICs"] = np.zeros(N_TYPES, dtype=np.uint32)
    u = f.create_group("Units")
    for key, value in unit_group_attributes(units).items():
        u.attrs[key] = np.array([value])
    return h


def _counts(parts: dict[int, dict[str, np.ndarray]]) -> np.ndarray:
    counts = np.zeros(N_TYPES, dtype=np.uint64)
    for t, fields in parts.items():
        counts[t] = len(fields["Masses"])
    return counts


def write_swift_snapshot(
    path: str | Path,
    *,
    time: float,
    box: np.ndarray,
    periodic: bool,
    dim: int,
    units: dict[str, float],
    parts: dict[int, dict[str, np.ndarray]],
    parameters: dict[str, Any],
    kernel: tuple[str, float],
    hydro: dict[str, Any],
    field_units: dict[str, tuple[tuple[float, ...], str]] | None = None,
) -> Path:
    """Write one snapshot in SWIFT's layout, atomically.

    Parameters
    ----------
    path : str or Path
    time : float
        Simulation time [internal units].
    box : numpy.ndarray, shape (3,)
        Box lengths [internal units].
    periodic : bool
    dim : int
    units : dict
        ``UnitLength_in_cm``, ``UnitMass_in_g``, ``UnitVelocity_in_cm_per_s``.
    parts : dict of int to dict
        Particle type -> datasets by our (GADGET-4) name, in internal units, with
        ``SmoothingLength`` the support radius H (stored as h = H / gamma_K) and
        ``StarFormationRate`` in internal mass per internal time.
    parameters : dict
        The run's parameter set (stored as JSON).
    kernel : (str, float)
        SWIFT's kernel name (``"Cubic spline (M4)"``, ``"Wendland C2"``) and its gamma_K.
    hydro : dict
        Further ``HydroScheme`` attributes (``Adiabatic index``, ``Scheme``, ...).
    field_units : dict, optional
        Name -> (exponents of U_M, U_L, U_t, U_T, U_I; description) of fields that
        :data:`SNAPSHOT_FIELDS` does not list (dimensionless without an entry).
    """
    path = Path(path)
    name_k, gamma_k = kernel
    extra = field_units or {}
    counts = _counts(parts)
    with atomic_path(path) as tmp, h5py.File(tmp, "w") as f:
        h = _header(f, counts, box, dim, time, units)
        h.attrs["Redshift"] = np.array([0.0])
        h.attrs["Scale-factor"] = np.array([1.0])
        h.attrs["OutputType"] = np.bytes_("FullVolume")
        h.attrs["Code"] = np.bytes_("SWIFT")  # what yt's SWIFT frontend looks for
        h.attrs["WrittenBy"] = np.bytes_(f"hydrotools {__version__}")
        h.attrs["NumPartTypes"] = np.array([N_TYPES], dtype=np.int32)
        h.attrs["RunName"] = np.bytes_("hydrotools run")
        ic = f.create_group("InternalCodeUnits")
        for key, value in unit_group_attributes(units).items():
            ic.attrs[key] = np.array([value])
        c = f.create_group("Cosmology")
        c.attrs["Cosmological run"] = np.array([0], dtype=np.int32)
        for key, value in (("Scale-factor", 1.0), ("Redshift", 0.0), ("h", 1.0)):
            c.attrs[key] = np.array([value])
        hs = f.create_group("HydroScheme")
        hs.attrs["Kernel function"] = np.bytes_(name_k)
        hs.attrs["Kernel gamma"] = np.array([gamma_k], dtype=np.float32)
        hs.attrs["Dimension"] = np.array([dim], dtype=np.int32)
        for key, value in hydro.items():
            hs.attrs[key] = np.bytes_(value) if isinstance(value, str) else np.array([value])
        p = f.create_group("Parameters")
        p.attrs["InitialConditions:periodic"] = np.bytes_(str(int(periodic)))
        p.attrs["hydrotools_parameters"] = json.dumps(parameters, sort_keys=True)
        pol = f.create_group("Policy")
        pol.attrs["hydro"] = np.array([1], dtype=np.int32)
        pol.attrs["cosmological integration"] = np.array([0], dtype=np.int32)
        f.create_group("SubgridScheme")  # read by yt's SWIFT frontend
        _particles(f, parts, units, gamma_k, extra, plural=True)
    return path


def write_swift_ics(
    path: str | Path,
    *,
    box: np.ndarray,
    dim: int,
    units: dict[str, float],
    parts: dict[int, dict[str, np.ndarray]],
    kernel: tuple[str, float],
) -> Path:
    """Write initial conditions SWIFT reads (``InitialConditions:file_name``), atomically.

    ``parts`` maps each particle type to its fields by our names (``Coordinates``,
    ``Velocities``, ``Masses``, ``ParticleIDs``, and for gas ``InternalEnergy`` and
    ``SmoothingLength`` = H, written as h = H / gamma_K of ``kernel`` (SWIFT's name, gamma_K)),
    in the units ``units`` names (the ``Units`` group, from which SWIFT converts). Unit
    attributes on the datasets, ``Header/WrittenBy`` and ``HydroScheme`` are extra (SWIFT ignores
    them) so that hydrotools' readers open the file.
    """
    path = Path(path)
    with atomic_path(path) as tmp, h5py.File(tmp, "w") as f:
        h = _header(f, _counts(parts), box, dim, 0.0, units)
        # ignored by SWIFT; they let hydrotools' readers open the file
        h.attrs["Code"] = np.bytes_("SWIFT")
        h.attrs["WrittenBy"] = np.bytes_(f"hydrotools {__version__}")
        hs = f.create_group("HydroScheme")
        hs.attrs["Kernel function"] = np.bytes_(kernel[0])
        hs.attrs["Kernel gamma"] = np.array([kernel[1]], dtype=np.float32)
        _particles(f, parts, units, kernel[1], {}, plural=False)
    return path


def _particles(
    f: h5py.File,
    parts: dict[int, dict[str, np.ndarray]],
    units: dict[str, float],
    gamma_k: float,
    extra: dict[str, tuple[tuple[float, ...], str]],
    plural: bool,
) -> None:
    """``PartType<t>`` groups with SWIFT's unit attributes on every dataset; h = H / gamma_K;
    snapshot names (plural) or the initial-condition names SWIFT reads (ours)."""
    for t, fields in parts.items():
        g = f.create_group(f"PartType{t}")
        for name, arr in fields.items():
            arr = np.asarray(arr)
            if name in SNAPSHOT_FIELDS:
                stored, exps, a_exp, desc = SNAPSHOT_FIELDS[name]
            else:
                stored, a_exp = name, 0.0
                exps, desc = extra.get(name, ((0, 0, 0, 0, 0), name))
            if not plural:
                stored = name
            if name == "SmoothingLength":
                arr = arr / gamma_k
            ds = g.create_dataset(stored, data=arr)
            _unit_attributes(ds, tuple(exps), a_exp, _cgs_factor(units, tuple(exps)), desc)


#: SWIFT's names of our kernels (its ``kernel_hydro.h``).
KERNEL_NAMES = {"cubic": "Cubic spline (M4)", "wendland_c2": "Wendland C2"}

#: SWIFT's kernel_gamma = H / h of our kernels by dimension (its ``kernel_hydro.h``).
KERNEL_GAMMAS = {
    ("cubic", 1): 1.732051,
    ("cubic", 2): 1.778002,
    ("cubic", 3): 1.825742,
    ("wendland_c2", 1): 1.620185,
    ("wendland_c2", 2): 1.897367,
    ("wendland_c2", 3): 1.936492,
}


def swift_kernel(kernel: str, dim: int) -> tuple[str, float]:
    """SWIFT's name and gamma_K of one of our kernels in ``dim`` dimensions."""
    # the float32 value SWIFT stores, so that h gamma_K gives H back to round-off
    return KERNEL_NAMES[kernel], float(np.float32(KERNEL_GAMMAS[(kernel, dim)]))
