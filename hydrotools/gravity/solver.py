"""The gravity API: accelerations and potentials of any particle set, by a chosen method.

``accelerations(pos, mass, softening, ...)`` checks its input, picks the method's settings
from :class:`Solver` (the ``gravity.solver`` section of SPH run configs: one declaration, one
default, one check per setting) and calls the method's kernel. Methods are registered in
:data:`METHODS` by name; each is a function ``(pos, mass, h, targets, box, solver, old_acc)``
returning accelerations and potentials over G; TreePM's also takes ``part`` (its short-range
or long-range part alone, :data:`PARTS`).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any, NamedTuple

import astropy.constants as const
import astropy.units as u
import numpy as np

from hydrotools.config import check_fields, one_of, param, positive
from hydrotools.errors import InputError
from hydrotools.gravity.direct import direct_sum
from hydrotools.gravity.kernel import SPLINE_PER_PLUMMER
from hydrotools.gravity.tree import tree_method


@dataclasses.dataclass(frozen=True)
class Solver:
    """How the gravitational forces are computed (GADGET-2/4's parameter names in brackets)."""

    method: str = param(
        "tree",
        doc="direct (every pair) | tree (Barnes-Hut, open boundaries) | treepm (periodic)",
        check=one_of("direct", "tree", "treepm"),
    )
    opening: str = param(
        "geometric",
        doc="tree opening criterion: geometric (theta) | relative (ErrTolForceAcc, needs the "
        "previous step's accelerations; geometric on the first)",
        check=one_of("geometric", "relative"),
    )
    theta: float = param(0.5, doc="geometric opening angle (ErrTolTheta)", check=positive)
    err_tol_force: float = param(
        0.005, doc="relative opening criterion's tolerance (ErrTolForceAcc)", check=positive
    )
    mesh: int = param(64, doc="PM mesh cells per side (PMGRID)", check=positive)
    assignment: str = param(
        "tsc",
        doc="PM mass assignment: cic | tsc (interlaced meshes either way)",
        check=one_of("cic", "tsc"),
    )
    asmth: float = param(1.25, doc="split scale r_s in mesh cells (ASMTH)", check=positive)
    rcut: float = param(4.5, doc="short-range cut-off in units of r_s (RCUT)", check=positive)

    def __post_init__(self) -> None:
        check_fields(self)

    def split_scale(self, box: float) -> float:
        """TreePM's r_s = ASMTH x box / PMGRID (length of the box)."""
        return self.asmth * box / self.mesh


#: what ``accelerations(..., part=)`` returns: the whole force, or TreePM's tree (short-range)
#: or mesh (long-range) part alone (Springel 2005, section 3.1; the two sum to the whole)
PARTS = ("both", "short", "long")


class Forces(NamedTuple):
    """Accelerations (N, 3) and potentials (N,) of the targets, in the units of G x mass /
    length^2 and G x mass / length (a particle's own potential excluded)."""

    acc: np.ndarray
    pot: np.ndarray


def _direct(pos, mass, h, targets, box, solver, old_acc):
    if box > 0.0:
        raise InputError("method direct sums open boundaries only; a periodic box needs treepm")
    acc = np.empty((targets.size, 3))
    pot = np.empty(targets.size)
    direct_sum(pos, mass, h, targets, 0.0, 0.0, acc, pot)
    return acc, pot


#: name -> function (pos, mass, h, targets, box, solver, old_acc) -> (acc / G, pot / G)
METHODS: dict[str, Callable[..., tuple[np.ndarray, np.ndarray]]] = {
    "direct": _direct,
    "tree": tree_method,
}


def _plain(value: Any, unit: u.Unit | None, name: str) -> np.ndarray:
    if isinstance(value, u.Quantity):
        if unit is None:
            raise InputError(f"{name} is a Quantity but pos is not: give all or none with units")
        try:
            return np.asarray(value.to_value(unit), dtype=np.float64)
        except u.UnitConversionError:
            raise InputError(f"{name} has units of {value.unit}, not {unit}") from None
    if unit is not None:
        raise InputError(f"{name} has no units but pos has: give all or none with units")
    try:
        return np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a number or array, got {value!r}") from None


def _check_positive(arr: np.ndarray, name: str) -> None:
    bad = ~(np.isfinite(arr) & (arr > 0.0))
    if np.any(bad):
        k = int(np.argmax(bad))
        raise InputError(f"{name}[{k}] must be finite and > 0, got {arr[k]!r}")


def accelerations(
    pos: Any,
    mass: Any,
    softening: Any,
    *,
    G: Any = None,
    box: Any = None,
    method: str = "tree",
    targets: np.ndarray | None = None,
    old_acc: np.ndarray | None = None,
    part: str = "both",
    **settings: Any,
) -> Forces:
    """Gravitational accelerations and potentials of a particle set.

    Parameters
    ----------
    pos : array_like or Quantity, shape (N, 3)
        Positions (length); inside ``[0, box)`` when periodic.
    mass : array_like or Quantity, shape (N,)
        Masses (mass), > 0.
    softening : float, array_like or Quantity, shape () or (N,)
        Plummer-equivalent softening epsilon of each particle (length), > 0; the spline
        kernel's support is 2.8 epsilon, and a pair uses the larger of its two.
    G : float or Quantity, optional
        Gravitational constant in the units of the other arguments; 1 for plain numbers,
        astropy's G when they are Quantities.
    box : float or Quantity, optional
        Side of the periodic cube (length); None for open boundaries.
    method : str
        ``direct``, ``tree`` or ``treepm`` (:class:`Solver`).
    targets : ndarray of int, optional
        The particles whose forces are wanted (all by default); every particle is a source.
    old_acc : ndarray, shape (N, 3), optional
        The previous step's accelerations of all particles, for the relative opening
        criterion (in the units of the result; with TreePM the total, long range included,
        as GADGET uses it).
    part : str
        ``both`` (the force), or with ``treepm`` one part alone: ``short``, the tree's
        erfc-truncated sum over the particles within ``rcut`` r_s (no mesh is made), or
        ``long``, the mesh's (no tree is built). ``short`` plus ``long`` is ``both`` to
        round-off, potentials included (each part has zero mean per mass: the short range's
        mean as cut is added to it, the mesh's self-potential taken from the long). For
        GADGET's split time steps (Springel 2005, section 4): the long range of every
        particle once per PM step, the short range of the active particles every step.
    **settings
        The other fields of :class:`Solver` (``theta``, ``opening``, ``err_tol_force``,
        ``mesh``, ``assignment``, ``asmth``, ``rcut``).

    Returns
    -------
    Forces
        ``acc`` (len(targets), 3) in length / time^2 and ``pot`` (len(targets),) in
        length^2 / time^2 of the units of G; Quantities in cgs when the input had units.
    """
    unit = pos.unit if isinstance(pos, u.Quantity) else None
    L = unit
    M = u.g if unit is not None else None
    x = _plain(pos, L, "pos")
    m = _plain(mass, M, "mass")
    eps = _plain(softening, L, "softening")
    if x.ndim != 2 or x.shape[1] != 3:
        raise InputError(f"pos must have shape (N, 3), got {x.shape}")
    n = x.shape[0]
    if not np.all(np.isfinite(x)):
        raise InputError(f"pos[{int(np.argmax(~np.isfinite(x).all(axis=1)))}] is not finite")
    if m.shape != (n,):
        raise InputError(f"mass must have shape ({n},), got {m.shape}")
    _check_positive(m, "mass")
    eps = np.broadcast_to(eps, (n,)) if eps.ndim == 0 else eps
    if eps.shape != (n,):
        raise InputError(f"softening must be a scalar or have shape ({n},), got {eps.shape}")
    _check_positive(eps, "softening")
    if G is None:
        g = const.G.to_value(L**3 / (M * u.s**2)) if unit is not None else 1.0
    else:
        g = float(G.to_value(L**3 / (M * u.s**2))) if isinstance(G, u.Quantity) else float(G)
    side = 0.0
    if box is not None:
        side = float(_plain(box, L, "box"))
        if not (np.isfinite(side) and side > 0.0):
            raise InputError(f"box must be finite and > 0, got {side!r}")
        outside = ~((x >= 0.0) & (x < side)).all(axis=1)
        if np.any(outside):
            k = int(np.argmax(outside))
            raise InputError(
                f"particle {k} at {x[k].tolist()} lies outside the periodic box [0, {side})"
            )
    idx = np.arange(n) if targets is None else np.asarray(targets, dtype=np.int64)
    if idx.size and (idx.min() < 0 or idx.max() >= n):
        raise InputError(f"targets must be indices in [0, {n})")
    if old_acc is not None:
        old_acc = np.ascontiguousarray(old_acc, dtype=np.float64) / g
        if old_acc.shape != (n, 3):
            raise InputError(f"old_acc must have shape ({n}, 3), got {old_acc.shape}")
    solver = Solver(method=method, **settings)
    if solver.method not in METHODS:
        raise InputError(f"gravity method {solver.method!r} is not available")
    if part not in PARTS:
        raise InputError(f"part must be one of {', '.join(PARTS)}, got {part!r}")
    split = {}
    if part != "both":
        if solver.method != "treepm":
            raise InputError(f"part={part!r} splits TreePM's force; method {method!r} has none")
        split = {"part": part}
    h = np.ascontiguousarray(SPLINE_PER_PLUMMER * eps)
    acc, pot = METHODS[solver.method](
        np.ascontiguousarray(x), np.ascontiguousarray(m), h, idx, side, solver, old_acc, **split
    )
    acc *= g
    pot *= g
    if unit is not None:
        a_unit = L / u.s**2
        return Forces((acc * a_unit).cgs, (pot * a_unit * L).cgs)
    return Forces(acc, pot)
