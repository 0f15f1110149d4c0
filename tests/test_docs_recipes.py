"""The README's recipes work as written (issue 19): yt on each code's snapshots, the SPH
estimates' values argument, shell completion. About 10 s (yt's first import)."""

import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from hydrotools.errors import InputError
from hydrotools.io import open_snapshot
from hydrotools.post.estimates import SPHField
from tests.shared_data import shared_file

README = (Path(__file__).parents[1] / "README.md").read_text()


def test_the_readme_gives_the_recipes_tested_here():
    assert "yt.load(path, unit_base=open_snapshot(path).meta.units)" in README
    assert 'SPHField.from_particles(gas).sums(gas["InternalEnergy"].values)' in README
    assert 'eval "$(_HYDROTOOLS_COMPLETE=bash_source hydrotools)"' in README


@pytest.mark.parametrize("name", ["gadget4_sf_box_1Gyr.hdf5", "gadget4_cosmo_box_z1.hdf5"])
def test_yt_recipe_on_gadget_files(name):
    yt = pytest.importorskip("yt")
    yt.set_log_level(40)
    path = str(shared_file(name))
    ds = yt.load(path, unit_base=open_snapshot(path).meta.units)  # the README's line
    ours = float(open_snapshot(path).particles(0)["Masses"].sum())
    theirs = float(ds.all_data()["PartType0", "Masses"].sum().in_cgs())
    assert theirs == pytest.approx(ours, rel=1e-12)  # the same numbers, two unit conversions


def test_yt_recipe_on_swift_files():
    """SWIFT files carry their units and yt's SWIFT frontend takes no unit_base: the README
    says `yt.load(path)`. yt 4.4.3 under numpy >= 2.4 fails inside that frontend (it calls
    int() on the one-element Header/Dimension array); the README says so and points to our
    reader. This test fails as soon as the recipe works, so the README can be updated."""
    yt = pytest.importorskip("yt")
    yt.set_log_level(40)
    path = str(shared_file("swift_sedov16_t0.05.hdf5"))
    with pytest.raises(TypeError):
        yt.load(path, unit_base=open_snapshot(path).meta.units)  # the GADGET recipe: refused
    try:
        ds = yt.load(path)
    except TypeError as exc:
        assert "0-dimensional" in str(exc) or "scalar" in str(exc)
        assert "int() on the one-element Header/Dimension" in README
        return
    pytest.fail(f"yt now opens SWIFT files ({ds}); update the README's yt paragraph")


def test_sums_takes_values_not_a_name():
    n = 6
    g = (np.arange(n) + 0.5) / n
    pos = np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3)
    field = SPHField(pos, np.full(n**3, 0.45), np.full(n**3, 1.0 / n**3), np.ones(n**3), np.ones(3))
    with pytest.raises(InputError, match=r"not its name: sums\(gas\['Density'\].values\)"):
        field.sums("Density")
    with pytest.raises(InputError, match=r"one row per particle; got \(5,\)"):
        field.sums(np.ones(5))
    s = field.sums(values=np.full(n**3, 7.0))  # the keyword the README names
    assert s["gradient_phi1"].shape == (n**3, 1, 3)
    assert np.all(s["gradient_phi1"] == 0.0)  # difference form: zero for a constant, exactly


def test_shell_completion_as_documented():
    m = re.search(r'eval "\$\((_HYDROTOOLS_COMPLETE=bash_source) hydrotools\)"', README)
    key, value = m.group(1).split("=")
    env = {**os.environ, key: value}
    exe = Path(sys.executable).parent / "hydrotools"
    r = subprocess.run([exe], env=env, capture_output=True, text=True, check=False)
    assert r.returncode == 0 and "_hydrotools_completion()" in r.stdout
    env = {**env, key: "bash_complete", "COMP_WORDS": "hydrotools po", "COMP_CWORD": "1"}
    r = subprocess.run([exe], env=env, capture_output=True, text=True, check=False)
    assert r.stdout.split() == ["plain,post"]
