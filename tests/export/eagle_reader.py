"""An independent reader of EAGLE-format cooling tables, written to SWIFT's specification
(``src/cooling/EAGLE/cooling_tables.c``, ``cooling_rates.h``, ``interpolate.h``), not to
hydrotools' writer: it locates values on the axes as SWIFT's ``get_index_1d`` does (distance
from the first bin over the mean spacing, clamped to the ends), interpolates log10 T in
(n_H, He, log10 u) and Net_Cooling in (n_H, He, log10 T) linearly, and between the two
bracketing redshift files linearly in z."""

from __future__ import annotations

from pathlib import Path

import h5py
import numpy as np


def index_1d(axis: np.ndarray, x: float) -> tuple[int, float]:
    """SWIFT's get_index_1d: (i, dx) with x = axis[i] + dx (axis[i+1] - axis[i])."""
    eps = 1e-4
    n = len(axis)
    delta = (n - 1) / (axis[-1] - axis[0])
    if x < axis[0] + eps:
        return 0, 0.0
    if x < axis[-1] - eps:
        i = int((x - axis[0]) * delta)
        return i, float((x - axis[i]) * delta)
    return n - 2, 1.0


def _lerp3(table: np.ndarray, idx: list[tuple[int, float]]) -> float:
    """Trilinear interpolation of table[a, b, c] at (index, offset) triples."""
    out = 0.0
    for corner in range(8):
        w, ix = 1.0, []
        for axis, (i, d) in enumerate(idx):
            bit = (corner >> axis) & 1
            w *= d if bit else 1.0 - d
            ix.append(i + bit)
        out += w * float(table[tuple(ix)])
    return out


class EagleTables:
    """The tables of one folder, read as SWIFT reads them."""

    def __init__(self, folder: str | Path):
        self.folder = Path(folder)
        lines = (self.folder / "redshifts.dat").read_text().split("\n")
        n = int(lines[0])
        self.redshifts = np.array([float(x) for x in lines[1 : 1 + n]], dtype=np.float32)
        assert n == 49 and np.all(np.diff(self.redshifts) > 0)
        with h5py.File(self.folder / f"z_{self.redshifts[0]:1.3f}.hdf5", "r") as f:
            assert int(f["Header/Number_of_temperature_bins"][()]) == 176
            assert int(f["Header/Number_of_density_bins"][()]) == 41
            assert int(f["Header/Number_of_helium_fractions"][()]) == 7
            assert int(f["Header/Number_of_metals"][()]) == 9
            assert int(f["Header/Abundances/Number_of_abundances"][()]) == 11
            self.log_T = np.log10(f["Solar/Temperature_bins"][:].astype(np.float32))
            self.log_nH = np.log10(f["Solar/Hydrogen_density_bins"][:].astype(np.float32))
            self.He = f["Metal_free/Helium_mass_fraction_bins"][:]
            self.log_u = np.log10(f["Metal_free/Temperature/Energy_density_bins"][:])
        self._cache: dict[str, tuple[np.ndarray, np.ndarray]] = {}

    def _file(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        if name not in self._cache:
            with h5py.File(self.folder / name, "r") as f:
                # SWIFT stores -Net_Cooling as heating and log10 of the temperatures
                net = f["Metal_free/Net_Cooling"][:]  # (He, T, n_H)
                logT = np.log10(f["Metal_free/Temperature/Temperature"][:])  # (He, u, n_H)
                for metal in ("Carbon", "Oxygen", "Iron"):
                    assert f[f"{metal}/Net_Cooling"].shape == (176, 41)
            self._cache[name] = (net, logT)
        return self._cache[name]

    def _at(self, name: str, nH: float, u: float, He: float) -> tuple[float, float]:
        net, logT = self._file(name)
        i_n = index_1d(self.log_nH, np.log10(nH))
        i_he = index_1d(self.He, He)
        i_u = index_1d(self.log_u, np.log10(u))
        lt = _lerp3(logT, [i_he, i_u, i_n])
        i_t = index_1d(self.log_T, lt)
        return _lerp3(net, [i_he, i_t, i_n]), 10.0**lt

    def net_cooling(self, z: float, nH: float, u: float, He: float) -> tuple[float, float]:
        """(Lambda_net / n_H^2 [erg cm^3 s^-1], T [K]) of metal-free gas at (z, n_H, u)."""
        zs = self.redshifts
        if z <= zs[0]:
            return self._at(f"z_{zs[0]:1.3f}.hdf5", nH, u, He)
        i = int(np.searchsorted(zs, z) - 1)
        dz = (z - zs[i]) / (zs[i + 1] - zs[i])
        lo = self._at(f"z_{zs[i]:1.3f}.hdf5", nH, u, He)
        hi = self._at(f"z_{zs[i + 1]:1.3f}.hdf5", nH, u, He)
        return (1 - dz) * lo[0] + dz * hi[0], (1 - dz) * lo[1] + dz * hi[1]
