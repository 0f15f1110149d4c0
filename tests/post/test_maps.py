"""Projections, slices, profiles and phase diagrams against exact values and yt."""

import numpy as np
import pytest

from hydrotools.errors import InputError
from hydrotools.io import open_snapshot
from hydrotools.post.maps import (
    neighbour_smoothing_lengths,
    projected_kernel_table,
    sph_map,
    with_smoothing_lengths,
)
from hydrotools.post.profiles import phase_diagram, profile
from tests.post.helpers import lattice_snapshot


def test_projected_kernel_table():
    F = projected_kernel_table("cubic")
    s2 = np.linspace(0, 1, F.size)
    # F(0) = 2 int_0^1 W(t) dt = 2 (8/pi) (11/32 + 1/32) = 6/pi for the cubic spline
    assert F[0] == pytest.approx(6 / np.pi, rel=1e-12)
    assert F[-1] == 0.0
    # int F 2 pi s ds = pi int F d(s^2) = 1; the trapezoid rule on 4096 points in s^2 is good
    # to ~1e-7 (F has a kink at s = 1/2 and a (1 - s^2)^2 edge)
    assert np.pi * np.trapezoid(F, s2) == pytest.approx(1.0, rel=1e-6)
    Fw = projected_kernel_table("wendland_c2")
    assert np.pi * np.trapezoid(Fw, s2) == pytest.approx(1.0, rel=1e-6)


def test_column_density_against_yt(gadget4_path):
    """Our projection of GADGET-4's snapshot against yt's (its SPH projection, same kernel)."""
    yt = pytest.importorskip("yt")
    yt.set_log_level(40)
    snap = open_snapshot(gadget4_path)
    ours = sph_map(snap.particles(0), npix=64)["column_density"].values
    ds = yt.load(str(gadget4_path), unit_base=snap.meta.units)
    frb = ds.proj(("gas", "density"), "z").to_frb(ds.domain_width[0], (64, 64))
    theirs = np.asarray(frb["gas", "density"].to("g/cm**2").value).T  # yt's images are (y, x)
    # the bounds: 1% in the mean, 5% per resolved pixel (every pixel here: H >= 0.15
    # box > 10 pixels); measured 1e-5 and 1.2e-5 (both tabulate the same projected kernel)
    assert ours.mean() == pytest.approx(theirs.mean(), rel=0.01)
    np.testing.assert_allclose(ours, theirs, rtol=0.05)


def test_uniform_box_projects_to_rho_L(tmp_path):
    gas = open_snapshot(lattice_snapshot(tmp_path / "l.hdf5", n=16)).particles(0)
    m = sph_map(gas, npix=50, fields=("InternalEnergy",))
    # rho L = 1 g cm^-2 through the unit box; the lattice of columns samples the projected
    # kernel at lattice offsets from each pixel, off by its 2-D lattice-sum error (< 0.5%,
    # as the 3-D density sum at off-lattice points, test_estimates)
    np.testing.assert_allclose(m["column_density"].values, 1.0, rtol=5e-3)
    # total mass: pixels sample the columns finely (H = 8 pixels): 1e-3
    assert m["column_density"].values.sum() / 50**2 == pytest.approx(1.0, rel=1e-3)
    # the mass-weighted mean of a constant is that constant
    np.testing.assert_allclose(m["InternalEnergy"].values, 1.0, rtol=1e-12)
    s = sph_map(gas, npix=20, slice_at=0.37)
    # a slice is the density sum at off-lattice points: 1 to the lattice-sum error (< 0.5%)
    np.testing.assert_allclose(s["density"].values, 1.0, rtol=5e-3)
    assert s["density"].attrs["units"] == "g cm^-3"
    # on the box face the kernels reach across the periodic boundary (half would be lost)
    edge = sph_map(gas, npix=20, slice_at=0.0)
    np.testing.assert_allclose(edge["density"].values, 1.0, rtol=5e-3)


def test_unresolved_particles_keep_their_mass(tmp_path):
    # H = 1/64 of the box on a 4x4 map: no pixel centre within H, each column goes whole to
    # the particle's own pixel, so every pixel holds 1/16 of the mass exactly (round-off)
    path = lattice_snapshot(tmp_path / "l.hdf5", n=16)
    gas = open_snapshot(path).particles(0)
    gas["SmoothingLength"] = gas["SmoothingLength"] * 0 + 1 / 64
    m = sph_map(gas, npix=4)
    np.testing.assert_allclose(m["column_density"].values * (1 / 4) ** 2, 1 / 16, rtol=1e-12)


def test_map_of_a_sub_region_and_axis(gadget4_path):
    snap = open_snapshot(gadget4_path)
    gas = snap.particles(0)
    whole = sph_map(gas, npix=64, axis=0)
    # the central quarter, 32 pixels: the same pixels as the whole map's centre
    part = sph_map(gas, npix=32, axis=0, width=snap.meta.box_cm[0] / 2)
    np.testing.assert_allclose(
        part["column_density"].values, whole["column_density"].values[16:48, 16:48], rtol=1e-10
    )
    assert whole.attrs["axis"] == "x" and whole["x"].attrs["long_name"] == "y"
    # a map centred on the box corner sees the particles' periodic images: the whole map's
    # four corner quarters, put together
    corner = sph_map(gas, npix=32, axis=0, width=snap.meta.box_cm[0] / 2, center=np.zeros(3))
    rolled = np.roll(whole["column_density"].values, 16, axis=(0, 1))[:32, :32]
    np.testing.assert_allclose(corner["column_density"].values, rolled, rtol=1e-10)


def test_spherical_and_cylindrical_profiles(tmp_path):
    # uniform random particles, total mass 1 in the unit box: each shell's density is 1 with
    # Poisson scatter 1/sqrt(count); held to 5 sigma
    rng = np.random.default_rng(7)
    n = 200_000
    path = lattice_snapshot(tmp_path / "l.hdf5", n=8)
    gas = open_snapshot(path).particles(0).load()
    import xarray as xr

    gas = xr.Dataset(
        {
            "Coordinates": (("particle", "axis"), rng.random((n, 3)), gas["Coordinates"].attrs),
            "Masses": ("particle", np.full(n, 1 / n), gas["Masses"].attrs),
            "InternalEnergy": ("particle", np.full(n, 3.0), gas["InternalEnergy"].attrs),
        },
        attrs=gas.attrs,
    )
    p = profile(gas, fields=("InternalEnergy",), bins=10, r_max=0.5, chunk_size=30_000)
    sig = 1 / np.sqrt(p["count"].values)
    assert np.all(np.abs(p["density"].values - 1) < 5 * sig)
    np.testing.assert_allclose(p["InternalEnergy"].values, 3.0, rtol=1e-12)
    c = profile(gas, bins=10, r_max=0.5, cylinder_axis=2)
    # a column of height 1 and rho = 1: surface density 1 g cm^-2
    assert np.all(np.abs(c["surface_density"].values - 1) < 5 / np.sqrt(c["count"].values))
    # half the height holds half the mass: binomial scatter 0.13% of 157k particles, 1% bound
    half = profile(gas, bins=10, r_max=0.5, cylinder_axis=2, height=0.5)
    assert float(half["mass"].sum()) == pytest.approx(0.5 * float(c["mass"].sum()), rel=0.01)
    # periodic minimum image: a centre at the corner sees the same uniform gas
    corner = profile(gas, bins=5, r_max=0.5, center=np.zeros(3))
    assert np.all(np.abs(corner["density"].values - 1) < 5 / np.sqrt(corner["count"].values))


def test_phase_diagram_bins():
    rho = np.array([1e-24, 1e-24, 1e-22])
    T = np.array([1e4, 1e4, 1e6])
    m = np.array([1.0, 2.0, 5.0])
    ds = phase_diagram(rho, T, m, rho_range=(1e-25, 1e-21), T_range=(1e3, 1e7), bins=4)
    # log rho bins of 1 dex from -25, log T bins of 1 dex from 3
    assert ds["mass"].values[1, 1] == 3.0 and ds["mass"].values[3, 3] == 5.0
    assert ds["mass_fraction"].values.sum() == pytest.approx(1.0)
    with pytest.raises(InputError, match="T must be finite and > 0"):
        phase_diagram(rho, np.array([1e4, 0, 1]), m)


def test_map_needs_smoothing_lengths(gadget4_path):
    stars = open_snapshot(gadget4_path).particles(4)
    with pytest.raises(
        InputError, match=r"gadget4_sf_box_1Gyr\.hdf5: a map needs PartType4/SmoothingLength"
    ):
        sph_map(stars)


def test_chunked_streaming_gives_the_same_map(gadget4_path):
    # larger-than-memory snapshots are mapped chunk by chunk; the sums only change order
    gas = open_snapshot(gadget4_path).particles(0, chunk_size=100)
    a = sph_map(gas, npix=32, fields=("InternalEnergy",))
    b = sph_map(gas, npix=32, fields=("InternalEnergy",), chunk_size=97)
    for name in a.data_vars:
        np.testing.assert_allclose(b[name].values, a[name].values, rtol=1e-12)


def test_generated_smoothing_lengths_on_a_lattice():
    """On a cubic lattice of spacing d the nearest shells hold 6 (d), 12 (sqrt 2 d), 8
    (sqrt 3 d) and 6 (2 d) particles: N = 6 gives H = d and N = 32 exactly 2 d, for every
    particle of a periodic lattice, also when positions lie outside the box (wrapped)."""
    n, d = 6, 0.25
    g = (np.arange(n) + 0.5) * d
    pos = np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3)
    pos[::7, 1] -= n * d  # an image of the same lattice
    box = np.full(3, n * d)
    for N, H in ((6, d), (18, np.sqrt(2) * d), (26, np.sqrt(3) * d), (32, 2 * d)):
        np.testing.assert_allclose(neighbour_smoothing_lengths(pos, box, True, N), H, rtol=1e-12)
    # open box: a corner particle has 3 neighbours at d, an inner one 6
    pos[::7, 1] += n * d
    H = neighbour_smoothing_lengths(pos, box, False, 3)
    assert H[0] == pytest.approx(d, rel=1e-12)
    with pytest.raises(InputError, match="needs at least one neighbour"):
        neighbour_smoothing_lengths(pos[:1], box, True)


def test_stars_get_smoothing_lengths_and_keep_their_mass(gadget4_path):
    stars = with_smoothing_lengths(open_snapshot(gadget4_path).particles(4))
    assert "32 nearest particles of type 4 (periodic)" in stars.attrs["smoothing_length"]
    assert stars["SmoothingLength"].attrs["units"] == "cm"
    m = sph_map(stars, npix=64)
    box = np.asarray(stars.attrs["box_cm"])
    pix = box[0] / 64
    # a projection of the whole periodic box keeps the mass (kernel table: 1e-6, the
    # deposit's pixel sampling of kernels >= 2 pixels wide: 1e-3, as for the gas)
    total = float(stars["Masses"].sum())
    assert float(m["column_density"].sum()) * pix**2 == pytest.approx(total, rel=1e-3)
    assert "smoothing_length" in m.attrs
