"""hydrotools' cooling against Grackle (gracklepy) on the same cells, one thread, alternately.

Optional: needs ``pip install gracklepy`` (benchmark-only, not a hydrotools dependency). Both
codes get the cells of ``bench_cooling`` (n_H log-uniform in 1e-6..1e2 cm^-3, T in 1e2..1e8 K,
no UV background, X = 0.76) with hydrotools' equilibrium species, Grackle with
primordial_chemistry = 1 (six species), and are timed alternately in this process, best of
``--repeat``:

(a) cooling time from the stored species (Grackle ``calculate_cooling_time``; hydrotools
    T from u and x_e, then ``net_cooling_species_grid``);
(b) one step of ``--dt`` with non-equilibrium chemistry (Grackle ``solve_chemistry``;
    hydrotools ``evolve_chemistry_grid`` at Grackle's sub-step factor 0.1);
(c) hydrotools' equilibrium step warm-started from the stored x_e (``gas_step``).

The rate fits differ (Katz96 against Grackle's Abel et al. 1997 / Hui & Gnedin 1997), so the
two codes' answers differ too; this script times, it does not compare answers.

Run: ``NUMBA_NUM_THREADS=1 OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_grackle.py``.
"""

import argparse
import time

import numpy as np

from hydrotools.constants import M_PROTON, YEAR
from hydrotools.cooling import CoolingModel, uvb_from_name
from hydrotools.cooling.chemistry import (
    STEP_FACTOR,
    evolve_chemistry_grid,
    net_cooling_species_grid,
)
from hydrotools.cooling.cooling import NO_LOOKUP, U_PER_T
from hydrotools.cooling.model import SPECIES
from hydrotools.sph.subgrid import gas_step

X = 0.76


def cells(n: int, seed: int = 1):
    rng = np.random.default_rng(seed)
    return 10 ** rng.uniform(-6, 2, n), 10 ** rng.uniform(2, 8, n)


def grackle(
    n: int, radiative_cooling: bool = True, data_file: str | None = None, redshift: float = 0.0
):
    """gracklepy's primordial_chemistry = 1, in units of m_p cm^-3, kpc and Myr, and a
    FluidContainer of n cells (``radiative_cooling``: Grackle's with_radiative_cooling).
    Without ``data_file`` there is no UV background; with one (a Grackle data file such as
    CloudyData_UVB=HM2012.h5) its UVBRates are the background, at ``redshift`` (the Compton
    term's too: a = 1 / (1 + z) in physical coordinates)."""
    from gracklepy import FluidContainer, chemistry_data

    c = chemistry_data()
    c.use_grackle = 1
    c.with_radiative_cooling = int(radiative_cooling)
    c.primordial_chemistry = 1
    c.metal_cooling = 0
    c.UVbackground = int(data_file is not None)
    if data_file is not None:
        c.grackle_data_file = str(data_file)
    c.comoving_coordinates = 0
    c.a_units = 1.0
    c.a_value = 1.0 / (1.0 + redshift)
    c.density_units = M_PROTON
    c.length_units = 3.085677581e21
    c.time_units = 1e6 * YEAR
    c.set_velocity_units()
    c.HydrogenFractionByMass = X
    c.initialize()
    return c, FluidContainer(c, n)


def best(f, repeat):
    t = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        f()
        t.append(time.perf_counter() - t0)
    return min(t)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=200_000)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--dt-yr", type=float, default=1e5, help="the step of (b) [yr]")
    a = ap.parse_args()
    m = CoolingModel(X, uvb_from_name("none"), 0.0)
    nH, T = cells(a.n)
    eq = m.equilibrium(nH, T)
    rho = nH * M_PROTON / X
    u = U_PER_T * T / eq["mu"]
    x = np.ascontiguousarray(np.stack([eq[k] for k in SPECIES[:5]], axis=1))
    dt = a.dt_yr * YEAR
    c, fc = grackle(a.n)
    v2 = c.velocity_units**2

    def load_grackle():
        fc["density"][:] = nH / X
        fc["HI_density"][:] = eq["x_HI"] * nH
        fc["HII_density"][:] = eq["x_HII"] * nH
        fc["HeI_density"][:] = 4 * eq["x_HeI"] * nH
        fc["HeII_density"][:] = 4 * eq["x_HeII"] * nH
        fc["HeIII_density"][:] = 4 * eq["x_HeIII"] * nH
        fc["e_density"][:] = eq["x_e"] * nH
        fc["internal_energy"][:] = u / v2
        for k in ("x_velocity", "y_velocity", "z_velocity"):
            fc[k][:] = 0.0

    out = np.empty(a.n)

    def ours_a():
        xe = x[:, 1] + x[:, 3] + 2 * x[:, 4]
        Tn = (1 + 4 * m.y) / (1 + m.y + xe) * u / U_PER_T
        net_cooling_species_grid(nH, Tn, x, m.table, m.params, out)

    bufs = [np.empty(a.n), np.empty(a.n), np.empty((a.n, 6))]
    ints = [np.empty(a.n, dtype=np.int64), np.empty(a.n, dtype=np.int64)]
    dts = np.full(a.n, dt)

    def ours_b():
        evolve_chemistry_grid(
            nH, rho, u, x, dts, False, STEP_FACTOR, 10**6, m.table, m.params, *bufs, *ints
        )

    s = np.zeros(32)
    act = np.ones(a.n, dtype=bool)
    g_out = [np.empty(a.n) for _ in range(4)]

    def ours_c():
        gas_step(
            u,
            rho,
            dts,
            act,
            True,
            False,
            s,
            m.table,
            m.params,
            NO_LOOKUP,
            g_out[0],
            g_out[1],
            g_out[2],
            eq["x_e"],
            g_out[3],
        )

    def grackle_a():
        load_grackle()
        fc.calculate_cooling_time()

    def grackle_b():
        load_grackle()
        fc.solve_chemistry(dt / c.time_units)

    load = best(load_grackle, a.repeat)  # subtracted: filling Grackle's arrays is not its cost
    for f in (ours_a, ours_b, ours_c, grackle_a, grackle_b):
        f()  # compile / warm up
    rows = []
    for name, ours, theirs in (
        ("(a) cooling time from stored species", ours_a, grackle_a),
        ("(b) one non-equilibrium step", ours_b, grackle_b),
        ("(c) equilibrium step, warm start", ours_c, None),
    ):
        t_o, t_g = [], []
        for _ in range(a.repeat):  # alternately
            t_o.append(best(ours, 1))
            if theirs is not None:
                t_g.append(best(theirs, 1) - load)
        o = min(t_o) / a.n * 1e9
        g = min(t_g) / a.n * 1e9 if t_g else float("nan")
        rows.append((name, o, g))
    print(f"{a.n} cells, 1 thread, dt = {a.dt_yr:g} yr, best of {a.repeat} (ns per cell)")
    print(f"{'':40s} {'hydrotools':>12s} {'gracklepy':>12s} {'ratio':>7s}")
    for name, o, g in rows:
        print(f"{name:40s} {o:12.0f} {g:12.0f} {o / g:7.2f}")


if __name__ == "__main__":
    main()
