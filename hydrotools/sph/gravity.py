"""Gravity in SPH runs: the one face between :mod:`hydrotools.sph` and
:mod:`hydrotools.gravity` (as :mod:`hydrotools.sph.subgrid` is to cooling and star formation).

:class:`Gravity` gathers the gas (:class:`~hydrotools.sph.particles.Particles`) and the
collisionless sets (dark matter and stars, :class:`~hydrotools.sph.particles.Collisionless`)
into one source set, asks :func:`hydrotools.gravity.accelerations` for the accelerations and
potentials of the particles that need new forces (``targets``), adds the external potential
(:mod:`hydrotools.gravity.external`) and hands the results back:

* gas: the gravitational acceleration is added to ``Particles.acc`` (which the hydrodynamic
  force loop has just written for the same particles), and kept in ``extra`` under
  :data:`GRAV_ACC` beside the potentials :data:`POTENTIAL` (self-gravity) and
  :data:`EXTERNAL_POTENTIAL`, so that the KDK leapfrog of :mod:`hydrotools.sph.step` and
  :mod:`hydrotools.sph.timebins` kicks gas with the sum and no SPH loop changes;
* collisionless sets: ``acc`` and the same two potentials in their ``extra``.

The potential energy is ``1/2 sum m phi_self + sum m phi_ext`` (each pair once; a particle's
own softened self-energy left out, a constant). The gravitational time step is GADGET's
(Springel 2005, eq. 34), dt = sqrt(2 eta epsilon / |a|) with epsilon the particle type's
Plummer-equivalent softening and a its total acceleration (gas: hydrodynamic plus
gravitational, as GADGET-2's ``get_timestep``).

In a comoving run (``comoving=True``) the positions are comoving and the solver's periodic
potential, that of the comoving density minus its mean (the Ewald convention of
:mod:`hydrotools.gravity.treepm`), is the comoving peculiar potential phi of Springel (2005,
section 3; grad^2 phi = 4 pi G (rho - rho_mean), dw/dt = -grad phi / a); the softening of a
type at scale factor a is the comoving min(epsilon_comoving, epsilon_max_phys / a) (GADGET's
SofteningComovingClass / SofteningMaxPhysClass) at :attr:`Gravity.scale_factor`, and the time
step is the physical one of :meth:`Gravity.comoving_time_step`.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from hydrotools.gravity import Solver, accelerations
from hydrotools.gravity.external import KINDS, external_field
from hydrotools.sph.config import GravityConfig
from hydrotools.sph.particles import Collisionless, Particles, SPHParams
from hydrotools.units import UnitSystem

#: the :attr:`extra` entries gravity keeps per particle: the gas's gravitational acceleration
#: (N, 3) and, in every set, the self-gravity and external potentials (N,)
GRAV_ACC = "grav_acc"
POTENTIAL = "potential"
EXTERNAL_POTENTIAL = "external_potential"
#: GADGET's split time steps (comoving TreePM runs with individual steps): while the long
#: range is kicked on its own PM step, every set keeps it here, (N, 3) and (N,), and
#: ``acc`` / ``GRAV_ACC`` / ``POTENTIAL`` hold the short range alone
LONG_ACC = "long_range_acc"
LONG_POTENTIAL = "long_range_potential"


class Gravity:
    """Self-gravity and the external potential of one run.

    Parameters
    ----------
    cfg : GravityConfig
        The run's ``gravity:`` section (enabled).
    units : UnitSystem
        The run's units (G when ``cfg.G`` is 0).
    prm : SPHParams
        The box: periodic boxes are passed on to the solver, the external potential sits at
        the box centre.
    sets : dict of str to Collisionless
        The collisionless sets by :data:`hydrotools.sph.config.PARTICLE_TYPES` name
        (``dark_matter``, ``stars``), held by reference: their contents may change.
    """

    def __init__(
        self,
        cfg: GravityConfig,
        units: UnitSystem,
        prm: SPHParams,
        sets: dict[str, Collisionless],
        comoving: bool = False,
    ) -> None:
        self.cfg = cfg
        self.comoving = comoving
        #: the scale factor the softenings are taken at (comoving runs; 1 otherwise)
        self.scale_factor = 1.0
        self.G = cfg.constant(units)
        self.box = float(prm.length[0]) if prm.periodic else None
        self.centre = 0.5 * prm.length
        self.sets = sets
        self.settings = {f.name: getattr(cfg.solver, f.name) for f in dataclasses.fields(Solver)}
        ext = cfg.external
        self.external = (KINDS[ext.kind], ext.mass, ext.scale_radius, ext.softening)

    @property
    def collisionless(self) -> list[Collisionless]:
        """The collisionless sets, in the order the source set stacks them after the gas."""
        return list(self.sets.values())

    def softening_of(self, ptype: str) -> float:
        """The (comoving, in a comoving run) softening of a particle type now."""
        if self.comoving:
            return self.cfg.softening_of(ptype, self.scale_factor)
        return self.cfg.softening_of(ptype)

    def _softenings(self, p: Particles) -> np.ndarray:
        eps = [np.full(p.n, self.softening_of("gas"))]
        eps += [np.full(s.n, self.softening_of(name)) for name, s in self.sets.items()]
        return np.concatenate(eps)

    @property
    def splits(self) -> bool:
        """Whether the solver's force has a short and a long part (TreePM) that split time
        steps can kick apart."""
        return self.cfg.self_gravity and self.settings["method"] == "treepm"

    def forces(
        self,
        p: Particles,
        gas: np.ndarray | None = None,
        others: list[np.ndarray] | None = None,
        part: str = "both",
    ) -> None:
        """New gravitational forces of the gas particles ``gas`` and of the rows ``others``
        (one index array per collisionless set) of the other sets; all of them when None.

        ``p.acc`` of those gas particles must hold their new hydrodynamic accelerations
        (:func:`hydrotools.sph.step.compute_forces`): the gravitational ones are added.
        ``part``: ``both``, or TreePM's ``short`` range (with the external potential) as
        above, or its ``long`` range alone, written to :data:`LONG_ACC` and
        :data:`LONG_POTENTIAL` of every set (``acc`` untouched; :meth:`split_off`).
        """
        if part == "long":
            self._long_forces(p)
            return
        sets = [p, *self.collisionless]
        if gas is None:
            gas = np.arange(p.n)
        if others is None:
            others = [np.arange(s.n) for s in sets[1:]]
        picks = [np.asarray(gas, dtype=np.int64), *(np.asarray(o, np.int64) for o in others)]
        for s in sets:
            self._ensure(s)
        n_targets = sum(t.size for t in picks)
        acc = np.zeros((n_targets, 3))
        pot = np.zeros(n_targets)
        offsets = np.cumsum([0] + [s.n for s in sets])
        idx = np.concatenate([o + t for o, t in zip(offsets[:-1], picks, strict=True)])
        if self.cfg.self_gravity and n_targets:
            pos = np.concatenate([s.pos for s in sets])
            mass = np.concatenate([s.mass for s in sets])
            old = None
            if self.cfg.solver.opening == "relative":  # the total, long range included
                old = np.concatenate([self._grav_acc(s) + _long(s) for s in sets])
                old = old if np.any(old) else None  # geometric until a first force exists
            settings = {k: v for k, v in self.settings.items() if k != "method"}
            f = accelerations(
                pos,
                mass,
                self._softenings(p),
                G=self.G,
                box=self.box,
                method=self.settings["method"],
                targets=idx,
                old_acc=old,
                part=part,
                **settings,
            )
            acc, pot = f.acc, f.pot
        ext_acc = np.zeros((n_targets, 3))
        ext_pot = np.zeros(n_targets)
        kind, m_ext, a_ext, eps_ext = self.external
        if kind and n_targets:
            where = np.concatenate([s.pos[t] for s, t in zip(sets, picks, strict=True)])
            c, G = self.centre, self.G
            external_field(where, c, kind, m_ext, a_ext, eps_ext, G, ext_acc, ext_pot)
        start = 0
        for s, t in zip(sets, picks, strict=True):
            stop = start + t.size
            a = acc[start:stop] + ext_acc[start:stop]
            s.extra[POTENTIAL][t] = pot[start:stop]
            s.extra[EXTERNAL_POTENTIAL][t] = ext_pot[start:stop]
            if s is p:
                p.extra[GRAV_ACC][t] = a
                p.acc[t] += a
            else:
                s.acc[t] = a
            start = stop

    def _long_forces(self, p: Particles) -> None:
        sets = [p, *self.collisionless]
        settings = {k: v for k, v in self.settings.items() if k != "method"}
        f = accelerations(
            np.concatenate([s.pos for s in sets]),
            np.concatenate([s.mass for s in sets]),
            self._softenings(p),
            G=self.G,
            box=self.box,
            method="treepm",
            part="long",
            **settings,
        )
        start = 0
        for s in sets:
            s.extra[LONG_ACC] = f.acc[start : start + s.n]
            s.extra[LONG_POTENTIAL] = f.pot[start : start + s.n]
            start += s.n

    def split_off(self, p: Particles) -> None:
        """Start split time steps: the long range of every particle into :data:`LONG_ACC`
        (a PM force now), taken out of the totals ``acc``, ``GRAV_ACC`` and ``POTENTIAL``,
        which keep the short range (forces current, as a step leaves them)."""
        self._long_forces(p)
        for s in [p, *self.collisionless]:
            self._ensure(s)
            long, pot = s.extra[LONG_ACC], s.extra[LONG_POTENTIAL]
            s.acc = s.acc - long
            if isinstance(s, Particles):
                s.extra[GRAV_ACC] = s.extra[GRAV_ACC] - long
            s.extra[POTENTIAL] = s.extra[POTENTIAL] - pot

    def join(self, p: Particles) -> None:
        """End split time steps: the long range added back into the totals (synchronised
        particles, every force current) and its entries removed."""
        for s in [p, *self.collisionless]:
            long, pot = s.extra.pop(LONG_ACC), s.extra.pop(LONG_POTENTIAL)
            s.acc = s.acc + long
            if isinstance(s, Particles):
                s.extra[GRAV_ACC] = s.extra[GRAV_ACC] + long
            s.extra[POTENTIAL] = s.extra[POTENTIAL] + pot

    def pm_step_log_a(self, p: Particles, a: float, hubble: float) -> float:
        """GADGET-2's long-range step in ln a (Springel 2005, section 4; its
        ``find_long_range_step_constraint``): d ln a = MaxRMSDisplacementFac a^2 H
        min(asmth, d_mean) / w_rms per set, w the canonical velocity (dx/d ln a = w / (a^2
        H)), d_mean its mean comoving spacing, asmth the mesh's split scale r_s; the
        smallest over the sets."""
        r_s = Solver(**self.settings).split_scale(self.box)
        out = np.inf
        for s in [p, *self.collisionless]:
            if not s.n:
                continue
            w_rms = float(np.sqrt(np.mean(np.sum(s.vel * s.vel, axis=1))))
            d_mean = self.box / s.n ** (1.0 / 3.0)
            if w_rms > 0.0:
                fac = self.cfg.max_rms_displacement
                out = min(out, fac * a * a * hubble * min(r_s, d_mean) / w_rms)
        return out

    @staticmethod
    def _grav_acc(s: Particles | Collisionless) -> np.ndarray:
        return s.extra[GRAV_ACC] if isinstance(s, Particles) else s.acc

    @staticmethod
    def _ensure(s: Particles | Collisionless) -> None:
        """Create gravity's entries of ``s.extra`` (zeros) when the set has none yet."""
        if POTENTIAL not in s.extra:
            s.extra[POTENTIAL] = np.zeros(s.n)
            s.extra[EXTERNAL_POTENTIAL] = np.zeros(s.n)
        if isinstance(s, Particles) and GRAV_ACC not in s.extra:
            s.extra[GRAV_ACC] = np.zeros((s.n, 3))

    def time_steps(self, s: Particles | Collisionless, ptype: str, idx=None) -> np.ndarray:
        """GADGET's dt = sqrt(2 eta epsilon / |a|) of the rows ``idx`` of a set (all when
        None; inf where a = 0), with its total acceleration ``s.acc``."""
        acc = s.acc if idx is None else s.acc[idx]
        a = np.sqrt((acc * acc).sum(axis=1))
        eps = self.cfg.softening_of(ptype)
        if eps <= 0.0:  # external potential alone: no softening scale (the Courant step rules)
            return np.full(a.size, np.inf)
        with np.errstate(divide="ignore"):
            return np.sqrt(2.0 * self.cfg.eta * eps / a)

    def min_time_step(self, p: Particles) -> float:
        """The smallest gravitational time step of every particle (the global step)."""
        dt = [self.time_steps(p, "gas"), *(self.time_steps(s, k) for k, s in self.sets.items())]
        dt = np.concatenate(dt)
        return float(dt.min()) if dt.size else np.inf

    def comoving_time_step(self, p: Particles, a: float, gamma: float) -> float:
        """The smallest physical gravitational time step of a comoving run at scale factor
        ``a`` [internal time]: GADGET-2's dt = sqrt(2 eta a epsilon / |a_phys|) (Springel
        2005, eq. 34 with the physical softening a epsilon), a_phys = g / a^2 + f /
        a^(3 gamma - 2) the physical peculiar acceleration of the comoving gravity g and
        hydrodynamic force f (gas; g / a^2 for the collisionless sets)."""
        steps = [self.comoving_time_steps(p, "gas", a, gamma)] if p.n else []
        for name, s in self.sets.items():
            if s.n:
                steps.append(self.comoving_time_steps(s, name, a, gamma))
        dt = np.concatenate(steps) if steps else np.zeros(0)
        return float(dt.min()) if dt.size else np.inf

    def comoving_time_steps(
        self, s: Particles | Collisionless, ptype: str, a: float, gamma: float, idx=None
    ) -> np.ndarray:
        """The physical gravitational time steps of :meth:`comoving_time_step` of the rows
        ``idx`` of one set (all when None) [internal time; individual steps in ln a]."""
        idx = np.arange(s.n) if idx is None else idx
        long = _long(s)[idx]  # split steps: the total, as GADGET takes it
        if isinstance(s, Particles):
            g = s.extra[GRAV_ACC][idx]
            acc = (g + long) / a**2 + (s.acc[idx] - g) / a ** (3.0 * gamma - 2.0)
        else:
            acc = (s.acc[idx] + long) / a**2
        return self._comoving_steps(acc, ptype, a)

    def _comoving_steps(self, acc: np.ndarray, ptype: str, a: float) -> np.ndarray:
        mag = np.sqrt((acc * acc).sum(axis=1))
        eps_phys = a * self.cfg.softening_of(ptype, a)
        with np.errstate(divide="ignore"):
            return np.sqrt(2.0 * self.cfg.eta * eps_phys / mag)

    def potential_energy(self, p: Particles) -> float:
        """1/2 sum m phi_self + sum m phi_ext over every set."""
        e = 0.0
        for s in [p, *self.collisionless]:
            if s.n and POTENTIAL in s.extra:
                e += 0.5 * float(np.dot(s.mass, s.extra[POTENTIAL]))
                if LONG_POTENTIAL in s.extra:
                    e += 0.5 * float(np.dot(s.mass, s.extra[LONG_POTENTIAL]))
                e += float(np.dot(s.mass, s.extra[EXTERNAL_POTENTIAL]))
        return e


def _long(s: Particles | Collisionless) -> np.ndarray | float:
    """The long-range acceleration a set holds under split time steps (0 otherwise)."""
    return s.extra[LONG_ACC] if LONG_ACC in s.extra else np.zeros((s.n, 3))
