"""The workflow scripts' collecting functions (workflows/scripts/), on made-up inputs."""

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parents[2] / "workflows" / "scripts"))

import convergence
import report
import summary


def test_fit_order_recovers_a_power_law():
    n = [50, 100, 200, 400]
    assert convergence.fit_order(n, [3.0 * k**-0.8 for k in n]) == pytest.approx(0.8)


def test_fit_order_needs_two_resolutions_and_positive_norms():
    with pytest.raises(ValueError, match="two distinct"):
        convergence.fit_order([100, 100], [0.1, 0.05])
    with pytest.raises(ValueError, match="positive"):
        convergence.fit_order([100, 200], [0.1, 0.0])


def test_convergence_sorts_by_resolution():
    compares = [{"L1": {"rho": 0.01, "v": 0.02}}, {"L1": {"rho": 0.04, "v": 0.08}}]
    result = convergence.convergence([200, 50], compares)
    assert result["resolution"] == [50, 200]
    assert result["L1"]["rho"] == [0.04, 0.01]
    assert result["order"]["rho"] == pytest.approx(1.0)
    with pytest.raises(ValueError, match="2 resolutions for 1"):
        convergence.convergence([50, 100], compares[:1])


def test_summary_and_report_tables_carry_units_and_groups():
    s = summary.Summary()
    s.coord("resolution", [50, 100], "1", "particles per unit length")
    s.add("l1", [0.02, 0.01], "1", "L1 norm", "sweep", "resolution")
    summary.add_box(s, "box", {"final_T_K": 1e4, "stellar_mass_sigma": 0.5})
    s.add("drift", 1e-3, "1", "max |E - E0|", "sweep")
    ds = s.dataset()
    assert ds["box_final_T_K"].attrs["units"] == "K"
    assert ds["box_stellar_mass_sigma"].attrs["units"] == "1"
    blocks = report.blocks(ds, ["/r/sph/a.png"], Path("/r"))
    tables = [b for b in blocks if b[0] == "table"]
    assert [len(t[2]) for t in tables] == [3, 2]
    assert tables[0][2][0][:2] == ["L1 norm at resolution = 50", "0.02"]
    md = report.markdown(blocks, "t")
    assert "![a](sph/a.png)" in md and "| box: final T K | 1e+04 | K | `box_final_T_K` |" in md
    assert "| max \\|E - E0\\| | 0.001 |" in md
    assert '<img src="sph/a.png"' in report.to_html(blocks, "t")
    assert np.isclose(float(ds["l1"][1]), 0.01)
