"""SPH estimates on a lattice and a glass against analytic values (the seed's Derivatives).

The lattice uses H = 2.6475 spacings (77.7 neighbours): there the cubic spline's lattice sum
sum_b V_b d_x^2 (dW/dr) / r_b equals its continuum value -1 to 9e-6 (computed from the kernel:
on other H / spacing ratios the sum misses by up to a few 1e-3, a floor that does not shrink
with resolution and would hide the h^2 term).
"""

import numpy as np
import pytest
from scipy.integrate import quad

from hydrotools.errors import InputError
from hydrotools.post.estimates import SPHField, curl, density_sum, divergence
from hydrotools.sph.ics import cubic_lattice
from hydrotools.sph.kernels import CUBIC, evaluate

ETA = 2.6475
K = 2 * np.pi  # one wavelength across the unit box


def lattice(n, periodic=True):
    pos = cubic_lattice((n, n, n), (0, 0, 0), (1, 1, 1))
    N = len(pos)
    return SPHField(
        pos, np.full(N, ETA / n), np.full(N, 1 / N), np.ones(N), np.ones(3), periodic=periodic
    )


def smoothing_factor(k, H):
    """Fourier transform W^(k) of the 3-D cubic spline of support H: the continuum SPH limit
    of every difference-form estimate of a plane wave is W^(k) times the exact derivative."""

    def w(r):
        return evaluate(CUBIC, 3, np.array([r]), H)[0][0]

    return quad(lambda r: w(r) * np.sinc(k * r / np.pi) * 4 * np.pi * r * r, 0, H, limit=200)[0]


def laplacian_factor(k, H):
    """Continuum limit of the seed's Laplacian for a plane wave, as a fraction of -k^2 f:
    -2 / k^2 int (1 - sin(kr)/(kr)) (dW/dr) / r d^3r (-> 1 as kH -> 0)."""

    def dw(r):
        return evaluate(CUBIC, 3, np.array([r]), H)[1][0]

    integrand = lambda r: (1 - np.sinc(k * r / np.pi)) * dw(r) * 4 * np.pi * r
    return -2 / k**2 * quad(integrand, 0, H, limit=200)[0]


def wave(pos):
    x, y = pos[:, 0], pos[:, 1]
    f = np.sin(K * x) * np.cos(K * y)
    grad = np.stack([K * np.cos(K * x) * np.cos(K * y), -K * np.sin(K * x) * np.sin(K * y)], 1)
    return f, grad


def rms(a):
    return float(np.sqrt(np.mean(np.square(a))))


def test_difference_form_errors_shrink_as_h_squared():
    resolutions = (16, 24, 32, 48)
    errors = {"gradient_phi1": [], "gradient_phirho": [], "laplacian": []}
    for n in resolutions:
        field = lattice(n)
        f, grad = wave(field.pos)
        s = field.sums(f)
        errors["gradient_phi1"].append(rms(s["gradient_phi1"][:, 0, :2] - grad) / K)
        errors["gradient_phirho"].append(rms(s["gradient_phirho"][:, 0, :2] - grad) / K)
        errors["laplacian"].append(rms(s["laplacian"][:, 0] + 2 * K * K * f) / K**2)
    H = ETA / np.array(resolutions)
    for name, err in errors.items():
        order = np.diff(np.log(err)) / np.diff(np.log(H))
        # the error is c (kH)^2 + O((kH)^4): the local order climbs to 2 from below as kH
        # falls (measured 1.90, 1.95, 1.97, 1.99 for kH = 1.04 ... 0.35)
        assert np.all((order > 1.85) & (order < 2.05)), (name, order)
        assert order[-1] > 1.95, (name, order)


def test_difference_forms_are_the_smoothed_derivative():
    # continuum limit of grad_1 A = W^(k) grad A for a plane wave; on this lattice the sums
    # reproduce it to the 9e-6 lattice-moment error plus the lattice error of the higher
    # moments, O((k H)^2) x 1e-3 (measured 1.6e-4 relative): held to 3e-4
    n = 32
    field = lattice(n)
    f, grad = wave(field.pos)
    s = field.sums(f)
    factor = smoothing_factor(np.sqrt(2) * K, ETA / n)  # sin kx cos ky: |k| = sqrt(2) K
    np.testing.assert_allclose(s["gradient_phi1"][:, 0, :2], factor * grad, atol=3e-4 * K)
    lap = laplacian_factor(np.sqrt(2) * K, ETA / n) * (-2 * K * K * f)
    np.testing.assert_allclose(s["laplacian"][:, 0], lap, atol=3e-4 * K * K)
    # uniform density: the Phi = rho form is the Phi = 1 form (round-off)
    np.testing.assert_allclose(s["gradient_phirho"], s["gradient_phi1"], atol=1e-12 * K)


def test_divergence_and_curl():
    n = 24
    field = lattice(n)
    x, y, z = field.pos.T
    factor = smoothing_factor(K, ETA / n)
    swirl = np.stack([np.sin(K * y), np.sin(K * z), np.sin(K * x)], 1)
    g = field.sums(swirl)["gradient_phi1"]
    expected_curl = -K * np.stack([np.cos(K * z), np.cos(K * x), np.cos(K * y)], 1)
    # the lattice error of the higher moments is larger at this coarser lattice (measured
    # 4.2e-4 relative): held to 1e-3
    np.testing.assert_allclose(curl(g), factor * expected_curl, atol=1e-3 * K)
    # divergence-free by symmetry of the lattice sum: round-off
    np.testing.assert_allclose(divergence(g), 0.0, atol=1e-11 * K)
    source = np.stack([np.sin(K * x), np.sin(K * y), np.sin(K * z)], 1)
    g = field.sums(source)["gradient_phirho"]
    expected_div = K * (np.cos(K * x) + np.cos(K * y) + np.cos(K * z))
    np.testing.assert_allclose(divergence(g), factor * expected_div, atol=1e-3 * 3 * K)
    np.testing.assert_allclose(curl(g), 0.0, atol=1e-11 * K)


def test_laplacian_of_a_quadratic_field():
    # lap (x^2 + 2 y^2 + 3 z^2) = 12. On a lattice the odd moments cancel and the even one is
    # 2 sum_i A_ii (-sum_b V_b d_i^2 W'/r) = 12 (1 + eps), eps = 9e-6 here: 1e-4 relative.
    n = 24
    field = lattice(n, periodic=False)
    x, y, z = field.pos.T
    s = field.sums(x**2 + 2 * y**2 + 3 * z**2)
    H = ETA / n
    inside = np.all((field.pos > H) & (field.pos < 1 - H), axis=1)  # full kernels only
    assert inside.sum() > 1000
    np.testing.assert_allclose(s["laplacian"][inside, 0], 12.0, rtol=1e-4)


def test_constant_fields(glass):
    for field in (lattice(16), glass):
        s = field.sums(np.full(len(field.pos), 7.0))
        # every term of the difference forms is (A_b - A_a) = 0 exactly
        assert np.all(s["gradient_phi1"] == 0) and np.all(s["gradient_phirho"] == 0)
        assert np.all(s["laplacian"] == 0)
    # the plain gradient of a constant is 7 x (SPH estimate of grad 1) = 7 sum_b V_b grad W:
    # zero by symmetry on a lattice (round-off) ...
    s = lattice(16).sums(np.full(16**3, 7.0))
    assert np.abs(s["gradient_plain"]).max() < 1e-11 * 7 * 16
    # ... but not on a glass, where the neighbours are not arranged symmetrically: its size is
    # the particle noise, RMS 0.022 A / H on 12^3, 16^3 and 24^3 glasses (48 neighbours), so it
    # grows as 1/H at a fixed neighbour number; it is the floor the difference forms remove
    s = glass.sums(np.full(len(glass.pos), 7.0))
    noise = rms(s["gradient_plain"]) * np.median(glass.H) / 7.0
    assert 0.01 < noise < 0.05


def test_difference_forms_ignore_an_added_constant(glass):
    f, grad = wave(glass.pos)
    a = glass.sums(f)
    b = glass.sums(f + 100.0)
    for name in ("gradient_phi1", "gradient_phirho", "laplacian"):
        # the sums see only A_b - A_a, up to the round-off of 100 + f (1e-14 relative)
        np.testing.assert_allclose(b[name], a[name], atol=1e-10 * K * K, err_msg=name)
    plain_a = rms(a["gradient_plain"][:, 0, :2] - grad)
    plain_b = rms(b["gradient_plain"][:, 0, :2] - grad)
    diff = rms(a["gradient_phi1"][:, 0, :2] - grad)
    # the plain form picks up 100 x its constant-field noise (0.1 / H each), the difference
    # forms do not: their error on this glass (particle noise + smoothing) is below 0.1 K
    assert plain_b > 10 * plain_a and diff < 0.1 * K


def test_estimates_at_points():
    n = 24
    field = lattice(n)
    f, _ = wave(field.pos)
    # at the particles themselves a scatter with equal H is the gather (same kernel values);
    # the difference forms differ there: at points A_a is the interpolant, not f_a
    at = field.sums(f, points=field.pos)
    own = field.sums(f)
    for name in ("density", "interpolant", "gradient_plain"):
        np.testing.assert_allclose(at[name], own[name], atol=1e-11 * K * K, err_msg=name)
    rng = np.random.default_rng(4)
    pts = rng.random((500, 3))
    s = field.sums(f, points=pts)
    fp, gp = wave(pts)
    factor = smoothing_factor(np.sqrt(2) * K, ETA / n)
    # at points off the lattice the kernel is not sampled at lattice offsets: the density sum
    # there misses 1 by the lattice-sum error (measured < 0.5%), so the interpolant and the
    # interpolant (which carries that normalisation) is held to 1%; the kernel gradient is
    # sampled more coarsely still (measured max error 1.35% of K): the gradient to 2%
    np.testing.assert_allclose(s["density"], 1.0, rtol=5e-3)
    np.testing.assert_allclose(s["interpolant"][:, 0], factor * fp, atol=0.01)
    np.testing.assert_allclose(s["gradient_phirho"][:, 0, :2], factor * gp, atol=0.02 * K)


def test_density_sum_of_a_lattice():
    # seed, Discretization: rho = sum m W; on this lattice the sum is 1 to the kernel's lattice
    # zeroth moment, sum_b W(d_b) / n^3 = 1 - 2.76e-3 for H = 2.6475 spacings (from the kernel)
    n = 16
    pos = cubic_lattice((n, n, n), (0, 0, 0), (1, 1, 1))
    d = np.arange(-3, 4)
    offsets = np.stack(np.meshgrid(d, d, d, indexing="ij"), -1).reshape(-1, 3)
    W = evaluate(CUBIC, 3, np.linalg.norm(offsets, axis=1).astype(float), ETA)[0]
    rho = density_sum(pos, np.full(n**3, ETA / n), np.full(n**3, 1 / n**3), np.ones(3))
    np.testing.assert_allclose(rho, W.sum(), rtol=1e-12)


def test_bad_inputs():
    pos = np.zeros((4, 3))
    with pytest.raises(InputError, match="H has shape"):
        SPHField(pos, np.ones(3), np.ones(4), np.ones(4), np.ones(3))
    with pytest.raises(InputError, match="rho must be finite and > 0"):
        SPHField(pos, np.full(4, 0.1), np.ones(4), np.zeros(4), np.ones(3))
    with pytest.raises(InputError, match="half the periodic box"):
        SPHField(pos, np.full(4, 0.6), np.ones(4), np.ones(4), np.ones(3))


def test_density_sum_reproduces_swift_and_gadget4(swift_path, gadget4_path):
    """The smoothing-length convention checked against the codes' own densities."""
    from hydrotools.io import open_snapshot

    gas = open_snapshot(swift_path).particles(0)
    field = SPHField.from_particles(gas, rho=None)  # H = SWIFT's kernel gamma x h
    # SWIFT's density sum with its h and our cubic spline of support H: the same numbers to
    # its float32 storage and h tolerance (measured 1.8e-6)
    np.testing.assert_allclose(field.rho, gas["Density"].values, rtol=1e-5)
    gas = open_snapshot(gadget4_path).particles(0)
    ours = SPHField.from_particles(gas, rho=None).rho
    theirs = gas["Density"].values
    rel = ours / theirs - 1
    # GADGET-4 turns gas into stars after its density loop: particles that lost a neighbour
    # that way have a smaller sum now (176 of 1262, never a larger one); the others agree to
    # float32 (measured 86% within 1e-5)
    assert np.all(rel < 1e-5) and np.mean(np.abs(rel) < 1e-5) > 0.8


@pytest.mark.slow
def test_glass_errors_shrink_more_slowly():
    """On glasses at a fixed neighbour number the disorder error does not shrink with H."""
    from hydrotools.sph.config import SchemeConfig
    from hydrotools.sph.ics import make_glass
    from hydrotools.sph.particles import SPHParams

    H, err = [], []
    for n in (12, 16, 24):
        p = make_glass(n, SPHParams(dim=3, scheme=SchemeConfig(n_ngb=48.0)), steps=150, seed=3)
        field = SPHField(p.pos, p.H, p.mass, p.rho, np.ones(3))
        f, grad = wave(field.pos)
        err.append(rms(field.sums(f)["gradient_phi1"][:, 0, :2] - grad) / K)
        H.append(np.median(p.H))
    order = np.diff(np.log(err)) / np.diff(np.log(H))
    # smoothing error c (kH)^2 plus a disorder floor: the local order falls from about 1.5
    # towards 1 and below as the floor takes over (measured 1.49, 1.09)
    assert np.all((order > 0.7) & (order < 1.9)) and order[1] < order[0], order
