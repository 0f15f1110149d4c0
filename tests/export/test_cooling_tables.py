"""Cooling tables for production codes: SWIFT's EAGLE format read back by an independent
reader written to SWIFT's specification (``eagle_reader.py``) against our own Katz96 net
cooling, and GADGET-4's TREECOOL against the background it encodes.

Cost: two EAGLE exports (51 files of 7 x 176 x 41 equilibria each), about 10 s each with a warm
numba cache (20 s under load).
"""

from __future__ import annotations

import numpy as np
from click.testing import CliRunner

from hydrotools.cli import main
from hydrotools.cooling import CoolingModel, uvb_from_name
from hydrotools.cooling.tables import build_table
from hydrotools.cooling.uvb import read_treecool
from hydrotools.io import write_dataset
from tests.export.eagle_reader import EagleTables


def _table_file(tmp_path, uvb: str):
    """A small `hydrotools cooling table` file: the export reads only its model (X, UVB)."""
    ds = build_table(0.76, uvb_from_name(uvb), [0.0], np.array([1e-2, 1.0]), np.array([1e4, 1e6]))
    return write_dataset(ds, tmp_path / f"table_{uvb}.nc", parameters={})


def _export(tmp_path, uvb: str):
    out = tmp_path / f"eagle_{uvb}"
    r = CliRunner().invoke(
        main,
        [
            "export",
            "cooling-table",
            str(_table_file(tmp_path, uvb)),
            "--format",
            "swift-eagle",
            "-o",
            str(out),
        ],
    )
    assert r.exit_code == 0, r.output
    return EagleTables(out)


def _errors(tables, model, z, nH_range, logT_range, n=300, seed=1):
    rng = np.random.default_rng(seed)
    nH = 10.0 ** rng.uniform(*nH_range, n)
    T = 10.0 ** rng.uniform(*logT_range, n)
    u = model.internal_energy(nH, T)
    ours = model.net_cooling(nH, T) / nH**2
    ch = model.channels(nH, T)
    scale = (ch["cooling"] + ch["heating"]) / nH**2
    looked_up = [tables.net_cooling(z, a, b, 0.24) for a, b in zip(nH, u, strict=True)]
    theirs, T_theirs = np.array(looked_up).T
    # relative to |cooling| + |heating|: Lambda_net itself crosses zero where gas is in
    # photo-heating equilibrium
    return np.abs(theirs - ours) / scale, np.abs(T_theirs / T - 1)


def test_eagle_tables_reproduce_katz96_without_uvb(tmp_path):
    tables = _export(tmp_path, "none")
    model = CoolingModel(0.76)
    # within 1% where the format's grid resolves Katz96 (0.04 dex in T, 0.25 dex in n_H):
    # T >= 1e5 K at n_H >= 1e-3 (measured max 0.5%); below 1e-3 cm^-3 the Compton term
    # (Lambda / n_H^2 ~ 1/n_H, linear interpolation over 0.25 dex) reaches 4%, and at
    # 2e4-1e5 K the steep excitation rise 2% (both measured; the README states them)
    err, errT = _errors(tables, model, 0.0, (-3.0, 2.0), (5.0, 8.9))
    assert err.max() < 0.01
    assert errT.max() < 2e-3  # T(u) interpolated in log u on the same grid
    err, _ = _errors(tables, model, 0.0, (-6.0, 2.0), (4.3, 5.0), seed=2)
    assert err.max() < 0.03


def test_eagle_tables_with_uvb_between_redshifts(tmp_path):
    """TREECOOL background: photo-heating in the tables; at z = 2.5, between two table
    redshifts, SWIFT's linear interpolation in z."""
    tables = _export(tmp_path, "treecool")
    model = CoolingModel(0.76, uvb_from_name("treecool"), 0.0)
    err, _ = _errors(tables, model, 0.0, (-3.0, 2.0), (5.0, 8.9))
    assert err.max() < 0.01  # measured 0.54%
    z = 2.5
    assert not np.any(np.isclose(tables.redshifts, z))
    model = CoolingModel(0.76, uvb_from_name("treecool"), z)
    err, _ = _errors(tables, model, z, (0.0, 2.0), (5.0, 8.9))
    assert err.max() < 0.01  # measured 0.54%
    # at lower densities Compton cooling, (1+z)^4 = 150 times stronger, makes Lambda / n_H^2
    # ~ 1/n_H, which the 0.25-dex n_H axis interpolates linearly: measured up to 3.8%
    err, _ = _errors(tables, model, z, (-3.0, 0.0), (5.0, 8.9))
    assert err.max() < 0.05


def test_treecool_export(tmp_path):
    runner = CliRunner()
    for uvb in ("treecool", "katz96"):
        out = tmp_path / uvb
        r = runner.invoke(
            main,
            [
                "export",
                "cooling-table",
                str(_table_file(tmp_path, uvb)),
                "--format",
                "gadget4-treecool",
                "-o",
                str(out),
            ],
        )
        assert r.exit_code == 0, r.output
        rows = read_treecool(out / "TREECOOL")
        background = uvb_from_name(uvb)
        # every row holds the background's rates at its redshift (written to 7 digits)
        for row in rows[:: max(1, len(rows) // 20)]:
            expected = background.rates(10 ** row[0] - 1).as_array()
            np.testing.assert_allclose(row[1:], expected, rtol=1e-6)
        # GADGET-4 interpolates log10 of the rates linearly in log10(1+z): at row midpoints
        # that reproduces the background within 1% (katz96 rows are 0.005 dex apart)
        if uvb == "katz96":
            mid = 0.5 * (rows[:-1, 0] + rows[1:, 0])
            for k in range(0, len(mid), 10):
                interp = 10 ** (0.5 * (np.log10(rows[k, 1:]) + np.log10(rows[k + 1, 1:])))
                exact = background.rates(10 ** mid[k] - 1).as_array()
                np.testing.assert_allclose(interp, exact, rtol=0.01)
    r = runner.invoke(
        main,
        [
            "export",
            "cooling-table",
            str(_table_file(tmp_path, "none")),
            "--format",
            "gadget4-treecool",
            "-o",
            str(tmp_path / "n"),
        ],
    )
    assert r.exit_code == 2 and "TREECOOL" in r.output
