"""The softened pair kernel and the direct sum against analytic results."""

import math
import re

import astropy.constants as const
import astropy.units as u
import numpy as np
import pytest
from scipy.integrate import quad

from hydrotools.errors import InputError
from hydrotools.gravity import accelerations
from hydrotools.gravity.direct import direct_sum
from hydrotools.gravity.kernel import (
    ERFC_X_MAX,
    SPLINE_PER_PLUMMER,
    erfc_exp,
    short_range,
    softened,
)
from hydrotools.sph.kernels import CUBIC, kernel_values


def test_newtonian_beyond_the_support():
    for r in (1.0, 1.5, 7.0):
        f, w = softened(r * r, 1.0)
        assert f == pytest.approx(r**-3, rel=1e-15)
        assert w == pytest.approx(1.0 / r, rel=1e-15)


def test_plummer_equivalent_at_the_centre():
    # GADGET's definition of epsilon: the potential at r = 0 is -G m / epsilon
    eps = 0.37
    _, w = softened(0.0, SPLINE_PER_PLUMMER * eps)
    assert w == pytest.approx(1.0 / eps, rel=1e-14)


@pytest.mark.parametrize("u_", [0.05, 0.2, 0.45, 0.5, 0.55, 0.8, 0.97, 1.0])
def test_force_is_the_mass_of_the_spline_sphere_inside_r(u_):
    # the softened force is that of a unit mass spread with the cubic spline of support h
    # (sph.kernels, independently written): f = M(<r) / r^3 with M(<r) = int 4 pi s^2 W ds.
    # quad (told of the kink at h/2) is good to ~1e-13 on polynomials: 1e-10 relative.
    h = 1.3
    r = u_ * h
    enclosed, _ = quad(
        lambda s: 4.0 * np.pi * s * s * kernel_values(CUBIC, 3, s, h)[0],
        0.0,
        r,
        epsabs=1e-14,
        points=[0.5 * h] if r > 0.5 * h else None,
    )
    f, _ = softened(r * r, h)
    assert f == pytest.approx(enclosed / r**3, rel=1e-10)


@pytest.mark.parametrize("u_", [0.1, 0.3, 0.5, 0.6, 0.9, 1.2])
def test_force_is_minus_the_potential_gradient(u_):
    # central difference of step d has error ~ d^2 w''' / 6 ~ 1e-12: tolerance 1e-8
    h, d = 1.0, 1e-5
    r = u_ * h
    w_plus = softened((r + d) ** 2, h)[1]
    w_minus = softened((r - d) ** 2, h)[1]
    f, _ = softened(r * r, h)
    assert f * r == pytest.approx(-(w_plus - w_minus) / (2 * d), rel=1e-8)


@pytest.mark.parametrize("r", [0.2, 1.0, 3.0, 6.0])
def test_short_range_factors_are_the_erfc_split(r):
    # -(d/dr)[erfc(r / 2 r_s) / r] = force_factor / r^2; central difference, tolerance 1e-8
    r_s, d = 0.8, 1e-5

    def phi(x):
        return short_range(x, r_s)[1] / x

    ff, fw = short_range(r, r_s)
    assert ff / r**2 == pytest.approx(-(phi(r + d) - phi(r - d)) / (2 * d), rel=1e-8)
    assert 0.0 < fw < 1.0 and ff > fw


def test_polynomial_erfc_and_gauss():
    # the tree's vectorisable erfc and exp(-x^2) against libm's over the fitted range: the fit
    # is good to 2.8e-13 and the six squarings of exp to 2.2e-14 (measured); bounds 1e-12
    x = np.linspace(0.0, ERFC_X_MAX, 4001)
    got = np.array([erfc_exp(v) for v in x])
    ref_erfc = np.array([math.erfc(v) for v in x])
    np.testing.assert_allclose(got[:, 0], ref_erfc, rtol=1e-12, atol=0)
    np.testing.assert_allclose(got[:, 1], np.exp(-x * x), rtol=1e-12, atol=0)


def test_two_particles():
    pos = np.array([[0.0, 0.0, 0.0], [3.0, 4.0, 0.0]])
    forces = accelerations(pos, np.array([2.0, 5.0]), 0.01, G=1.5, method="direct")
    # Newton: |a_0| = G m_1 / r^2 towards particle 1, r = 5
    np.testing.assert_allclose(
        forces.acc[0], 1.5 * 5.0 / 25.0 * np.array([0.6, 0.8, 0.0]), rtol=1e-14
    )
    np.testing.assert_allclose(forces.pot, [-1.5 * 5.0 / 5.0, -1.5 * 2.0 / 5.0], rtol=1e-14)


def test_third_law_and_pair_sum_of_a_cluster():
    rng = np.random.default_rng(3)
    n = 300
    pos = rng.normal(size=(n, 3))
    mass = rng.uniform(0.5, 2.0, n)
    eps = rng.uniform(0.01, 0.05, n)
    forces = accelerations(pos, mass, eps, method="direct")
    # total force: each pair's terms cancel exactly in exact arithmetic; summed in floating
    # point the residue is ~ N eps_mach of the typical |m a|
    total = (mass[:, None] * forces.acc).sum(axis=0)
    scale = np.abs(mass[:, None] * forces.acc).sum()
    assert np.abs(total).max() < 1e-13 * scale
    # the potential energy, independently from numpy's pair distances (softened pairs included)
    dx = pos[:, None, :] - pos[None, :, :]
    r = np.sqrt((dx**2).sum(axis=-1))
    h = SPLINE_PER_PLUMMER * np.maximum(eps[:, None], eps[None, :])
    w = np.vectorize(lambda r2, hh: softened(r2, hh)[1])(r * r, h)
    np.fill_diagonal(w, 0.0)
    energy = -0.5 * (mass[:, None] * mass[None, :] * w).sum()
    assert 0.5 * (mass * forces.pot).sum() == pytest.approx(energy, rel=1e-12)


def test_minimum_image_short_range():
    # a pair across the periodic boundary: the nearest image is 0.2 away, not 0.8
    pos = np.array([[0.1, 0.5, 0.5], [0.9, 0.5, 0.5]])
    acc = np.empty((2, 3))
    pot = np.empty(2)
    h = np.full(2, 1e-3)
    r_s = 0.05
    direct_sum(pos, np.ones(2), h, np.arange(2), 1.0, r_s, acc, pot)
    ff, fw = short_range(0.2, r_s)
    assert acc[0, 0] == pytest.approx(-ff / 0.2**2, rel=1e-13)
    assert acc[1, 0] == pytest.approx(ff / 0.2**2, rel=1e-13)
    assert pot[0] == pytest.approx(-fw / 0.2, rel=1e-13)


def test_quantities_in_and_out():
    pos = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]]) * u.AU
    mass = np.array([1.0, 1.0]) * u.Msun
    forces = accelerations(pos, mass, 1e-6 * u.AU, method="direct")
    expected = (const.G * u.Msun / u.AU**2).cgs
    assert forces.acc.unit == u.cm / u.s**2
    assert forces.acc[0, 0].value == pytest.approx(expected.value, rel=1e-12)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"softening": 0.0}, "softening[0] must be finite and > 0"),
        ({"softening": -1.0}, "softening[0]"),
        ({"mass": np.array([1.0, np.nan, 1.0])}, "mass[1]"),
        ({"mass": np.array([1.0, -2.0, 1.0])}, "mass[1]"),
        ({"pos": np.ones((3, 2))}, "pos must have shape (N, 3)"),
        ({"box": 1.0, "pos": np.array([[0.5] * 3, [0.2] * 3, [1.2, 0.5, 0.5]])}, "particle 2"),
        ({"method": "fmm"}, "method"),
        ({"theta": -0.1}, "theta"),
    ],
)
def test_bad_input_names_the_value(kwargs, message):
    args = {"pos": np.full((3, 3), 0.5) + np.arange(3)[:, None] * 0.1, "mass": np.ones(3)}
    args["softening"] = 0.01
    args.update(kwargs)
    pos, mass, soft = args.pop("pos"), args.pop("mass"), args.pop("softening")
    args.setdefault("method", "direct")
    with pytest.raises(InputError, match=re.escape(message)):
        accelerations(pos, mass, soft, **args)
