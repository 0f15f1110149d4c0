"""``hydrotools export swift``: an SPH run's set-up as a SWIFT run folder.

Writes ``ics.hdf5`` (:func:`hydrotools.io.writers.swift.write_swift_ics`: SWIFT's IC layout,
``Units`` group, h = H / gamma_K), ``params.yml`` (the sections of SWIFT's
``examples/parameter_example.yml``), ``coolingtables/`` (EAGLE-format tables of our Katz96
model, :mod:`hydrotools.export.cooling_tables`) with cooling, ``configure.sh`` (the configure
line), ``job.sh`` (SLURM) and a README with the mapping of every option.

What maps (SWIFT 8a8f0d79):

* the scheme: ``--with-hydro=gadget2`` is GADGET-2's entropy SPH with the signal-velocity
  viscosity (beta = 3) and the Balsara switch, ``SPH:viscosity_alpha`` = alpha; SWIFT's
  ``resolution_eta`` = h / mean spacing with H = gamma_K h, so N_ngb = (4 pi / 3)
  (gamma_K eta)^3 in 3-D (pi (gamma_K eta)^2 in 2-D, 2 gamma_K eta in 1-D); dt = 2 gamma_K
  ``CFL_condition`` h / v_sig, so ``CFL_condition`` = courant / 2; kernels
  ``--with-kernel=cubic-spline`` / ``wendland-C2``; ``--with-hydro-dimension``;
  ``--with-adiabatic-index`` (5/3, 7/5, 4/3 or 2); boxes of any shape (``BoxSize`` (3,));
* cooling: ``--with-cooling=EAGLE --with-chemistry=EAGLE`` reading the exported tables, metal
  abundances zero (``EAGLEChemistry``), reionisation heat injections off; SWIFT's
  non-cosmological runs take the z = 0 tables;
* star formation: SWIFT has no SH03 multiphase model, no SH03 winds and no Katz96 scheme.

Gravity: :func:`_gravity` maps the ``gravity:`` section to ``Gravity:`` (``eta``, ``MAC``,
``theta_cr``, the baryon and DM softenings, ``mesh_side_length``) and ``--self-gravity``.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import yaml

from hydrotools.cooling.uvb import uvb_from_name
from hydrotools.export.cooling_tables import LOG_T_RANGE, write_eagle_tables
from hydrotools.export.setup import (
    APPROXIMATE,
    EXACT,
    NONE,
    Item,
    StartState,
    mapping_table,
    particle_counts,
    prepare_folder,
    refuse_inexpressible,
    slurm_script,
    start_state,
    write_text,
)
from hydrotools.io.writers.swift import swift_kernel, write_swift_ics
from hydrotools.sph.config import SPHRunConfig

#: Adiabatic indices SWIFT compiles (``--with-adiabatic-index``).
GAMMAS = {"5/3": 5 / 3, "7/5": 7 / 5, "4/3": 4 / 3, "2": 2.0}


def resolution_eta(n_ngb: float, gamma_k: float, dim: int) -> float:
    """SWIFT's ``resolution_eta`` of a neighbour number within the support radius."""
    if dim == 3:
        return (3.0 * n_ngb / (4.0 * math.pi)) ** (1.0 / 3.0) / gamma_k
    if dim == 2:
        return math.sqrt(n_ngb / math.pi) / gamma_k
    return n_ngb / (2.0 * gamma_k)


def plan(cfg: SPHRunConfig, box: np.ndarray) -> tuple[list[Item], dict, list[str]]:
    """The mapping items, the ``params.yml`` content and the configure options of a run."""
    s, U = cfg.scheme, cfg.units
    _, gamma_k = swift_kernel(s.kernel, cfg.dim)
    items: list[Item] = []
    add = items.append
    n_snap = cfg.n_snapshots
    eta = resolution_eta(s.n_ngb, gamma_k, cfg.dim)
    params: dict = {
        "MetaData": {"run_name": "hydrotools export"},
        "InternalUnitSystem": {
            "UnitMass_in_cgs": U.mass,
            "UnitLength_in_cgs": U.length,
            "UnitVelocity_in_cgs": U.velocity,
            "UnitCurrent_in_cgs": 1.0,
            "UnitTemp_in_cgs": 1.0,
        },
        "TimeIntegration": {
            "time_begin": 0.0,
            "time_end": cfg.t_end,
            "dt_min": cfg.dt_min,
            "dt_max": cfg.t_end / n_snap,
        },
        "Snapshots": {
            "basename": "snapshot",
            "time_first": cfg.t_end / n_snap,
            "delta_time": cfg.t_end / n_snap,
        },
        "Statistics": {"delta_time": cfg.t_end / n_snap / 10.0},
        "SPH": {
            "resolution_eta": eta,
            "CFL_condition": s.courant / 2.0,
            "viscosity_alpha": s.alpha,
            "H_mass_fraction": cfg.physics.gas.hydrogen_fraction,
            "minimal_temperature": 0.0,
        },
        "InitialConditions": {"file_name": "./ics.hdf5", "periodic": 1},
    }
    hydro = "gadget2" if s.formulation == "entropy" else "minimal"
    kernel = {"cubic": "cubic-spline", "wendland_c2": "wendland-C2"}[s.kernel]
    opts = [f"--with-hydro={hydro}", f"--with-kernel={kernel}"]
    opts.append(f"--with-hydro-dimension={cfg.dim}")
    add(
        Item(
            "units",
            f"{U.length:g} cm, {U.mass:g} g, {U.velocity:g} cm/s",
            "InternalUnitSystem",
            EXACT,
            "the ICs' Units group holds the same",
        )
    )
    add(
        Item(
            "t_end, n_snapshots",
            f"{cfg.t_end:g}, {n_snap}",
            "TimeIntegration:time_end, Snapshots:time_first = delta_time",
            EXACT,
        )
    )
    add(
        Item(
            "problem (box)",
            " x ".join(f"{b:g}" for b in box),
            "Header/BoxSize (3 sides)",
            EXACT,
            "periodic",
        )
    )
    add(Item("dim", str(cfg.dim), opts[-1], EXACT))
    gamma = next((k for k, v in GAMMAS.items() if abs(v - cfg.gamma) < 1e-12), None)
    if gamma is None:
        add(
            Item(
                "gamma",
                f"{cfg.gamma:.6g}",
                "--with-adiabatic-index=5/3",
                NONE,
                "SWIFT compiles gamma = 5/3, 7/5, 4/3 or 2 only",
            )
        )
        gamma = "5/3"
    else:
        add(Item("gamma", f"{cfg.gamma:.6g}", f"--with-adiabatic-index={gamma}", EXACT))
    opts.append(f"--with-adiabatic-index={gamma}")
    add(
        Item(
            "scheme.kernel",
            s.kernel,
            f"--with-kernel={kernel}",
            EXACT,
            f"SWIFT stores h = H / {gamma_k:.6f}",
        )
    )
    add(
        Item(
            "scheme.n_ngb",
            f"{s.n_ngb:g}",
            f"SPH:resolution_eta {eta:.6f}",
            EXACT,
            "same neighbour number within the support radius",
        )
    )
    if s.formulation == "entropy":
        add(
            Item(
                "scheme.formulation",
                "entropy",
                "--with-hydro=gadget2",
                EXACT,
                "GADGET-2 SPH (Springel 2005)",
            )
        )
    else:
        add(
            Item(
                "scheme.formulation",
                "energy",
                "--with-hydro=minimal",
                APPROXIMATE,
                "SWIFT's minimal SPH evolves u, with a constant alpha and no Balsara switch",
            )
        )
    if s.viscosity == "signal":
        add(
            Item(
                "scheme.viscosity, scheme.alpha",
                f"signal, {s.alpha:g}",
                f"SPH:viscosity_alpha {s.alpha:g}",
                EXACT,
                "signal velocity with beta = 3",
            )
        )
    else:
        add(
            Item(
                "scheme.viscosity",
                "monaghan",
                f"SPH:viscosity_alpha {s.alpha:g}",
                NONE,
                "SWIFT's GADGET-2 scheme has the signal-velocity form only",
            )
        )
    add(
        Item(
            "scheme.balsara",
            str(s.balsara),
            "Balsara switch (always on)",
            EXACT if s.balsara or hydro == "minimal" else APPROXIMATE,
            "" if s.balsara else "SWIFT's GADGET-2 scheme cannot switch it off",
        )
    )
    add(
        Item(
            "scheme.courant",
            f"{s.courant:g}",
            f"SPH:CFL_condition {s.courant / 2:g}",
            EXACT,
            "SWIFT: dt = 2 gamma_K CFL h / v_sig = 2 CFL H / v_sig",
        )
    )
    add(
        Item(
            "scheme.time_steps",
            s.time_steps,
            "individual power-of-two steps, limiter",
            APPROXIMATE,
            "SWIFT always steps particles individually (dt_max = snapshot interval)",
        )
    )
    add(
        Item(
            "dt_min",
            f"{cfg.dt_min:g}",
            f"TimeIntegration:dt_min {cfg.dt_min:g}",
            EXACT,
            "SWIFT stops when a step falls below it",
        )
    )
    _subgrid(cfg, items, params, opts)
    _gravity(cfg, items, params, opts)
    return items, params, opts


def _subgrid(cfg: SPHRunConfig, items: list[Item], params: dict, opts: list[str]) -> None:
    ph, add = cfg.physics, items.append
    gas = ph.gas
    if ph.cooling != "off":
        opts += ["--with-cooling=EAGLE", "--with-chemistry=EAGLE"]
        X = gas.hydrogen_fraction
        params["EAGLECooling"] = {
            "dir_name": "./coolingtables/",
            # above the last table redshift: SWIFT adds Compton cooling analytically only there
            "H_reion_z": 11.5,
            "H_reion_eV_p_H": 0.0,
            "He_reion_z_centre": 3.5,
            "He_reion_z_sigma": 0.5,
            "He_reion_eV_p_H": 0.0,
        }
        # SWIFT's guess of the task count overflowed with cooling on the 16^3 cooling box
        params["Scheduler"] = {"tasks_per_cell": 64}
        # SWIFT refuses cooling without a temperature floor: the tables' lowest temperature
        params["SPH"]["minimal_temperature"] = float(10.0 ** LOG_T_RANGE[0])
        add(
            Item(
                "(temperature floor)",
                "none",
                f"SPH:minimal_temperature {10.0 ** LOG_T_RANGE[0]:g} K",
                APPROXIMATE,
                "SWIFT needs a floor with cooling: the tables' lowest temperature",
            )
        )
        chem = {
            "init_abundance_metal": 0.0,
            "init_abundance_Hydrogen": X,
            "init_abundance_Helium": 1.0 - X,
        }
        for el in ("Carbon", "Nitrogen", "Oxygen", "Neon", "Magnesium", "Silicon", "Iron"):
            chem[f"init_abundance_{el}"] = 0.0
        params["EAGLEChemistry"] = chem
        add(
            Item(
                "physics.cooling",
                ph.cooling,
                "--with-cooling=EAGLE, coolingtables/",
                APPROXIMATE,
                "our Katz96 Lambda_net and x_e on SWIFT's EAGLE grid (0.04 dex "
                "in T, 0.25 dex in n_H): within 1% above 1e5 K for n_H >= 1e-3 cm^-3, up to "
                "2% at 2e4-1e5 K (tested)",
            )
        )
        add(
            Item(
                "physics.gas.hydrogen_fraction, uvb",
                f"{X:g}, {gas.uvb}",
                "EAGLEChemistry abundances, the tables' UV background",
                EXACT,
                "metal-free gas",
            )
        )
        if gas.redshift > 0:
            add(
                Item(
                    "physics.gas.redshift",
                    f"{gas.redshift:g}",
                    "z = 0 tables",
                    APPROXIMATE,
                    "SWIFT's non-cosmological runs cool with the z = 0 tables",
                )
            )
        if ph.cooling_time_step > 0:
            add(
                Item(
                    "physics.cooling_time_step",
                    f"{ph.cooling_time_step:g}",
                    "-",
                    APPROXIMATE,
                    "SWIFT's EAGLE cooling is implicit, without a cooling-time step limit",
                )
            )
    if ph.star_formation == "sh03":
        add(
            Item(
                "physics.star_formation",
                "sh03",
                "--with-star-formation=none",
                NONE,
                "SWIFT has no SH03 multiphase model (its EAGLE star formation is a pressure law "
                "on an entropy floor): exported without star formation",
            )
        )
        if ph.winds:
            add(Item("physics.winds", "true", "-", NONE, "SWIFT has no SH03 winds"))
    elif ph.star_formation == "katz96":
        add(
            Item(
                "physics.star_formation",
                "katz96",
                "--with-star-formation=none",
                NONE,
                "SWIFT has no Katz96 star formation: exported without star formation",
            )
        )


def _gravity(cfg: SPHRunConfig, items: list[Item], params: dict, opts: list[str]) -> None:
    """Self-gravity (``gravity:``): the ``Gravity:`` section (eta, the opening criterion, the
    softenings of baryons and dark matter, TreePM's mesh), ``PhysicalConstants:G`` when the
    run sets G, open boundaries; SWIFT runs with ``--self-gravity`` (:func:`run_flags`)."""
    add = items.append
    g = cfg.gravity
    if not g.enabled:
        add(Item("(gravity)", "off", "swift --hydro (no --self-gravity)", EXACT))
        return
    sv = g.solver
    if not cfg.periodic:
        params["InitialConditions"]["periodic"] = 0
        add(Item("problem (boundaries)", "isolated", "InitialConditions:periodic 0", EXACT))
    if not g.self_gravity:
        add(Item("gravity.self_gravity", "false", "(none)", NONE, "--self-gravity is all or none"))
    if g.external.kind != "none":
        add(
            Item(
                "gravity.external",
                g.external.kind,
                "(none)",
                NONE,
                "SWIFT has --with-ext-potential=point-mass|hernquist|nfw with parameters of "
                "its own; not mapped",
            )
        )
    grav: dict = {"eta": g.eta, "theta_cr": sv.theta}
    if sv.opening == "geometric":
        grav["MAC"] = "geometric"
    else:
        grav.update(MAC="adaptive", epsilon_fmm=sv.err_tol_force)
    types = cfg.particle_types()
    baryons = sorted({g.softening_of(t) for t in types if t != "dark_matter"})
    if baryons:
        grav["comoving_baryon_softening"] = baryons[0]
        grav["max_physical_baryon_softening"] = baryons[0]
    if "dark_matter" in types:
        grav["comoving_DM_softening"] = g.softening_of("dark_matter")
        grav["max_physical_DM_softening"] = g.softening_of("dark_matter")
    if cfg.periodic:
        grav.update(mesh_side_length=sv.mesh, a_smooth=sv.asmth, r_cut_max=sv.rcut)
    params["Gravity"] = grav
    add(Item("gravity.eta", f"{g.eta:g}", f"Gravity:eta {g.eta:g}", EXACT))
    add(
        Item(
            "gravity.softening",
            ", ".join(f"{t} {g.softening_of(t):g}" for t in types),
            "Gravity:comoving_/max_physical_ baryon and DM softenings",
            APPROXIMATE if len(baryons) <= 1 else NONE,
            "the same Plummer-equivalent epsilon, softened with SWIFT's Wendland C2, not GADGET's "
            "spline" + ("" if len(baryons) <= 1 else "; SWIFT has one baryon softening"),
        )
    )
    add(
        Item(
            "gravity.solver",
            f"{sv.method}, {sv.opening}, theta {sv.theta:g}",
            f"Gravity:MAC {grav['MAC']}, theta_cr {sv.theta:g}"
            + (f", mesh_side_length {sv.mesh}" if cfg.periodic else ""),
            APPROXIMATE,
            "SWIFT's fast multipole method with its own MAC, not a Barnes-Hut tree",
        )
    )
    if g.G > 0.0:
        params["PhysicalConstants"] = {"G": g.G}
        add(Item("gravity.G", f"{g.G:g}", f"PhysicalConstants:G {g.G:g}", EXACT))


def run_flags(cfg: SPHRunConfig) -> str:
    """The flags of the swift command line the set-up needs."""
    flags = "--hydro" if cfg.particle_types() != ("dark_matter",) else ""
    if cfg.physics.cooling != "off":
        flags += " --cooling"
    if cfg.gravity.enabled:
        flags += " --self-gravity"
    return flags.strip()


def export(
    cfg: SPHRunConfig,
    out: Path,
    config_name: str = "CONFIG",
    overrides: tuple[str, ...] = (),
    allow_approximate: bool = False,
    force: bool = False,
    state: StartState | None = None,
) -> list[Path]:
    """Write the SWIFT run folder of ``cfg`` into ``out``; returns the files written.

    Raises
    ------
    InputError
        If ``out`` exists (without ``force``) or an option has no SWIFT equivalent (without
        ``allow_approximate``): the message names the options.
    """
    from hydrotools.sph.simulation import scheme_params

    box = np.array(scheme_params(cfg).length, dtype=float)
    items, params, opts = plan(cfg, box)
    refuse_inexpressible(items, "SWIFT", allow_approximate)
    prepare_folder(out, force)
    st = state or start_state(cfg)
    kernel = swift_kernel(cfg.scheme.kernel, cfg.dim)
    files = [
        write_swift_ics(
            out / "ics.hdf5", box=st.box, dim=st.dim, units=st.units, parts=st.parts, kernel=kernel
        )
    ]
    files.append(
        write_text(
            out / "params.yml",
            "# SWIFT parameters written by hydrotools "
            "export swift\n" + yaml.safe_dump(params, sort_keys=False),
        )
    )
    configure = "./configure " + " ".join(opts)
    files.append(
        write_text(out / "configure.sh", f'#!/bin/sh\n{configure} "$@"\n', executable=True)
    )
    flags = run_flags(cfg)
    if cfg.physics.cooling != "off":
        gas = cfg.physics.gas
        files += write_eagle_tables(
            out / "coolingtables", gas.hydrogen_fraction, uvb_from_name(gas.uvb)
        )
    files.append(
        write_text(
            out / "job.sh",
            slurm_script(
                "hydrotools-swift",
                f"mpirun -np $SLURM_NTASKS ./swift_mpi {flags} --threads=1 params.yml",
            ),
            executable=True,
        )
    )
    sets = " ".join(f"--set {o}" for o in overrides)
    files.append(
        write_text(out / "README.md", _readme(config_name, sets, st, items, configure, flags))
    )
    return files


def _readme(
    config_name: str, sets: str, st: StartState, items: list[Item], configure: str, flags: str
) -> str:
    approx = [i for i in items if i.status != EXACT]
    return f"""# SWIFT set-up of `{config_name}` (written by hydrotools export swift)

{particle_counts(st)}: the state a hydrotools run starts from (after its first density pass).
Files:

| file | what |
|---|---|
| `ics.hdf5` | initial conditions, SWIFT's layout (`Units` group; h = H / gamma_K) |
| `params.yml` | SWIFT parameters |
| `configure.sh` | `{configure}` |
| `coolingtables/` | EAGLE-format tables of hydrotools' Katz96 cooling (with cooling) |
| `job.sh` | SLURM job script (set account, partition, nodes) |

## Build and run

```bash
hydrotools export swift {config_name} {sets} -o THIS_FOLDER      # this export
git clone <SWIFT repository> swift && cd swift && ./autogen.sh   # needs HDF5, GSL, FFTW3 (MPI)
THIS_FOLDER/configure.sh && make -j 8                            # the configure line above
cp swift_mpi swift THIS_FOLDER/ && cd THIS_FOLDER                # binaries in the build's root
./swift {flags} --threads=8 params.yml                  # or: sbatch job.sh (MPI)
```

## How the options map

{len(approx)} option(s) are not exact{": see below" if approx else ""}.

{mapping_table(items)}"""
