"""UV backgrounds: the Katz96 integrals against their closed forms, TREECOOL reading."""

import math

import numpy as np
import pytest

from hydrotools.constants import H_PLANCK
from hydrotools.cooling.uvb import (
    CROSS_SECTIONS,
    Katz96UVB,
    NoUVB,
    TreecoolUVB,
    packaged_treecool,
    photo_rates_from_spectrum,
    uvb_from_name,
)
from hydrotools.errors import DataFileError, InputError

SHARED_TREECOOL_Z0 = (3.03516e-14, 1.37296e-14, 3.04873e-16, 1.74434e-25, 1.76233e-25, 1.00198e-26)


def closed_form(J0, name):
    """Gamma and eps for J = J0 nu0/nu with the Osterbrock sigma (x = nu/nu_T):

    Gamma = 4 pi J0 (nu0/nu_T) a_T / h  [beta/(s+1) + (1-beta)/(s+2)]
    eps   = 4 pi J0 nu0 a_T [beta (1/s - 1/(s+1)) + (1-beta)(1/(s+1) - 1/(s+2))]
    """
    cs = CROSS_SECTIONS[name]
    nu0 = CROSS_SECTIONS["HI"].nu_T
    b, s = cs.beta, cs.s
    gamma = (
        4 * math.pi * J0 * (nu0 / cs.nu_T) * cs.a_T / H_PLANCK * (b / (s + 1) + (1 - b) / (s + 2))
    )
    eps = (
        4
        * math.pi
        * J0
        * nu0
        * cs.a_T
        * (b * (1 / s - 1 / (s + 1)) + (1 - b) * (1 / (s + 1) - 1 / (s + 2)))
    )
    return gamma, eps


@pytest.mark.parametrize("name", ["HI", "HeI", "HeII"])
def test_katz96_integrals_match_closed_forms(name):
    # quad runs at epsrel 1e-12 and the truncated tail beyond 1e5 nu_T is < 1e-14: 1e-9 is safe
    uvb = Katz96UVB()
    r = uvb.rates(2.5)  # F = 1
    gamma, eps = closed_form(1e-22, name)
    assert getattr(r, f"gamma_{name}") == pytest.approx(gamma, rel=1e-9)
    assert getattr(r, f"eps_{name}") == pytest.approx(eps, rel=1e-9)


def test_generic_integrator_scales_with_the_spectrum():
    nu0 = CROSS_SECTIONS["HI"].nu_T
    a = photo_rates_from_spectrum(lambda nu: 1e-22 * nu0 / nu)
    b = photo_rates_from_spectrum(lambda nu: 3e-22 * nu0 / nu)
    np.testing.assert_allclose(b.as_array(), 3 * a.as_array(), rtol=1e-10)


@pytest.mark.parametrize(
    ("z", "F"),
    [
        (0.0, 1 / 27),
        (1.0, 8 / 27),
        (2.0, 1.0),
        (2.9, 1.0),
        (3.0, 1.0),
        (5.0, 4 / 6),
        (6.0, 0.0),
        (9.0, 0.0),
    ],
)
def test_katz96_redshift_dependence(z, F):
    assert Katz96UVB.F(z) == pytest.approx(F, rel=1e-14)
    uvb = Katz96UVB()
    np.testing.assert_allclose(uvb.rates(z).as_array(), F * uvb.rates(2.5).as_array(), rtol=1e-14)


def test_treecool_z0_row_is_read_exactly():
    r = uvb_from_name("treecool").rates(0.0)
    np.testing.assert_allclose(r.as_array(), SHARED_TREECOOL_Z0, rtol=1e-12)


def test_treecool_interpolates_linearly_in_log1pz():
    uvb = TreecoolUVB(packaged_treecool())
    row0, row1 = uvb.table[10], uvb.table[11]
    lz = 0.5 * (row0[0] + row1[0])
    got = uvb.rates(10**lz - 1).as_array()
    np.testing.assert_allclose(got, 0.5 * (row0[1:] + row1[1:]), rtol=1e-10)


def test_treecool_is_zero_beyond_its_last_redshift():
    assert np.all(uvb_from_name("treecool").rates(20.0).as_array() == 0.0)


def test_none_is_zero():
    assert np.all(NoUVB().rates(1.0).as_array() == 0.0)


def write(tmp_path, text):
    p = tmp_path / "TREECOOL"
    p.write_text(text)
    return p


def test_treecool_wrong_column_count(tmp_path):
    p = write(tmp_path, "0.0 1 2 3 4 5 6\n0.1 1 2 3 4 5\n")
    with pytest.raises(DataFileError, match="row 2 has 6 columns"):
        TreecoolUVB(p)


def test_treecool_non_monotonic_redshift(tmp_path):
    p = write(tmp_path, "0.0 1 2 3 4 5 6\n0.2 1 2 3 4 5 6\n0.1 1 2 3 4 5 6\n")
    with pytest.raises(DataFileError, match="increase strictly"):
        TreecoolUVB(p)


def test_treecool_missing_and_garbage(tmp_path):
    with pytest.raises(DataFileError, match="does not exist"):
        uvb_from_name(str(tmp_path / "nope.dat"))
    with pytest.raises(DataFileError, match="non-numeric"):
        TreecoolUVB(write(tmp_path, "0.0 a 2 3 4 5 6\n"))
    with pytest.raises(DataFileError, match="no rows"):
        TreecoolUVB(write(tmp_path, "# only a comment\n"))


def test_unknown_uvb_name():
    with pytest.raises(InputError, match="unknown UV background 'hm12'"):
        uvb_from_name("hm12")


def test_negative_redshift():
    with pytest.raises(InputError, match="redshift"):
        Katz96UVB().rates(-1.0)
