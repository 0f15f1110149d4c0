"""L1 norms of the Sod 1-D sweep against resolution, with the fitted order of convergence.

Usage: ``python convergence.py COMPARE.json ... --resolution N ... --json OUT.json -o OUT.png``
where each COMPARE.json is the output of ``hydrotools sph compare --problem sod --json`` at the
resolution given in the same position.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from typing import Any

import numpy as np
from _common import read_json, save_figure, write_json


def fit_order(resolutions: Sequence[float], l1: Sequence[float]) -> float:
    """Order p of L1 ~ N^-p: minus the least-squares slope of log L1 against log N.

    Parameters
    ----------
    resolutions : sequence of float
        Particles per unit length N, at least two distinct values.
    l1 : sequence of float
        Positive L1 norms at those resolutions.

    Returns
    -------
    float
        The fitted order p.
    """
    n = np.asarray(resolutions, float)
    e = np.asarray(l1, float)
    if n.size < 2 or np.unique(n).size < 2:
        raise ValueError("fitting an order needs at least two distinct resolutions")
    if np.any(e <= 0) or np.any(n <= 0):
        raise ValueError("resolutions and L1 norms must be positive")
    return float(-np.polyfit(np.log(n), np.log(e), 1)[0])


def convergence(resolutions: Sequence[int], compares: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """The sweep's L1 norms per quantity, sorted by resolution, and their fitted orders.

    Parameters
    ----------
    resolutions : sequence of int
        Resolution of each comparison.
    compares : sequence of dict
        ``hydrotools sph compare --json`` figures, one per resolution.

    Returns
    -------
    dict
        ``resolution`` (list), ``L1`` (quantity -> list), ``order`` (quantity -> float).
    """
    if len(resolutions) != len(compares):
        raise ValueError(f"{len(resolutions)} resolutions for {len(compares)} comparisons")
    order = np.argsort(resolutions)
    res = [int(resolutions[i]) for i in order]
    quantities = list(compares[0]["L1"])
    l1 = {q: [float(compares[i]["L1"][q]) for i in order] for q in quantities}
    return {
        "problem": "sod",
        "resolution": res,
        "L1": l1,
        "order": {q: fit_order(res, l1[q]) for q in quantities},
    }


def plot(result: dict[str, Any], path: str) -> None:
    """Log-log L1 against resolution with the fitted power laws.

    Parameters
    ----------
    result : dict
        Output of :func:`convergence`.
    path : str
        PNG to write.
    """
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.5, 4.8))
    n = np.asarray(result["resolution"], float)
    for q, values in result["L1"].items():
        e = np.asarray(values)
        p = result["order"][q]
        (line,) = ax.loglog(n, e, "o", label=f"L1({q}): order {p:.2f}")
        # the power law of slope -p through the geometric mean of the points
        c = np.exp(np.mean(np.log(e) + p * np.log(n)))
        ax.loglog(n, c * n**-p, "-", color=line.get_color(), lw=1)
    ax.set_xlabel("resolution (left-state particles per unit length)")
    ax.set_ylabel("L1 norm at t = 0.2")
    ax.set_title("SPH Sod 1-D: L1 against resolution", fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    save_figure(fig, path)


def main(argv: Sequence[str] | None = None) -> None:
    """Command line: see the module docstring."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("compare", nargs="+", help="sph compare --json outputs")
    ap.add_argument("--resolution", type=int, action="append", required=True)
    ap.add_argument("--json", required=True, help="output JSON")
    ap.add_argument("-o", "--output", required=True, help="output PNG")
    args = ap.parse_args(argv)
    result = convergence(args.resolution, [read_json(p) for p in args.compare])
    write_json(result, args.json)
    plot(result, args.output)
    print(", ".join(f"order({q}) = {p:.3f}" for q, p in result["order"].items()))


if __name__ == "__main__":
    main()
