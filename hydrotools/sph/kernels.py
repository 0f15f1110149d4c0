"""SPH kernels in 1, 2 and 3 dimensions: W, dW/dr and dW/dH.

Written in terms of the support radius H and q = r / H in [0, 1):

    W(r, H) = sigma_d / H^d w(q),
    dW/dr   = sigma_d / H^(d+1) w'(q),
    dW/dH   = -sigma_d / H^(d+1) (d w(q) + q w'(q)).

* Cubic spline (the seed's M4, "Kernel function" section, with h = H/2):
  w = 1 - 6 q^2 + 6 q^3 (q < 1/2), 2 (1 - q)^3 (1/2 <= q < 1);
  sigma_1 = 4/3, sigma_2 = 40 / (7 pi), sigma_3 = 8 / pi (the seed's 1 / (pi h^3) in 3-D).
* Wendland C2 (Wendland 1995; Dehnen & Aly 2012): in 2-D and 3-D w = (1 - q)^4 (1 + 4 q) with
  sigma_2 = 7 / pi, sigma_3 = 21 / (2 pi); in 1-D w = (1 - q)^3 (1 + 3 q), sigma_1 = 5/4.

Kernels are selected by integer id (``CUBIC``, ``WENDLAND_C2``) so that numba loops can branch
on them without function objects.
"""

import numba
import numpy as np

_JIT = {"cache": True, "nogil": True, "fastmath": {"contract", "arcp", "nsz"}}

CUBIC = 0
WENDLAND_C2 = 1
KERNELS = {"cubic": CUBIC, "wendland_c2": WENDLAND_C2}

#: Volume factor V_d of the support sphere, V_d H^d: 2 (1-D), pi (2-D), 4 pi / 3 (3-D)
VOLUME = np.array([2.0, np.pi, 4.0 * np.pi / 3.0])

_SIGMA = np.array(
    [
        [4.0 / 3.0, 40.0 / (7.0 * np.pi), 8.0 / np.pi],
        [5.0 / 4.0, 7.0 / np.pi, 21.0 / (2.0 * np.pi)],
    ]
)


@numba.njit(inline="always", **_JIT)
def sigma(kernel: int, dim: int) -> float:
    """Normalisation sigma_d of kernel ``kernel`` in ``dim`` dimensions."""
    return _SIGMA[kernel, dim - 1]


@numba.njit(inline="always", **_JIT)
def w_dw(kernel: int, dim: int, q: float) -> tuple[float, float]:
    """Dimensionless kernel w(q) and its derivative w'(q) (zero for q >= 1).

    Written without branches on q (the cubic spline as 2 (1-q)_+^3 - 8 (1/2-q)_+^3, which
    equals both pieces above) so that loops over neighbours vectorise.
    """
    a = max(1.0 - q, 0.0)
    if kernel == CUBIC:
        b = max(0.5 - q, 0.0)
        return 2.0 * a * a * a - 8.0 * b * b * b, -6.0 * a * a + 24.0 * b * b
    if dim == 1:
        return a * a * a * (1.0 + 3.0 * q), -12.0 * q * a * a
    a3 = a * a * a
    return a3 * a * (1.0 + 4.0 * q), -20.0 * q * a3


@numba.njit(inline="always", **_JIT)
def kernel_values(kernel: int, dim: int, r: float, H: float) -> tuple[float, float, float]:
    """(W, dW/dr, dW/dH) at separation ``r`` for support radius ``H``."""
    inv = 1.0 / H
    q = r * inv
    w, dw = w_dw(kernel, dim, q)
    norm = sigma(kernel, dim) * inv**dim
    return norm * w, norm * inv * dw, -norm * inv * (dim * w + q * dw)


@numba.njit(**_JIT)
def evaluate(
    kernel: int, dim: int, r: np.ndarray, H: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Vectorised :func:`kernel_values` over an array of separations (for tests and plots)."""
    W = np.empty(r.size)
    dWdr = np.empty(r.size)
    dWdH = np.empty(r.size)
    for k in range(r.size):
        W[k], dWdr[k], dWdH[k] = kernel_values(kernel, dim, r[k], H)
    return W, dWdr, dWdH
