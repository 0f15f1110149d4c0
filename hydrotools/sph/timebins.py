"""Individual power-of-two time steps: GADGET-2's timeline with a wake-up limiter.

An interval [t_a, t_b] between two outputs is divided into 2^MAX_BIN ticks. Particle i steps
with dt_i = (t_b - t_a) / 2^b_i, its bin b_i the smallest with dt_i at most the scheme's time
step (GADGET-2: C H_i / v_sig,i, the seed's Delta t_CV), and a step may begin only at a tick
that is a multiple of its length, so the particles ending a step at the same tick are
synchronised there and all of them end at t_b. Every system step drifts all particles to the
next tick where some step ends (with their half-step velocities, and the density and H of the
inactive ones predicted from div v); the particles ending there (the active set) get new
densities and forces, with the velocities and entropies of the others predicted to that time,
close their step with a half kick and open the next with another, in the KDK form of the
global scheme.

Limiter (Saitoh & Makino 2009; SWIFT's time-step limiter): no particle steps more than
2^LIMIT times longer than a neighbour. An active particle's bin is raised to at least its
neighbours' largest bin minus LIMIT, and neighbours whose bin is smaller than its own minus
LIMIT are woken: their step is cut short at the current tick (their opening kick corrected
to the shortened step), they get new forces there and start a short step. Without this, cold
gas ahead of a blast would sleep through the shock's arrival. The neighbour search runs in
parallel over the active particles, each writing only its own elements: it counts the
neighbours it wakes, and a second pass over the waking ones lists them in slices of a buffer
of their own; the woken set is their union.

The timeline's per-particle state (bins, step starts) lives in ``Particles.extra`` under
:data:`TIME_BIN` and :data:`STEP_START`.

Comoving runs (:func:`advance_comoving`) take the same timeline with ticks even in ln a and
the kick and drift factors of :class:`~hydrotools.cosmology.background.Background` between
ticks in place of the tick lengths (Springel 2005, sections 3-4), and with TreePM gravity the
long range split off onto a PM step of its own (GADGET's split time steps: the mesh force of
everyone at its ends, the tree's short range of the active particles at every system step).

Subgrid physics (:class:`StepPhysics`) acts on each gas particle over each step it closes.

Momentum is no longer conserved to round-off (a pair's forces act over different steps); it
is with global steps, which stay the default.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Protocol

import numba
import numpy as np

from hydrotools.errors import ConvergenceError
from hydrotools.sph import schemes
from hydrotools.sph.density import CHUNK
from hydrotools.sph.neighbours import ROWS, CellGrid, neighbour_ranges, separation
from hydrotools.sph.particles import Collisionless, Expansion, Particles, SPHParams
from hydrotools.sph.step import cell_grid, compute_forces, drift

if TYPE_CHECKING:
    from hydrotools.sph.gravity import Gravity

#: ticks per interval are 2^MAX_BIN
MAX_BIN = 40
#: a particle's step is at most 2^LIMIT times its neighbours'
LIMIT = 2
#: the per-particle state of the timeline in :attr:`Particles.extra`: the bin b of each
#: particle (dt = span / 2^b) and the tick at which its current step began
TIME_BIN = "time_bin"
STEP_START = "step_start"


class StepPhysics(Protocol):
    """Subgrid physics on the timeline (:class:`hydrotools.sph.simulation.SPHSimulation`
    adapts :class:`~hydrotools.sph.subgrid.Subgrid` to it): applied to the gas particles
    whose step has just closed, over that step, after the closing kick (operator split, as
    with global steps; GADGET-2 cools the active particles over their step likewise)."""

    def apply(self, rows: np.ndarray, dt: np.ndarray, stream: int) -> np.ndarray | None:
        """Cool, form stars and launch winds for the gas ``rows`` over their steps ``dt``
        [internal time; cosmic in a comoving run] (``stream``: which random stream of this
        time to draw from); returns the rows of the gas kept (:meth:`Particles.reorder`)
        when some turned into stars entirely, else None. New stars are appended to the star
        set with their gas's gravitational acceleration."""
        ...

    def time_steps(self, idx: np.ndarray) -> np.ndarray:
        """The physics' limit on the steps of the gas rows ``idx`` [as ``apply``'s dt]."""
        ...


def _physics_step(p, physics, rows, dt, stream, sets):
    """Run ``physics`` on the gas ``rows``; returns ``(kept, born)``: the kept rows (None
    when no gas particle went) and, per set of ``sets``, the rows of particles it gained
    (new stars)."""
    sizes = [s.n for s in sets]
    kept = physics.apply(rows, dt, stream)
    born = [np.arange(n0, s.n) for n0, s in zip(sizes, sets, strict=True)]
    return kept, born


def _remap(idx: np.ndarray, kept: np.ndarray | None, n_before: int) -> np.ndarray:
    """The rows ``idx`` after :meth:`Particles.reorder` took the rows ``kept`` (those not
    kept dropped)."""
    if kept is None:
        return idx
    new = np.full(n_before, -1, dtype=np.int64)
    new[kept] = np.arange(kept.size)
    out = new[idx]
    return out[out >= 0]


@numba.njit(inline="always", cache=True, nogil=True)
def _walk(i, cells, pos, H, bins, limit, rows, shifts, woken, at):
    """The neighbours j of particle i (r_ij < H_i): their largest bin, and how many have a bin
    below bins[i] - ``limit`` (their indices written to ``woken[at:]`` unless ``woken`` is
    empty). Returns ``(rows, shifts, b_max, n_woken)``."""
    xi = (pos[i, 0], pos[i, 1], pos[i, 2])
    rows, shifts, k_rows, _, _ = neighbour_ranges(
        xi,
        H[i],
        cells.lo,
        cells.cell_len,
        cells.ncell,
        cells.length,
        cells.periodic,
        cells.start,
        rows,
        shifts,
    )
    H2 = H[i] * H[i]
    b_max = 0
    n_woken = 0
    for k in range(k_rows):
        for s in range(rows[k, 0], rows[k, 1]):
            j = cells.order[s]
            _, _, _, r2 = separation(xi, pos[j], cells.length, cells.periodic)
            if r2 < H2:
                b_max = max(b_max, bins[j])
                if bins[j] < bins[i] - limit:
                    if woken.size > 0:
                        woken[at + n_woken] = j
                    n_woken += 1
    return rows, shifts, b_max, n_woken


@numba.njit(parallel=True, cache=True, nogil=True)
def neighbour_bins(cells, pos, H, bins, targets, limit, out, n_woken):
    """For each target t (particle i = targets[t]; in parallel): the largest bin among its
    neighbours (r < H_i) into ``out[i]`` and the number of neighbours whose bin is below
    bins[i] - ``limit`` into ``n_woken[t]`` (each iteration writes only its own elements)."""
    n = targets.size
    for chunk in numba.prange((n + CHUNK - 1) // CHUNK):
        rows = np.empty((ROWS, 2), dtype=np.int64)
        shifts = np.empty((ROWS, 3))
        none = np.empty(0, dtype=np.int64)
        for t in range(chunk * CHUNK, min(n, (chunk + 1) * CHUNK)):
            i = targets[t]
            rows, shifts, b_max, n_w = _walk(i, cells, pos, H, bins, limit, rows, shifts, none, 0)
            out[i] = b_max
            n_woken[t] = n_w


@numba.njit(parallel=True, cache=True, nogil=True)
def woken_neighbours(cells, pos, H, bins, targets, limit, first, woken):
    """For each target t (in parallel): the neighbours that :func:`neighbour_bins` counted for
    it, into its own slice ``woken[first[t]:first[t + 1]]``."""
    n = targets.size
    for chunk in numba.prange((n + CHUNK - 1) // CHUNK):
        rows = np.empty((ROWS, 2), dtype=np.int64)
        shifts = np.empty((ROWS, 3))
        for t in range(chunk * CHUNK, min(n, (chunk + 1) * CHUNK)):
            rows, shifts, _, _ = _walk(
                targets[t], cells, pos, H, bins, limit, rows, shifts, woken, first[t]
            )


def _courant_bins(
    p: Particles,
    prm: SPHParams,
    idx: np.ndarray,
    span: float,
    gravity: Gravity | None = None,
    physics: StepPhysics | None = None,
) -> np.ndarray:
    """Smallest bins b with span / 2^b <= the scheme's time step for the particles ``idx``
    (and, with ``gravity`` and ``physics``, at most their gravitational and physics time
    steps)."""
    dt = schemes.of(prm).time_step(p, prm, idx)
    if gravity is not None:
        dt = np.minimum(dt, gravity.time_steps(p, "gas", idx))
    if physics is not None:
        dt = np.minimum(dt, physics.time_steps(idx))
    return _bins_of(dt, span, p.ids[idx])


def _bins_of(dt: np.ndarray, span: float, ids: np.ndarray) -> np.ndarray:
    """Smallest bins b with span / 2^b <= dt (0 for dt >= span)."""
    with np.errstate(divide="ignore"):
        b = np.ceil(np.log2(span / dt))
    if np.any(b > MAX_BIN):
        k = int(np.argmax(b))
        raise ConvergenceError(
            f"particle {ids[k]} needs a step of {float(dt[k])!r}, below 2^-{MAX_BIN} of "
            "the output interval"
        )
    return np.maximum(b, 0).astype(np.int64)


def _align(b: np.ndarray, now: int) -> np.ndarray:
    """Raise bins until the tick ``now`` is a multiple of the step length 2^(MAX_BIN - b)."""
    b = b.copy()
    for _ in range(MAX_BIN + 1):
        bad = (now % (1 << (MAX_BIN - b))) != 0
        if not bad.any():
            return b
        b[bad] += 1
    return b


def _limit(
    p: Particles, prm: SPHParams, idx: np.ndarray, bins: np.ndarray, grid: CellGrid | None = None
) -> np.ndarray:
    """Apply the limiter to the new bins ``bins`` of the particles ``idx``: raise them to the
    neighbours' largest bin minus LIMIT; return the mask of the particles to wake. ``grid``:
    the cells of the current positions (built when not given)."""
    if grid is None:
        grid = cell_grid(p, prm)
    all_bins = p.extra[TIME_BIN].copy()
    all_bins[idx] = bins
    out = np.zeros(p.n, dtype=np.int64)
    n_woken = np.zeros(idx.size, dtype=np.int64)
    cells = grid.cells(p.pos)
    neighbour_bins(cells, p.pos, p.H, all_bins, idx, LIMIT, out, n_woken)
    bins[:] = np.maximum(bins, out[idx] - LIMIT)
    wake = np.zeros(p.n, dtype=np.bool_)
    waking = np.nonzero(n_woken)[0]
    if waking.size:  # each waking particle lists its neighbours in a slice of its own
        first = np.zeros(waking.size + 1, dtype=np.int64)
        np.cumsum(n_woken[waking], out=first[1:])
        woken = np.empty(first[-1], dtype=np.int64)
        woken_neighbours(cells, p.pos, p.H, all_bins, idx[waking], LIMIT, first, woken)
        wake[woken] = True
    wake[idx] = False
    return wake


def advance(
    p: Particles,
    prm: SPHParams,
    t_end: float,
    on_step: Callable[[float], None] | None = None,
    max_steps: int = 10**7,
    gravity: Gravity | None = None,
    physics: StepPhysics | None = None,
    passive: Sequence[Collisionless] = (),
) -> int:
    """Advance synchronised particles (forces current, at ``p.time``) to ``t_end`` with
    individual steps; all particles are synchronised again at the end.

    Parameters
    ----------
    p : Particles
    prm : SPHParams
    t_end : float
        End of the interval (internal time), > p.time.
    on_step : callable, optional
        Called after every system step with its length and the number of particles that
        got new forces in it.
    max_steps : int
        Bound on the system steps.
    gravity : Gravity, optional
        Self-gravity and external potentials (:mod:`hydrotools.sph.gravity`, forces
        current): the active gas and collisionless particles get new gravitational forces,
        the gas's bins follow the gravitational time step too, and the collisionless sets
        step in bins of their own (their gravitational step; no limiter).
    physics : StepPhysics, optional
        Subgrid physics for each gas particle over each step it closes (woken particles over
        the part of the step they took); its time-step limit joins the bins' criteria.
    passive : sequence of Collisionless
        Sets that only drift (the stars of a run without gravity).

    Returns
    -------
    int
        Number of system steps taken.
    """
    t0 = p.time
    span = t_end - t0
    tick = span / 2.0**MAX_BIN
    every = np.arange(p.n)
    p.extra[TIME_BIN] = _courant_bins(p, prm, every, span, gravity, physics)
    if p.n:
        _limit(p, prm, every, p.extra[TIME_BIN])
    p.extra[STEP_START] = np.zeros(p.n, dtype=np.int64)
    _kick(p, p.extra[TIME_BIN], every, tick, 0.5)
    others = [] if gravity is None else list(gravity.sets.items())
    for name, s in others:
        s.extra[TIME_BIN] = _bins_of(gravity.time_steps(s, name), span, s.ids)
        s.extra[STEP_START] = np.zeros(s.n, dtype=np.int64)
        _kick_collisionless(s, np.arange(s.n), tick, 0.5)
    now = 0
    steps = 0
    total = 1 << MAX_BIN
    while now < total:
        nxt = min(int(_ends(x).min()) for x in [p, *(s for _, s in others)] if x.n)
        dt_sys = (nxt - now) * tick
        grid = drift(p, prm, dt_sys)
        for s in [*(s for _, s in others), *passive]:
            s.drift(dt_sys, prm)
        now = nxt
        p.time = t0 + now * tick if now < total else t_end
        ends = _ends(p)
        active = np.nonzero(ends == now)[0]
        updated = _close_and_reopen(p, prm, active, now, tick, span, ends, grid, gravity, physics)
        steps += 1
        if on_step is not None:
            on_step(dt_sys, updated)
        if steps > max_steps:
            raise ConvergenceError(f"more than max_steps = {max_steps} steps")
    return steps


def _ends(p: Particles | Collisionless) -> np.ndarray:
    """The tick at which each particle's current step ends."""
    return p.extra[STEP_START] + (1 << (MAX_BIN - p.extra[TIME_BIN]))


def _kick_collisionless(s: Collisionless, idx: np.ndarray, tick: float, frac: float) -> None:
    """Half kicks (frac 0.5) of the rows ``idx`` of a collisionless set over their steps."""
    dt = (2.0 ** (MAX_BIN - s.extra[TIME_BIN][idx])) * tick * frac
    s.vel[idx] += s.acc[idx] * dt[:, None]


def _kick(p: Particles, bins: np.ndarray, idx: np.ndarray, tick: float, frac: float) -> None:
    """Half kicks (frac 0.5) of the particles ``idx`` over their steps of the bins ``bins``."""
    dt = (2.0 ** (MAX_BIN - bins)) * tick * frac
    p.vel[idx] += p.acc[idx] * dt[:, None]
    p.thermal[idx] += p.dthermal[idx] * dt


def _predicted(p: Particles, now: int, tick: float) -> tuple[np.ndarray, np.ndarray]:
    """Velocities and thermal variables of every particle predicted to the tick ``now``
    from the middle of its current step (the half-step values of the KDK scheme)."""
    vel = np.empty_like(p.vel)
    thermal = np.empty_like(p.thermal)
    start, bins = p.extra[STEP_START], p.extra[TIME_BIN]
    _predict(p.vel, p.acc, p.thermal, p.dthermal, start, bins, now, tick, vel, thermal)
    return vel, thermal


@numba.njit(parallel=True, cache=True)
def _predict(vel, acc, thermal, dthermal, step_start, time_bin, now, tick, out_vel, out_thermal):
    """v + a lag and A + dA/dt lag, lag = now - the middle of each particle's step [ticks]."""
    for i in numba.prange(vel.shape[0]):
        mid = step_start[i] + 0.5 * 2.0 ** (MAX_BIN - time_bin[i])
        lag = (now - mid) * tick
        for d in range(3):
            out_vel[i, d] = vel[i, d] + acc[i, d] * lag
        out_thermal[i] = thermal[i] + dthermal[i] * lag


def _close_and_reopen(
    p, prm, active, now, tick, span, ends, grid, gravity=None, physics=None
) -> int:
    """Forces, closing and opening kicks of the active particles at the tick ``now`` (and of
    the neighbours the limiter wakes; ``grid``: the cells of the positions; ``gravity``: the
    collisionless sets step with them; ``physics``: subgrid physics over the closed steps);
    returns how many particles got new forces."""
    if active.size:
        vel, thermal = _predicted(p, now, tick)
        compute_forces(p, prm, vel, thermal, active=active, grid=grid)
    others = [] if gravity is None else list(gravity.sets.items())
    due = [np.nonzero(_ends(s) == now)[0] for _, s in others]
    if gravity is not None:
        gravity.forces(p, active, due)
    for (_, s), idx in zip(others, due, strict=True):
        _kick_collisionless(s, idx, tick, 0.5)  # closing half kick
    n_coll = sum(idx.size for idx in due)
    time_bin, step_start = p.extra[TIME_BIN], p.extra[STEP_START]
    _kick(p, time_bin[active], active, tick, 0.5)  # closing half kick
    n_forces = active.size + n_coll
    if physics is not None and active.size:
        dt = (2.0 ** (MAX_BIN - time_bin[active])) * tick
        n0 = p.n
        kept, born = _physics_step(p, physics, active, dt, 0, [s for _, s in others])
        if kept is not None:  # the rows left keep their (cell) order
            active, ends = _remap(active, kept, n0), ends[kept]
            time_bin, step_start = p.extra[TIME_BIN], p.extra[STEP_START]
            grid = cell_grid(p, prm)
        due = [np.concatenate([d, b]) for d, b in zip(due, born, strict=True)]
    if now == 1 << MAX_BIN:
        return n_forces
    for (name, s), idx in zip(others, due, strict=True):
        _open_steps(gravity, name, s, idx, now, span, tick)
    if not active.size:
        return n_forces
    bins = _align(_courant_bins(p, prm, active, span, gravity, physics), now)
    wake = _limit(p, prm, active, bins, grid)
    bins = _align(bins, now)
    time_bin[active] = bins
    step_start[active] = now
    _kick(p, bins, active, tick, 0.5)  # opening half kick of the next step
    woken = np.nonzero(wake & (ends > now))[0]
    if not woken.size:
        return n_forces
    # cut the woken particles' steps short at `now`: take back the part of the opening kick
    # beyond `now`, then close and reopen them like the active ones
    done = (now - step_start[woken]) * tick
    full = (2.0 ** (MAX_BIN - time_bin[woken])) * tick
    p.vel[woken] -= p.acc[woken] * (0.5 * (full - done))[:, None]
    p.thermal[woken] -= p.dthermal[woken] * 0.5 * (full - done)
    vel, thermal = _predicted(p, now, tick)
    # their predicted values: from the middle of the shortened step
    lag = 0.5 * done
    vel[woken] = p.vel[woken] + p.acc[woken] * lag[:, None]
    thermal[woken] = p.thermal[woken] + p.dthermal[woken] * lag
    compute_forces(p, prm, vel, thermal, active=woken, grid=grid)
    if gravity is not None:
        gravity.forces(p, woken, [np.zeros(0, dtype=np.int64) for _ in others])
    p.vel[woken] += p.acc[woken] * (0.5 * done)[:, None]
    p.thermal[woken] += p.dthermal[woken] * 0.5 * done
    n_forces += woken.size
    if physics is not None:
        sets = [s for _, s in others]
        woken, grid, born = _woken_physics(p, prm, physics, woken, done, sets, grid)
        for (name, s), idx in zip(others, born, strict=True):
            _open_steps(gravity, name, s, idx, now, span, tick)
    bins_w = _courant_bins(p, prm, woken, span, gravity, physics)
    _limit(p, prm, woken, bins_w, grid)  # at least the waking neighbour's bin - LIMIT
    bins_w = _align(bins_w, now)
    time_bin, step_start = p.extra[TIME_BIN], p.extra[STEP_START]
    time_bin[woken] = bins_w
    step_start[woken] = now
    _kick(p, bins_w, woken, tick, 0.5)
    return n_forces


def _woken_physics(p, prm, physics, woken, done, sets, grid):
    """Subgrid physics of the woken gas over the part ``done`` of the step they took (random
    stream 1 of this time). Returns the woken rows and the cells after any gas left, and per
    set of ``sets`` the rows of new stars (to open their first step)."""
    n0 = p.n
    kept, born = _physics_step(p, physics, woken, done, 1, sets)
    if kept is not None:
        woken = _remap(woken, kept, n0)
        grid = cell_grid(p, prm)
    return woken, grid, born


def _open_steps(gravity, name, s, idx, now, span, tick) -> None:
    """Open the next steps of the collisionless rows ``idx`` at the tick ``now``: bins of
    their gravitational step, and the opening half kick."""
    dt = gravity.time_steps(s, name, idx)
    s.extra[TIME_BIN][idx] = _align(_bins_of(dt, span, s.ids[idx]), now)
    s.extra[STEP_START][idx] = now
    _kick_collisionless(s, idx, tick, 0.5)


# ---------------------------------------------------------------------------------------
# Comoving runs: the same timeline in ln a (GADGET-2's, Springel 2005, sections 3 and 4)


class _LnaTimeline:
    """Ticks of an interval [a0, a1] in ln a: tick t is at a0 exp(t (ln a1 - ln a0) /
    2^MAX_BIN) (a1 exactly at the last), and the kick and drift factors of ``background``
    between ticks (:class:`~hydrotools.cosmology.background.Background`)."""

    def __init__(self, background, a0: float, a1: float) -> None:
        self.bg = background
        self.a0, self.a1 = a0, a1
        self.span = math.log(a1 / a0)
        self.tick = self.span / 2.0**MAX_BIN
        #: split time steps (:func:`advance_comoving`): the long-range (PM) step's bin and
        #: start tick; no particle's bin is below it (0: no split, no bound)
        self.pm_bin = 0
        self.pm_start = 0
        self.split = False

    @property
    def pm_end(self) -> int:
        """The tick at which the current PM step ends."""
        return self.pm_start + (1 << (MAX_BIN - self.pm_bin))

    @property
    def pm_mid(self) -> float:
        """The middle tick of the current PM step (where its two long-range kicks meet)."""
        return self.pm_start + 0.5 * 2.0 ** (MAX_BIN - self.pm_bin)

    def a(self, t: float) -> float:
        """The scale factor at tick ``t`` (a float: a step's middle may be half a tick)."""
        if t >= 1 << MAX_BIN:
            return self.a1
        return self.a0 * math.exp(t * self.tick) if t > 0 else self.a0

    def factor(self, name: str, t0, t1) -> np.ndarray:
        """``name`` (drift_factor, gravkick_factor, hydrokick_factor, time_between) from tick
        ``t0`` to ``t1`` per element (signed: negative for t1 < t0)."""
        return self.factors((name,), t0, t1)[0]

    def factors(self, names: tuple[str, ...], t0, t1) -> list[np.ndarray]:
        """:meth:`factor` of each of ``names`` over the same ticks, one integral per name and
        distinct pair (the ticks take few distinct values: steps start and end on the
        power-of-two lattice)."""
        t0, t1 = np.broadcast_arrays(np.asarray(t0, dtype=float), np.asarray(t1, dtype=float))
        shape = t0.shape
        t0, t1 = t0.ravel(), t1.ravel()
        if t0.size and (t1 == t1[0]).all():  # one end shared (predictions, kicks to now)
            u0, inverse = np.unique(t0, return_inverse=True)
            pairs = np.stack([u0, np.full(u0.size, t1[0])], axis=1)
        elif t0.size and (t0 == t0[0]).all():
            u1, inverse = np.unique(t1, return_inverse=True)
            pairs = np.stack([np.full(u1.size, t0[0]), u1], axis=1)
        else:
            pairs, inverse = np.unique(np.stack([t0, t1], axis=1), axis=0, return_inverse=True)
        inverse = np.asarray(inverse).ravel()
        out = []
        for name in names:
            fn = getattr(self.bg, name)
            vals = np.array([fn(self.a(x), self.a(y)) if x != y else 0.0 for x, y in pairs])
            out.append(vals[inverse].reshape(shape) if vals.size else np.zeros(shape))
        return out


def _mid(s: Particles | Collisionless, idx: np.ndarray) -> np.ndarray:
    """The middle tick of the current steps of the rows ``idx``."""
    return s.extra[STEP_START][idx] + 0.5 * 2.0 ** (MAX_BIN - s.extra[TIME_BIN][idx])


def _kick_gas(p: Particles, tl: _LnaTimeline, idx: np.ndarray, t0, t1, vel=None, thermal=None):
    """Kick the gas rows ``idx`` from tick ``t0`` to ``t1`` (per row): w += g F_grav + (acc -
    g) F_hydro, A += dA/dt t (into ``vel``/``thermal`` when given, else the particles')."""
    from hydrotools.sph.gravity import GRAV_ACC

    vel = p.vel if vel is None else vel
    thermal = p.thermal if thermal is None else thermal
    if not idx.size:
        return
    g = p.extra[GRAV_ACC][idx]
    names = ("gravkick_factor", "hydrokick_factor", "time_between")
    f_grav, f_hydro, dt = tl.factors(names, t0, t1)
    vel[idx] += (p.acc[idx] - g) * f_hydro[:, None] + g * f_grav[:, None]
    thermal[idx] += p.dthermal[idx] * dt


def _kick_dm(s: Collisionless, tl: _LnaTimeline, idx: np.ndarray, t0, t1) -> None:
    """Kick the collisionless rows ``idx`` from tick ``t0`` to ``t1``: w += g F_grav."""
    if idx.size:
        s.vel[idx] += s.acc[idx] * tl.factor("gravkick_factor", t0, t1)[:, None]


def _lna_bins(s, name, prm, tl, gravity, idx, a, cap, now=None, physics=None) -> np.ndarray:
    """Bins of the rows ``idx`` of a set at scale factor ``a``: their Courant (gas) and
    gravitational steps of :func:`~hydrotools.sph.step.comoving_step` per particle (and the
    gas's ``physics`` limit), times H, at most ``cap`` in ln a (aligned to the tick ``now``
    when given)."""
    dt = gravity.comoving_time_steps(s, name, a, prm.gamma, idx)
    if name == "gas":
        dt = np.minimum(dt, a * schemes.of(prm).time_step(s, prm, idx))
        if physics is not None:
            dt = np.minimum(dt, physics.time_steps(idx))
    dlna = np.minimum(float(tl.bg.hubble(a)) * dt, cap)
    b = np.maximum(_bins_of(dlna, tl.span, s.ids[idx]), tl.pm_bin)  # within the PM step
    return b if now is None else _align(b, now)


def advance_comoving(
    p: Particles,
    prm: SPHParams,
    a_end: float,
    background,
    gravity: Gravity,
    max_step_log_a: float,
    on_step: Callable[[float, int], None] | None = None,
    max_steps: int = 10**7,
    physics: StepPhysics | None = None,
) -> int:
    """:func:`advance` for a comoving run: synchronised particles (forces current at the
    scale factor ``p.time``) to ``a_end`` with individual power-of-two steps in ln a.

    Each particle steps from tick s to e with d ln a = span / 2^b; its half kicks span
    [a(s), a(m)] and [a(m), a(e)], m the middle of its step in ln a (the global step's
    sqrt(a0 a1)), with the gravity and hydro kick factors (w += g F_grav + f F_hydro) and the
    cosmic time for the entropy; every system step drifts everyone by the drift factor
    between the sync points; inactive neighbours are predicted from the middles of their
    steps with the same factors, and the limiter wakes neighbours as in :func:`advance`.
    The bins follow the Courant and gravitational criteria of
    :func:`~hydrotools.sph.step.comoving_step` per particle, turned into d ln a = H dt and at
    most ``max_step_log_a``. ``on_step`` gets the cosmic time of each system step and the
    number of particles that got new forces. ``physics`` (subgrid physics, as for
    :func:`advance`) takes the cosmic time of each closed step. Returns the number of system
    steps.
    """
    bg = background
    tl = _LnaTimeline(bg, p.time, a_end)
    a0 = p.time
    gas = np.arange(p.n)
    others = list(gravity.sets.items())
    tl.split = gravity.splits
    if tl.split:
        gravity.split_off(p)
        _open_pm(p, gravity, tl, 0, max_step_log_a)
    if p.n:
        p.extra[TIME_BIN] = _lna_bins(
            p, "gas", prm, tl, gravity, gas, a0, max_step_log_a, physics=physics
        )
        _limit(p, prm, gas, p.extra[TIME_BIN])
    else:
        p.extra[TIME_BIN] = np.zeros(0, dtype=np.int64)
    p.extra[STEP_START] = np.zeros(p.n, dtype=np.int64)
    _kick_gas(p, tl, gas, 0.0, _mid(p, gas))
    for name, s in others:
        every = np.arange(s.n)
        s.extra[TIME_BIN] = _lna_bins(s, name, prm, tl, gravity, every, a0, max_step_log_a)
        s.extra[STEP_START] = np.zeros(s.n, dtype=np.int64)
        _kick_dm(s, tl, every, 0.0, _mid(s, every))
    now = 0
    steps = 0
    total = 1 << MAX_BIN
    while now < total:
        nxt = min(int(_ends(x).min()) for x in [p, *(s for _, s in others)] if x.n)
        f_drift = float(tl.factor("drift_factor", now, nxt))
        grid = drift(p, prm, f_drift)
        for _, s in others:
            s.drift(f_drift, prm)
        a_prev = p.time
        now = nxt
        p.time = tl.a(now)
        gravity.scale_factor = p.time
        updated = _close_and_reopen_comoving(
            p, prm, tl, gravity, now, grid, max_step_log_a, physics
        )
        steps += 1
        if on_step is not None:
            on_step(bg.time_between(a_prev, p.time), updated)
        if steps > max_steps:
            raise ConvergenceError(f"more than max_steps = {max_steps} steps")
    if tl.split:
        gravity.join(p)
    return steps


def _open_pm(p, gravity, tl, now, cap) -> None:
    """Open a PM step at the tick ``now`` (every particle synchronised, its long range
    current): its bin from the long-range step criterion (at most ``cap`` in ln a), and the
    opening long-range kick of every set to the step's middle."""
    a = tl.a(now)
    dlna = min(cap, gravity.pm_step_log_a(p, a, float(tl.bg.hubble(a))))
    tl.pm_bin = int(_align(_bins_of(np.array([dlna]), tl.span, np.array([-1])), now)[0])
    tl.pm_start = now
    _kick_long(p, gravity, tl, float(now), tl.pm_mid)


def _kick_long(p, gravity, tl, t0, t1) -> None:
    """The long-range kick w += g_long F_grav(t0, t1) of every particle of every set."""
    from hydrotools.sph.gravity import LONG_ACC

    f = float(tl.factor("gravkick_factor", t0, t1))
    for s in [p, *gravity.collisionless]:
        s.vel += s.extra[LONG_ACC] * f


def _close_and_reopen_comoving(p, prm, tl, gravity, now, grid, cap, physics=None) -> int:
    """:func:`_close_and_reopen` with the kicks and predictions of the ln a timeline."""
    a = tl.a(now)
    ex = Expansion(a, float(tl.bg.hubble(a)))
    ends = _ends(p)
    active = np.nonzero(ends == now)[0]
    if active.size:
        vel, thermal = _predicted_comoving(p, tl, gravity, now)
        compute_forces(p, prm, vel, thermal, active=active, grid=grid, expansion=ex)
    others = list(gravity.sets.items())
    sets = [s for _, s in others]
    due = [np.nonzero(_ends(s) == now)[0] for _, s in others]
    gravity.forces(p, active, due, part="short" if tl.split else "both")
    for (_, s), idx in zip(others, due, strict=True):
        _kick_dm(s, tl, idx, _mid(s, idx), float(now))  # closing half kick
    n_forces = active.size + sum(idx.size for idx in due)
    time_bin, step_start = p.extra[TIME_BIN], p.extra[STEP_START]
    _kick_gas(p, tl, active, _mid(p, active), float(now))  # closing half kick
    pm_sync = tl.split and now == tl.pm_end  # everyone is active: the mesh force anew
    if pm_sync:
        gravity.forces(p, part="long")
        _kick_long(p, gravity, tl, tl.pm_mid, float(now))  # closing long-range half kick
    if physics is not None and active.size:
        dt = tl.factor("time_between", step_start[active], float(now))
        n0 = p.n
        kept, born = _physics_step(p, physics, active, dt, 0, sets)
        if kept is not None:  # the rows left keep their (cell) order
            active, ends = _remap(active, kept, n0), ends[kept]
            time_bin, step_start = p.extra[TIME_BIN], p.extra[STEP_START]
            grid = cell_grid(p, prm)
        due = [np.concatenate([d, b]) for d, b in zip(due, born, strict=True)]
    if now == 1 << MAX_BIN:
        return n_forces
    if pm_sync:
        _open_pm(p, gravity, tl, now, cap)
    for (name, s), idx in zip(others, due, strict=True):
        _open_lna(s, name, prm, tl, gravity, idx, a, cap, now)
    if not active.size:
        return n_forces
    bins = _lna_bins(p, "gas", prm, tl, gravity, active, a, cap, now, physics)
    wake = _limit(p, prm, active, bins, grid)
    time_bin[active] = _align(bins, now)
    step_start[active] = now
    _kick_gas(p, tl, active, float(now), _mid(p, active))  # opening half kick
    woken = np.nonzero(wake & (ends > now))[0]
    if not woken.size:
        return n_forces
    # cut the woken steps short at `now`: move their opening kick's end from the old middle
    # to the middle of [start, now], predict them from there, close and reopen them
    m_old = _mid(p, woken)
    m_new = step_start[woken] + 0.5 * (now - step_start[woken])
    _kick_gas(p, tl, woken, m_old, m_new)
    mids = _mid(p, np.arange(p.n))
    mids[woken] = m_new
    vel, thermal = _predicted_comoving(p, tl, gravity, now, mids)
    compute_forces(p, prm, vel, thermal, active=woken, grid=grid, expansion=ex)
    none = [np.zeros(0, dtype=np.int64) for _ in others]
    gravity.forces(p, woken, none, part="short" if tl.split else "both")
    _kick_gas(p, tl, woken, m_new, float(now))
    n_forces += woken.size
    if physics is not None:
        done = tl.factor("time_between", step_start[woken], float(now))
        woken, grid, born = _woken_physics(p, prm, physics, woken, done, sets, grid)
        for (name, s), idx in zip(others, born, strict=True):
            _open_lna(s, name, prm, tl, gravity, idx, a, cap, now)
        time_bin, step_start = p.extra[TIME_BIN], p.extra[STEP_START]
    bins_w = _lna_bins(p, "gas", prm, tl, gravity, woken, a, cap, physics=physics)
    _limit(p, prm, woken, bins_w, grid)
    time_bin[woken] = _align(bins_w, now)
    step_start[woken] = now
    _kick_gas(p, tl, woken, float(now), _mid(p, woken))
    return n_forces


def _predicted_comoving(p, tl, gravity, now, mids=None):
    """Velocities and thermal variables of every gas particle predicted to the tick ``now``
    from the middles ``mids`` of their steps (their own by default), the long range's kick
    from the PM step's middle added under split steps."""
    vel, thermal = p.vel.copy(), p.thermal.copy()
    every = np.arange(p.n)
    mids = _mid(p, every) if mids is None else mids
    _kick_gas(p, tl, every, mids, float(now), vel, thermal)
    if tl.split:
        from hydrotools.sph.gravity import LONG_ACC

        vel += p.extra[LONG_ACC] * float(tl.factor("gravkick_factor", tl.pm_mid, float(now)))
    return vel, thermal


def _open_lna(s, name, prm, tl, gravity, idx, a, cap, now) -> None:
    """Open the next steps of the collisionless rows ``idx`` at the tick ``now`` (bins and
    the opening half kick in ln a)."""
    s.extra[TIME_BIN][idx] = _lna_bins(s, name, prm, tl, gravity, idx, a, cap, now)
    s.extra[STEP_START][idx] = now
    _kick_dm(s, tl, idx, float(now), _mid(s, idx))  # opening half kick
