"""hydrotools' equilibrium cooling against Grackle's (gracklepy, primordial_chemistry = 1).

Optional, like ``bench_grackle.py``: needs ``pip install gracklepy`` (the ``bench`` extra).
On a grid of T (10^4..10^8 K, every 0.25 dex), X = 0.76:

* hydrotools: the Katz96 ionisation equilibrium and Lambda_net of ``CoolingModel``;
* Grackle: the six species relaxed to equilibrium at fixed T (``solve_chemistry`` with
  radiative cooling off, the internal energy reset to the target T after each call, until
  the species change by < 1e-10), then Lambda_net = -rho u / t_cool from
  ``calculate_cooling_time`` with cooling on (its own rates: Abel et al. 1997 / Hui & Gnedin
  1997 fits, Grackle's Compton term against the CMB at z).

Without ``--uvb-file``: no UV background, z = 0, n_H = 0.1 and 1 cm^-3. With
``--uvb-file CloudyData_UVB=HM2012.h5`` (Grackle's data file; the gracklepy wheel does not
ship it) and ``--redshift z``: both codes take the same background, the file's UVBRates
(Haardt & Madau 2012: k24, k26, k25 = Gamma of H0, He0, He+ [s^-1], piHI, piHeI, piHeII
[eV s^-1]), Grackle from the file and hydrotools as a TREECOOL table written from it (linear
in log10(1+z) between the file's redshifts, where Grackle interpolates in its own way: the
two agree at the file's nodes), at n_H = 1e-4, 1e-2 and 1 cm^-3. The rate fits still differ,
the background does not: a like-with-like comparison.

Prints a markdown table: log10 T, n_H, Lambda_net / n_H^2 of both, their ratio, and x_HI and
x_e of both.

Run: ``.venv/bin/python benchmarks/grackle_accuracy.py [--uvb-file F --redshift Z]``.
"""

import argparse
import tempfile
from pathlib import Path

import numpy as np

from hydrotools.constants import M_PROTON
from hydrotools.cooling import CoolingModel, uvb_from_name
from hydrotools.cooling.cooling import U_PER_T
from hydrotools.cooling.uvb import TreecoolUVB

X = 0.76
LOG_T = np.arange(4.0, 8.001, 0.25)
N_H = (0.1, 1.0)
N_H_UVB = (1e-4, 1e-2, 1.0)


EV = 1.602176634e-12  # erg


def treecool_from_grackle(data_file: str, out: Path) -> Path:
    """Write the UVBRates of a Grackle data file as a TREECOOL table (log10(1+z), Gamma_HI,
    Gamma_HeI, Gamma_HeII [s^-1], eps_HI, eps_HeI, eps_HeII [erg s^-1])."""
    import h5py

    with h5py.File(data_file, "r") as f:
        g = f["UVBRates"]
        z = g["z"][:]
        cols = [g["Chemistry/k24"][:], g["Chemistry/k26"][:], g["Chemistry/k25"][:]]
        cols += [g[f"Photoheating/{k}"][:] * EV for k in ("piHI", "piHeI", "piHeII")]
    np.savetxt(out, np.column_stack([np.log10(1.0 + z), *cols]), fmt="%.8e")
    return out


def grackle_equilibrium(nH: float, T: np.ndarray, data_file: str | None, redshift: float):
    """Grackle's equilibrium x_HI, x_e and Lambda_net [erg s^-1 cm^-3] at n_H and each T."""
    from bench_grackle import grackle

    n = T.size
    c, fc = grackle(n, radiative_cooling=False, data_file=data_file, redshift=redshift)
    v2 = c.velocity_units**2
    fc["density"][:] = nH / X
    y = (1 - X) / (4 * X)
    fc["HI_density"][:] = 0.5 * nH  # any start: the chemistry forgets it
    fc["HII_density"][:] = 0.5 * nH
    fc["HeI_density"][:] = 4 * y * nH / 3
    fc["HeII_density"][:] = 4 * y * nH / 3
    fc["HeIII_density"][:] = 4 * y * nH / 3
    fc["e_density"][:] = fc["HII_density"] + fc["HeII_density"] / 4 + fc["HeIII_density"] / 2
    for k in ("x_velocity", "y_velocity", "z_velocity"):
        fc[k][:] = 0.0
    fc["internal_energy"][:] = U_PER_T * T / 0.6 / v2
    prev = None
    for _ in range(20000):
        fc.calculate_temperature()
        fc["internal_energy"][:] *= T / fc["temperature"]
        fc.solve_chemistry(1.0)  # 1 Myr (Grackle sub-cycles; longer calls hit its 1e4 cap)
        now = np.stack([fc["HI_density"], fc["e_density"]]) / nH
        if prev is not None and np.max(np.abs(now / prev - 1)) < 1e-10:
            break
        prev = now
    fc.calculate_temperature()
    fc["internal_energy"][:] *= T / fc["temperature"]
    c.with_radiative_cooling = 1
    c.initialize()
    fc.calculate_cooling_time()
    rho = nH * M_PROTON / X
    u = fc["internal_energy"] * v2
    net = -rho * u / (fc["cooling_time"] * c.time_units)
    return fc["HI_density"] / nH, fc["e_density"] / nH, net


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--uvb-file", help="Grackle data file with UVBRates (HM2012); none: no UVB")
    ap.add_argument("--redshift", type=float, default=0.0, help="redshift of the background")
    a = ap.parse_args()
    T = 10**LOG_T
    with tempfile.TemporaryDirectory() as tmp:
        if a.uvb_file:
            uvb = TreecoolUVB(treecool_from_grackle(a.uvb_file, Path(tmp) / "TREECOOL"), "HM2012")
            n_H = N_H_UVB
        else:
            uvb, n_H = uvb_from_name("none"), N_H
        m = CoolingModel(X, uvb, a.redshift)
        print(
            "| log10 T | n_H | Lambda/n_H^2 ours | Grackle | ours/Grackle | x_HI ours | Grackle "
            "| x_e ours | Grackle |"
        )
        print("|---|---|---|---|---|---|---|---|---|")
        for nH in n_H:
            eq = m.equilibrium(np.full(T.size, nH), T)
            ours = m.net_cooling(np.full(T.size, nH), T)
            xHI, xe, net = grackle_equilibrium(nH, T, a.uvb_file, a.redshift)
            for k in range(T.size):
                print(
                    f"| {LOG_T[k]:.2f} | {nH:g} | {ours[k] / nH**2:.3e} | {net[k] / nH**2:.3e} "
                    f"| {ours[k] / net[k]:.3f} | {eq['x_HI'][k]:.3e} | {xHI[k]:.3e} "
                    f"| {eq['x_e'][k]:.4f} | {xe[k]:.4f} |"
                )


if __name__ == "__main__":
    main()
