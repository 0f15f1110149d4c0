"""TreePM against the Ewald sum: pairs, a lattice, uniform and clustered sets, convergence.

Cost (wall, 2 cores at load 10-12, pytest's start included): 79 s from a cold numba cache
(the tree's kernels too), 28 s warm; two Ewald references on 100 targets of 32^3 particles,
shared by the tests through module fixtures, and 16 TreePM evaluations of those targets.
"""

import math

import numpy as np
import pytest

from hydrotools.errors import ConfigError, InputError
from hydrotools.gravity import Solver, accelerations, samples, treepm
from hydrotools.gravity.ewald import ewald_sum
from hydrotools.gravity.kernel import SPLINE_PER_PLUMMER, short_range

R_S = Solver().split_scale(1.0)  # 1.25 / 64 of the box


def _rel(a, ref):
    return np.linalg.norm(a - ref, axis=1) / np.linalg.norm(ref, axis=1)


@pytest.mark.parametrize(
    "direction",
    [(1, 0, 0), (1, 1, 0), (1, 1, 1), (0.48, -0.31, 0.82)],
    ids=["axis", "face-diagonal", "body-diagonal", "random"],
)
@pytest.mark.parametrize("r", [0.5 * R_S, R_S, 2 * R_S, 3 * R_S, 4 * R_S, 8 * R_S, 0.2, 0.45])
def test_pair_matches_ewald(direction, r):
    # the figure: 1e-3 (measured at most 3.7e-4 over 40 random pairs at 2-4 r_s, where
    # the mesh's anisotropy peaks). Separations between RCUT r_s = 4.5 r_s and ~7 r_s are left
    # out: there the cut short-range walk drops up to erfc-factor 1.8% of the pair's force
    e = np.asarray(direction, dtype=float)
    e /= np.linalg.norm(e)
    x0 = np.array([0.2137, 0.4311, 0.6071])
    pos = np.array([x0, np.mod(x0 + r * e, 1.0)])
    eps = 1e-5
    got = accelerations(pos, np.array([1.0, 2.0]), eps, box=1.0, method="treepm")
    ref_acc, ref_pot = ewald_sum(pos, np.array([1.0, 2.0]), SPLINE_PER_PLUMMER * eps, [0, 1], 1.0)
    assert _rel(got.acc, ref_acc).max() < 1e-3
    # potentials in the Ewald convention: the mesh's own-potential of a particle depends on
    # where it sits in its cell, 1e-4 of m / r_s at most (measured 5e-5)
    assert np.abs(got.pot - ref_pot).max() < 1e-4 * 2.0 / R_S


def test_uniform_lattice_feels_no_force():
    # a 16^3 lattice, commensurate with the 64^3 mesh and offset from its nodes: by symmetry no
    # particle feels a force; round-off of the force scale m / a^2 (measured 1.4e-14)
    k = 16
    g = (np.arange(k) + 0.37) / k
    pos = np.stack(np.meshgrid(g, g + 0.11 / k, g + 0.51 / k, indexing="ij"), -1).reshape(-1, 3)
    got = accelerations(pos, np.ones(k**3), 0.02 / k, box=1.0, method="treepm")
    assert np.abs(got.acc).max() < 1e-12 * k**2
    # and the potential is the simple cubic lattice's, 2.8372975 m / a (test_ewald), to the
    # mesh's 1e-4 of m / r_s once the short range is cut where its erfc is negligible (RCUT 7:
    # erfc(3.5) = 7e-7; at 4.5 the lattice's 12 second neighbours lie just beyond the cut and
    # their 1.5e-3 is missing: 0.3%)
    got = accelerations(pos, np.ones(k**3), 0.02 / k, box=1.0, method="treepm", rcut=7.0)
    assert np.abs(got.pot - 2.8372974794806 * k).max() < 1e-4 / R_S


@pytest.fixture(scope="module", params=["uniform", "clustered"])
def particle_set(request):
    rng = np.random.default_rng(21)
    n = 32**3
    pos, mass = getattr(samples, request.param)(n, rng)
    eps = 0.02 / 32  # 2% of the mean spacing
    targets = np.sort(rng.choice(n, 100, replace=False))
    ref_acc, ref_pot = ewald_sum(pos, mass, SPLINE_PER_PLUMMER * eps, targets, 1.0)
    return request.param, pos, mass, eps, targets, ref_acc, ref_pot


def _errors(particle_set, **settings):
    _, pos, mass, eps, targets, ref_acc, _ = particle_set
    got = accelerations(pos, mass, eps, box=1.0, method="treepm", targets=targets, **settings)
    return _rel(got.acc, ref_acc)


def test_force_errors_of_the_defaults(particle_set):
    # the targets for 32^3 uniform random and clustered sets: 50th / 99th percentile
    # <= 2e-3 / 1e-2 (measured 9.5e-4 / 5.1e-3 uniform, 1.8e-4 / 7.0e-4 clustered, where the
    # short range's cut at RCUT and the walk's theta 0.5 dominate); 100 targets, so the 99th
    # percentile is about the largest error
    err = _errors(particle_set)
    assert np.percentile(err, 50) <= 2e-3
    assert np.percentile(err, 99) <= 1e-2
    # CIC, the coarser window, does worse but within the figures (1.4e-3 / 6.9e-3 uniform,
    # 5.8e-4 / 2.4e-3 clustered)
    cic = _errors(particle_set, assignment="cic")
    assert np.percentile(cic, 50) <= 2e-3 and np.percentile(cic, 99) <= 1e-2


def test_potentials_follow_the_ewald_convention(particle_set):
    # the same zero-mean convention: what differs is the short range's cut (each particle
    # beyond r_cut loses erfc(RCUT / 2) = 1.5e-3 of its potential, whose mean is added back)
    # and the mesh's 1e-4 of m / r_s per particle; measured 5.4e-4 (uniform), 7.6e-5 (clustered)
    _, pos, mass, eps, targets, _, ref_pot = particle_set
    got = accelerations(pos, mass, eps, box=1.0, method="treepm", targets=targets)
    assert np.abs(got.pot - ref_pot).max() < 2e-3 * np.abs(ref_pot).max()


def _p(err):
    return np.percentile(err, [50, 99])


def test_errors_fall_with_cut_opening_angle_and_mesh(particle_set):
    # measured medians (uniform / clustered): rcut 3: 2.4e-2 / 8.6e-4; the defaults (rcut 4.5,
    # theta 0.5): 9.5e-4 / 1.8e-4; rcut 6: 1.6e-4 / 1.7e-4; rcut 6 and theta 0.3: 6.6e-5 / 4.9e-5
    default = _p(_errors(particle_set))
    assert np.all(_p(_errors(particle_set, rcut=3.0)) > 3.0 * default)
    wide = _p(_errors(particle_set, rcut=6.0))
    assert np.all(_p(_errors(particle_set, rcut=6.0, theta=0.3)) < 0.5 * np.minimum(wide, default))
    # with the short range tight, the mesh's error shows: a finer mesh at the same split scale
    # (r_s = 1.25 / 32 box: 1.25 then 2.5 cells) smooths its anisotropy away (4.6e-5 -> 1.4e-5
    # uniform, 3.2e-5 -> 9.8e-6 clustered)
    tight = {"theta": 0.2, "rcut": 6.0}
    coarse = _p(_errors(particle_set, mesh=32, asmth=1.25, **tight))
    fine = _p(_errors(particle_set, mesh=64, asmth=2.5, **tight))
    assert np.all(fine < 0.5 * coarse)


def test_bad_input():
    pos = np.full((4, 3), 0.5) + np.arange(4)[:, None] * 0.1
    with pytest.raises(InputError, match="treepm needs a periodic box"):
        accelerations(pos, np.ones(4), 0.01, method="treepm")
    with pytest.raises(ConfigError, match=r"gravity\.solver\.mesh"):
        accelerations(pos, np.ones(4), 0.01, box=1.0, method="treepm", mesh=8)
    with pytest.raises(ConfigError, match="mesh"):
        accelerations(pos, np.ones(4), 0.01, box=1.0, method="treepm", mesh=0)
    with pytest.raises(InputError, match="outside the periodic box"):
        accelerations(pos + 0.3, np.ones(4), 0.01, box=1.0, method="treepm")


@pytest.mark.parametrize("mesh", [45, 48])
def test_any_mesh_size(mesh):
    # scipy's FFTs take any size: an odd mesh (no Nyquist plane) and a non-power of two give
    # the same accuracy for a pair at 2 r_s (the 1e-3)
    r_s = Solver(mesh=mesh).split_scale(1.0)
    e = np.array([0.48, -0.31, 0.82]) / np.linalg.norm([0.48, -0.31, 0.82])
    pos = np.array([[0.3, 0.4, 0.5], [0.3, 0.4, 0.5] + 2.0 * r_s * e])
    got = accelerations(pos, np.ones(2), 1e-5, box=1.0, method="treepm", mesh=mesh)
    ref, _ = ewald_sum(pos, np.ones(2), SPLINE_PER_PLUMMER * 1e-5, [0, 1], 1.0)
    assert _rel(got.acc, ref).max() < 1e-3


@pytest.mark.parametrize("r", [5.0 * R_S, 6.0 * R_S])
def test_pair_beyond_the_cut_loses_the_erfc_factor(r):
    # GADGET's trade at RCUT 4.5: a partner beyond r_cut is felt through the mesh alone, which
    # lacks its short-range force factor erfc(x) + 2 x / sqrt(pi) exp(-x^2), x = r / 2 r_s
    # (1.1e-2 at 5 r_s, 2.4e-3 at 6 r_s); with the cut at 7 r_s the pair meets 1e-3 again
    e = np.array([0.48, -0.31, 0.82]) / np.linalg.norm([0.48, -0.31, 0.82])
    x0 = np.array([0.2137, 0.4311, 0.6071])
    pos = np.array([x0, x0 + r * e])
    ref, _ = ewald_sum(pos, np.ones(2), SPLINE_PER_PLUMMER * 1e-5, [0, 1], 1.0)
    got = accelerations(pos, np.ones(2), 1e-5, box=1.0, method="treepm")
    x = 0.5 * r / R_S
    dropped = math.erfc(x) + 2.0 * x / math.sqrt(math.pi) * math.exp(-x * x)
    # the mesh's own error (3.7e-4 at most) on top: within 20% of the dropped factor
    assert _rel(got.acc, ref).max() == pytest.approx(dropped, rel=0.2)
    wide = accelerations(pos, np.ones(2), 1e-5, box=1.0, method="treepm", rcut=7.0)
    assert _rel(wide.acc, ref).max() < 1e-3


def test_short_plus_long_is_both(monkeypatch):
    # GADGET's split time steps call the two parts apart: each part is the very array the
    # whole sums, so the accelerations add up bit for bit; the potentials' constants (the
    # short range's mean, the mesh's self-potential) are added in another order: round-off
    rng = np.random.default_rng(5)
    pos, mass = samples.clustered(2000, rng)
    targets = np.sort(rng.choice(2000, 50, replace=False))
    kw = {"box": 1.0, "method": "treepm", "targets": targets, "mesh": 32}
    both = accelerations(pos, mass, 1e-3, **kw)
    short = accelerations(pos, mass, 1e-3, part="short", **kw)
    long = accelerations(pos, mass, 1e-3, part="long", **kw)
    np.testing.assert_array_equal(short.acc + long.acc, both.acc)
    np.testing.assert_allclose(short.pot + long.pot, both.pot, rtol=1e-13)

    # each part computes only its own half: no mesh for the short range, no tree for the long
    def refuse(*args, **kwargs):
        raise AssertionError("computed the other part")

    monkeypatch.setattr(treepm, "long_range", refuse)
    np.testing.assert_array_equal(accelerations(pos, mass, 1e-3, part="short", **kw).acc, short.acc)
    monkeypatch.undo()
    monkeypatch.setattr(treepm, "short_range", refuse)
    np.testing.assert_array_equal(accelerations(pos, mass, 1e-3, part="long", **kw).acc, long.acc)


@pytest.mark.parametrize("r", [R_S, 2 * R_S, 8 * R_S, 0.3])
def test_long_range_alone_is_ewald_less_the_short_range(r):
    # the mesh's part alone is the periodic force less the erfc-truncated pair force of the
    # nearest image (kernel.short_range, uncut): to the mesh's own error, the pair test's 1e-3
    # of the whole force (measured 3.7e-4 at most at 2-4 r_s); its potential likewise is the
    # Ewald potential less the short range's, -m erfc(r / 2 r_s) / r plus its mean as cut
    # (treepm's background), to the mesh's 1e-4 of m / r_s
    e = np.array([0.48, -0.31, 0.82]) / np.linalg.norm([0.48, -0.31, 0.82])
    x0 = np.array([0.2137, 0.4311, 0.6071])
    pos = np.array([x0, np.mod(x0 + r * e, 1.0)])
    m = np.array([1.0, 2.0])
    h = SPLINE_PER_PLUMMER * 1e-5
    ref_acc, ref_pot = ewald_sum(pos, m, h, [0, 1], 1.0)
    ff, fw = short_range(r, R_S)
    d = np.array([-r * e, r * e])  # x_i - x_j of each particle's partner
    short_acc = -(m[::-1] * ff / r**3)[:, None] * d
    got = accelerations(pos, m, 1e-5, box=1.0, method="treepm", part="long")
    err = np.linalg.norm(got.acc - (ref_acc - short_acc), axis=1) / np.linalg.norm(ref_acc, axis=1)
    assert err.max() < 1e-3
    background = 4.0 * math.pi * treepm._truncated_mean(4.5 * R_S, R_S) * m.sum()
    short_pot = -m[::-1] * fw / r + background
    assert np.abs(got.pot - (ref_pot - short_pot)).max() < 1e-4 * 2.0 / R_S


def test_part_needs_treepm():
    pos = np.random.default_rng(0).uniform(size=(10, 3))
    with pytest.raises(InputError, match="splits TreePM"):
        accelerations(pos, np.ones(10), 0.01, method="tree", part="short")
    with pytest.raises(InputError, match="part must be one of"):
        accelerations(pos, np.ones(10), 0.01, box=1.0, method="treepm", part="mesh")
