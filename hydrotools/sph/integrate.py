"""Particles, scheme parameters and the kick-drift-kick leapfrog with global Courant steps.

One step of length dt (GADGET-2's KDK):

    v_{n+1/2} = v_n + a_n dt/2,           A_{n+1/2} = A_n + (dA/dt)_n dt/2
    x_{n+1}   = x_n + v_{n+1/2} dt        (wrapped into a periodic box)
    density and forces at x_{n+1} with the predicted v = v_{n+1/2} + a_n dt/2 and
    A = A_{n+1/2} + (dA/dt)_n dt/2
    v_{n+1}   = v_{n+1/2} + a_{n+1} dt/2, A_{n+1} = A_{n+1/2} + (dA/dt)_{n+1} dt/2

The time step is the Courant condition with the signal velocity (the seed's Delta t_CV):
dt = C min_i H_i / v_sig,i, v_sig,i = max_j (c_i + c_j - 3 min(w_ij, 0)).
"""

from __future__ import annotations

import dataclasses

import numba
import numpy as np

from hydrotools.errors import InputError
from hydrotools.sph import forces as F
from hydrotools.sph.density import cell_size_for, compute_density, large_H
from hydrotools.sph.kernels import CUBIC
from hydrotools.sph.neighbours import CellGrid


@dataclasses.dataclass(frozen=True)
class SPHParams:
    """Scheme parameters (GADGET-2 defaults where it has them).

    Parameters
    ----------
    dim : int
        1, 2 or 3.
    box : tuple of float
        Box size per axis (only the first ``dim`` are used); the box starts at 0.
    periodic : bool
    gamma : float
    kernel : int
        :data:`hydrotools.sph.kernels.CUBIC` or ``WENDLAND_C2``.
    n_ngb : float
        N_ngb of the constraint V_d H^d rho = N_ngb m.
    viscosity : int
        :data:`hydrotools.sph.forces.SIGNAL` (GADGET-2) or ``MONAGHAN``.
    alpha, beta, eps : float
        Viscosity parameters (beta and eps only for ``MONAGHAN``).
    balsara : bool
        Balsara switch on the viscosity.
    formulation : int
        ``forces.ENTROPY`` (A = P / rho^gamma evolved) or ``forces.ENERGY`` (u evolved).
    courant : float
        dt = courant min(H / v_sig) (GADGET-2's 2 x CourantFac with its H).
    """

    dim: int = 3
    box: tuple[float, float, float] = (1.0, 1.0, 1.0)
    periodic: bool = True
    gamma: float = 5.0 / 3.0
    kernel: int = CUBIC
    n_ngb: float = 48.0
    viscosity: int = F.SIGNAL
    alpha: float = 1.0
    beta: float = 2.0
    eps: float = 0.01
    balsara: bool = True
    formulation: int = F.ENTROPY
    courant: float = 0.3

    @property
    def lo(self) -> np.ndarray:
        """Box origin (3,)."""
        return np.zeros(3)

    @property
    def length(self) -> np.ndarray:
        """Box lengths (3,); unused axes are 1."""
        out = np.ones(3)
        out[: self.dim] = self.box[: self.dim]
        return out


@dataclasses.dataclass
class Particles:
    """Struct of arrays for N gas particles (positions are (N, 3) whatever the dimension)."""

    pos: np.ndarray
    vel: np.ndarray
    mass: np.ndarray
    thermal: np.ndarray  # entropy A = P / rho^gamma, or u, per SPHParams.formulation
    H: np.ndarray
    ids: np.ndarray
    time: float = 0.0
    # derived by compute_forces
    rho: np.ndarray = dataclasses.field(default=None, repr=False)
    P: np.ndarray = dataclasses.field(default=None, repr=False)
    c: np.ndarray = dataclasses.field(default=None, repr=False)
    acc: np.ndarray = dataclasses.field(default=None, repr=False)
    dthermal: np.ndarray = dataclasses.field(default=None, repr=False)
    v_sig: np.ndarray = dataclasses.field(default=None, repr=False)
    n_ngb: np.ndarray = dataclasses.field(default=None, repr=False)
    f_grad: np.ndarray = dataclasses.field(default=None, repr=False)
    div_v: np.ndarray = dataclasses.field(default=None, repr=False)
    balsara: np.ndarray = dataclasses.field(default=None, repr=False)
    # subgrid state (hydrotools.sph.subgrid): time until which a wind particle stays
    # hydrodynamically decoupled (None: no winds), star formation rate, cold gas fraction
    wind_until: np.ndarray = dataclasses.field(default=None, repr=False)
    sfr: np.ndarray = dataclasses.field(default=None, repr=False)
    x_cold: np.ndarray = dataclasses.field(default=None, repr=False)
    # individual time steps (hydrotools.sph.timebins): bin b (dt = span / 2^b) and the tick at
    # which the particle's current step began
    time_bin: np.ndarray = dataclasses.field(default=None, repr=False)
    step_start: np.ndarray = dataclasses.field(default=None, repr=False)

    def decoupled(self) -> np.ndarray | None:
        """Mask of the wind particles that are hydrodynamically decoupled now (None if none)."""
        if self.wind_until is None:
            return None
        mask = self.wind_until > self.time
        return mask if mask.any() else None

    @property
    def n(self) -> int:
        """Number of particles."""
        return self.mass.size

    def reorder(self, perm: np.ndarray) -> None:
        """Replace every per-particle array by its rows ``perm`` (an index array: a
        permutation, or a subset that drops particles), in place."""
        for f in dataclasses.fields(self):
            arr = getattr(self, f.name)
            if isinstance(arr, np.ndarray):
                rows = _take(arr.reshape(arr.shape[0], -1), perm)
                setattr(self, f.name, rows.reshape((perm.size, *arr.shape[1:])))

    def check(self, params: SPHParams) -> None:
        """Refuse NaN or non-positive masses, NaN positions, particles outside a periodic box."""
        if not np.all(np.isfinite(self.mass) & (self.mass > 0)):
            k = int(np.argmax(~(np.isfinite(self.mass) & (self.mass > 0))))
            raise InputError(
                f"particle {self.ids[k]} has mass {float(self.mass[k])!r}; masses must be > 0"
            )
        for name in ("pos", "vel", "thermal", "H"):
            arr = getattr(self, name)
            bad = ~np.isfinite(arr)
            if np.any(bad):
                k = int(np.argmax(bad.reshape(len(arr), -1).any(axis=1)))
                raise InputError(f"particle {self.ids[k]} has a non-finite {name}")
        if np.any(self.thermal <= 0):
            k = int(np.argmax(self.thermal <= 0))
            raise InputError(
                f"particle {self.ids[k]} has non-positive entropy/energy {float(self.thermal[k])!r}"
            )
        if params.periodic:
            L = params.length
            out = (self.pos[:, : params.dim] < 0) | (self.pos[:, : params.dim] >= L[: params.dim])
            if np.any(out):
                k = int(np.argmax(out.any(axis=1)))
                raise InputError(
                    f"particle {self.ids[k]} at {self.pos[k, : params.dim].tolist()} lies outside "
                    f"the periodic box {list(params.box[: params.dim])}"
                )


def pressure(thermal: np.ndarray, rho: np.ndarray, params: SPHParams) -> np.ndarray:
    """P = A rho^gamma (entropy) or (gamma - 1) rho u (energy)."""
    if params.formulation == F.ENTROPY:
        return thermal * rho**params.gamma
    return (params.gamma - 1.0) * rho * thermal


def internal_energy(p: Particles, params: SPHParams) -> np.ndarray:
    """u = A rho^(gamma-1) / (gamma-1), or u itself."""
    if params.formulation == F.ENTROPY:
        return p.thermal * p.rho ** (params.gamma - 1.0) / (params.gamma - 1.0)
    return p.thermal


def domain(p: Particles, params: SPHParams) -> tuple[np.ndarray, np.ndarray]:
    """Origin and size of the region the cells cover: the box if periodic, else the
    particles' bounding box (open boundaries: the gas may expand freely)."""
    if params.periodic:
        return params.lo, params.length
    lo = np.zeros(3)
    length = np.ones(3)
    d = params.dim
    lo[:d] = p.pos[:, :d].min(axis=0)
    length[:d] = np.maximum(p.pos[:, :d].max(axis=0) - lo[:d], 1e-300) * (1 + 1e-12)
    return lo, length


def cell_grid(p: Particles, params: SPHParams) -> CellGrid:
    """The cells of the particles' current positions, sized by :func:`cell_size_for`."""
    lo, length = domain(p, params)
    return CellGrid(p.pos, params.dim, lo, length, params.periodic, cell_size_for(p.H))


def sort_by_cell(p: Particles, params: SPHParams) -> CellGrid:
    """Store the particles in the order of the cells they lie in (in place) and return those
    cells (for :func:`compute_forces` at these positions).

    Neighbours are then near each other in memory: on the 64^3 benchmark box a step takes
    ~2.5x longer with the particles in random order (as a glass leaves them) than sorted.
    """
    grid = cell_grid(p, params)
    p.reorder(grid.order)
    grid.order = np.arange(p.n)
    grid.sorted = True
    return grid


def search_radii(grid: CellGrid, H: np.ndarray, H_cut: float) -> np.ndarray:
    """Per particle, the radius the force loop must search in ``grid``: max(H_i, M_c), M_c the
    largest H <= H_cut among the cells close enough to the particle's cell c to hold a
    neighbour j with r_ij < H_j <= H_cut (a max-filter of the per-cell largest H over
    ceil(H_cut / cell side) cells each way). Where H is uniform this is H_i; a particle next
    to larger-H gas searches as far as that gas reaches. Pairs with H_j > H_cut come from the
    coarse grid of :func:`compute_forces`.
    """
    from scipy.ndimage import maximum_filter

    hmax = np.empty(grid.cell_start.size - 1)
    _cell_max(H, H_cut, grid.order, grid.cell_start, hmax)
    k = np.where(grid.ncell > 1, np.ceil(H_cut / grid.cell_len).astype(np.int64), 0)
    reach = maximum_filter(
        hmax.reshape(tuple(grid.ncell)),
        size=tuple(2 * k + 1),
        mode="wrap" if grid.periodic else "constant",
    ).ravel()
    R = np.empty(H.size)
    _at_least_reach(H, reach, grid.order, grid.cell_start, R)
    return R


@numba.njit(parallel=True, cache=True)
def _cell_max(H, H_cut, order, start, out):
    """out[c] = the largest min(H, H_cut) in cell c (0 in empty cells)."""
    for c in numba.prange(out.size):
        m = 0.0
        for s in range(start[c], start[c + 1]):
            m = max(m, min(H[order[s]], H_cut))
        out[c] = m


@numba.njit(parallel=True, cache=True)
def _at_least_reach(H, reach, order, start, R):
    """R_i = max(H_i, reach[c]) for the particles i of each cell c."""
    for c in numba.prange(reach.size):
        for s in range(start[c], start[c + 1]):
            i = order[s]
            R[i] = max(H[i], reach[c])


def compute_forces(
    p: Particles,
    params: SPHParams,
    vel: np.ndarray | None = None,
    thermal: np.ndarray | None = None,
    active: np.ndarray | None = None,
    grid: CellGrid | None = None,
) -> None:
    """Density, smoothing lengths, pressures and forces at the current positions (in place).

    ``vel`` and ``thermal`` are the predicted values to use (default: the particles' own).
    With ``active`` (indices; individual time steps) only those particles get a new density,
    H, Balsara factor and force; the others keep theirs (their pressure and sound speed follow
    ``thermal`` and their stored density) and act as neighbours. ``grid``: the cells of the
    current positions (:func:`sort_by_cell`), built here when not given; the density and the
    force loops both search them.
    """
    vel = p.vel if vel is None else vel
    thermal = p.thermal if thermal is None else thermal
    lo, length = domain(p, params)
    # decoupled wind particles neither count as neighbours nor feel the gas (their density is
    # still that of the gas around them)
    decoupled = p.decoupled()
    src = p.mass if decoupled is None else np.where(decoupled, 0.0, p.mass)
    if grid is None:
        grid = cell_grid(p, params)
    dens = compute_density(
        p.pos,
        vel,
        p.mass,
        p.H,
        params.n_ngb,
        params.kernel,
        params.dim,
        lo,
        length,
        params.periodic,
        source_mass=src,
        targets=active,
        grid=grid,
    )
    sel = slice(None) if active is None else active
    fields = ("rho", "n_ngb", "f_grad", "div_v")
    if active is None:
        for name in fields:
            setattr(p, name, dens[name])
        p.balsara = np.ones(p.n)
    else:
        for name in fields:
            getattr(p, name)[active] = dens[name][active]
    p.H = dens["H"]
    p.P = pressure(thermal, p.rho, params)
    p.c = np.sqrt(params.gamma * p.P / p.rho)
    if params.balsara:
        a = np.abs(dens["div_v"][sel])
        p.balsara[sel] = a / (a + dens["curl_v"][sel] + 1e-4 * p.c[sel] / p.H[sel])
    balsara = p.balsara
    # the max-filter of search_radii covers H up to twice the 99th percentile; the rarer
    # larger H (a hot bubble) are searched through a coarse grid of their own
    H_cut = min(float(p.H.max()), 2.0 * large_H(p.H))
    R_search = search_radii(grid, p.H, H_cut)
    big = np.nonzero(p.H > H_cut)[0]
    H_big = float(p.H[big].max()) if big.size else H_cut
    big_grid = CellGrid(p.pos[big], params.dim, lo, length, params.periodic, H_big)
    big_order = big[big_grid.order]
    if active is None:
        p.acc = np.zeros((p.n, 3))
        p.dthermal = np.zeros(p.n)
        p.v_sig = np.zeros(p.n)
    F.force_loop(
        p.pos,
        grid.cell_positions(p.pos),
        vel,
        src,
        p.H,
        p.rho,
        p.P,
        p.c,
        p.f_grad,
        balsara,
        params.kernel,
        params.dim,
        grid.lo,
        grid.cell_len,
        grid.ncell,
        grid.length,
        params.periodic,
        grid.order,
        grid.cell_start,
        R_search,
        big_grid.cell_len,
        big_grid.ncell,
        p.pos[big_order],
        big_order,
        big_grid.cell_start,
        H_big,
        params.viscosity,
        params.alpha,
        params.beta,
        params.eps,
        params.gamma,
        params.formulation,
        np.arange(p.n) if active is None else np.asarray(active, dtype=np.int64),
        p.acc,
        p.dthermal,
        p.v_sig,
    )
    if decoupled is not None:
        p.acc[decoupled] = 0.0
        p.dthermal[decoupled] = 0.0


def courant_step(p: Particles, params: SPHParams) -> float:
    """Global Courant step C min_i H_i / v_sig,i over the hydrodynamically coupled particles
    (decoupled winds move ballistically and limit no one's step, as in GADGET)."""
    dec = p.decoupled()
    ratio = p.H / p.v_sig if dec is None else (p.H / p.v_sig)[~dec]
    return float(params.courant * np.min(ratio)) if ratio.size else np.inf


def wrap(pos: np.ndarray, params: SPHParams) -> None:
    """Map positions (N, 3) into a periodic box in place (no-op for open boxes)."""
    if params.periodic:
        _wrap(pos, params.dim, params.length)


@numba.njit(parallel=True, cache=True)
def _wrap(pos, dim, length):
    for i in numba.prange(pos.shape[0]):
        for d in range(dim):
            x = pos[i, d]
            L = length[d]
            if x < 0.0 or x >= L:
                x = x + L if -L <= x < 0.0 else (x - L if L <= x < 2.0 * L else x % L)
                pos[i, d] = 0.0 if x >= L else x  # x % L and x + L can round up to L


@numba.njit(parallel=True, cache=True)
def _take(arr, perm):
    """arr[perm] for a 2-D array, rows copied in parallel."""
    out = np.empty((perm.size, arr.shape[1]), dtype=arr.dtype)
    for i in numba.prange(perm.size):
        for k in range(arr.shape[1]):
            out[i, k] = arr[perm[i], k]
    return out


def drift(p: Particles, params: SPHParams, dt: float) -> CellGrid:
    """Move every particle by v dt, predict rho and H from the continuity equation
    (d ln rho/dt = -div v, H ~ rho^(-1/d), the change capped at 20% in H per drift) so the
    density solve starts near its answer, and keep the particles in cell order; returns the
    cells (:func:`sort_by_cell`)."""
    p.pos = p.pos + p.vel * dt
    wrap(p.pos, params)
    growth = np.clip(p.div_v * dt, -0.2 * params.dim, 0.2 * params.dim)
    p.rho = p.rho * np.exp(-growth)
    p.H = p.H * np.exp(growth / params.dim)
    return sort_by_cell(p, params)


def kdk_step(p: Particles, params: SPHParams, dt: float) -> None:
    """Advance the particles by one kick-drift-kick step of length ``dt`` (in place).

    Requires forces at the current state (:func:`compute_forces`).
    """
    half = 0.5 * dt
    p.vel = p.vel + p.acc * half
    p.thermal = p.thermal + p.dthermal * half
    grid = drift(p, params, dt)
    vel_pred = p.vel + p.acc * half
    thermal_pred = p.thermal + p.dthermal * half
    compute_forces(p, params, vel_pred, thermal_pred, grid=grid)
    p.vel = p.vel + p.acc * half
    p.thermal = p.thermal + p.dthermal * half
    p.time += dt


def conserved(p: Particles, params: SPHParams) -> dict[str, float]:
    """Total mass, momentum (3), angular momentum (3, about the box centre), kinetic, thermal
    and total energy."""
    entropy = params.formulation == F.ENTROPY
    parts = _conserved_parts(
        p.pos, p.vel, p.mass, p.thermal, p.rho, 0.5 * params.length, params.gamma, entropy
    )
    tot = parts.sum(axis=0)  # the chunks in a fixed order: the same sums on any thread count
    kin, th = float(tot[7]), float(tot[8])
    return {
        "mass": float(tot[0]),
        "momentum_x": float(tot[1]),
        "momentum_y": float(tot[2]),
        "momentum_z": float(tot[3]),
        "angular_momentum_x": float(tot[4]),
        "angular_momentum_y": float(tot[5]),
        "angular_momentum_z": float(tot[6]),
        "kinetic_energy": kin,
        "thermal_energy": th,
        "total_energy": kin + th,
    }


#: particles per partial sum of :func:`_conserved_parts`
_SUM_CHUNK = 4096


@numba.njit(parallel=True, cache=True)
def _conserved_parts(pos, vel, mass, thermal, rho, centre, gamma, entropy):
    """Partial sums per chunk of ``_SUM_CHUNK`` particles of m, m v (3), m r x v (3, r from
    ``centre``), m v^2 / 2 and m u (u = A rho^(gamma-1) / (gamma-1) for the entropy)."""
    n = mass.size
    n_chunks = (n + _SUM_CHUNK - 1) // _SUM_CHUNK
    out = np.zeros((n_chunks, 9))
    for c in numba.prange(n_chunks):
        for i in range(c * _SUM_CHUNK, min(n, (c + 1) * _SUM_CHUNK)):
            m = mass[i]
            vx, vy, vz = vel[i, 0], vel[i, 1], vel[i, 2]
            rx, ry, rz = pos[i, 0] - centre[0], pos[i, 1] - centre[1], pos[i, 2] - centre[2]
            u = thermal[i] * rho[i] ** (gamma - 1.0) / (gamma - 1.0) if entropy else thermal[i]
            out[c, 0] += m
            out[c, 1] += m * vx
            out[c, 2] += m * vy
            out[c, 3] += m * vz
            out[c, 4] += m * (ry * vz - rz * vy)
            out[c, 5] += m * (rz * vx - rx * vz)
            out[c, 6] += m * (rx * vy - ry * vx)
            out[c, 7] += 0.5 * m * (vx * vx + vy * vy + vz * vz)
            out[c, 8] += m * u
    return out
