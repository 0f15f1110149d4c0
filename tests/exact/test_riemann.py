"""Exact Riemann solver against Toro's Table 4.2 and the conservation laws it must obey."""

import numpy as np
import pytest

from hydrotools.errors import InputError
from hydrotools.exact import VacuumError, solve_riemann

# REFERENCES.md / Toro (2009) Table 4.2: left, right, p*, u*, rho*_L, rho*_R (gamma = 1.4)
TORO = [
    ((1, 0, 1), (0.125, 0, 0.1), 0.30313, 0.92745, 0.42632, 0.26557),
    ((1, -2, 0.4), (1, 2, 0.4), 0.00189, 0.00000, 0.02185, 0.02185),
    ((1, 0, 1000), (1, 0, 0.01), 460.894, 19.5975, 0.57506, 5.99924),
    ((1, 0, 0.01), (1, 0, 100), 46.0950, -6.19633, 5.99242, 0.57511),
    ((5.99924, 19.5975, 460.894), (5.99242, -6.19633, 46.0950), 1691.64, 8.68975, 14.2823, 31.0426),
]


@pytest.mark.parametrize(("left", "right", "p", "u", "rl", "rr"), TORO)
def test_toro_table_4_2(left, right, p, u, rl, rr):
    s = solve_riemann(left, right, 1.4)
    # Toro prints 5-6 significant figures (and test 5's inputs are themselves rounded): 1e-4
    # relative, with an absolute floor for the printed zeros and 3-figure values of test 2
    assert s.p_star == pytest.approx(p, rel=1e-4, abs=6e-6)
    assert s.u_star == pytest.approx(u, rel=1e-4, abs=1e-5)
    assert s.rho_star_L == pytest.approx(rl, rel=1e-4, abs=6e-6)
    assert s.rho_star_R == pytest.approx(rr, rel=1e-4, abs=6e-6)


def test_sod_gamma_five_thirds():
    s = solve_riemann((1, 0, 1), (0.125, 0, 0.1), 5 / 3)
    assert s.p_star == pytest.approx(0.29395, rel=2e-5)
    assert s.u_star == pytest.approx(0.84119, rel=2e-5)
    assert s.rho_star_L == pytest.approx(0.47969, rel=2e-5)
    assert s.rho_star_R == pytest.approx(0.22981, rel=2e-5)
    assert s.wave_speeds()["shock_R"] == pytest.approx(1.84447, rel=2e-5)
    assert 1.0 + 0.2 * s.wave_speeds()["shock_R"] == pytest.approx(1.36889, abs=1e-5)


@pytest.mark.parametrize(("left", "right", "p", "u", "rl", "rr"), TORO)
def test_sampled_solution_conserves_mass_momentum_energy(left, right, p, u, rl, rr):
    """Integrals over [-X, X] change only by the boundary fluxes of the undisturbed states."""
    g = 1.4
    s = solve_riemann(left, right, g)
    t = 0.01
    speeds = [abs(v) for v in s.wave_speeds().values()]
    X = 1.2 * max(speeds) * t
    x = np.linspace(-X, X, 400_001)
    rho, vel, P = s.sample(x / t)

    def cons(r, v, pr):
        return np.array([r, r * v, pr / (g - 1) + 0.5 * r * v * v])

    def flux(r, v, pr):
        E = pr / (g - 1) + 0.5 * r * v * v
        return np.array([r * v, r * v * v + pr, (E + pr) * v])

    Lq, Rq = np.array(left, float), np.array(right, float)
    initial = X * (cons(*Lq) + cons(*Rq))
    expected = initial + t * (flux(*Lq) - flux(*Rq))
    got = np.trapezoid(cons(rho, vel, P), x, axis=1)
    scale = np.abs(initial) + np.abs(t * flux(*Lq)) + np.abs(t * flux(*Rq))
    # trapezoid over 4e5 cells with a few discontinuities: error ~ jump x dx ~ 1e-5 relative
    np.testing.assert_array_less(np.abs(got - expected), 2e-5 * scale)


def test_sampling_limits():
    s = solve_riemann((1, 0, 1), (0.125, 0, 0.1), 1.4)
    rho, u, p = s.sample(np.array([-1e3, 1e3, s.u_star - 1e-9, s.u_star + 1e-9]))
    assert (rho[0], u[0], p[0]) == (1.0, 0.0, 1.0)
    assert (rho[1], u[1], p[1]) == (0.125, 0.0, 0.1)
    assert rho[2] == pytest.approx(s.rho_star_L) and rho[3] == pytest.approx(s.rho_star_R)
    # the rarefaction fan joins its head and tail continuously
    ws = s.wave_speeds()
    r, _, _ = s.sample(np.array([ws["head_L"] + 1e-9, ws["tail_L"] - 1e-9]))
    assert r[0] == pytest.approx(1.0, rel=1e-8) and r[1] == pytest.approx(s.rho_star_L, rel=1e-8)


def test_vacuum_is_reported():
    with pytest.raises(VacuumError, match="vacuum"):
        solve_riemann((1, -20, 1), (1, 20, 1), 1.4)


@pytest.mark.parametrize(
    ("left", "right", "gamma", "match"),
    [
        ((0, 0, 1), (1, 0, 1), 1.4, "rho > 0"),
        ((1, 0, -1), (1, 0, 1), 1.4, "p > 0"),
        ((1, np.nan, 1), (1, 0, 1), 1.4, "finite"),
        ((1, 0, 1), (1, 0, 1), 1.0, "gamma"),
    ],
)
def test_bad_states(left, right, gamma, match):
    with pytest.raises(InputError, match=match):
        solve_riemann(left, right, gamma)
