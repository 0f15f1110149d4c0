"""The Gresho-Chan vortex: its pressure balances the centrifugal force."""

import numpy as np
import pytest

from hydrotools.exact import gresho_state


def test_pressure_gradient_balances_the_centrifugal_force():
    """dP/dr = rho v_phi^2 / r (rho = 1) everywhere, checked by centred differences (error
    O(dr^2) ~ 1e-9 of the force away from the kinks at r = 0.2 and 0.4)."""
    r = np.linspace(0.01, 0.6, 5901)
    dr = 1e-5
    v, _ = gresho_state(r)
    dP = (gresho_state(r + dr)[1] - gresho_state(r - dr)[1]) / (2 * dr)
    smooth = (np.abs(r - 0.2) > 2 * dr) & (np.abs(r - 0.4) > 2 * dr)
    np.testing.assert_allclose(dP[smooth], (v * v / r)[smooth], rtol=0, atol=1e-7)


def test_velocity_and_pressure_are_continuous():
    for r0 in (0.2, 0.4):
        lo, hi = gresho_state(np.array([r0 - 1e-12, r0 + 1e-12]))
        assert lo[0] == pytest.approx(lo[1], abs=1e-10)
        assert hi[0] == pytest.approx(hi[1], abs=1e-10)
    v, P = gresho_state(np.array([0.0, 0.2, 1.0]))
    assert v.tolist() == pytest.approx([0.0, 1.0, 0.0])
    assert P[0] == 5.0 and P[2] == pytest.approx(3 + 4 * np.log(2.0), rel=1e-15)
