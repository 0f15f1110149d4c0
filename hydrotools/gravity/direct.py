"""Direct summation: every pair, the reference of the tree and TreePM tests.

Each target sums the softened pair interaction (:mod:`hydrotools.gravity.kernel`) over every
source but itself, in a ``prange`` over targets (each writes only its own row). O(N M) for N
targets and M sources: a reference, not a solver for large N.
"""

import numba
import numpy as np

from hydrotools.gravity.kernel import short_range, softened


@numba.njit(parallel=True, cache=True, nogil=True, fastmath={"contract", "arcp", "nsz"})
def direct_sum(
    pos: np.ndarray,
    mass: np.ndarray,
    h: np.ndarray,
    targets: np.ndarray,
    box: float,
    r_s: float,
    acc: np.ndarray,
    pot: np.ndarray,
) -> None:
    """Accelerations and potentials of ``targets`` by direct summation over all particles.

    Open boundaries when ``box <= 0``. With ``box > 0`` the nearest image of each source is
    taken (minimum image) and, if ``r_s > 0``, its interaction multiplied by TreePM's
    short-range factors (Springel 2005, section 3.1) — the short-range half of a periodic
    force, valid while the truncation radius is below half the box.

    Parameters
    ----------
    pos : ndarray, shape (M, 3)
        Source positions (length); targets are a subset of them.
    mass : ndarray, shape (M,)
        Masses (mass).
    h : ndarray, shape (M,)
        Spline softening support ``2.8 epsilon`` of each particle (length); a pair uses the
        larger.
    targets : ndarray of int64, shape (N,)
        Indices of the particles whose forces are wanted.
    box : float
        Periodic box side (length), or <= 0 for open boundaries.
    r_s : float
        Short-range split scale (length), or <= 0 for the full Newtonian interaction.
    acc : ndarray, shape (N, 3)
        Output: acceleration over G (mass length^-2), row k for ``targets[k]``.
    pot : ndarray, shape (N,)
        Output: potential over G (mass length^-1), the particle itself excluded.
    """
    m_src = pos.shape[0]
    periodic = box > 0.0
    split = r_s > 0.0
    for k in numba.prange(targets.shape[0]):
        i = targets[k]
        xi, yi, zi = pos[i, 0], pos[i, 1], pos[i, 2]
        hi = h[i]
        ax = 0.0
        ay = 0.0
        az = 0.0
        phi = 0.0
        for j in range(m_src):
            if j == i:
                continue
            dx = xi - pos[j, 0]
            dy = yi - pos[j, 1]
            dz = zi - pos[j, 2]
            if periodic:
                dx -= box * np.rint(dx / box)
                dy -= box * np.rint(dy / box)
                dz -= box * np.rint(dz / box)
            r2 = dx * dx + dy * dy + dz * dz
            f, w = softened(r2, max(hi, h[j]))
            if split:
                ff, fw = short_range(np.sqrt(r2), r_s)
                f *= ff
                w *= fw
            mj = mass[j]
            ax -= mj * f * dx
            ay -= mj * f * dy
            az -= mj * f * dz
            phi -= mj * w
        acc[k, 0] = ax
        acc[k, 1] = ay
        acc[k, 2] = az
        pot[k] = phi
