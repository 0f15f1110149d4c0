"""The finite-volume solver: a uniform mesh, a scheme, CFL-limited steps.

Each step is built from the sweeps of :mod:`hydrotools.grid.kernels`:

* ``strang``: dimensional splitting (Strang 1968; the seed's "From 1D to 3D: operator
  splitting"), one 1-D sweep per axis over the full step, the order reversed every other step
  (x y z, then z y x), which makes the pair second-order accurate;
* ``unsplit``: the predictor-corrector of Stone & Gardiner (2009, "VL2"): a half step with
  piecewise-constant states and the chosen flux from U^n, then the full step from U^n with the
  fluxes of the chosen reconstruction of the half-step state, all directions at once.

The floors (density, pressure) and the cells whose reconstructed face states were unphysical
(first-order fallback) are counted by every kernel and summed in :class:`Counters`, so that a
run reports every time they acted.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable

import numpy as np

from hydrotools.config import ConfigError, check_fields, one_of, param, positive
from hydrotools.errors import ConvergenceError, InputError
from hydrotools.grid import kernels
from hydrotools.grid.flux import FLUXES
from hydrotools.grid.reconstruct import RECONSTRUCTIONS
from hydrotools.threads import serial_below

BOUNDARIES = ("periodic", "outflow", "reflecting")
INTEGRATORS = ("muscl_hancock", "euler")
SPLITTINGS = ("strang", "unsplit")
COUNTER_NAMES = ("density_floor", "pressure_floor", "first_order_fallback")
#: below this many interior cells a step runs on one thread: a parallel region costs tens of
#: microseconds, and milliseconds when the cores are shared with other processes
PARALLEL_MIN_CELLS = 16384


@dataclasses.dataclass(frozen=True)
class Mesh:
    """A uniform Cartesian mesh of ``cells`` over [0, box) with ``ng`` ghost cells per side.

    Parameters
    ----------
    cells : tuple of int
        Cells along each of the dim = len(cells) axes.
    box : tuple of float
        Box length along each axis.
    ng : int
        Ghost cells on each side of every axis.
    """

    cells: tuple[int, ...]
    box: tuple[float, ...]
    ng: int

    @property
    def dim(self) -> int:
        """Number of dimensions."""
        return len(self.cells)

    @property
    def dx(self) -> tuple[float, ...]:
        """Cell widths per axis."""
        return tuple(L / n for L, n in zip(self.box, self.cells, strict=True))

    @property
    def shape(self) -> tuple[int, int, int, int]:
        """Shape (5, n0, n1, n2) of a state array with ghosts; unused axes have length 1."""
        full = [n + 2 * self.ng for n in self.cells] + [1] * (3 - self.dim)
        return (kernels.NVAR, *full)

    @property
    def interior(self) -> tuple[slice, ...]:
        """Index of the interior cells of a state array (all five variables)."""
        s = [slice(self.ng, self.ng + n) for n in self.cells] + [slice(0, 1)] * (3 - self.dim)
        return (slice(None), *s)

    @property
    def cell_volume(self) -> float:
        """Volume (length^dim) of one cell."""
        return float(np.prod(self.dx))

    def centres(self, axis: int) -> np.ndarray:
        """Cell-centre coordinates (n,) along ``axis``."""
        return (np.arange(self.cells[axis]) + 0.5) * self.dx[axis]


def cfl_range(x: float) -> str | None:
    """Check that a Courant number lies in (0, 1]."""
    return None if 0.0 < x <= 1.0 else f"must lie in (0, 1], got {x!r}"


def above_one(x: float) -> str | None:
    """Check that an adiabatic index is finite and > 1."""
    return None if math.isfinite(x) and x > 1.0 else f"must be > 1, got {x!r}"


@dataclasses.dataclass(frozen=True)
class Scheme:
    """The numerical scheme, the ``scheme:`` section of a grid run's config.

    Parameters
    ----------
    gamma : float
        Adiabatic index of the ideal gas, > 1.
    reconstruction, flux : str
        Names in :data:`RECONSTRUCTIONS` and :data:`FLUXES`.
    integrator : str
        ``muscl_hancock`` or ``euler`` (face values used as they are reconstructed; stable
        only with the ``constant`` reconstruction).
    splitting : str
        ``strang`` or ``unsplit``.
    cfl : float
        Courant number in (0, 1].
    boundaries : tuple of str
        Per axis: ``periodic``, ``outflow`` or ``reflecting``.
    density_floor, pressure_floor : float
        Floors applied (and counted) after each update.
    """

    gamma: float = param(1.4, doc="adiabatic index", check=above_one)
    reconstruction: str = param(
        "plm_mc", doc=" | ".join(RECONSTRUCTIONS), check=one_of(*RECONSTRUCTIONS)
    )
    flux: str = param("hllc", doc=" | ".join(FLUXES), check=one_of(*FLUXES))
    integrator: str = param(
        "muscl_hancock",
        doc="muscl_hancock (second order) | euler (the seed's first-order update)",
        check=one_of(*INTEGRATORS),
    )
    splitting: str = param(
        "strang", doc="strang (dimensional splitting) | unsplit", check=one_of(*SPLITTINGS)
    )
    cfl: float = param(0.8, doc="Courant number, in (0, 1]", check=cfl_range)
    boundaries: tuple[str, ...] = param(
        ["outflow"], doc="per axis: " + " | ".join(BOUNDARIES), check=one_of(*BOUNDARIES)
    )
    density_floor: float = param(1e-12, doc="density floor (each use is counted)", check=positive)
    pressure_floor: float = param(1e-12, doc="pressure floor (each use is counted)", check=positive)

    def __post_init__(self) -> None:
        check_fields(self)
        if self.integrator == "euler" and self.reconstruction != "constant":
            raise ConfigError(
                "integrator",
                "euler (the seed's update with face values at t^n) is stable only with "
                f"reconstruction: constant, not {self.reconstruction!r}; use muscl_hancock",
            )

    @property
    def n_ghost(self) -> int:
        """Ghost cells the reconstruction needs: its stencil plus the face neighbour."""
        return RECONSTRUCTIONS[self.reconstruction].STENCIL + 1

    @property
    def recon_index(self) -> int:
        """Index of the reconstruction in the kernels' dispatch."""
        return list(RECONSTRUCTIONS).index(self.reconstruction)

    @property
    def flux_index(self) -> int:
        """Index of the flux in the kernels' dispatch."""
        return list(FLUXES).index(self.flux)


@dataclasses.dataclass
class Counters:
    """How often the floors and the first-order fallback acted, summed over a run."""

    density_floor: int = 0
    pressure_floor: int = 0
    first_order_fallback: int = 0

    def add(self, counts: np.ndarray) -> None:
        """Add the (3,) counters a kernel returned."""
        self.density_floor += int(counts[0])
        self.pressure_floor += int(counts[1])
        self.first_order_fallback += int(counts[2])

    def as_dict(self) -> dict[str, int]:
        """The counters by name."""
        return dataclasses.asdict(self)


def fill_ghosts(U: np.ndarray, mesh: Mesh, axis: int, boundary: str) -> None:
    """Fill the ghost cells of ``U`` along ``axis`` in place.

    ``periodic`` copies the interior cells from the far side, ``outflow`` repeats the edge
    cell (zero gradient) and ``reflecting`` mirrors the interior cells and flips the sign of
    the momentum normal to the boundary.
    """
    g = mesh.ng
    n = mesh.cells[axis]
    a = U.ndim - 3 + axis  # the array axis (after the variable axis)
    V = np.moveaxis(U, a, 1)  # a view: (5, n + 2g, ...)
    if boundary == "periodic":
        V[:, :g] = V[:, n : n + g]
        V[:, n + g :] = V[:, g : 2 * g]
    elif boundary == "outflow":
        V[:, :g] = V[:, g : g + 1]
        V[:, n + g :] = V[:, n + g - 1 : n + g]
    else:
        V[:, :g] = V[:, 2 * g - 1 : g - 1 : -1]
        V[:, n + g :] = V[:, n + g - 1 : n - 1 : -1]
        V[1 + axis, :g] *= -1.0
        V[1 + axis, n + g :] *= -1.0


def fill_all_ghosts(U: np.ndarray, mesh: Mesh, scheme: Scheme) -> None:
    """Fill the ghosts of every axis."""
    for d in range(mesh.dim):
        fill_ghosts(U, mesh, d, scheme.boundaries[d])


def time_step(U: np.ndarray, mesh: Mesh, scheme: Scheme) -> float:
    """The CFL-limited step dt = cfl / max rate (see :func:`kernels.signal_rate`)."""
    inv_dx = np.zeros(3)
    inv_dx[: mesh.dim] = 1.0 / np.asarray(mesh.dx)
    rate = kernels.signal_rate(U, mesh.ng, scheme.gamma, inv_dx, scheme.splitting == "unsplit")
    return scheme.cfl / rate if rate > 0 else np.inf


def _sweep(U, mesh, scheme, axis, dt, recon, hancock, dU=None):
    return kernels.sweep(
        U,
        axis,
        mesh.ng,
        dt / mesh.dx[axis],
        scheme.gamma,
        recon,
        scheme.flux_index,
        hancock,
        scheme.density_floor,
        scheme.pressure_floor,
        U if dU is None else dU,
        dU is not None,
    )


def step(U: np.ndarray, mesh: Mesh, scheme: Scheme, dt: float, number: int) -> np.ndarray:
    """Advance ``U`` (``mesh.shape``) by ``dt`` in place; ``number`` orders the split sweeps.

    Returns
    -------
    numpy.ndarray
        int64 (3,) counters: density floors, pressure floors, first-order fallbacks.
    """
    counts = np.zeros(kernels.N_COUNTERS, dtype=np.int64)
    hancock = scheme.integrator == "muscl_hancock"
    if scheme.splitting == "strang" or mesh.dim == 1:
        axes = range(mesh.dim) if number % 2 == 0 else range(mesh.dim - 1, -1, -1)
        for d in axes:
            fill_ghosts(U, mesh, d, scheme.boundaries[d])
            counts += _sweep(U, mesh, scheme, d, dt, scheme.recon_index, hancock)
        return counts
    # unsplit VL2: predictor with piecewise-constant states over dt/2, corrector over dt
    U0 = U.copy()
    dU = np.zeros_like(U)
    fill_all_ghosts(U, mesh, scheme)
    for d in range(mesh.dim):
        counts += _sweep(U, mesh, scheme, d, dt, 0, False, dU)
    g, rf, pf = scheme.gamma, scheme.density_floor, scheme.pressure_floor
    counts += kernels.apply_update(U0, dU, 0.5, mesh.ng, g, rf, pf, U)
    fill_all_ghosts(U, mesh, scheme)
    dU[:] = 0.0
    for d in range(mesh.dim):
        counts += _sweep(U, mesh, scheme, d, dt, scheme.recon_index, False, dU)
    counts += kernels.apply_update(U0, dU, 1.0, mesh.ng, g, rf, pf, U)
    return counts


def evolve(
    U: np.ndarray,
    mesh: Mesh,
    scheme: Scheme,
    t: float,
    t_target: float,
    counters: Counters,
    step_number: int = 0,
    max_steps: int = 1_000_000,
    on_step: Callable[[int, float, float], None] | None = None,
) -> tuple[float, int]:
    """Advance ``U`` from ``t`` to exactly ``t_target`` in CFL-limited steps.

    Returns the time reached (``t_target``) and the number of steps taken so far (counting
    from ``step_number``). ``on_step(step, t, dt)`` is called after every step.

    Raises
    ------
    ConvergenceError
        If the state becomes non-finite or ``max_steps`` is exceeded.
    """
    with serial_below(int(np.prod(mesh.cells)), PARALLEL_MIN_CELLS):
        return _evolve(U, mesh, scheme, t, t_target, counters, step_number, max_steps, on_step)


def _evolve(U, mesh, scheme, t, t_target, counters, step_number, max_steps, on_step):
    while t < t_target:
        dt = time_step(U, mesh, scheme)
        if not np.isfinite(dt) or dt <= 0:
            raise ConvergenceError(f"the time step is {dt!r} at t = {t!r}: the state is invalid")
        last = t + dt >= t_target * (1 - 1e-14)
        if last:
            dt = t_target - t
        counters.add(step(U, mesh, scheme, dt, step_number))
        if not np.isfinite(U[mesh.interior]).all():
            raise ConvergenceError(f"the state became non-finite in the step from t = {t!r}")
        step_number += 1
        t = t_target if last else t + dt
        if step_number > max_steps:
            raise ConvergenceError(f"more than max_steps = {max_steps} steps")
        if on_step is not None:
            on_step(step_number, t, dt)
    return t, step_number


def primitive_fields(U: np.ndarray, mesh: Mesh, gamma: float) -> dict[str, np.ndarray]:
    """Interior density, velocity components and pressure, each of shape ``mesh.cells``."""
    q = U[mesh.interior].reshape(kernels.NVAR, *mesh.cells)
    rho = q[0]
    v = q[1:4] / rho
    p = (gamma - 1.0) * (q[4] - 0.5 * rho * (v * v).sum(axis=0))
    return {"rho": rho, "vx": v[0], "vy": v[1], "vz": v[2], "p": p}


def from_primitive(
    mesh: Mesh, rho: np.ndarray, vel: tuple[np.ndarray, ...], p: np.ndarray, gamma: float
) -> np.ndarray:
    """A state array (``mesh.shape``, ghosts zero) from interior primitives of shape cells.

    Raises
    ------
    InputError
        Naming the first cell with a density or pressure that is not > 0 (or not finite).
    """
    rho = np.broadcast_to(np.asarray(rho, float), mesh.cells)
    p = np.broadcast_to(np.asarray(p, float), mesh.cells)
    for name, arr in (("density", rho), ("pressure", p)):
        bad = ~(np.isfinite(arr) & (arr > 0))
        if np.any(bad):
            idx = np.unravel_index(int(np.argmax(bad)), mesh.cells)
            raise InputError(
                f"initial {name} must be > 0 everywhere; cell {tuple(map(int, idx))} has "
                f"{float(arr[idx])!r}"
            )
    v = [np.broadcast_to(np.asarray(c, float), mesh.cells) for c in vel]
    v += [np.zeros(mesh.cells)] * (3 - len(v))
    U = np.zeros(mesh.shape)
    shape = U[mesh.interior].shape[1:]
    U[mesh.interior] = np.stack(
        [
            rho,
            rho * v[0],
            rho * v[1],
            rho * v[2],
            p / (gamma - 1.0) + 0.5 * rho * (v[0] ** 2 + v[1] ** 2 + v[2] ** 2),
        ]
    ).reshape(kernels.NVAR, *shape)
    return U


def totals(U: np.ndarray, mesh: Mesh) -> np.ndarray:
    """Mass, three momenta and total energy in the box (5,): sums of q times the cell volume."""
    return U[mesh.interior].reshape(kernels.NVAR, -1).sum(axis=1) * mesh.cell_volume
