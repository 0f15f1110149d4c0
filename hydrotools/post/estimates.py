"""SPH estimates of any field at the particles or at arbitrary points (the seed's
"Discretization", "Derivatives" and "Second order derivatives").

With W_ab = W(|r_a - r_b|, H) (support radius H, :mod:`hydrotools.sph.kernels`) and
nabla_a W_ab = dW/dr (r_a - r_b) / r_ab, the sums are

* interpolant (seed, Discretization): f(r_a) = sum_b m_b / rho_b f_b W_ab;
* density sum (same, f = rho): rho(r_a) = sum_b m_b W_ab;
* plain gradient (seed, Derivatives, first formula): grad f_a = sum_b m_b / rho_b f_b nabla_a W_ab
  -- not zero for a constant f: it is f times the SPH estimate of grad 1, which vanishes only
  where the particles sample the kernel symmetrically (see ``docs/ARCHITECTURE.md``, post);
* difference forms (seed, Derivatives, Phi = 1 and Phi = rho):
  grad_1 A_a = sum_b m_b / rho_b (A_b - A_a) nabla_a W_ab,
  grad_rho A_a = 1 / rho_a sum_b m_b (A_b - A_a) nabla_a W_ab -- zero for a constant A term by term;
* divergence and curl: the trace and the antisymmetric part of the gradient of a vector field
  in one of these forms (the Phi = rho trace is the seed's continuity-equation sum, -1/rho_a
  d rho_a/dt);
* Laplacian (seed, Second order derivatives, Brookshaw 1985):
  lap f_a = 2 sum_b m_b / rho_b (f_a - f_b) (dW/dr)_ab / r_ab.

At the particles the kernel is the target's own, W(r_ab, H_a) (a gather: the neighbours of the
density loop). At arbitrary points each particle contributes with its own support,
W(r - r_b, H_b) (a scatter, as in SPH maps); the difference forms and the Laplacian there use
the interpolated f and rho at the point as A_a and rho_a.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np
import xarray as xr

from hydrotools.errors import InputError
from hydrotools.sph.kernels import KERNELS, kernel_values
from hydrotools.sph.neighbours import CellGrid, neighbour_cells, separation

_JIT = {"cache": True, "nogil": True}


@numba.njit(parallel=True, **_JIT)
def sph_sums(
    tx,
    tH,
    f_t,
    rho_t,
    scatter,
    pos,
    H,
    m,
    rho,
    f,
    kernel,
    dim,
    lo,
    cell_len,
    ncell,
    length,
    periodic,
    order,
    start,
    interp,
    dens,
    grad_plain,
    grad_one,
    grad_rho,
    lap,
):
    """The seed's SPH sums at the targets ``tx`` (M, 3), in parallel over targets.

    With V_b = m_b / rho_b and nabla_a W_ab = (dW/dr)(r_ab) (r_a - r_b) / r_ab:

    * interp_a = sum_b V_b f_b W_ab and dens_a = sum_b m_b W_ab (seed, "Discretization");
    * grad_plain_a = sum_b V_b f_b nabla_a W_ab (seed, "Derivatives", first formula);
    * grad_one_a = sum_b V_b (f_b - f_a) nabla_a W_ab and
      grad_rho_a = 1/rho_a sum_b m_b (f_b - f_a) nabla_a W_ab (seed, "Derivatives", Phi = 1 and
      Phi = rho);
    * lap_a = 2 sum_b V_b (f_a - f_b) (dW/dr)_ab / r_ab (seed, "Second order derivatives";
      Brookshaw 1985, Proc. Astron. Soc. Aust. 6, 207).

    Parameters
    ----------
    tx : (M, 3) target positions; tH : (M,) their support radii (gather; unused if scatter).
    f_t : (M, K) field values A_a at the targets; rho_t : (M,) densities rho_a there.
    scatter : bool -- use each particle's H_b (searching within max H) instead of tH.
    pos, H, m, rho : (N, 3), (N,), (N,), (N,) particles; f : (N, K) the field.
    kernel, dim, lo ... start : kernel id, dimensions and a :class:`CellGrid` of ``pos``.

    Outputs (written per target, race-free): interp (M, K), dens (M,), grad_plain,
    grad_one, grad_rho (M, K, 3) and lap (M, K).
    """
    n_t = tx.shape[0]
    K = f.shape[1]
    H_search = H.max()
    for a in numba.prange(n_t):
        xa = tx[a]
        radius = H_search if scatter else tH[a]
        cells = neighbour_cells(xa, radius, lo, cell_len, ncell, periodic)
        # accumulate straight into this target's rows of the outputs (owned by this thread)
        for k in range(K):
            interp[a, k] = 0.0
            lap[a, k] = 0.0
            for d in range(3):
                grad_plain[a, k, d] = 0.0
                grad_one[a, k, d] = 0.0
                grad_rho[a, k, d] = 0.0
        s_dens = 0.0
        for c in cells:
            for s in range(start[c], start[c + 1]):
                b = order[s]
                dx, dy, dz, r2 = separation(xa, pos[b], length, periodic)
                Hb = H[b] if scatter else tH[a]
                if r2 >= Hb * Hb:
                    continue
                r = np.sqrt(r2)
                W, dWdr, _ = kernel_values(kernel, dim, r, Hb)
                vol = m[b] / rho[b]
                s_dens += m[b] * W
                if r > 0.0:
                    g = dWdr / r
                    gx, gy, gz = g * dx, g * dy, g * dz
                    lap_w = 2.0 * g
                else:
                    gx = gy = gz = 0.0
                    lap_w = 0.0
                for k in range(K):
                    fb = f[b, k]
                    diff = fb - f_t[a, k]
                    vf = vol * fb
                    vd = vol * diff
                    md = m[b] * diff
                    interp[a, k] += vf * W
                    grad_plain[a, k, 0] += vf * gx
                    grad_plain[a, k, 1] += vf * gy
                    grad_plain[a, k, 2] += vf * gz
                    grad_one[a, k, 0] += vd * gx
                    grad_one[a, k, 1] += vd * gy
                    grad_one[a, k, 2] += vd * gz
                    grad_rho[a, k, 0] += md * gx
                    grad_rho[a, k, 1] += md * gy
                    grad_rho[a, k, 2] += md * gz
                    lap[a, k] -= vd * lap_w
        dens[a] = s_dens
        inv_rho = 1.0 / rho_t[a]
        for k in range(K):
            for d in range(3):
                grad_rho[a, k, d] *= inv_rho


@dataclass(frozen=True)
class SPHField:
    """Particles that carry a field: what every estimate needs.

    Parameters
    ----------
    pos : numpy.ndarray, shape (N, 3)
        Positions (any length unit L; unused axes zero in 1-D and 2-D).
    H : numpy.ndarray, shape (N,)
        Kernel support radii [L].
    mass : numpy.ndarray, shape (N,)
        Masses [M].
    rho : numpy.ndarray, shape (N,)
        Densities [M L^-dim] (the snapshot's, or :func:`density_sum` of these particles).
    box : numpy.ndarray, shape (3,)
        Periodic box size [L] (origin 0); unused for open boxes.
    periodic : bool
    dim : int
    kernel : str
        ``"cubic"`` or ``"wendland_c2"``.
    """

    pos: np.ndarray
    H: np.ndarray
    mass: np.ndarray
    rho: np.ndarray
    box: np.ndarray
    periodic: bool = True
    dim: int = 3
    kernel: str = "cubic"

    def __post_init__(self) -> None:
        n = len(self.pos)
        for name in ("H", "mass", "rho"):
            arr = getattr(self, name)
            if arr.shape != (n,):
                raise InputError(f"{name} has shape {arr.shape}, positions {n} particles")
            if not np.all(np.isfinite(arr) & (arr > 0)):
                raise InputError(f"{name} must be finite and > 0 for every particle")
        if self.kernel not in KERNELS:
            raise InputError(f"unknown kernel {self.kernel!r} (known: {', '.join(KERNELS)})")
        if self.periodic and np.max(self.H) >= 0.5 * np.min(self.box[: self.dim]):
            raise InputError("a kernel support radius reaches half the periodic box")
        object.__setattr__(self, "pos", np.ascontiguousarray(self.pos, dtype=np.float64))
        lo, length = np.zeros(3), np.asarray(self.box, dtype=np.float64)
        if not self.periodic:  # cells over the particles' bounding box
            lo = self.pos.min(axis=0)
            length = np.maximum(self.pos.max(axis=0) - lo, 0.0) * (1 + 1e-12) + 1e-300
        grid = CellGrid(
            self.pos, self.dim, lo, length, self.periodic, float(np.percentile(self.H, 99))
        )
        object.__setattr__(self, "_grid", grid)

    @classmethod
    def from_particles(cls, gas: xr.Dataset, rho: str | None = "Density") -> SPHField:
        """The particles of a snapshot Dataset (:meth:`Snapshot.particles`, cgs).

        Parameters
        ----------
        gas : xarray.Dataset
            Needs Coordinates, SmoothingLength (support radius H), Masses and, unless ``rho``
            is None, that density field; loaded into memory (neighbour sums need all of it).
        rho : str or None
            Density field for the volumes m_b / rho_b; None computes the density sum.
        """
        from hydrotools.post.chunked import require

        need = ["Coordinates", "SmoothingLength", "Masses"] + ([rho] if rho else [])
        require(gas, need, "SPH estimates")
        pos = np.asarray(gas["Coordinates"].values, dtype=np.float64)
        H = np.asarray(gas["SmoothingLength"].values, dtype=np.float64)
        m = np.asarray(gas["Masses"].values, dtype=np.float64)
        box = np.asarray(gas.attrs["box_cm"], dtype=np.float64)
        periodic = bool(gas.attrs.get("periodic", 1))
        kernel = str(gas.attrs.get("kernel", "cubic"))
        if rho:
            density = np.asarray(gas[rho].values, dtype=np.float64)
        else:
            density = density_sum(pos, H, m, box, periodic, 3, kernel)
        return cls(pos, H, m, density, box, periodic, 3, kernel)

    def sums(
        self,
        values: np.ndarray,
        points: np.ndarray | None = None,
    ) -> dict[str, np.ndarray]:
        """Every SPH sum of a field, given by its ``values`` at the particles, evaluated at
        the particles (``points`` None) or at ``points``.

        Parameters
        ----------
        values : numpy.ndarray, shape (N,) or (N, K)
            The field's values at the particles, in their order (any unit U), e.g.
            ``gas["InternalEnergy"].values`` of the Dataset the field came from; not a name
            (an SPHField holds no fields, only the particles).
        points : numpy.ndarray, shape (M, 3), optional
            Targets (inside the box when periodic; wrapped into it).

        Returns
        -------
        dict of str to numpy.ndarray
            ``interpolant`` [U] (M, K), ``density`` [M L^-dim] (M,), ``gradient_plain``,
            ``gradient_phi1``, ``gradient_phirho`` [U / L] (M, K, 3) and ``laplacian``
            [U / L^2] (M, K); K = 1 when ``values`` was 1-D (the K axis is kept).

        Raises
        ------
        InputError
            For a name instead of values, values not one row per particle, or a point
            outside every particle's kernel.
        """
        if isinstance(values, str):
            raise InputError(
                "sums takes the field's values at the particles, not its name: "
                f"sums(gas[{values!r}].values)"
            )
        f = np.asarray(values, dtype=np.float64)
        if f.ndim not in (1, 2) or len(f) != len(self.pos):
            raise InputError(
                f"sums needs values of shape ({len(self.pos)},) or ({len(self.pos)}, K), one "
                f"row per particle; got {f.shape}"
            )
        f2 = f.reshape(len(self.pos), -1)
        if points is None:
            return self._run(self.pos, self.H, f2, self.rho, False, f2)
        pts = np.array(points, dtype=np.float64).reshape(-1, 3)
        if self.periodic:
            pts = pts % np.asarray(self.box, dtype=np.float64)
        dummy_H = np.zeros(len(pts))
        first = self._run(
            pts, dummy_H, np.zeros((len(pts), f2.shape[1])), np.ones(len(pts)), True, f2
        )
        rho_pt = first["density"]
        if np.any(rho_pt <= 0):
            k = int(np.argmax(rho_pt <= 0))
            raise InputError(f"point {pts[k].tolist()} lies outside every particle's kernel")
        second = self._run(pts, dummy_H, first["interpolant"], rho_pt, True, f2)
        second["interpolant"] = first["interpolant"]
        second["gradient_plain"] = first["gradient_plain"]
        return second

    def _run(self, tx, tH, f_t, rho_t, scatter, f):
        g = self._grid
        m, k = len(tx), f.shape[1]
        out = {
            "interpolant": np.empty((m, k)),
            "density": np.empty(m),
            "gradient_plain": np.empty((m, k, 3)),
            "gradient_phi1": np.empty((m, k, 3)),
            "gradient_phirho": np.empty((m, k, 3)),
            "laplacian": np.empty((m, k)),
        }
        sph_sums(
            tx,
            tH,
            np.ascontiguousarray(f_t),
            rho_t,
            scatter,
            self.pos,
            self.H,
            self.mass,
            self.rho,
            np.ascontiguousarray(f),
            KERNELS[self.kernel],
            self.dim,
            g.lo,
            g.cell_len,
            g.ncell,
            g.length,
            g.periodic,
            g.order,
            g.cell_start,
            *out.values(),
        )
        return out


def divergence(gradient: np.ndarray) -> np.ndarray:
    """Divergence (M,) from the gradient (M, 3, 3) of a vector field: the trace d_i v_i."""
    return np.trace(gradient, axis1=1, axis2=2)


def curl(gradient: np.ndarray) -> np.ndarray:
    """Curl (M, 3) from the gradient (M, 3, 3) of a vector field (g[:, k, d] = d_d v_k)."""
    g = gradient
    return np.stack(
        [g[:, 2, 1] - g[:, 1, 2], g[:, 0, 2] - g[:, 2, 0], g[:, 1, 0] - g[:, 0, 1]], axis=1
    )


def density_sum(
    pos: np.ndarray,
    H: np.ndarray,
    mass: np.ndarray,
    box: np.ndarray,
    periodic: bool = True,
    dim: int = 3,
    kernel: str = "cubic",
) -> np.ndarray:
    """SPH density rho_a = sum_b m_b W(r_ab, H_a) [M L^-dim] (seed, Discretization), (N,).

    Arguments as for :class:`SPHField` (without ``rho``).
    """
    field = SPHField(pos, H, mass, np.ones(len(mass)), np.asarray(box), periodic, dim, kernel)
    return field.sums(np.zeros(len(mass)))["density"]
