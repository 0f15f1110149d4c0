"""Configuration of SPH runs (``configs/sph/*.yaml``)."""

from __future__ import annotations

import dataclasses
from typing import ClassVar

from hydrotools.config import (
    ConfigError,
    check_fields,
    fraction,
    non_negative,
    one_of,
    open_unit_interval,
    param,
    positive,
    section,
)
from hydrotools.constants import G_NEWTON
from hydrotools.cooling.model import Gas
from hydrotools.cosmology.config import CosmologyConfig
from hydrotools.gravity import Solver
from hydrotools.sfr.katz96 import Katz96SF
from hydrotools.sfr.sh03 import SH03Params
from hydrotools.sph.kernels import KERNELS
from hydrotools.sph.schemes.gadget2.hydro import FORMULATIONS, VISCOSITIES
from hydrotools.units import GADGET_LENGTH_CM, GADGET_MASS_G, GADGET_VELOCITY_CM_S, UnitSystem

#: the particle types of a run (GADGET's PartType0, 1, 4) by the names of their softenings
PARTICLE_TYPES = {"gas": 0, "dark_matter": 1, "stars": 4}


@dataclasses.dataclass(frozen=True)
class SchemeConfig:
    """The parameters of GADGET-2's SPH scheme (:mod:`hydrotools.sph.schemes.gadget2`, its
    defaults), with the integer codes its numba loops take."""

    #: the scheme these parameters are for (:data:`hydrotools.sph.schemes.SCHEMES`)
    name: ClassVar[str] = "gadget2"

    kernel: str = param("cubic", doc="cubic | wendland_c2", check=one_of("cubic", "wendland_c2"))
    n_ngb: float = param(48.0, doc="N_ngb of the constraint V_d H^d rho = N_ngb m", check=positive)
    viscosity: str = param(
        "signal", doc="signal (GADGET-2) | monaghan", check=one_of("signal", "monaghan")
    )
    alpha: float = param(1.0, doc="viscosity alpha", check=non_negative)
    beta: float = param(2.0, doc="Monaghan beta", check=non_negative)
    balsara: bool = param(True, doc="Balsara switch")
    formulation: str = param("entropy", doc="entropy | energy", check=one_of("entropy", "energy"))
    # H is the support radius, so at courant = 1 a signal crosses a whole kernel in one step;
    # beyond it the KDK step is not stable and the run ends in "time step collapsed" later.
    # Codes run far below it: GADGET-2's CourantFac (the same H / v_sig) is set to 0.1-0.3,
    # SWIFT's example parameter files take CFL_condition 0.1.
    courant: float = param(0.3, doc="dt = courant min(H / v_sig), in (0, 1]", check=fraction)
    time_steps: str = param(
        "global",
        doc="global (one Courant step for all) | individual (power-of-two bins, limiter)",
        check=one_of("global", "individual"),
    )

    @property
    def kernel_code(self) -> int:
        """:data:`hydrotools.sph.kernels.CUBIC` or ``WENDLAND_C2``."""
        return KERNELS[self.kernel]

    @property
    def viscosity_code(self) -> int:
        """``SIGNAL`` or ``MONAGHAN`` of :mod:`hydrotools.sph.schemes.gadget2`."""
        return VISCOSITIES[self.viscosity]

    @property
    def formulation_code(self) -> int:
        """``ENTROPY`` or ``ENERGY`` of :mod:`hydrotools.sph.schemes.gadget2`."""
        return FORMULATIONS[self.formulation]


@dataclasses.dataclass(frozen=True)
class UnitsConfig:
    """The run's unit system in cgs, stored in every snapshot (GADGET's default: kpc,
    1e10 Msun, km/s). Hydrodynamics alone is scale-free; the subgrid physics reads it."""

    length: float = param(GADGET_LENGTH_CM, unit="cm", doc="unit length", check=positive)
    mass: float = param(GADGET_MASS_G, unit="g", doc="unit mass", check=positive)
    velocity: float = param(GADGET_VELOCITY_CM_S, unit="cm/s", doc="unit velocity", check=positive)

    def system(self) -> UnitSystem:
        """These units as a :class:`~hydrotools.units.UnitSystem`."""
        return UnitSystem(self.length, self.mass, self.velocity)


@dataclasses.dataclass(frozen=True)
class PhysicsConfig:
    """Cooling, star formation and winds in the box (``hydrotools.sph.subgrid``)."""

    cooling: str = param(
        "off",
        doc="off | direct (equilibrium solved) | table (cooling_table interpolated)",
        check=one_of("off", "direct", "table"),
    )
    cooling_table: str = param("", doc="netCDF table from `hydrotools cooling table` (table)")
    off_table: str = param(
        "error",
        doc="gas off the table's n_H grid: error | clamp (counted, warned)",
        check=one_of("error", "clamp"),
    )
    cooling_time_step: float = param(
        0.0, doc="limit dt to this fraction of the cooling time (0: no limit)", check=non_negative
    )
    chemistry: str = param(
        "equilibrium",
        doc="equilibrium | non_equilibrium (the six species per particle, evolved with "
        "hydrotools.cooling.chemistry; needs cooling: direct)",
        check=one_of("equilibrium", "non_equilibrium"),
    )
    gas: Gas = section(Gas)
    star_formation: str = param(
        "none", doc="none | sh03 | katz96", check=one_of("none", "sh03", "katz96")
    )
    stars_per_gas: int = param(2, doc="star particles each gas particle can spawn", check=positive)
    winds: bool = param(False, doc="SH03 kinetic winds (star_formation: sh03)")
    wind_free_travel: float = param(
        20.0, unit="kpc", doc="wind particles stay decoupled for this length / v_w", check=positive
    )
    wind_recouple_density: float = param(
        0.1,
        doc="... or until their density falls below this fraction of rho_th",
        check=open_unit_interval,
    )
    min_temperature: float = param(
        10.0,
        unit="K",
        doc="floor of the gas temperature (GADGET's MinGasTemp -> MinEgySpec, neutral mu): "
        "u never falls below it; 10 K, the bottom of the Katz96 rates; 0: no floor",
        check=non_negative,
    )
    crit_over_density: float = param(
        57.7,
        doc="comoving runs: star formation (SH03 multiphase gas, Katz96) also needs rho > "
        "this times the mean baryon density (GADGET's CritOverDensity)",
        check=non_negative,
    )
    seed: int = param(1, doc="random seed of star formation and winds")
    sh03: SH03Params = section(SH03Params)
    katz96: Katz96SF = section(Katz96SF)

    def __post_init__(self) -> None:
        if self.cooling == "table" and not self.cooling_table:
            raise ConfigError("cooling_table", "cooling: table needs a cooling_table file")
        if self.chemistry == "non_equilibrium" and self.cooling != "direct":
            raise ConfigError(
                "chemistry", f"non_equilibrium needs cooling: direct, got {self.cooling!r}"
            )
        if self.winds and self.star_formation != "sh03":
            raise ConfigError("winds", "SH03 winds need star_formation: sh03")

    @property
    def active(self) -> bool:
        """Whether any subgrid physics is switched on."""
        return self.cooling != "off" or self.star_formation != "none"


@dataclasses.dataclass(frozen=True)
class Softening:
    """Plummer-equivalent gravitational softening epsilon per particle type (GADGET's
    ``SofteningComovingType*``; the spline kernel reaches 2.8 epsilon), internal length.
    0 means not set: every type a run holds needs one when gravity is on."""

    gas: float = param(0.0, doc="gas (PartType0)", check=non_negative)
    dark_matter: float = param(0.0, doc="dark matter (PartType1)", check=non_negative)
    stars: float = param(0.0, doc="stars (PartType4)", check=non_negative)


@dataclasses.dataclass(frozen=True)
class MaxPhysicalSoftening:
    """The largest physical softening per particle type of a comoving run (GADGET's
    ``SofteningMaxPhysClass*``): the comoving softening used at scale factor a is
    min(epsilon_comoving, epsilon_max_phys / a), internal (physical) length. 0: no cap, the
    comoving softening throughout."""

    gas: float = param(0.0, doc="gas (PartType0)", check=non_negative)
    dark_matter: float = param(0.0, doc="dark matter (PartType1)", check=non_negative)
    stars: float = param(0.0, doc="stars (PartType4)", check=non_negative)


@dataclasses.dataclass(frozen=True)
class ExternalPotential:
    """A static external potential centred on the box centre
    (:mod:`hydrotools.gravity.external`), internal units."""

    kind: str = param(
        "none",
        doc="none | point_mass | hernquist | nfw",
        check=one_of("none", "point_mass", "hernquist", "nfw"),
    )
    mass: float = param(
        1.0,
        doc="point_mass: M; hernquist: total mass M; nfw: M_s = 4 pi rho_0 r_s^3",
        check=positive,
    )
    scale_radius: float = param(1.0, doc="hernquist: a; nfw: r_s", check=positive)
    softening: float = param(
        0.0, doc="point_mass: Plummer softening of the point mass", check=non_negative
    )


@dataclasses.dataclass(frozen=True)
class GravityConfig:
    """Self-gravity and external potentials in an SPH run (:mod:`hydrotools.sph.gravity`)."""

    enabled: bool = param(False, doc="gravity on (self-gravity and the external potential)")
    self_gravity: bool = param(True, doc="the particles' own gravity (off: external only)")
    G: float = param(
        0.0,
        doc="G in internal units (GravityConstantInternal); 0: from the units section",
        check=non_negative,
    )
    eta: float = param(
        0.025, doc="time step sqrt(2 eta epsilon / |a|) (ErrTolIntAccuracy)", check=positive
    )
    max_rms_displacement: float = param(
        0.2,
        doc="comoving TreePM runs with individual steps: the long-range (PM) step moves the "
        "particles by at most this fraction of min(asmth, mean spacing) at their rms velocity "
        "(MaxRMSDisplacementFac)",
        check=positive,
    )
    softening: Softening = section(Softening)
    max_physical_softening: MaxPhysicalSoftening = section(MaxPhysicalSoftening)
    solver: Solver = section(Solver)
    external: ExternalPotential = section(ExternalPotential)

    def constant(self, units: UnitSystem) -> float:
        """G in the run's internal units: ``G`` when set, else G_cgs M t^2 / L^3."""
        if self.G > 0.0:
            return self.G
        return G_NEWTON * units.mass * units.time**2 / units.length**3

    def softening_of(self, ptype: str, a: float = 1.0) -> float:
        """The softening of a particle type by its :data:`PARTICLE_TYPES` name; at scale
        factor ``a`` of a comoving run, min(epsilon_comoving, epsilon_max_phys / a) (the
        comoving softening, capped where a maximum physical one is set)."""
        eps = float(getattr(self.softening, ptype))
        cap = float(getattr(self.max_physical_softening, ptype))
        return min(eps, cap / a) if cap > 0.0 else eps


@dataclasses.dataclass(frozen=True)
class ZeldovichConfig:
    """The Zel'dovich (1970) pancake (``problem: zeldovich``): one plane mode of wavelength
    the box along x in an Einstein-de Sitter universe, gas and dark matter, collapsing into a
    caustic at ``z_caustic``."""

    z_caustic: float = param(1.0, doc="redshift of the caustic (the first shell crossing)")
    T_start: float = param(
        100.0, unit="K", doc="gas temperature at z_start (then adiabatic)", check=positive
    )

    def __post_init__(self) -> None:
        check_fields(self)


@dataclasses.dataclass(frozen=True)
class SPHRunConfig:
    """One SPH run: a test problem, the scheme, outputs."""

    problem: str = param(
        "sod",
        doc="sod | sedov | gresho | box | kh | evrard | plummer | zeldovich | cosmo "
        "(the last two comoving: cosmology.enabled)",
        check=one_of(
            "sod", "sedov", "gresho", "box", "kh", "evrard", "plummer", "zeldovich", "cosmo"
        ),
    )
    dim: int = param(1, doc="dimensions (sod: 1 or 3; sedov: 3; gresho: 2)")
    resolution: int = param(
        200,
        doc="particles per unit length (sod: left state; evrard: lattice across the diameter; "
        "plummer: the number of particles; others: box side)",
        check=positive,
    )
    cross_section: int = param(
        16, doc="sod in 3-D: left-state particles across the tube", check=positive
    )
    gamma: float = param(5.0 / 3.0, doc="adiabatic index", check=positive)
    t_end: float = param(
        0.2, doc="end time (internal units; a comoving run ends at cosmology.z_end)", check=positive
    )
    n_snapshots: int = param(
        4,
        doc="snapshots, evenly spaced up to t_end (comoving runs: evenly in ln a up to z_end)",
        check=positive,
    )
    output_redshifts: tuple[float, ...] = param(
        [],
        doc="comoving runs: snapshots at these redshifts (and at z_end) instead of n_snapshots",
        check=non_negative,
    )
    max_step_log_a: float = param(
        0.025,
        doc="comoving runs: the largest step in ln a (GADGET's MaxSizeTimestep)",
        check=positive,
    )
    snapshot_format: str = param(
        "gadget4",
        doc="gadget4 (our GADGET-4 dialect) | swift (SWIFT's layout, opens in swiftsimio)",
        check=one_of("gadget4", "swift"),
    )
    max_steps: int = param(1_000_000, doc="step bound", check=positive)
    dt_min: float = param(
        1e-10, doc="time-step floor: a step below it stops the run", check=positive
    )
    ic_file: str = param(
        "",
        doc="positions from a glass (hydrotools sph ic glass): sedov, gresho, kh; the "
        "initial conditions (GADGET format) of problem: cosmo",
    )
    glass_steps: int = param(
        0,
        doc="sod in 3-D: relax glass cubes this many steps (0: lattices)",
        check=lambda n: None if n >= 0 else "must be >= 0",
    )
    box_size: float = param(
        1.0,
        doc="box, zeldovich, cosmo: side of the periodic cube (internal length; comoving)",
        check=positive,
    )
    box_nH: float = param(0.1, unit="cm^-3", doc="box: hydrogen density", check=positive)
    box_T: float = param(1e6, unit="K", doc="box: initial temperature", check=positive)
    scheme: SchemeConfig = section(SchemeConfig)
    units: UnitsConfig = section(UnitsConfig)
    physics: PhysicsConfig = section(PhysicsConfig)
    seed: int = param(1, doc="plummer: random seed of the positions and velocities")
    gravity: GravityConfig = section(GravityConfig)
    cosmology: CosmologyConfig = section(CosmologyConfig)
    zeldovich: ZeldovichConfig = section(ZeldovichConfig)

    def __post_init__(self) -> None:
        if self.gamma <= 1.0:
            raise ConfigError("gamma", f"must be > 1, got {self.gamma!r}")
        if self.ic_file and self.problem == "sod":
            raise ConfigError(
                "ic_file", "the Sod tube is set up on lattices; use it with sedov or gresho"
            )
        if self.physics.active and abs(self.gamma - 5.0 / 3.0) > 1e-12:
            raise ConfigError("gamma", "cooling and star formation assume gamma = 5/3")
        if self.physics.star_formation != "none" and self.problem not in ("box", "cosmo"):
            raise ConfigError(
                "physics.star_formation", "star formation runs in problem: box or cosmo"
            )
        allowed = {
            "sod": (1, 3),
            "sedov": (3,),
            "gresho": (2,),
            "box": (3,),
            "kh": (2,),
            "evrard": (3,),
            "plummer": (3,),
            "zeldovich": (3,),
            "cosmo": (3,),
        }[self.problem]
        if self.dim not in allowed:
            raise ConfigError(
                "dim", f"{self.problem} runs in {' or '.join(map(str, allowed))}-D, got {self.dim}"
            )
        self._check_gravity()
        self._check_cosmology()

    @property
    def comoving(self) -> bool:
        """Whether the run integrates in comoving coordinates (``cosmology.enabled``)."""
        return self.cosmology.enabled

    @property
    def periodic(self) -> bool:
        """Whether the problem's box is periodic (evrard and plummer are isolated)."""
        return self.problem not in ("evrard", "plummer")

    def particle_types(self) -> tuple[str, ...]:
        """The :data:`PARTICLE_TYPES` this run holds (stars when it forms them)."""
        if self.problem == "plummer":
            return ("dark_matter",)
        if self.problem in ("zeldovich", "cosmo"):
            gas_dm = ("gas", "dark_matter")
            return (*gas_dm, "stars") if self.physics.star_formation != "none" else gas_dm
        return ("gas", "stars") if self.physics.star_formation != "none" else ("gas",)

    def _check_gravity(self) -> None:
        grav = self.gravity
        if self.problem in ("evrard", "plummer") and not grav.enabled:
            raise ConfigError("gravity.enabled", f"{self.problem} is a self-gravitating problem")
        if self.problem == "plummer" and self.physics.active:
            raise ConfigError("physics", "plummer has no gas: cooling and star formation are off")
        if not grav.enabled:
            return
        if self.dim != 3:
            raise ConfigError("gravity.enabled", f"gravity runs in 3-D, not {self.dim}-D")
        for ptype in self.particle_types():
            if grav.softening_of(ptype) <= 0.0:
                raise ConfigError(
                    f"gravity.softening.{ptype}",
                    f"gravity is on and the run holds {ptype.replace('_', ' ')}: give its "
                    "softening (> 0, internal length; it also sets the gravitational time step)",
                )
        if grav.self_gravity:
            method = grav.solver.method
            if self.periodic and method != "treepm":
                raise ConfigError(
                    "gravity.solver.method",
                    f"{self.problem} runs in a periodic box: gravity needs treepm, not {method}",
                )
            if not self.periodic and method == "treepm":
                raise ConfigError(
                    "gravity.solver.method",
                    f"{self.problem} has open boundaries: use tree or direct, not treepm",
                )

    def _check_cosmology(self) -> None:
        cosmo = self.cosmology
        comoving_problem = self.problem in ("zeldovich", "cosmo")
        if comoving_problem and not cosmo.enabled:
            raise ConfigError(
                "cosmology.enabled", f"{self.problem} is a comoving run: enable the cosmology"
            )
        if not cosmo.enabled:
            if self.output_redshifts:
                raise ConfigError("output_redshifts", "output redshifts need cosmology.enabled")
            return
        if not comoving_problem:
            raise ConfigError(
                "cosmology.enabled",
                f"comoving integration runs problem: zeldovich or cosmo, not {self.problem}",
            )
        if not self.gravity.enabled:
            raise ConfigError("gravity.enabled", "a comoving run is self-gravitating: enable it")
        if self.scheme.formulation != "entropy":
            raise ConfigError(
                "scheme.formulation",
                "comoving runs evolve the entropy (A is unchanged by the expansion)",
            )
        if self.scheme.viscosity != "signal":
            raise ConfigError(
                "scheme.viscosity", "comoving runs take the signal-velocity viscosity"
            )
        if self.snapshot_format != "gadget4":
            raise ConfigError(
                "snapshot_format", "comoving runs write GADGET-4 cosmological snapshots"
            )
        if self.gravity.external.kind != "none":
            raise ConfigError("gravity.external.kind", "comoving runs take no external potential")
        for i, z in enumerate(self.output_redshifts):
            if not cosmo.z_end <= z < cosmo.z_start:
                raise ConfigError(
                    f"output_redshifts[{i}]",
                    f"{z!r} lies outside the run's [z_end, z_start) = "
                    f"[{cosmo.z_end!r}, {cosmo.z_start!r})",
                )
        if self.problem == "zeldovich":
            if cosmo.Omega_m != 1.0 or cosmo.Omega_Lambda != 0.0:
                raise ConfigError(
                    "cosmology.Omega_m",
                    "the Zel'dovich pancake is an Einstein-de Sitter test: Omega_m = 1, "
                    f"Omega_Lambda = 0, got {cosmo.Omega_m!r}, {cosmo.Omega_Lambda!r}",
                )
            if not self.zeldovich.z_caustic < cosmo.z_start:
                raise ConfigError(
                    "zeldovich.z_caustic",
                    f"the caustic ({self.zeldovich.z_caustic!r}) must come after z_start",
                )
            if self.ic_file:
                raise ConfigError("ic_file", "the Zel'dovich pancake sets up its own lattices")
        if self.problem == "cosmo" and not self.ic_file:
            raise ConfigError("ic_file", "problem: cosmo starts from an initial-conditions file")
