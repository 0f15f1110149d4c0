"""The Kennicutt relation of SH03 sheets for several t0* (``hydrotools sfr kennicutt`` outputs).

Usage: ``python kennicutt_sweep.py KENNICUTT.nc ... --json OUT.json -o OUT.png``. The JSON holds,
per t0*, the slope and median ratio to Kennicutt (1998) that each dataset carries.
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Sequence
from typing import Any

import astropy.units as u
import xarray as xr
from _common import save_figure, write_json

from hydrotools.io import open_dataset


def t0_star_gyr(ds: xr.Dataset) -> float:
    """The t0* [Gyr] a ``sfr kennicutt`` dataset was computed with (its parameters)."""
    return float(u.Quantity(json.loads(ds.attrs["parameters"])["sh03"]["t0_star"]).to_value(u.Gyr))


def sweep(datasets: Sequence[xr.Dataset]) -> dict[str, Any]:
    """Slopes and median ratios of the datasets, sorted by t0*.

    Parameters
    ----------
    datasets : sequence of xarray.Dataset
        ``hydrotools sfr kennicutt`` outputs.

    Returns
    -------
    dict
        ``t0_star_Gyr``, ``slope`` and ``ratio_median`` lists in increasing t0*.
    """
    rows = sorted(
        (t0_star_gyr(ds), float(ds.attrs["slope"]), float(ds.attrs["ratio_median"]))
        for ds in datasets
    )
    return {
        "t0_star_Gyr": [r[0] for r in rows],
        "slope": [r[1] for r in rows],
        "ratio_median": [r[2] for r in rows],
    }


def plot(datasets: Sequence[xr.Dataset], path: str) -> None:
    """Sigma_SFR(Sigma_gas) of each dataset and Kennicutt (1998) on one log-log plot.

    Parameters
    ----------
    datasets : sequence of xarray.Dataset
        ``hydrotools sfr kennicutt`` outputs.
    path : str
        PNG to write.
    """
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 5))
    for ds in sorted(datasets, key=t0_star_gyr):
        sg, ss = ds["sigma_gas"].values, ds["sigma_sfr"].values
        ok = ss > 0
        ax.loglog(
            sg[ok],
            ss[ok],
            "-",
            lw=1.5,
            label=f"t0* = {t0_star_gyr(ds):g} Gyr (ratio {float(ds.attrs['ratio_median']):.2f})",
        )
    ref = datasets[0]
    ax.loglog(ref["sigma_gas"], ref["sigma_sfr_kennicutt"], "k--", lw=1.2, label="Kennicutt (1998)")
    ax.set_xlabel(r"$\Sigma_\mathrm{gas}$ [M$_\odot$ pc$^{-2}$]")
    ax.set_ylabel(r"$\Sigma_\mathrm{SFR}$ [M$_\odot$ yr$^{-1}$ kpc$^{-2}$]")
    ax.set_title("SH03 sheets: t0* sweep", fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    save_figure(fig, path)


def main(argv: Sequence[str] | None = None) -> None:
    """Command line: see the module docstring."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("datasets", nargs="+", help="sfr kennicutt outputs")
    ap.add_argument("--json", required=True, help="output JSON")
    ap.add_argument("-o", "--output", required=True, help="output PNG")
    args = ap.parse_args(argv)
    datasets = [open_dataset(p) for p in args.datasets]
    result = sweep(datasets)
    write_json(result, args.json)
    plot(datasets, args.output)
    for t0, r in zip(result["t0_star_Gyr"], result["ratio_median"], strict=True):
        print(f"t0* = {t0:g} Gyr: median ratio {r:.3f}")


if __name__ == "__main__":
    main()
