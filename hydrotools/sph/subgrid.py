"""Subgrid physics in SPH runs: the one face between :mod:`hydrotools.sph` and
:mod:`hydrotools.cooling` / :mod:`hydrotools.sfr` (GADGET-4's ``cooling_sfr`` layout).

After each hydro step of length dt (operator split, after the closing kick) every coupled gas
particle is updated at its own density (with individual time steps, :mod:`hydrotools.sph.timebins`,
each particle over its own step when it closes it: :meth:`Subgrid.apply` with ``rows``):

* **single-phase gas** cools (or is photo-heated) at fixed density by the backward-Euler
  step of :func:`hydrotools.cooling.evolve.cool_isochoric_warm` (Katz96 rates, the UV
  background at the run's redshift; the equilibrium solved directly, or Lambda_net and x_e
  interpolated from a ``hydrotools cooling table`` file);
* **multiphase gas** (SH03, rho > rho_th) takes the quasi-static cold fraction x, star
  formation time t* and effective energy u_eff of :func:`hydrotools.sfr.sh03.effective_state`
  (SH03 eqs. 15-21), and its specific energy relaxes towards u_eff
  (:func:`hydrotools.sfr.sh03.relaxed_energy`),

      u(t + dt) = u_eff + (u(t) - u_eff) exp(-dt / tau),
      tau = t* (1 - x) / (x beta (1 + A)),

  the relaxation GADGET-2 and GADGET-4 use (the time on which the SN heating beta x rho / t*
  times (1 + A) evaporates the cold phase back into equilibrium; SH03 section 3);
* **star formation** is stochastic: a gas particle of mass m spawns a star particle of mass
  m_* = m_0 / ``stars_per_gas`` (m_0: the initial gas particle mass; the whole particle when
  m <= m_*) with probability

      p = (m / m_*) [1 - exp(-r dt)],    r = (1 - beta) x / t*   (SH03 eq. 39)

  or r = c_* / t_g with t_g = max(t_dyn, t_cool) for the Katz96 scheme (Katz96 eqs. 19-21,
  whose supernova energy epsilon_SN m_* is then added to the gas at once); the expected mass
  turned into stars per step is m [1 - exp(-r dt)] either way. A star takes the position and
  velocity of its gas, so mass and momentum are conserved exactly;
* **winds** (SH03 section 5): a multiphase particle is launched with probability
  1 - exp(-eta (1 - beta) x dt / t*) (:func:`hydrotools.sfr.winds.wind_launch_probability`),
  so the launched mass is eta times the mass turned into stars on average, kicked by
  v_w = sqrt(2 beta chi u_SN / (eta (1 - beta))) in a random direction, and decoupled from
  the hydrodynamics until it has travelled ``wind_free_travel`` (t = L / v_w) or its density
  falls below ``wind_recouple_density``
  rho_th (GADGET's free-travel length and density factor).

With ``chemistry: non_equilibrium`` single-phase gas carries the five ion fractions
x_HI ... x_HeIII (n_X / n_H) in :attr:`Particles.extra` (initialised at the first step from
the equilibrium at the particle's u) and cools with
:func:`hydrotools.cooling.chemistry.evolve_chemistry` (backward differentiation sub-cycled on
0.1 of the chemistry and cooling times, Grackle's factor); snapshots hold them under GADGET-4's
``NeutralHydrogenAbundance`` and ``ElectronAbundance`` and the names of
:data:`SPECIES_FIELDS` for the rest. Multiphase (SH03) particles keep their species unchanged.

**Comoving runs** (issue 15; Springel 2005, MNRAS 364, 1105, "GADGET-2", section 3 and
its comoving SPH; GADGET-4's ``cooling_sfr``): constructed with the run's
:class:`~hydrotools.cosmology.background.Background` and called with the step's
:class:`~hydrotools.cosmology.background.Epoch`, the subgrid physics works in physical units:
the density is rho a^-3 (``p.rho`` is comoving), dt is the cosmic time of the step, the
specific energy is u = A (rho a^-3)^(gamma-1) / (gamma-1) of the entropic function A (which
the expansion leaves unchanged; the new u goes back into A at the same physical density);
the UV background (TREECOOL in log10(1+z), zero above its last row, as GADGET), Compton
cooling off the CMB at T_cmb0 / a and a cooling table's redshift slices follow the epoch's
redshift, computed once per redshift; SH03 multiphase gas and Katz96 star formation need, as
well as the physical threshold, a comoving density above ``crit_over_density`` times the
comoving mean baryon density (GADGET's CritOverDensity); new stars take time = a (GADGET's
``StellarFormationTime``); a wind of physical speed v_w adds a v_w to the stored canonical
momentum w = a^2 dx/dt = a v_pec and stays decoupled until the scale factor a free-travel
time L / v_w later. In every run u never falls below ``min_temperature``'s MinEgySpec
(GADGET's floor, neutral mu), so gas that expansion cools to ~1 K before reionisation stays
on the rates.

Inside, the microphysics is cgs; the particles are in the run's
:class:`~hydrotools.units.UnitSystem`, converted here and nowhere else.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from pathlib import Path
from typing import TYPE_CHECKING

import numba
import numpy as np

from hydrotools.constants import GAMMA, KPC, M_PROTON
from hydrotools.cooling.chemistry import STEP_FACTOR, evolve_chemistry_grid
from hydrotools.cooling.cooling import (
    NO_LOOKUP,
    U_PER_T,
    net_cooling_state,
    temperature_from_u_with,
)
from hydrotools.cooling.equilibrium import P_TCMB, P_X
from hydrotools.cooling.evolve import cool_isochoric_warm, cooling_time
from hydrotools.cooling.model import check_uvb_covers, min_specific_energy
from hydrotools.cooling.tables import CoolingTableLookup
from hydrotools.cooling.uvb import uvb_from_name
from hydrotools.errors import ConvergenceError, InputError
from hydrotools.io.datasets import open_dataset
from hydrotools.sfr.sh03 import (
    N_S,
    S_BETA,
    S_RHOTH,
    SH03Model,
    effective_state,
    relaxed_energy,
    sfr_per_mass,
)
from hydrotools.sfr.winds import wind_launch_probability, wind_speed
from hydrotools.sph import schemes
from hydrotools.sph.config import PhysicsConfig
from hydrotools.sph.particles import DECOUPLED_UNTIL, Collisionless, Particles, SPHParams
from hydrotools.units import UnitSystem

if TYPE_CHECKING:
    from hydrotools.cosmology.background import Background, Epoch

_JIT = {"cache": True, "nogil": True}

#: the subgrid state per gas particle, in :attr:`Particles.extra` beside the engine's
#: ``DECOUPLED_UNTIL`` (the time until which a wind particle stays hydrodynamically decoupled;
#: absent: no winds yet): the star formation rate [internal mass / time] and the SH03 cold gas
#: fraction (absent before the first step)
SFR = "sfr"
X_COLD = "x_cold"
#: non-equilibrium chemistry: the ion fractions in :attr:`Particles.extra` and their snapshot
#: names (GADGET-4's for H0 and e; x_e is the ions' charge, written, not stored)
SPECIES_FIELDS = {
    "x_HI": "NeutralHydrogenAbundance",
    "x_HII": "IonizedHydrogenAbundance",
    "x_HeI": "NeutralHeliumAbundance",
    "x_HeII": "HeliumIIAbundance",
    "x_HeIII": "HeliumIIIAbundance",
}
ELECTRON_FIELD = "ElectronAbundance"
#: equilibrium chemistry: n_e / n_H of each particle's last cooling step (its warm start)
X_E = "x_e"


@numba.njit(parallel=True, **_JIT)
def gas_step(
    u, rho, dt, active, cooling, sh03, s, table, params, lookup, out_u, out_x, out_rate, xe, out_xe
):
    """Specific energies after a step of every gas particle (SH03 relaxation or cooling).

    Parameters
    ----------
    u, rho : numpy.ndarray, shape (N,)
        Specific energy [erg g^-1] and density [g cm^-3].
    dt : numpy.ndarray, shape (N,)
        Step of each particle [s] (individual time steps give each its own).
    active : numpy.ndarray of bool, shape (N,)
        Particles to update (decoupled winds are left alone).
    cooling, sh03 : bool
        Cool single-phase gas; treat gas above rho_th (``s[S_RHOTH]``) as SH03 multiphase.
    s, table, params, lookup : numpy.ndarray
        SH03 vector, Katz96 rate table and parameters, packed cooling table (empty: direct).
    out_u, out_x, out_rate : numpy.ndarray, shape (N,)
        New specific energy, cold fraction x and star formation rate per unit mass
        (1 - beta) x / t* [s^-1] (zero for single-phase gas).
    xe, out_xe : numpy.ndarray, shape (N,)
        The electron abundance n_e / n_H of each particle's previous step, which warm-starts
        T(u) and the x_e iteration (<= 0: from scratch; GADGET keeps ``Ne`` for this), and
        the new one (-1 where not cooled: multiphase gas).

    Returns
    -------
    int
        Particles whose cooling or SH03 solve failed.
    """
    n = u.size
    failed = np.zeros(n, dtype=np.int64)
    for i in numba.prange(n):
        out_x[i] = 0.0
        out_rate[i] = 0.0
        out_u[i] = u[i]
        out_xe[i] = xe[i]
        if not active[i]:
            continue
        if sh03 and rho[i] > s[S_RHOTH]:
            x, _, u_eff, t_star, A, st = effective_state(rho[i], s, table, params)
            if st != 0:
                failed[i] = 1
            out_x[i] = x
            out_rate[i] = sfr_per_mass(x, t_star, s[S_BETA])
            out_u[i] = relaxed_energy(u[i], dt[i], x, u_eff, t_star, A, s[S_BETA])
            out_xe[i] = -1.0
        elif cooling:
            u_new, _, xe_new, st = cool_isochoric_warm(
                u[i], rho[i], dt[i], xe[i], table, params, lookup
            )
            out_u[i] = u_new
            out_xe[i] = xe_new
            if st < 0:
                failed[i] = 1
    return failed.sum()


def equilibrium_state(physics: PhysicsConfig, nH: float, T: float) -> tuple[float, float]:
    """Density [g cm^-3] and specific energy [erg g^-1] of the run's gas at hydrogen density
    ``nH`` [cm^-3] and temperature ``T`` [K]: rho = n_H m_p / X, u = 3/2 k T / (mu m_p) with
    the mu of the Katz96 ionisation equilibrium of ``physics.gas``."""
    gas = physics.gas
    rho = nH * M_PROTON / gas.hydrogen_fraction
    return rho, float(gas.cooling().internal_energy(nH, T))


def species_snapshot_fields(p: Particles) -> dict[str, np.ndarray]:
    """The species of non-equilibrium chemistry as snapshot fields (n_X / n_H, GADGET-4's
    ``ElectronAbundance`` among them); empty when the run carries none."""
    if "x_HI" not in p.extra:
        return {ELECTRON_FIELD: p.extra[X_E]} if X_E in p.extra else {}
    out = {SPECIES_FIELDS[k]: p.extra[k] for k in SPECIES_FIELDS}
    out[ELECTRON_FIELD] = p.extra["x_HII"] + p.extra["x_HeII"] + 2.0 * p.extra["x_HeIII"]
    return out


def species_from_snapshot(p: Particles, gas: dict) -> None:
    """Read the species back for a restart (nothing when the snapshot has none)."""
    if SPECIES_FIELDS["x_HI"] in gas:
        for k, name in SPECIES_FIELDS.items():
            p.extra[k] = np.array(gas[name], dtype=float)
    elif ELECTRON_FIELD in gas:  # equilibrium chemistry: the warm start of the next step
        p.extra[X_E] = np.array(gas[ELECTRON_FIELD], dtype=float)


@numba.njit(parallel=True, **_JIT)
def cooling_times(u, rho, xe_guess, table, params, lookup, out_T, out_tcool):
    """Temperature [K] and cooling time u rho / |Lambda_net| [s] of equilibrium gas, T(u)
    warm-started from ``xe_guess`` (the stored x_e of the last step; <= 0: from scratch)."""
    X = params[P_X]
    for i in numba.prange(u.size):
        nH = X * rho[i] / M_PROTON
        T, xe, _ = temperature_from_u_with(nH, u[i], xe_guess[i], table, params, lookup)
        net, _, _ = net_cooling_state(nH, T, xe, table, params, lookup)
        out_T[i] = T
        out_tcool[i] = cooling_time(u[i], rho[i], net)


@dataclasses.dataclass
class Stars(Collisionless):
    """Star particles (GADGET's PartType4), internal units: a :class:`Collisionless` set
    (they feel and source gravity when it is on) with their formation times."""

    formation_time: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0))

    def add(self, pos, vel, mass, ids, time: float) -> None:
        """Append new stars formed at ``time``."""
        self.append(pos, vel, mass, ids)
        self.formation_time = np.concatenate([self.formation_time, np.full(len(mass), time)])

    def snapshot(self) -> dict[str, np.ndarray]:
        """PartType4 datasets."""
        return {**super().snapshot(), "StellarFormationTime": self.formation_time}

    @classmethod
    def from_snapshot(cls, group: dict[str, np.ndarray]) -> Stars:
        """Stars from a snapshot's PartType4 (empty when it has none)."""
        if not group:
            return cls()
        base = Collisionless.from_snapshot(group)
        return cls(
            base.pos,
            base.vel,
            base.mass,
            base.ids,
            formation_time=np.array(group["StellarFormationTime"], dtype=float),
        )


def _inherit_gravity(stars: Stars, p: Particles, k: np.ndarray) -> None:
    """New stars (the last ``k.size`` rows of ``stars``) take the gravitational acceleration and
    potentials their gas particles ``k`` had (at the same place: current where the gas's
    forces are, as individual time steps need for the stars' first kick)."""
    from hydrotools.sph import gravity as g

    if g.GRAV_ACC not in p.extra:
        return
    new = slice(stars.n - k.size, stars.n)
    stars.acc[new] = p.extra[g.GRAV_ACC][k]
    for name in (g.POTENTIAL, g.EXTERNAL_POTENTIAL, g.LONG_ACC, g.LONG_POTENTIAL):
        if name in stars.extra and name in p.extra:
            stars.extra[name][new] = p.extra[name][k]


@dataclasses.dataclass
class StepReport:
    """What the subgrid physics did in one step (internal units unless named)."""

    sfr: float = 0.0  # model rate sum_i r_i m_i at the start of the step [internal mass/time]
    expected_star_mass: float = 0.0  # sum_i m_i [1 - exp(-r_i dt)]
    star_mass: float = 0.0  # mass turned into stars
    n_stars: int = 0
    wind_mass: float = 0.0  # mass launched as winds
    n_winds: int = 0
    radiated_energy: float = 0.0  # sum m (u_before - u_after) of the cooling and relaxation
    feedback_energy: float = 0.0  # Katz96 supernova energy added
    off_table: int = 0  # particles clamped to the cooling table's n_H range
    kept: np.ndarray | None = None  # the gas rows kept when some turned into stars entirely


class Subgrid:
    """Cooling, star formation and winds for one SPH run.

    Parameters
    ----------
    physics : PhysicsConfig
    units : UnitSystem
        The run's internal units; in a comoving run :attr:`Background.units` (h applied).
    gas_particle_mass : float
        The initial gas particle mass m_0 [internal units] (m_* = m_0 / stars_per_gas).
    background : Background, optional
        The expansion history of a comoving run: its end redshift is checked against the
        UV background (and the cooling table's redshifts), and
        :meth:`apply`, :meth:`time_step` and :meth:`temperatures` then take the step's
        :class:`~hydrotools.cosmology.background.Epoch` (see the module notes on comoving
        runs). ``physics.gas.redshift`` is then unused: the epoch's redshift sets the UV
        background and Compton cooling.
    """

    def __init__(
        self,
        physics: PhysicsConfig,
        units: UnitSystem,
        gas_particle_mass: float,
        background: Background | None = None,
    ):
        self.cfg = physics
        self.units = units
        self.background = background
        if background is not None:  # before the model reads the file at gas.redshift
            z_end = 1.0 / background.a_max - 1.0
            check_uvb_covers(uvb_from_name(physics.gas.uvb), z_end, "physics.gas.uvb")
        self.cooling = physics.gas.cooling()
        self.lookup = NO_LOOKUP
        self.table: CoolingTableLookup | None = None
        self.nH_range = (0.0, np.inf)
        if physics.cooling == "table":
            self._load_table(Path(physics.cooling_table))
        self.sh03 = None
        self.s = np.zeros(N_S)  # SH03 off: gas_step never reads it
        self.v_wind = 0.0
        if physics.star_formation == "sh03":
            self.sh03 = SH03Model(physics.sh03, self.cooling)
            self.s = self.sh03.vector
            if physics.winds:
                self.v_wind = wind_speed(self.sh03) / units.velocity
        self.katz96 = physics.katz96 if physics.star_formation == "katz96" else None
        self.m_star = gas_particle_mass / physics.stars_per_gas
        #: MinEgySpec [erg g^-1]: no step leaves u below it
        self.u_min = min_specific_energy(physics.min_temperature, physics.gas.hydrogen_fraction)
        #: the cooling parameters and packed table of the last redshift asked for
        self._at_z: tuple[float, np.ndarray, np.ndarray] | None = None
        if background is not None:
            self._check_span(background)

    def _load_table(self, path: Path) -> None:
        if not path.is_file():
            raise InputError(f"physics.cooling_table: {path} does not exist")
        ds = open_dataset(path)
        # a comoving run reads the table at each step's redshift (packed_at); the slice
        # read here, the table's first, is never used there
        z = self.cfg.gas.redshift if self.background is None else float(ds["redshift"][0])
        lk = CoolingTableLookup(ds, z)
        keys = ("physics.gas.hydrogen_fraction", "physics.gas.uvb")
        lk.check_model(self.cooling, str(path), keys, "the run declares")
        self.lookup = lk.packed
        self.nH_range = lk.nH_range
        self.table = lk

    def _check_span(self, background: Background) -> None:
        """Refuse a cooling table that does not cover the run's redshifts."""
        z_hi, z_lo = 1.0 / background.a_min - 1.0, 1.0 / background.a_max - 1.0
        if self.table is not None:
            zs = self.table.redshifts
            if not (zs[0] <= z_lo + 1e-9 and zs[-1] >= z_hi - 1e-9):
                raise InputError(
                    f"physics.cooling_table: {self.cfg.cooling_table} holds the redshifts "
                    f"{zs[0]:g} to {zs[-1]:g}, and a comoving run from z = {z_hi:g} to "
                    f"{z_lo:g} needs them all (the UV background follows the run): build it "
                    f"with `hydrotools cooling table --uvb {self.cfg.gas.uvb} --redshift-span "
                    f"{z_lo:g} {z_hi:g}`"
                )

    def _rates(self, epoch: Epoch | None) -> tuple[np.ndarray, np.ndarray]:
        """The cooling parameter vector and packed table at the epoch's redshift (the run's
        ``gas.redshift`` without one): TREECOOL interpolated in log10(1+z)
        (:meth:`CoolingModel.params_at`), Compton off the CMB at T_CMB0 (1+z), the table
        interpolated along its redshift axis; computed once per redshift, so a step that asks
        again (time step, temperatures, apply) pays nothing."""
        if epoch is None:
            return self.cooling.params, self.lookup
        z = float(epoch.redshift)
        if self._at_z is None or self._at_z[0] != z:
            params = self.cooling.params_at(z)
            if self.background is not None:  # the CMB of the run's cosmology (T_cmb / a)
                params[P_TCMB] = self.background.T_cmb(epoch.a)
            lookup = self.table.packed_at(z) if self.table is not None else NO_LOOKUP
            self._at_z = (z, params, lookup)
        return self._at_z[1], self._at_z[2]

    # -- conversions ----------------------------------------------------------------------
    @staticmethod
    def _physical_rho(p: Particles, epoch: Epoch | None) -> np.ndarray:
        """The physical density [internal]: rho a^-3 in a comoving run."""
        return p.rho if epoch is None else p.rho * epoch.a3inv

    def _cgs(
        self, p: Particles, prm: SPHParams, epoch: Epoch | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Physical density [g cm^-3] and specific energy [erg g^-1] of the gas particles.

        In a comoving run the thermal variable is the entropic function A, unchanged by the
        expansion, and u = A (rho a^-3)^(gamma-1) / (gamma-1) (Springel 2005, section 3):
        the scheme's u of the physical density."""
        rho = self._physical_rho(p, epoch)
        u = schemes.of(prm).internal_energy(p.thermal, rho, prm)
        return rho * self.units.density, u * self.units.specific_energy

    def _set_energy(
        self,
        p: Particles,
        prm: SPHParams,
        u_cgs: np.ndarray,
        epoch: Epoch | None = None,
        rows: np.ndarray | None = None,
    ) -> None:
        """Store physical specific energies ``u_cgs`` [erg g^-1] of the rows ``rows`` (all when
        None) in the thermal variable (A of the physical density in a comoving run), with P and
        c of the run's own density (comoving in a comoving run, as the engine's force loop
        takes them)."""
        scheme = schemes.of(prm)
        k = slice(None) if rows is None else rows
        rho = self._physical_rho(p, epoch)[k]
        u = u_cgs[k] / self.units.specific_energy
        p.thermal[k] = scheme.thermal_from_energy(u, rho, prm)
        p.P[k] = scheme.pressure(p.thermal[k], p.rho[k], prm)
        p.c[k] = scheme.sound_speed(p.P[k], p.rho[k], prm)

    def temperatures(self, p: Particles, prm: SPHParams, epoch: Epoch | None = None) -> np.ndarray:
        """Temperature [K] of every gas particle (equilibrium mu, or the mu of its own species
        with non-equilibrium chemistry; the effective temperature of multiphase gas); at the
        physical density and the epoch's UV background in a comoving run).

        Equilibrium gas that has cooled keeps the x_e of its last step (:data:`X_E`), so its
        T is the ideal gas's, T = (1 + 4y) / (1 + y + x_e) u / U_PER_T, without solving for
        it again (the cooling step's own T to its tolerance, 1e-13, where u is the one it
        left; with individual time steps an inactive particle's u has moved by its opening
        kick since); the others are solved for."""
        if X_E not in p.extra or "x_HI" in p.extra:
            return self._T_tcool(p, prm, epoch)[0]
        xe = p.extra[X_E]
        known = xe > 0.0
        _, u = self._cgs(p, prm, epoch)
        y = self.cooling.y
        T = np.empty(p.n)
        T[known] = (1.0 + 4.0 * y) / (1.0 + y + xe[known]) * np.maximum(u[known], self.u_min)
        T[known] = np.clip(T[known] / U_PER_T, *self.cooling.T_range)
        rest = np.nonzero(~known)[0]
        if rest.size:
            T[rest] = self._T_tcool(p, prm, epoch, rest)[0]
        return T

    def _T_tcool(
        self, p: Particles, prm: SPHParams, epoch: Epoch | None = None, idx=None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Temperatures [K] and cooling times [s] of the gas rows ``idx`` (all when None)."""
        rho, u = self._cgs(p, prm, epoch)
        k = np.arange(p.n) if idx is None else np.asarray(idx)
        rho, u = rho[k], np.maximum(u[k], self.u_min)
        params, lookup = self._rates(epoch)
        if "x_HI" not in p.extra:
            T = np.empty(k.size)
            t_cool = np.empty(k.size)
            xe = p.extra[X_E][k] if X_E in p.extra else np.full(k.size, -1.0)
            cooling_times(u, rho, xe, self.cooling.table, params, lookup, T, t_cool)
        else:  # non-equilibrium: T and Lambda_net of the particle's species
            m = self.cooling
            y = m.y
            xe = p.extra["x_HII"][k] + p.extra["x_HeII"][k] + 2.0 * p.extra["x_HeIII"][k]
            T = (1.0 + 4.0 * y) / (1.0 + y + xe) * u / U_PER_T
            T_lo, T_hi = m.T_range
            T = np.clip(T, T_lo, T_hi)
            nH = m.hydrogen_fraction * rho / M_PROTON
            species = {name: p.extra[name][k] for name in SPECIES_FIELDS}
            if epoch is None:
                net = m.net_cooling_species(nH, T, species)
            else:
                net = self._net_cooling_species(nH, T, species, params)
            t_cool = cooling_time(u, rho, net)
        return T, t_cool

    def _net_cooling_species(self, nH, T, species, params) -> np.ndarray:
        """Lambda_net of the particles' own ``species`` with the parameter vector ``params``."""
        from hydrotools.cooling.chemistry import net_cooling_species_grid

        x = np.ascontiguousarray(np.stack([species[k] for k in SPECIES_FIELDS], axis=1))
        out = np.empty(nH.size)
        net_cooling_species_grid(nH, T, x, self.cooling.table, params, out)
        return out

    def time_step(self, p: Particles, prm: SPHParams, epoch: Epoch | None = None) -> float:
        """The cooling-time limit ``cooling_time_step`` x min t_cool of single-phase gas
        [internal time; a cosmic time in a comoving run] (inf when off): the smallest of
        :meth:`time_steps`."""
        dt = self.time_steps(p, prm, None, epoch)
        return float(dt.min()) if dt.size else math.inf

    def time_steps(
        self, p: Particles, prm: SPHParams, idx: np.ndarray | None = None, epoch=None
    ) -> np.ndarray:
        """``cooling_time_step`` x t_cool of each gas row ``idx`` (all when None), shape
        (len(idx),) [internal time; cosmic in a comoving run]: inf for multiphase gas,
        decoupled winds, and everywhere when the limit or cooling is off."""
        k = np.arange(p.n) if idx is None else np.asarray(idx)
        f = self.cfg.cooling_time_step
        if f == 0.0 or self.cfg.cooling == "off" or not k.size:
            return np.full(k.size, math.inf)
        single = (self._coupled(p) & ~self._multiphase(p, epoch))[k]
        out = np.full(k.size, math.inf)
        if single.any():
            _, t_cool = self._T_tcool(p, prm, epoch, k[single])
            out[single] = f * t_cool / self.units.time
        return out

    def _multiphase(self, p: Particles, epoch: Epoch | None) -> np.ndarray:
        """SH03 multiphase gas: physical density above rho_th and, in a comoving run, comoving
        density above ``crit_over_density`` times the mean baryon density (:meth:`_sf_gate`)."""
        if self.sh03 is None:
            return np.zeros(p.n, dtype=bool)
        rho = self._physical_rho(p, epoch) * self.units.density
        return (rho > self.s[S_RHOTH]) & self._sf_gate(p, epoch)

    def _sf_gate(self, p: Particles, epoch: Epoch | None) -> np.ndarray:
        """GADGET's star-formation gate of a minimum overdensity: in a comoving run, gas forms
        stars (or is multiphase) only where its comoving density exceeds CritOverDensity
        times the comoving mean baryon density, 3 H0^2 Omega_b / (8 pi G) (GADGET-2's
        OverDensThresh; Springel & Hernquist 2003, section 6, keep gas in the diffuse IGM out
        of the multiphase regime at high redshift, where the physical threshold alone would
        let it in); everywhere outside comoving runs."""
        if epoch is None or self.background is None:
            return np.ones(p.n, dtype=bool)
        threshold = self.cfg.crit_over_density * self.background.mean_density("baryons")
        return p.rho > threshold

    @staticmethod
    def _coupled(p: Particles) -> np.ndarray:
        dec = p.decoupled()
        return np.ones(p.n, dtype=bool) if dec is None else ~dec

    def _check_table_range(self, rho_cgs: np.ndarray, active: np.ndarray) -> int:
        nH = self.cfg.gas.hydrogen_fraction * rho_cgs / M_PROTON
        lo, hi = self.nH_range
        off = active & ((nH < lo * (1 - 1e-12)) | (nH > hi * (1 + 1e-12)))
        n_off = int(off.sum())
        if n_off and self.cfg.off_table == "error":
            k = int(np.argmax(off))
            raise InputError(
                f"gas particle at n_H = {nH[k]:.4g} cm^-3 lies off the cooling table's n_H grid "
                f"({lo:g} to {hi:g} cm^-3); extend the table or set physics.off_table: clamp"
            )
        if n_off:
            warnings.warn(
                f"{n_off} gas particles off the cooling table's n_H grid were clamped to it",
                stacklevel=3,
            )
        return n_off

    # -- the step ----------------------------------------------------------------------------
    def apply(
        self,
        p: Particles,
        stars: Stars,
        prm: SPHParams,
        dt: float | np.ndarray,
        next_id: int,
        epoch: Epoch | None = None,
        rows: np.ndarray | None = None,
        stream: int = 0,
    ) -> tuple[StepReport, int]:
        """Cool, relax, form stars and launch winds over a step ``dt`` that has just been taken
        (in place; gas particles turned into stars entirely are removed).

        With an ``epoch`` (a comoving run) ``p.rho`` is comoving and ``dt`` the cosmic time
        of the step [internal time]: the microphysics sees the physical density rho a^-3, the
        UV background of the epoch's redshift and dt; energies return to the thermal
        variable; new stars carry the scale factor as their formation time.

        Parameters
        ----------
        rows : numpy.ndarray of int, optional
            Individual time steps: the gas particles whose step has just ended (all when
            None); ``dt`` is then one step per row, shape (len(rows),), and the others keep
            their state (their star formation rates and cold fractions of their last step).
        stream : int
            Which random stream of this time star formation and winds draw from (the
            timeline calls twice at one time: its active and its woken particles).

        Returns the step's :class:`StepReport` (``kept``: the rows of the surviving gas
        when some turned into stars entirely, as :meth:`Particles.reorder` took them) and
        the next free particle ID.
        """
        rep = StepReport()
        if DECOUPLED_UNTIL not in p.extra:
            p.extra[DECOUPLED_UNTIL] = np.full(p.n, -np.inf)
        self._recouple(p, epoch)
        if rows is None:
            mine = np.ones(p.n, dtype=bool)
            dt_s = np.full(p.n, float(dt) * self.units.time)
        else:
            mine = np.zeros(p.n, dtype=bool)
            mine[rows] = True
            dt_s = np.zeros(p.n)
            dt_s[rows] = np.asarray(dt, dtype=float) * self.units.time
        active = self._coupled(p) & mine
        rho, u = self._cgs(p, prm, epoch)
        params, lookup = self._rates(epoch)
        if self.cfg.cooling == "table":
            rep.off_table = self._check_table_range(rho, active)
        u_new, x, rate = np.empty(p.n), np.empty(p.n), np.empty(p.n)
        non_eq = self.cfg.chemistry == "non_equilibrium"
        xe_old = p.extra.get(X_E, np.full(p.n, -1.0))
        xe_new = np.empty(p.n)
        cool = self.cfg.cooling != "off" and not non_eq
        gate = self._sf_gate(p, epoch)
        args = (self.s, self.cooling.table, params, lookup)
        sh03 = self.sh03 is not None
        failed = gas_step(
            u, rho, dt_s, active & gate, cool, sh03, *args, u_new, x, rate, xe_old, xe_new
        )
        if not gate.all():  # below the overdensity gate: single-phase gas, whatever rho_phys
            below = active & ~gate
            u2, x2, r2, xe2 = np.empty(p.n), np.empty(p.n), np.empty(p.n), np.empty(p.n)
            failed += gas_step(u, rho, dt_s, below, cool, False, *args, u2, x2, r2, xe_old, xe2)
            u_new[below], x[below], rate[below], xe_new[below] = u2[below], 0.0, 0.0, xe2[below]
        if cool:
            p.extra[X_E] = xe_new
        if failed:
            raise ConvergenceError(f"the cooling solve failed for {failed} gas particles")
        if non_eq:
            single = active & ~self._multiphase(p, epoch)
            u_new[single] = self._chemistry_step(p, rho, u, dt_s, single, params)
        if self.katz96 is not None:
            rate = self._katz96_rate(p, prm, rho, u, active & gate, epoch)
        u_new = np.maximum(u_new, self.u_min)  # MinEgySpec
        u_new = np.where(mine, u_new, u)
        rep.radiated_energy = float(np.sum(p.mass * (u - u_new))) / self.units.specific_energy
        self._set_energy(p, prm, u_new, epoch, np.nonzero(mine)[0])
        sfr = rate * self.units.time * p.mass  # internal mass per internal time
        if rows is not None and SFR in p.extra:  # the others keep their last step's
            x = np.where(mine, x, p.extra[X_COLD])
            sfr = np.where(mine, sfr, p.extra[SFR])
        p.extra[X_COLD] = x
        p.extra[SFR] = sfr
        rep.sfr = float(sfr.sum())
        if self.cfg.star_formation != "none":
            r_dt = np.where(mine, rate * dt_s, 0.0)
            next_id = self._form_stars(p, stars, prm, r_dt, rep, next_id, epoch, stream)
        return rep, next_id

    def _chemistry_step(self, p, rho, u, dt_s, sel, params) -> np.ndarray:
        """Non-equilibrium species and u of the particles ``sel`` after their steps ``dt_s``
        [s, per particle]; the species start from the equilibrium at the particles' u the
        first time."""
        m = self.cooling
        if "x_HI" not in p.extra:
            nH = m.hydrogen_fraction * rho / M_PROTON
            eq = m.equilibrium(nH, m.temperature(nH, np.maximum(u, self.u_min)))
            for k in SPECIES_FIELDS:
                p.extra[k] = eq[k].copy()
        k = np.nonzero(sel)[0]
        x = np.ascontiguousarray(np.stack([p.extra[s][k] for s in SPECIES_FIELDS], axis=1))
        nH = m.hydrogen_fraction * rho[k] / M_PROTON
        n = k.size
        u_out, T_out, x_out = np.empty(n), np.empty(n), np.empty((n, 6))
        n_sub, status = np.empty(n, dtype=np.int64), np.empty(n, dtype=np.int64)
        evolve_chemistry_grid(
            nH,
            rho[k],
            u[k],
            x,
            dt_s[k],
            False,
            STEP_FACTOR,
            1_000_000,
            m.table,
            params,
            u_out,
            T_out,
            x_out,
            n_sub,
            status,
        )
        if np.any(status < 0):
            raise ConvergenceError(
                f"the chemistry step failed for {int(np.sum(status < 0))} gas particles"
            )
        for j, s in enumerate(SPECIES_FIELDS):
            p.extra[s][k] = x_out[:, j]
        return u_out

    def _katz96_rate(self, p, prm, rho, u, active, epoch=None) -> np.ndarray:
        """c_* / t_g [s^-1] of the gas that meets Katz96's criteria (zero elsewhere; Katz96
        eqs. 19-21), all in physical units: in a comoving run the smoothing length is a H / 2
        and the velocity divergence that of the physical velocity, Hubble flow included,
        div_x w / a^2 + 3 H (w = a^2 dx/dt is stored, and the physical peculiar velocity is
        w / a with gradients d/dr = a^-1 d/dx)."""
        cooled = self.cfg.cooling != "off"
        _, t_cool = self._T_tcool(p, prm, epoch) if cooled else (None, np.inf)
        nH = self.cfg.gas.hydrogen_fraction * rho / M_PROTON
        c = np.sqrt(GAMMA * (GAMMA - 1.0) * u)
        a = 1.0 if epoch is None else epoch.a
        h = 0.5 * a * p.H * self.units.length  # Katz96's h is the seed's, half the support radius
        div_v = p.div_v if p.div_v is not None else np.zeros(p.n)
        if epoch is not None:
            div_v = div_v / a**2 + 3.0 * epoch.hubble
        rho_sfr = self.katz96.sfr_density(rho, nH, h, c, div_v / self.units.time, t_cool)
        return np.where(active, rho_sfr / rho, 0.0)

    def _rng(self, time: float, stream: int = 0) -> np.random.Generator:
        """The random stream ``stream`` of the step ending at ``time``: a function of the
        seed, the time and the stream alone, so a resumed run draws the same numbers."""
        key = [self.cfg.seed, int(np.float64(time).view(np.uint64))]
        return np.random.default_rng(key if stream == 0 else [*key, stream])

    def _form_stars(self, p, stars, prm, r_dt, rep, next_id, epoch=None, stream=0) -> int:
        rng = self._rng(p.time, stream)
        draw_sf, draw_wind = rng.random(p.n), rng.random(p.n)
        m = p.mass
        m_star = np.minimum(self.m_star, m)
        whole = m <= self.m_star * (1.0 + 1e-9)
        prob = m / self.m_star * -np.expm1(-r_dt)
        rep.expected_star_mass = float(np.sum(m * -np.expm1(-r_dt)))
        form = (r_dt > 0) & (draw_sf < prob)
        k = np.nonzero(form)[0]
        if k.size:
            mass = np.where(whole[k], m[k], m_star[k])
            new_ids = np.where(whole[k], p.ids[k], next_id + np.arange(k.size))
            next_id += k.size
            # p.time is the scale factor in a comoving run: GADGET's StellarFormationTime
            stars.add(p.pos[k], p.vel[k], mass, new_ids, p.time)
            _inherit_gravity(stars, p, k)
            p.mass[k] -= mass
            rep.star_mass = float(mass.sum())
            rep.n_stars = int(k.size)
            if self.katz96 is not None:
                rep.feedback_energy = self._feedback(p, prm, k, mass, whole[k], epoch)
        if self.v_wind > 0:
            self._launch_winds(p, r_dt, draw_wind, form & whole, rng, rep, epoch)
        gone = form & whole
        if gone.any():
            rep.kept = np.nonzero(~gone)[0]
            p.reorder(rep.kept)
        return next_id

    def _feedback(self, p, prm, k, m_star, whole, epoch=None) -> float:
        """Katz96 thermal feedback: epsilon_SN m_* into the gas left at each site (into the
        nearest other gas particle where the whole particle became a star)."""
        e_cgs = self.katz96.feedback_energy_per_mass * m_star * self.units.mass
        target = k.copy()
        if whole.any():
            target[whole] = [self._nearest(p, i) for i in k[whole]]
        _, u = self._cgs(p, prm, epoch)
        du = np.zeros(p.n)
        np.add.at(du, target, e_cgs / (p.mass[target] * self.units.mass))
        self._set_energy(p, prm, u + du, epoch)
        return float(e_cgs.sum()) / self.units.energy

    @staticmethod
    def _nearest(p: Particles, i: int) -> int:
        d2 = np.sum((p.pos - p.pos[i]) ** 2, axis=1)
        d2[i] = np.inf
        d2[p.mass <= 0] = np.inf
        return int(np.argmin(d2))

    def _launch_winds(self, p, r_dt, draw, exclude, rng, rep, epoch=None) -> None:
        prob = wind_launch_probability(self.cfg.sh03.wind_eta, r_dt)
        launch = (r_dt > 0) & (draw < prob) & ~exclude
        k = np.nonzero(launch)[0]
        if not k.size:
            return
        direction = rng.normal(size=(k.size, 3))
        direction /= np.linalg.norm(direction, axis=1, keepdims=True)
        # the stored velocity of a comoving run is w = a^2 dx/dt = a v_pec (v_pec = a dx/dt,
        # the physical peculiar velocity), so a kick of physical speed v_w adds a v_w to w
        # (GADGET-2 and GADGET-4 kick the velocity by v_w a likewise)
        a = 1.0 if epoch is None else epoch.a
        p.vel[k] += a * self.v_wind * direction
        travel = self.cfg.wind_free_travel * KPC / self.units.length
        p.extra[DECOUPLED_UNTIL][k] = self._time_after(p.time, travel / self.v_wind, epoch)
        rep.wind_mass = float(p.mass[k].sum())
        rep.n_winds = int(k.size)

    def _time_after(self, time: float, dt: float, epoch: Epoch | None) -> float:
        """The run's time variable ``dt`` [internal cosmic time] after ``time``: the time
        itself, or in a comoving run the scale factor a cosmic time dt after a = ``time``
        (the inverse of flat LCDM's age, a^1.5 = sqrt(Omega_m / Omega_L)
        sinh(3/2 sqrt(Omega_L) H0 t); Einstein-de Sitter's a^1.5 = 3/2 H0 t)."""
        if epoch is None or self.background is None:
            return time + dt
        bg = self.background
        t = bg.age(time) + dt
        om = bg.cfg.Omega_m
        ol = 1.0 - om
        if ol <= 0.0:
            return float((1.5 * bg.H0 * t) ** (2.0 / 3.0))
        return float((math.sqrt(om / ol) * math.sinh(1.5 * math.sqrt(ol) * bg.H0 * t)) ** (2 / 3))

    def _recouple(self, p: Particles, epoch: Epoch | None = None) -> None:
        """End the decoupling of winds below the density limit (physical density)."""
        dec = p.decoupled()
        if dec is None or self.sh03 is None or p.rho is None:
            return
        rho = self._physical_rho(p, epoch) * self.units.density
        low = dec & (rho < self.cfg.wind_recouple_density * self.s[S_RHOTH])
        p.extra[DECOUPLED_UNTIL][low] = -np.inf
