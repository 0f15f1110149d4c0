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

import dataclasses
import json
import re
import shutil
from pathlib import Path
from typing import Any

import h5py
import numpy as np
import xarray as xr

from hydrotools._version import __version__
from hydrotools.constants import M_SUN, YEAR
from hydrotools.errors import DataFileError, InputError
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


# -- reading any code's snapshot lazily ------------------------------------------------------

UNIT_KEYS = ("UnitLength_in_cm", "UnitMass_in_g", "UnitVelocity_in_cm_per_s")

#: Particle types by GADGET number (SWIFT uses the same numbering).
PARTICLE_TYPES = {0: "gas", 1: "dark matter", 2: "disk", 3: "bulge", 4: "stars", 5: "black holes"}

#: SWIFT's plural dataset names -> the GADGET-4 names every Dataset uses.
SWIFT_NAMES = {
    "Densities": "Density",
    "InternalEnergies": "InternalEnergy",
    "SmoothingLengths": "SmoothingLength",
    "Pressures": "Pressure",
    "Entropies": "Entropy",
    "Potentials": "Potential",
    "StarFormationRates": "StarFormationRate",
    "ElectronNumberDensities": "ElectronNumberDensity",
    "Temperatures": "Temperature",
    "BirthTimes": "StellarFormationTime",
}

#: Dimensions (length, mass, velocity exponents of the file's unit system) of GADGET fields,
#: for files whose datasets carry no unit attributes (GADGET-2/3, older GADGET-4 and ours).
#: Entropy is P / rho^gamma with gamma = 5/3. StarFormationRate is always Msun/yr (below).
GADGET_DIMENSIONS: dict[str, tuple[float, float, float]] = {
    "Coordinates": (1, 0, 0),
    "Velocities": (0, 0, 1),
    "Masses": (0, 1, 0),
    "Density": (-3, 1, 0),
    "InternalEnergy": (0, 0, 2),
    "SmoothingLength": (1, 0, 0),
    "Pressure": (-3, 1, 2),
    "Entropy": (2, -2 / 3, 2),
    "Potential": (0, 0, 2),
    "Acceleration": (-1, 0, 2),
    "TimeStep": (1, 0, -1),
    "TimeStepHydro": (1, 0, -1),
    "StellarFormationTime": (1, 0, -1),
    "ParticleIDs": (0, 0, 0),
    "ElectronAbundance": (0, 0, 0),
    "Metallicity": (0, 0, 0),
}

#: Long names of the common fields (others get their dataset name).
LONG_NAMES = {
    "Coordinates": "position",
    "Velocities": "velocity",
    "Masses": "particle mass",
    "ParticleIDs": "particle identifier",
    "Density": "SPH density",
    "InternalEnergy": "specific internal energy",
    "SmoothingLength": "kernel support radius H (W = 0 beyond H)",
    "Pressure": "pressure",
    "Entropy": "entropic function A = P / rho^gamma",
    "StarFormationRate": "star formation rate",
    "ElectronAbundance": "electron abundance n_e / n_H",
    "Metallicity": "metal mass fraction",
    "StellarFormationTime": "formation time",
}

_CGS_BASE = ("g", "cm", "s", "K", "A")


def unit_string(exponents: dict[str, float]) -> str:
    """A cgs unit string such as ``"g cm^-3"`` from base-unit exponents (``"1"`` if none)."""
    from fractions import Fraction

    parts = []
    for base in _CGS_BASE:
        e = Fraction(float(exponents.get(base, 0.0))).limit_denominator(12)
        if e == 0:
            continue
        parts.append(base if e == 1 else f"{base}^{e}")
    return " ".join(parts) if parts else "1"


def _scalar(value: Any) -> Any:
    arr = np.asarray(value).ravel()
    return arr[0].item() if arr.size else None


class _HDF5Field:
    """A picklable array-like view of one dataset: each read opens the file (so dask workers,
    threads or processes, need no shared file handle)."""

    def __init__(self, path: Path, name: str, shape: tuple[int, ...], dtype: np.dtype):
        self.path, self.name, self.shape, self.dtype = str(path), name, shape, dtype
        self.ndim = len(shape)

    def __getitem__(self, index: Any) -> np.ndarray:
        with h5py.File(self.path, "r") as f:
            return f[self.name][index]


@dataclasses.dataclass(frozen=True)
class Snapshot:
    """An opened GADGET-format (ours, GADGET-2/4) or SWIFT snapshot, one or several files.

    Nothing is read until :meth:`particles` is computed; arrays are dask-backed.

    Attributes
    ----------
    path : Path
        The file named by the user (the first file of a multi-file snapshot).
    files : tuple of Path
        Every file of the snapshot, in order.
    code : str
        ``"hydrotools"``, ``"GADGET-4"``, ``"GADGET"`` (GADGET-2/3 HDF5) or ``"SWIFT"``.
    time : float
        Simulation time in the file's time unit (scale factor for comoving runs).
    redshift : float
    box : numpy.ndarray, shape (3,)
        Box size [cm].
    periodic : bool
    dim : int
    units : dict of str to float
        ``UnitLength_in_cm``, ``UnitMass_in_g``, ``UnitVelocity_in_cm_per_s`` of the file.
    counts : dict of int to int
        Particles of each type present (type -> total over all files).
    kernel : str
        SPH kernel the code used (``"cubic"``, ``"wendland_c2"``, or another code's name such
        as ``"wendland_c4"`` that hydrotools' estimates and maps refuse); GADGET files that do
        not say are taken to use GADGET's cubic spline.
    length_unit_cm : float
        Physical cm per length unit of the file (UnitLength_in_cm x a / h for comoving runs):
        what box, positions and command-line lengths are multiplied by.
    kernel_gamma : float
        Factor from the stored smoothing length to the kernel support radius H (SWIFT: its
        kernel gamma; 1 for GADGET and hydrotools files, which store H).
    parameters : dict
        The file's ``Parameters`` attributes (or hydrotools' run parameters).
    """

    path: Path
    files: tuple[Path, ...]
    code: str
    time: float
    redshift: float
    box: np.ndarray
    periodic: bool
    dim: int
    units: dict[str, float]
    counts: dict[int, int]
    kernel: str
    kernel_gamma: float
    parameters: dict[str, Any]
    length_unit_cm: float
    _layout: dict[int, list[tuple[Path, int]]] = dataclasses.field(repr=False)
    _comoving: bool = dataclasses.field(repr=False, default=False)
    _scale: tuple[float, float] = dataclasses.field(repr=False, default=(1.0, 1.0))

    def fields(self, ptype: int) -> list[str]:
        """Dataset names (normalised to GADGET-4's) of particle type ``ptype``."""
        self._check_type(ptype)
        path = next(fp for fp, n in self._layout[ptype] if n > 0)
        with h5py.File(path, "r") as f:
            names = [SWIFT_NAMES.get(k, k) for k in f[f"PartType{ptype}"]]
        if "Masses" not in names:
            names.append("Masses")  # from the MassTable
        return sorted(names)

    def _check_type(self, ptype: int) -> None:
        if self.counts.get(ptype, 0) == 0:
            have = ", ".join(f"PartType{t}" for t in sorted(self.counts)) or "none"
            raise InputError(
                f"{self.path}: no PartType{ptype} ({PARTICLE_TYPES.get(ptype, '?')}) particles "
                f"(has {have})"
            )

    def particles(
        self, ptype: int = 0, fields: list[str] | None = None, chunk_size: int = 1 << 20
    ) -> xr.Dataset:
        """Particles of one type as a lazy xarray Dataset over ``particle``, in cgs units.

        Parameters
        ----------
        ptype : int
            GADGET particle type (0 gas, 4 stars, ...).
        fields : list of str, optional
            Fields to load (GADGET-4 names, e.g. ``"Density"``); default every field whose
            units are known. A requested field that is missing or has unknown units raises.
        chunk_size : int
            Particles per dask chunk.

        Returns
        -------
        xarray.Dataset
            One variable per field, dims ``(particle,)`` or ``(particle, axis)``, values in
            cgs (physical, h removed; fields written by :func:`add_to_copy` keep their stated
            units) with ``units`` and ``long_name``; ``SmoothingLength`` is
            the kernel support radius H whatever the code stored. ``attrs`` hold the
            snapshot's code, time, redshift, box, kernel and the fields left out for lack of
            units (``fields_without_units``).
        """
        self._check_type(ptype)
        available = self.fields(ptype)
        wanted = available if fields is None else list(fields)
        for name in wanted:
            if name not in available:
                raise InputError(
                    f"{self.path}: PartType{ptype} has no field {name!r} "
                    f"(it has {', '.join(available)})"
                )
        variables: dict[str, xr.DataArray] = {}
        skipped = []
        for name in wanted:
            try:
                variables[name] = self._field(ptype, name, chunk_size)
            except _UnknownUnits as exc:
                if fields is not None:
                    raise InputError(str(exc)) from None
                skipped.append(name)
        ds = xr.Dataset(variables)
        ds.attrs.update(
            code=self.code,
            source=str(self.path),
            particle_type=ptype,
            time=self.time,
            redshift=self.redshift,
            box_cm=self.box.tolist(),
            periodic=int(self.periodic),
            kernel=self.kernel,
            smoothing_length_convention="kernel support radius H (W(r, H) = 0 for r >= H)",
            fields_without_units=", ".join(skipped),
        )
        return ds

    def _field(self, ptype: int, name: str, chunk_size: int) -> xr.DataArray:
        import dask.array as da

        pieces = []
        unit, factor = None, None
        for path, n in self._layout[ptype]:
            if n == 0:
                continue
            with h5py.File(path, "r") as f:
                group = f[f"PartType{ptype}"]
                stored = _stored_name(group, name)
                if stored is None:
                    if name != "Masses":
                        raise InputError(f"{path}: PartType{ptype} has no field {name!r}")
                    mass = self._mass_table(f, ptype, path)
                    pieces.append(da.full(n, mass, chunks=chunk_size))
                    this_unit, this_factor = self._units_of(path, f, None, "Masses")
                else:
                    ds = group[stored]
                    if ds.shape[0] != n:
                        raise InputError(
                            f"{path}: PartType{ptype}/{stored} holds {ds.shape[0]} rows but the "
                            f"header counts {n} particles"
                        )
                    field = _HDF5Field(path, ds.name, ds.shape, ds.dtype)
                    chunks = (chunk_size, *ds.shape[1:])
                    pieces.append(da.from_array(field, chunks=chunks, lock=False, asarray=True))
                    this_unit, this_factor = self._units_of(path, f, ds, name)
            if unit is None:
                unit, factor = this_unit, this_factor
            elif (unit, factor) != (this_unit, this_factor):
                raise InputError(
                    f"{path}: PartType{ptype}/{name} has units {this_unit} x {this_factor:g}, "
                    f"the first file {unit} x {factor:g}"
                )
        data = da.concatenate(pieces) if len(pieces) > 1 else pieces[0]
        if name != "ParticleIDs":
            data = data.astype(np.float64) * factor
            if name == "SmoothingLength":
                data = data * self.kernel_gamma
        dims = ("particle",) if data.ndim == 1 else ("particle", "axis")
        attrs = {"units": unit, "long_name": LONG_NAMES.get(name, name)}
        return xr.DataArray(data, dims=dims, attrs=attrs)

    def _mass_table(self, f: h5py.File, ptype: int, path: Path) -> float:
        table = np.asarray(f["Header"].attrs.get("MassTable", np.zeros(6)), dtype=float)
        if ptype >= table.size or not table[ptype] > 0:
            raise InputError(
                f"{path}: PartType{ptype} has no Masses dataset and MassTable[{ptype}] is 0"
            )
        return float(table[ptype])

    def _units_of(
        self, path: Path, f: h5py.File, ds: h5py.Dataset | None, name: str
    ) -> tuple[str, float]:
        """(cgs unit string, factor from stored values to physical cgs) of one dataset."""
        attrs = dict(ds.attrs) if ds is not None else {}
        where = f"{path}: {ds.name if ds is not None else name}"
        L = self.units["UnitLength_in_cm"]
        M = self.units["UnitMass_in_g"]
        V = self.units["UnitVelocity_in_cm_per_s"]
        if "written_by" in attrs and "units" in attrs:  # added by hydrotools (add_to_copy)
            unit = attrs["units"]
            return (unit.decode() if isinstance(unit, bytes) else str(unit)), 1.0
        if "U_L exponent" in attrs:  # SWIFT
            exps = {}
            for base, key in zip(_CGS_BASE, ("U_M", "U_L", "U_t", "U_T", "U_I"), strict=True):
                if f"{key} exponent" not in attrs:
                    raise InputError(f"{where}: unit attribute '{key} exponent' is missing")
                exps[base] = float(_scalar(attrs[f"{key} exponent"]))
            key = "Conversion factor to physical CGS (including cosmological corrections)"
            if key not in attrs:
                raise InputError(f"{where}: unit attribute {key!r} is missing")
            factor = float(_scalar(attrs[key]))
        elif "to_cgs" in attrs:  # GADGET-4
            try:
                l_, m_, v_ = (
                    float(_scalar(attrs[f"{k}_scaling"])) for k in ("length", "mass", "velocity")
                )
                a_, h_ = float(_scalar(attrs["a_scaling"])), float(_scalar(attrs["h_scaling"]))
            except KeyError as exc:
                raise InputError(f"{where}: unit attribute {exc.args[0]!r} is missing") from None
            a, hub = self._scale
            factor = float(_scalar(attrs["to_cgs"])) * a**a_ * hub**h_
            exps = {"g": m_, "cm": l_ + v_, "s": -v_}
            if name == "StarFormationRate":  # GADGET writes Msun/yr; to_cgs says so
                exps = {"g": 1.0, "s": -1.0}
        elif name == "StarFormationRate":
            factor, exps = M_SUN / YEAR, {"g": 1.0, "s": -1.0}
        elif name in GADGET_DIMENSIONS:
            if self._comoving:
                raise _UnknownUnits(
                    f"{where}: comoving snapshot without per-dataset unit attributes "
                    "(a and h scalings unknown)"
                )
            l_, m_, v_ = GADGET_DIMENSIONS[name]
            factor = L**l_ * M**m_ * V**v_
            exps = {"g": m_, "cm": l_ + v_, "s": -v_}
        else:
            raise _UnknownUnits(f"{where}: units unknown (no unit attributes, not a known field)")
        if not (np.isfinite(factor) and factor > 0):
            raise InputError(f"{where}: unit conversion factor {factor!r} is not finite and > 0")
        return unit_string(exps), factor


class _UnknownUnits(InputError):
    """A dataset whose units cannot be worked out (left out unless asked for by name)."""


def _stored_name(group: h5py.Group, name: str) -> str | None:
    if name in group:
        return name
    for swift, ours in SWIFT_NAMES.items():
        if ours == name and swift in group:
            return swift
    return None


def snapshot_files(path: str | Path) -> tuple[Path, ...]:
    """Every file of the snapshot that ``path`` names.

    ``path`` is a single file, or any file ``BASE.K.hdf5`` of a multi-file snapshot, or its
    ``BASE`` (``BASE.0.hdf5`` must exist). Multi-file snapshots list ``BASE.0.hdf5`` ...
    ``BASE.(NumFilesPerSnapshot-1).hdf5``.
    """
    path = Path(path)
    match = re.fullmatch(r"(.*)\.(\d+)\.(hdf5|h5)", path.name)
    if not path.is_file():
        first = path.with_name(path.name + ".0.hdf5")
        if not first.is_file():
            raise DataFileError(f"snapshot {path} does not exist")
        path, match = first, re.fullmatch(r"(.*)\.(\d+)\.(hdf5|h5)", first.name)
    n_files = _header_value(path, "NumFilesPerSnapshot", 1)
    if n_files <= 1:
        return (path,)
    if match is None:
        raise InputError(
            f"{path}: Header/NumFilesPerSnapshot = {n_files} but the name is not BASE.K.hdf5"
        )
    base, ext = match.group(1), match.group(3)
    files = tuple(path.with_name(f"{base}.{k}.{ext}") for k in range(n_files))
    for f in files:
        if not f.is_file():
            raise DataFileError(
                f"{path}: Header/NumFilesPerSnapshot = {n_files} but {f.name} does not exist"
            )
    return files


def _open_h5(path: Path) -> h5py.File:
    try:
        return h5py.File(path, "r")
    except OSError as exc:
        raise DataFileError(f"{path} is not an HDF5 snapshot ({exc})") from None


def _header_value(path: Path, key: str, default: Any) -> Any:
    with _open_h5(path) as f:
        if "Header" not in f:
            raise DataFileError(f"{path} is not a GADGET/SWIFT snapshot: it has no Header group")
        value = f["Header"].attrs.get(key)
    return default if value is None else _scalar(value)


def _counts(path: Path, header: Any, key: str) -> np.ndarray:
    if key not in header:
        raise DataFileError(f"{path} is not a GADGET/SWIFT snapshot: Header/{key} is missing")
    low = np.asarray(header[key], dtype=np.uint64).ravel()
    if key == "NumPart_Total" and "NumPart_Total_HighWord" in header:
        high = np.asarray(header["NumPart_Total_HighWord"], dtype=np.uint64).ravel()
        low = low + (high[: low.size] << np.uint64(32))
    return low.astype(np.int64)


def _code_of(f: h5py.File) -> str:
    code = f["Header"].attrs.get("Code", b"")
    code = code.decode() if isinstance(code, bytes) else str(code)
    if code.startswith("SWIFT") or "Cells" in f:
        return "SWIFT"
    if code.startswith("hydrotools"):
        return "hydrotools"
    if "Git_commit" in f["Header"].attrs or "Config" in f:
        return "GADGET-4"
    return "GADGET"


def _file_units(path: Path, f: h5py.File, given: dict[str, float] | None) -> dict[str, float]:
    if given is not None:
        units = {k: float(given[k]) for k in UNIT_KEYS}
        for key in UNIT_KEYS:
            if not (np.isfinite(units[key]) and units[key] > 0):
                raise InputError(f"given {key} = {units[key]!r} is not finite and > 0")
        return units
    units = {}
    swift = {
        "UnitLength_in_cm": "Unit length in cgs (U_L)",
        "UnitMass_in_g": "Unit mass in cgs (U_M)",
    }
    for key in ("UnitLength_in_cm", "UnitMass_in_g", "UnitVelocity_in_cm_per_s"):
        for group in ("Parameters", "Header"):
            if group in f and key in f[group].attrs:
                units[key] = float(_scalar(f[group].attrs[key]))
                break
        else:
            if "Units" in f and key in swift and swift[key] in f["Units"].attrs:
                units[key] = float(_scalar(f["Units"].attrs[swift[key]]))
            elif "Units" in f and key == "UnitVelocity_in_cm_per_s":
                ua = f["Units"].attrs
                if "Unit length in cgs (U_L)" in ua and "Unit time in cgs (U_t)" in ua:
                    units[key] = float(
                        _scalar(ua["Unit length in cgs (U_L)"])
                        / _scalar(ua["Unit time in cgs (U_t)"])
                    )
    for key in ("UnitLength_in_cm", "UnitMass_in_g", "UnitVelocity_in_cm_per_s"):
        if key not in units:
            raise InputError(
                f"{path}: unknown units: no {key} in Parameters or Header, nor a SWIFT Units "
                "group (GADGET-2 files do not store them: give the unit system, --units L,M,V)"
            )
        if not (np.isfinite(units[key]) and units[key] > 0):
            raise InputError(f"{path}: {key} = {units[key]!r} is not finite and > 0")
    return units


def _kernel_of(code: str, f: h5py.File, parameters: dict[str, Any]) -> tuple[str, float]:
    if code == "SWIFT":
        hs = f["HydroScheme"].attrs if "HydroScheme" in f else {}
        if "Kernel gamma" not in hs:
            raise InputError(
                f"{f.filename}: SWIFT snapshot without HydroScheme/'Kernel gamma': its "
                "smoothing lengths cannot be converted to kernel support radii"
            )
        name = hs.get("Kernel function", b"")
        name = name.decode() if isinstance(name, bytes) else str(name)
        # SWIFT's names: "Cubic spline (M4)", "Quartic spline (M5)", "Wendland C2", ...
        kernel = name.split(" (")[0].lower().replace(" ", "_").replace("_spline", "")
        return kernel, float(_scalar(hs["Kernel gamma"]))
    if code == "hydrotools":
        return str(parameters.get("kernel", "cubic")), 1.0
    config = f["Config"].attrs if "Config" in f else {}
    for order in ("C2", "C4", "C6"):  # GADGET-4's kernel options (the cubic spline otherwise)
        if f"WENDLAND_{order}_KERNEL" in config:
            return f"wendland_{order.lower()}", 1.0
    return "cubic", 1.0


def open_snapshot(path: str | Path, units: dict[str, float] | None = None) -> Snapshot:
    """Open a snapshot of hydrotools, GADGET-2/4 (HDF5) or SWIFT, single- or multi-file.

    Reads the headers only; :meth:`Snapshot.particles` gives lazy datasets.

    Parameters
    ----------
    path : str or Path
        A file, any file ``BASE.K.hdf5`` of a multi-file snapshot, or ``BASE``.
    units : dict, optional
        ``UnitLength_in_cm``, ``UnitMass_in_g``, ``UnitVelocity_in_cm_per_s`` of the file,
        for files that do not store them (GADGET-2); overrides the file's own.

    Raises
    ------
    DataFileError
        If a file is missing, not HDF5 or has no GADGET-style Header.
    InputError
        If particle counts disagree between the files and the header, or the units are unknown.
    """
    files = snapshot_files(path)
    first = files[0]
    with _open_h5(first) as f:
        if "Header" not in f:
            raise DataFileError(f"{first} is not a GADGET/SWIFT snapshot: it has no Header group")
        h = f["Header"].attrs
        code = _code_of(f)
        total = _counts(first, h, "NumPart_Total")
        units = _file_units(first, f, units)
        parameters: dict[str, Any] = {}
        comoving = False
        if "Parameters" in f:
            pa = f["Parameters"].attrs
            if "hydrotools_parameters" in pa:
                parameters = json.loads(pa["hydrotools_parameters"])
            else:
                parameters = {
                    k: (v.decode() if isinstance(v, bytes) else _scalar(v)) for k, v in pa.items()
                }
            comoving = bool(int(_scalar(pa.get("ComovingIntegrationOn", 0)) or 0))
        if code == "SWIFT" and "Cosmology" in f:
            comoving = bool(int(_scalar(f["Cosmology"].attrs.get("Cosmological run", 0))))
        kernel, gamma = _kernel_of(code, f, parameters)
        box = np.atleast_1d(np.asarray(h.get("BoxSizeXYZ", h.get("BoxSize", 0.0)), dtype=float))
        if box.size == 1:
            box = np.repeat(box, 3)
        time = float(_scalar(h.get("Time", 0.0)))
        redshift = float(_scalar(h.get("Redshift", 0.0)))
        hubble = float(_scalar(h.get("HubbleParam", parameters.get("HubbleParam", 1.0))) or 1.0)
        if code == "SWIFT":  # SWIFT's units have no h in them
            hubble = 1.0
        periodic = True
        if isinstance(parameters.get("Periodic"), int | float):
            periodic = bool(parameters["Periodic"])
        if code == "hydrotools":
            pa = f["Parameters"].attrs
            periodic = bool(int(_scalar(pa.get("Periodic", 1))))
        if code == "GADGET-4" and "Config" in f:
            periodic = "PERIODIC" in f["Config"].attrs
        dim = int(_scalar(h.get("Dimension", 3)))
        a = 1.0
        if comoving:  # lengths to physical: x a / h (SWIFT stores the scale factor)
            a = float(_scalar(h.get("Scale-factor", time))) if code == "SWIFT" else time
    layout: dict[int, list[tuple[Path, int]]] = {t: [] for t in range(total.size)}
    summed = np.zeros_like(total)
    for fp in files:
        with _open_h5(fp) as f:
            if "Header" not in f:
                raise DataFileError(f"{fp} is not a GADGET/SWIFT snapshot: it has no Header group")
            this = _counts(fp, f["Header"].attrs, "NumPart_ThisFile")
            if this.size != total.size:
                raise InputError(
                    f"{fp}: Header/NumPart_ThisFile has {this.size} types, "
                    f"NumPart_Total {total.size}"
                )
            for t in range(total.size):
                if this[t] > 0 and f"PartType{t}" not in f:
                    raise InputError(
                        f"{fp}: Header/NumPart_ThisFile[{t}] = {this[t]} but there is no "
                        f"PartType{t} group"
                    )
                layout[t].append((fp, int(this[t])))
            summed += this
    if np.any(summed != total):
        t = int(np.argmax(summed != total))
        raise InputError(
            f"{first}: inconsistent particle counts for PartType{t}: Header/NumPart_Total says "
            f"{total[t]}, the files' NumPart_ThisFile add up to {summed[t]}"
        )
    length = units["UnitLength_in_cm"] * (a / hubble)
    return Snapshot(
        path=Path(path),
        files=files,
        code=code,
        time=time,
        redshift=redshift,
        box=box * length,
        length_unit_cm=length,
        periodic=periodic,
        dim=dim,
        units=units,
        counts={t: int(n) for t, n in enumerate(total) if n > 0},
        kernel=kernel,
        kernel_gamma=gamma,
        parameters=parameters,
        _layout=layout,
        _comoving=comoving,
        _scale=(a, hubble),
    )


def add_to_copy(snap: Snapshot, ds: xr.Dataset, path: str | Path, force: bool = False) -> Path:
    """Write a copy of a single-file snapshot with ``ds``'s per-particle variables added.

    Each variable of ``ds`` (over ``particle``, in the snapshot's PartType0 order, which its
    ``ParticleIDs`` must confirm) becomes ``PartType0/<name>``, values as they are (cgs) with
    ``units`` and ``long_name`` attributes. Written atomically; the original is untouched.

    Raises
    ------
    InputError
        For multi-file snapshots, a name the snapshot already has, or particles out of order.
    """
    from hydrotools.io.datasets import check_output

    path = check_output(path, force)
    if len(snap.files) > 1:
        raise InputError(
            f"{snap.path}: adding fields to a copy needs a single-file snapshot "
            f"(this one has {len(snap.files)} files); write the netCDF output instead"
        )
    with h5py.File(snap.files[0], "r") as f:
        group = f["PartType0"]
        clash = [n for n in ds.data_vars if n != "ParticleIDs" and _stored_name(group, n)]
        if clash:
            raise InputError(f"{snap.path}: PartType0 already has {', '.join(clash)}")
        ids = _stored_name(group, "ParticleIDs")
        if ids is None or not np.array_equal(group[ids][...], ds["ParticleIDs"].values):
            raise InputError(f"{snap.path}: the particles are not in the snapshot's order")
    with atomic_path(path) as tmp:
        shutil.copyfile(snap.files[0], tmp)
        with h5py.File(tmp, "a") as f:
            for name, var in ds.data_vars.items():
                if name == "ParticleIDs":
                    continue
                out = f["PartType0"].create_dataset(name, data=var.values)
                out.attrs["units"] = var.attrs["units"]
                out.attrs["long_name"] = var.attrs["long_name"]
                out.attrs["written_by"] = f"hydrotools {__version__}"
    return path
