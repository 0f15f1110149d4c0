"""The UV background along a run: CoolingModel.params_at(z) against models built at each z,
TREECOOL's interpolation in log10(1+z) and its zero before reionisation, Katz96's F(z)."""

import time

import numpy as np
import pytest

from hydrotools.cooling import CoolingModel, Katz96UVB, uvb_from_name
from hydrotools.cooling import equilibrium as eq
from hydrotools.cooling.uvb import packaged_treecool, read_treecool
from hydrotools.errors import ConfigError, InputError

PHOTO = slice(eq.P_G_HI, eq.P_E_HEII + 1)


@pytest.mark.parametrize("uvb", ["none", "katz96", "treecool"])
def test_params_at_equals_a_model_built_at_that_redshift(uvb):
    shield = "none" if uvb == "none" else "rahmati13"
    m = CoolingModel(0.76, uvb_from_name(uvb), 0.0, self_shielding=shield)
    for z in (0.0, 0.7, 2.5, 3.0, 5.9, 6.0, 6.2, 9.0):
        p = m.params_at(z)
        ref = CoolingModel(0.76, uvb_from_name(uvb), z, self_shielding=shield).params
        np.testing.assert_array_equal(p, ref)  # the same code writes both: bit for bit
    assert np.all(m.params_at(0.0) == m.params)


def test_treecool_in_log_one_plus_z_and_zero_before_reionisation():
    rows = read_treecool(packaged_treecool())
    m = CoolingModel(0.76, uvb_from_name("treecool"), 0.0)
    for i in (0, 40, 120, rows.shape[0] - 2):
        z = 10 ** rows[i, 0] - 1
        # on a row: the row itself (to the rounding of 10**lz - 1 and back)
        np.testing.assert_allclose(m.params_at(z)[PHOTO], rows[i, 1:], rtol=1e-9, atol=0)
        # halfway in log10(1+z) between two rows: their mean (linear interpolation there)
        zm = 10 ** (0.5 * (rows[i, 0] + rows[i + 1, 0])) - 1
        mean = 0.5 * (rows[i, 1:] + rows[i + 1, 1:])
        np.testing.assert_allclose(m.params_at(zm)[PHOTO], mean, rtol=1e-9, atol=0)
    z_last = 10 ** rows[-1, 0] - 1
    assert np.all(m.params_at(z_last + 0.5)[PHOTO] == 0.0)
    assert np.all(m.params_at(20.0)[PHOTO] == 0.0)
    # the file's on-ramp: the rates fall to zero at its last row, continuously
    z_ramp = 10 ** rows[-2, 0] - 1
    assert 0 < m.params_at(z_ramp)[eq.P_G_HI] < 0.1 * m.params_at(0.0)[eq.P_G_HI]


def test_katz96_follows_F_of_z():
    m = CoolingModel(0.76, uvb_from_name("katz96"), 2.0)
    unit = m.params[PHOTO]  # F(2) = 1
    for z, F in ((0.0, 1 / 27), (1.0, 8 / 27), (2.5, 1.0), (3.0, 1.0), (4.0, 0.8), (6.0, 0.0)):
        assert Katz96UVB.F(z) == pytest.approx(F, rel=1e-15)
        np.testing.assert_allclose(m.params_at(z)[PHOTO], F * unit, rtol=1e-15, atol=0)


def test_bad_redshifts():
    m = CoolingModel(0.76, uvb_from_name("treecool"), 0.0)
    for z in (-0.5, float("nan"), float("inf")):
        with pytest.raises((ConfigError, InputError), match="redshift"):
            m.params_at(z)


def test_params_at_is_cheap():
    m = CoolingModel(0.76, uvb_from_name("treecool"), 0.0, self_shielding="rahmati13")
    zs = np.linspace(0, 8, 2000)
    t0 = time.perf_counter()
    for z in zs:
        m.params_at(z)
    per_call = (time.perf_counter() - t0) / zs.size
    assert per_call < 2e-3  # measured 0.12 ms on the loaded 2-core machine; a run step is more
