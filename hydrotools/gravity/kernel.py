"""The softened pair interaction every gravity method sums, and TreePM's short-range split.

GADGET's softening (Springel 2005, section 2.1): each particle's mass is spread with the
cubic spline kernel of support ``h = 2.8 epsilon`` (``epsilon`` the Plummer-equivalent
softening, so that the potential at r = 0 is the Plummer sphere's, -G m / epsilon). With
``u = r / h``, the potential of a unit mass is ``-G W_2(u) / h`` and the acceleration it causes
at separation ``dx = x_i - x_j`` is ``-G m f(u) dx / h^3``:

    u < 1/2:      W_2 = 14/5 - 16/3 u^2 + 48/5 u^4 - 32/5 u^5
                  f   = 32/3 - 192/5 u^2 + 32 u^3
    1/2 <= u < 1: W_2 = 16/5 - 1/(15 u) - 32/3 u^2 + 16 u^3 - 48/5 u^4 + 32/15 u^5
                  f   = 64/3 - 48 u + 192/5 u^2 - 32/3 u^3 - 1/(15 u^3)
    u >= 1:       W_2 = 1/u,  f = 1/u^3            (Newton)

f = -(1/u) dW_2/du (and W_2, f and f's derivative are continuous at u = 1/2 and u = 1).
A pair of particles with different softenings interacts with the larger ``h`` (GADGET-4).

TreePM (Springel 2005, section 3.1, after Bagla 2002): the potential of a point mass is split
as ``1/r = erfc(r / 2 r_s) / r + erf(r / 2 r_s) / r``; the tree sums the first, short-range,
part (truncated at ``RCUT r_s``), the particle mesh the second, whose Fourier transform is
``4 pi exp(-k^2 r_s^2) / k^2``. The short-range part multiplies the potential by
``erfc(r / 2 r_s)`` and the force by ``erfc(r / 2 r_s) + r / (r_s sqrt(pi)) exp(-r^2 / 4 r_s^2)``.
"""

import math

import numba

_JIT = {"cache": True, "nogil": True, "fastmath": {"contract", "arcp", "nsz"}}

#: spline support h over the Plummer-equivalent softening epsilon (GADGET)
SPLINE_PER_PLUMMER = 2.8

_SQRT_PI = math.sqrt(math.pi)


@numba.njit(inline="always", **_JIT)
def softened(r2: float, h: float) -> tuple[float, float]:
    """Force and potential factors of a unit point mass at squared distance ``r2``.

    Parameters
    ----------
    r2 : float
        Squared separation (length^2), > 0.
    h : float
        Spline support of the pair, ``2.8 max(epsilon_i, epsilon_j)`` (length).

    Returns
    -------
    f : float
        The acceleration is ``-G m f dx`` (length^-3).
    w : float
        The potential is ``-G m w`` (length^-1).
    """
    r = math.sqrt(r2)
    if r >= h:
        inv_r = 1.0 / r
        return inv_r * inv_r * inv_r, inv_r
    inv_h = 1.0 / h
    u = r * inv_h
    u2 = u * u
    if u < 0.5:
        f = 32.0 / 3.0 + u2 * (32.0 * u - 192.0 / 5.0)
        w = 14.0 / 5.0 + u2 * (-16.0 / 3.0 + u2 * (48.0 / 5.0 - 32.0 / 5.0 * u))
    else:
        f = 64.0 / 3.0 - 48.0 * u + 192.0 / 5.0 * u2 - 32.0 / 3.0 * u2 * u - 1.0 / (15.0 * u2 * u)
        w = (
            16.0 / 5.0
            - 1.0 / (15.0 * u)
            + u2 * (-32.0 / 3.0 + u * (16.0 + u * (-48.0 / 5.0 + 32.0 / 15.0 * u)))
        )
    return f * inv_h * inv_h * inv_h, w * inv_h


@numba.njit(inline="always", **_JIT)
def short_range(r: float, r_s: float) -> tuple[float, float]:
    """TreePM's short-range factors of the force and of the potential at distance ``r``.

    Parameters
    ----------
    r : float
        Separation (length).
    r_s : float
        Split scale (length).

    Returns
    -------
    force_factor, potential_factor : float
        ``erfc(r / 2 r_s) + r / (r_s sqrt(pi)) exp(-r^2 / 4 r_s^2)`` and ``erfc(r / 2 r_s)``.
    """
    x = 0.5 * r / r_s
    e = math.erfc(x)
    return e + 2.0 * x / _SQRT_PI * math.exp(-x * x), e
