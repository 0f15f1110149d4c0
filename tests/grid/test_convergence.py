"""Convergence orders on smooth periodic waves, measured from four resolutions."""

import numpy as np
import pytest

from hydrotools.config import load_config
from hydrotools.errors import InputError
from hydrotools.grid.config import GridRunConfig
from hydrotools.grid.problems import sound_wave_state
from hydrotools.grid.simulation import run
from hydrotools.grid.solver import Scheme

CELLS = [32, 64, 128, 256]
CELLS_2D = [12, 24, 48, 96]  # below PARALLEL_MIN_CELLS: one thread, whatever the load


def l1(problem, n, recon, *extra):
    cfg = load_config(
        GridRunConfig,
        None,
        [
            f"problem={problem}",
            f"cells=[{n}]",
            "scheme.boundaries=[periodic]",
            f"scheme.reconstruction={recon}",
            "t_end=1.0",
            "n_outputs=1",
            *extra,
        ],
    )
    r = run(cfg)
    x = r.mesh.centres(0)
    w = cfg.wave
    if problem == "advection":  # one full crossing of the unit box at velocity 1
        exact = w.rho0 * (1 + w.amplitude * np.sin(2 * np.pi * (x - w.velocity * r.time)))
    else:
        exact = sound_wave_state(x, r.time, w.rho0, w.pressure, w.amplitude, cfg.scheme.gamma, 1.0)[
            0
        ]
    return float(np.mean(np.abs(r.fields()["rho"] - exact)))


def order(problem, recon, *extra):
    errors = [l1(problem, n, recon, *extra) for n in CELLS]
    return -np.polyfit(np.log(CELLS), np.log(errors), 1)[0], errors


# Limiters clip the extrema of the sine to first order in a few cells, which costs a little
# of the nominal order 2 (minmod, the most compressive, the most); the first-order scheme
# approaches 1 from below as the wave stops being damped away at the coarse end.
@pytest.mark.parametrize(
    ("recon", "lo", "hi"),
    [
        ("plm_mc", 1.9, 2.3),
        ("vanleer", 1.9, 2.3),
        ("minmod", 1.7, 2.2),
        ("ppm", 1.8, 2.3),
        ("constant", 0.85, 1.1),
    ],
)
def test_density_advection_order(recon, lo, hi):
    p, _ = order("advection", recon)
    assert lo <= p <= hi


@pytest.mark.parametrize(("recon", "lo", "hi"), [("plm_mc", 1.9, 2.3), ("constant", 0.9, 1.1)])
def test_sound_wave_order(recon, lo, hi):
    """A linear sound wave of relative amplitude 1e-6: the nonlinear steepening (~A^2) is far
    below the truncation errors, so the linear solution is exact to this accuracy."""
    p, _ = order("sound_wave", recon, "wave.amplitude=1e-6")
    assert lo <= p <= hi


def test_first_order_damping_matches_the_modified_equation():
    """Godunov's scheme on a wave moving at c with Courant number nu solves, to leading order,
    q_t + c q_x = D q_xx with D = c dx (1 - nu) / 2 (Toro 2009 §5.2 for the upwind scheme):
    the wave's amplitude falls by exp(-k^2 D t), and the mean |error| of a sine of amplitude
    A is (2/pi) A (1 - exp(-k^2 D t)) at leading order (dispersion is one order higher)."""
    n, A, nu = 256, 1e-6, 0.8
    c = np.sqrt(1.4)
    D = c * (1.0 / n) * (1 - nu) / 2
    expected = 2 / np.pi * A * (1 - np.exp(-((2 * np.pi) ** 2) * D * 1.0))
    got = l1("sound_wave", n, "constant", f"wave.amplitude={A}", f"scheme.cfl={nu}")
    assert got == pytest.approx(expected, rel=0.05)


@pytest.mark.parametrize(("splitting", "cfl"), [("strang", 0.8), ("unsplit", 0.4)])
def test_2d_diagonal_advection_is_second_order(splitting, cfl):
    """Density advected along the diagonal of the periodic square, so that both sweeps (or
    both directions of the unsplit step) carry it: second order (Strang's splitting error and
    the VL2 predictor are both O(dt^2))."""
    errors = []
    for n in CELLS_2D:
        cfg = load_config(
            GridRunConfig,
            None,
            [
                "problem=advection",
                "dim=2",
                f"cells=[{n},{n}]",
                "box=[1,1]",
                "scheme.boundaries=[periodic,periodic]",
                f"scheme.splitting={splitting}",
                f"scheme.cfl={cfl}",
                "t_end=0.5",
                "n_outputs=1",
            ],
        )
        r = run(cfg)
        x, y = r.mesh.centres(0)[:, None], r.mesh.centres(1)[None, :]
        exact = 1 + 0.2 * np.sin(2 * np.pi * (x + y - 2 * r.time))
        errors.append(float(np.mean(np.abs(r.fields()["rho"] - exact))))
    p = -np.polyfit(np.log(CELLS_2D), np.log(errors), 1)[0]
    assert 1.8 <= p <= 2.4, errors


def test_euler_update_needs_the_constant_reconstruction():
    with pytest.raises(InputError, match="plm_mc"):
        Scheme(reconstruction="plm_mc", integrator="euler")
