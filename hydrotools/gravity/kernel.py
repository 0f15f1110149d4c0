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


#: largest x = r / 2 r_s at which :func:`erfc_exp` is fitted; beyond it erfc(x) < 4e-20 and
#: the short-range kernel is taken as zero
ERFC_X_MAX = 6.5

# erfcx(x) = exp(x^2) erfc(x) = t P(s), t = 1 / (1 + x / 2), s = (2 t - 1 - t_min) / (1 - t_min)
# with t_min = 1 / (1 + ERFC_X_MAX / 2): P is the least-squares Chebyshev fit of degree 14 to
# erfcx(x) / t at 4000 Chebyshev nodes in t (scipy.special.erfcx), written out in powers of s;
# its largest relative error on [0, ERFC_X_MAX] is 2.8e-13 (tests/gravity/test_direct.py)
_S_SCALE = 2.6153846153846154  # 2 / (1 - t_min)
_S_SHIFT = -1.6153846153846156  # -(1 + t_min) / (1 - t_min)
_P0, _P1, _P2, _P3 = (
    0.5995723714285005,
    0.31487669485038516,
    0.08694383989885524,
    3.0135977521785922e-3,
)
_P4, _P5, _P6 = -4.501185227270241e-3, -2.1134449829838338e-4, 3.482963896098983e-4
_P7, _P8, _P9 = -2.2642214400137226e-05, -2.7405016984980973e-05, 7.652539537490769e-06
_P10, _P11, _P12 = 9.775468542014192e-07, -1.0809413304915168e-06, 1.8557128147481337e-07
_P13, _P14 = 7.353895271821352e-08, -3.1618053230291985e-08

_VEC = {"cache": True, "nogil": True, "error_model": "numpy"}
_VEC_FAST = {"contract", "arcp", "nsz", "reassoc"}


@numba.njit(inline="always", fastmath=_VEC_FAST, **_VEC)
def erfc_exp(x: float) -> tuple[float, float]:
    """``erfc(x)`` and ``exp(-x^2)`` for ``0 <= x <= ERFC_X_MAX`` in arithmetic alone.

    libm's ``erfc`` and ``exp`` (12-27 ns a call here) keep LLVM from vectorising the tree's
    short-range sums; these polynomials vectorise (1 ns for both): ``exp(-y) = exp(-y / 64)^64``
    with the Taylor series of degree 15 of ``exp(-u)``, ``u <= 0.66`` (relative error 2e-14
    after the six squarings), and ``erfc = exp(-x^2) erfcx(x)`` with the fit above (2.8e-13).

    Parameters
    ----------
    x : float
        Argument, in ``[0, ERFC_X_MAX]`` (the caller clamps larger ones).

    Returns
    -------
    erfc, gauss : float
        ``erfc(x)`` and ``exp(-x^2)``.
    """
    u = x * x * 0.015625
    e = 1.0 - u * 0.06666666666666667
    e = 1.0 - u * e * 0.07142857142857142
    e = 1.0 - u * e * 0.07692307692307693
    e = 1.0 - u * e * 0.08333333333333333
    e = 1.0 - u * e * 0.09090909090909091
    e = 1.0 - u * e * 0.1
    e = 1.0 - u * e * 0.1111111111111111
    e = 1.0 - u * e * 0.125
    e = 1.0 - u * e * 0.14285714285714285
    e = 1.0 - u * e * 0.16666666666666666
    e = 1.0 - u * e * 0.2
    e = 1.0 - u * e * 0.25
    e = 1.0 - u * e * 0.3333333333333333
    e = 1.0 - u * e * 0.5
    e = 1.0 - u * e
    e *= e
    e *= e
    e *= e
    e *= e
    e *= e
    e *= e
    t = 1.0 / (1.0 + 0.5 * x)
    s = _S_SCALE * t + _S_SHIFT
    p = _P14 * s + _P13
    p = p * s + _P12
    p = p * s + _P11
    p = p * s + _P10
    p = p * s + _P9
    p = p * s + _P8
    p = p * s + _P7
    p = p * s + _P6
    p = p * s + _P5
    p = p * s + _P4
    p = p * s + _P3
    p = p * s + _P2
    p = p * s + _P1
    p = p * s + _P0
    return e * t * p, e
