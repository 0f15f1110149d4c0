"""The Barnes-Hut tree (open) and its periodic short-range mode against the direct sum.

Cost: 32^3 particles, forces compared on 600 random targets (direct: 2e7 pairs per set);
the tree walks those targets, or all 32^3 in two tests. About 40 s from a cold numba cache on a loaded
2-core machine, a few seconds warm.
"""

import itertools

import numba
import numpy as np
import pytest

from hydrotools.errors import InputError
from hydrotools.gravity import accelerations, samples, tree
from hydrotools.gravity.direct import direct_sum
from hydrotools.gravity.kernel import SPLINE_PER_PLUMMER, short_range

N = 32**3
EPS = 1e-3  # Plummer-equivalent softening: 1/30 of the mean spacing, ~ the densest core's
N_TARGETS = 600


@pytest.fixture(scope="module", params=["uniform", "clustered"])
def particles(request):
    rng = np.random.default_rng(14)
    pos, mass = getattr(samples, request.param)(N, rng)
    targets = np.sort(rng.choice(N, N_TARGETS, replace=False))
    h = np.full(N, SPLINE_PER_PLUMMER * EPS)
    acc = np.empty((N_TARGETS, 3))
    pot = np.empty(N_TARGETS)
    direct_sum(pos, mass, h, targets, 0.0, 0.0, acc, pot)
    return pos, mass, h, targets, acc, pot


def _errors(acc, ref):
    return np.linalg.norm(acc - ref, axis=1) / np.linalg.norm(ref, axis=1)


def test_accuracy_with_the_defaults(particles):
    pos, mass, _, targets, ref, ref_pot = particles
    # every particle a target: the grouped walk as a run uses it (the other tests' few targets
    # mostly walk alone)
    forces = accelerations(pos, mass, EPS, method="tree")
    forces = forces._replace(acc=forces.acc[targets], pot=forces.pot[targets])
    p50, p99 = np.percentile(_errors(forces.acc, ref), [50, 99])
    # the targets at the defaults (theta 0.5, quadrupoles); measured ~4e-4 / 2e-3
    assert p50 <= 2e-3 and p99 <= 1e-2, (p50, p99)
    # the potential is an integral of the force over the path from infinity: its error is
    # smaller (measured ~2e-5 / 1e-4); 1e-3 at the 99th percentile is a loose bound
    pot_err = np.abs(forces.pot - ref_pot) / np.abs(ref_pot)
    assert np.percentile(pot_err, 99) <= 1e-3


def test_errors_fall_as_theta_falls(particles):
    pos, mass, h, targets, ref, _ = particles
    p = [
        np.percentile(_errors(tree.tree_forces(pos, mass, h, targets, theta=t)[0], ref), [50, 99])
        for t in (0.9, 0.6, 0.4, 0.25)
    ]
    # the quadrupole truncation error goes as theta^3: each step here should cut it by
    # (0.6/0.9)^3 ~ 0.3 or more; a factor 1.5 at every step and both percentiles is a safe floor
    for coarse, fine in itertools.pairwise(p):
        assert np.all(fine * 1.5 < coarse), p


def test_relative_criterion_meets_its_tolerance(particles):
    pos, mass, h, targets, ref, _ = particles
    # the previous step's accelerations: a tight geometric walk (good to ~1e-4)
    old = tree.tree_forces(pos, mass, h, np.arange(N), theta=0.3)[0]
    prev = np.inf
    for alpha in (0.02, 0.005, 0.001):
        acc, _ = tree.tree_forces(pos, mass, h, targets, err_tol_force=alpha, old_acc=old)
        err = _errors(acc, ref)
        # each accepted node's error estimate is below alpha |a|, and the errors of the many
        # nodes partly cancel: the median total error is well below alpha, and the 99th
        # percentile stays below it (GADGET-2 paper, section 3.2, fig. 4, shows the same)
        p50, p99 = np.percentile(err, [50, 99])
        assert p50 <= 0.3 * alpha and p99 <= alpha, (alpha, p50, p99)
        assert p99 < prev
        prev = p99
    forces = accelerations(
        pos, mass, EPS, targets=targets, opening="relative", err_tol_force=0.005, old_acc=old
    )
    np.testing.assert_array_equal(
        forces.acc, tree.tree_forces(pos, mass, h, targets, err_tol_force=0.005, old_acc=old)[0]
    )


def _cluster(rng, centre, size, n=300):
    return centre + rng.normal(size=(n, 3)) * size * np.array([1.0, 0.5, 0.25])


@pytest.mark.parametrize("periodic", [False, True])
def test_distant_cluster_is_its_monopole_and_quadrupole(periodic):
    # a clump inside one octree cell of side 1/32 of the unit box, a test particle 0.14 away:
    # with theta = 0.5 the walk accepts that cell whole (l / r = 0.22), and its force must be
    # the analytic monopole + quadrupole of the clump, to round-off (1e-12)
    rng = np.random.default_rng(5)
    centre = 0.5 + 0.5 / 32
    clump = np.clip(_cluster(rng, centre, 0.0015), 0.5 + 1e-6, 0.5 + 1 / 32 - 1e-6)
    target = np.array([[centre + 0.1, centre - 0.08, centre + 0.06]])
    pos = np.vstack([clump, target])
    mass = np.concatenate([rng.uniform(1.0, 2.0, clump.shape[0]), [1.0]])
    h = np.full(pos.shape[0], 1e-5)
    mc = mass[:-1]
    m_tot = mc.sum()
    s = (mc[:, None] * clump).sum(axis=0) / m_tot
    d = clump - s
    S = np.einsum("i,ij,ik->jk", mc, d, d)
    r = target[0] - s
    R = np.linalg.norm(r)
    t = np.array([pos.shape[0] - 1])
    if periodic:
        # also the root cell is the unit box; the short-range kernel's derivatives D1..D3
        r_s = 0.05
        g, d1, d2, d3 = tree._erfc_derivatives(R, r_s)
        expected = m_tot * d1 * r + d2 * (S @ r + np.trace(S) * r / 2) + d3 * (r @ S @ r) * r / 2
        expected_pot = -(m_tot * g + 0.5 * (d1 * np.trace(S) + d2 * (r @ S @ r)))
        monopole = m_tot * d1 * r
        acc, pot = tree.short_range(pos, mass, h, t, 1.0, r_s, 0.3)
    else:
        Q = 3.0 * S - np.trace(S) * np.eye(3)
        expected = -m_tot * r / R**3 + Q @ r / R**5 - 2.5 * (r @ Q @ r) * r / R**7
        expected_pot = -(m_tot / R + 0.5 * (r @ Q @ r) / R**5)
        monopole = -m_tot * r / R**3
        acc, pot = tree.tree_forces(pos, mass, h, t)
    scale = np.linalg.norm(expected)
    np.testing.assert_allclose(acc[0], expected, rtol=0, atol=1e-12 * scale)
    assert pot[0] == pytest.approx(expected_pot, rel=1e-12)
    # and the quadrupole matters here (the test would notice its loss)
    assert np.linalg.norm(monopole - expected) > 1e-4 * scale


@pytest.mark.parametrize("r", [0.03, 0.1, 0.25])
def test_short_range_kernel_derivatives(r):
    # D1 = g'/r, D2 = D1'/r, D3 = D2'/r of g = erfc(r / 2 r_s) / r by central differences
    # (step 1e-6 r: truncation ~1e-12, round-off ~1e-10 relative): tolerance 1e-7
    r_s, d = 0.05, 1e-6 * r
    g, d1, d2, d3 = tree._erfc_derivatives(r, r_s)
    # the walk's erfc is kernel.erfc_exp's polynomial, 2.8e-13 from libm's at most
    assert g == pytest.approx(short_range(r, r_s)[1] / r, rel=1e-12)
    gp = [tree._erfc_derivatives(r + s * d, r_s) for s in (1, -1)]
    assert d1 == pytest.approx((gp[0][0] - gp[1][0]) / (2 * d) / r, rel=1e-7)
    assert d2 == pytest.approx((gp[0][1] - gp[1][1]) / (2 * d) / r, rel=1e-7)
    assert d3 == pytest.approx((gp[0][2] - gp[1][2]) / (2 * d) / r, rel=1e-7)


@pytest.fixture(scope="module", params=["uniform", "clustered"])
def periodic_set(request):
    rng = np.random.default_rng(41)
    pos, mass = getattr(samples, request.param)(N, rng)
    targets = np.sort(rng.choice(N, N_TARGETS, replace=False))
    h = np.full(N, SPLINE_PER_PLUMMER * EPS)
    r_s = 1.25 / 32  # ASMTH x box / PMGRID for a 32^3 mesh
    return pos, mass, h, targets, r_s


def test_short_range_against_the_minimum_image_direct_sum(periodic_set):
    pos, mass, h, targets, r_s = periodic_set
    ref = np.empty((targets.size, 3))
    ref_pot = np.empty(targets.size)
    direct_sum(pos, mass, h, targets, 1.0, r_s, ref, ref_pot)
    # r_cut = 0.3 box = 7.7 r_s: what lies beyond carries a force factor below 2e-6, so the
    # tree differs from the minimum-image sum by its multipole truncation alone. The
    # short-range force is a difference (Newton minus the mesh's part), smaller than either,
    # and its relative errors are larger than the open tree's; measured at theta 0.5: 8e-4 /
    # 5e-3 (uniform), 2e-4 / 6e-3 (clustered). The targets for the total force hold
    # for this part alone:
    acc, pot = tree.short_range(pos, mass, h, targets, 1.0, r_s, 0.3)
    p50, p99 = np.percentile(_errors(acc, ref), [50, 99])
    assert p50 <= 2e-3 and p99 <= 1e-2, (p50, p99)
    # potentials: measured 99th percentiles 7e-4 (uniform), 4e-3 (clustered: a few targets
    # whose short-range potential nearly cancels between clumps)
    assert np.percentile(np.abs(pot - ref_pot) / np.abs(ref_pot), 99) <= 1e-2
    # and the errors fall with theta, as in the open walk
    acc, _ = tree.short_range(pos, mass, h, targets, 1.0, r_s, 0.3, theta=0.25)
    assert np.percentile(_errors(acc, ref), 99) < 0.3 * p99


def test_short_range_with_the_default_cut_off(periodic_set):
    pos, mass, h, targets, r_s = periodic_set
    ref = np.empty((targets.size, 3))
    full = np.empty((targets.size, 3))
    pot = np.empty(targets.size)
    direct_sum(pos, mass, h, targets, 1.0, r_s, ref, pot)
    direct_sum(pos, mass, h, targets, 1.0, 0.0, full, pot)
    acc = tree.short_range(pos, mass, h, np.arange(N), 1.0, r_s, 4.5 * r_s)[0][targets]
    # RCUT = 4.5 drops every pair beyond r_cut, whose force factor is below 1.8e-2 (GADGET's
    # choice and its per-pair cut): an error of TreePM's total force, so measured against the
    # total's size, for which the minimum-image Newtonian sum stands in (it differs from the
    # periodic force by the box-scale mesh part only). Measured 2.2e-3 / 1.1e-2 (uniform),
    # 9e-5 / 8e-4 (clustered) on this 32^3 mesh's r_s: bounded at 1.5x. The targets
    # are TreePM's total force against Ewald (tests/gravity/test_treepm.py), where the random
    # parts of the dropped tails partly cancel against the mesh's
    err = np.linalg.norm(acc - ref, axis=1) / np.linalg.norm(full, axis=1)
    p50, p99 = np.percentile(err, [50, 99])
    assert p50 <= 3.3e-3 and p99 <= 1.7e-2, (p50, p99)


def test_tree_structure():
    rng = np.random.default_rng(7)
    pos, mass = samples.clustered(5000, rng)
    h = np.full(5000, 1e-3)
    t = tree.build(pos, mass, h)
    itab, node = t.itab, t.node
    leaves = itab[itab[:, 3] == 1]
    # every sorted slot lies in exactly one leaf, and leaves tile [0, N) in order
    assert leaves[0, 1] == 0 and leaves[-1, 2] == 5000
    np.testing.assert_array_equal(leaves[1:, 1], leaves[:-1, 2])
    assert np.all(leaves[:, 2] - leaves[:, 1] <= tree.LEAF_SIZE)
    assert node[0, 6] == pytest.approx(mass.sum(), rel=1e-14)
    np.testing.assert_allclose(node[0, 3:6], (mass[:, None] * pos).sum(0) / mass.sum(), rtol=1e-13)
    # each node's particles lie in its cube, and its quadrupole is traceless
    for k in range(0, itab.shape[0], 97):
        x = t.x[itab[k, 1] : itab[k, 2]]
        assert np.all(np.abs(x - node[k, :3]) <= 0.5 * node[k, 7] * (1 + 1e-12))
        assert abs(node[k, 9] + node[k, 10] + node[k, 11]) <= 1e-12 * node[k, 15] + 1e-300
    np.testing.assert_array_equal(t.x, pos[t.order])


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="needs 2 numba threads")
def test_same_bits_on_any_thread_count(particles):
    pos, mass, h, targets, _, _ = particles
    before = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        one = tree.tree_forces(pos, mass, h, targets)
        numba.set_num_threads(2)
        two = tree.tree_forces(pos, mass, h, targets)
    finally:
        numba.set_num_threads(before)
    np.testing.assert_array_equal(one[0], two[0])
    np.testing.assert_array_equal(one[1], two[1])


def test_tree_refuses_a_periodic_box():
    pos = np.random.default_rng(0).uniform(size=(10, 3))
    with pytest.raises(InputError, match="treepm"):
        accelerations(pos, np.ones(10), 0.01, box=1.0, method="tree")


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="needs 2 numba threads")
def test_short_range_same_bits_on_any_thread_count(periodic_set):
    pos, mass, h, targets, r_s = periodic_set
    before = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        one = tree.short_range(pos, mass, h, targets, 1.0, r_s, 4.5 * r_s)
        numba.set_num_threads(2)
        two = tree.short_range(pos, mass, h, targets, 1.0, r_s, 4.5 * r_s)
    finally:
        numba.set_num_threads(before)
    np.testing.assert_array_equal(one[0], two[0])
    np.testing.assert_array_equal(one[1], two[1])
