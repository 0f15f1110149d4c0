"""SPH and the grid on the same problem (seed, "Eulerian vs Lagrangian: pros and cons").

``sod``: the Sod tube (rho, P = 1, 1 | 0.125, 0.1, gamma = 5/3) at t = 0.2 against the exact
Riemann solution; each method's L1 norm is the volume-weighted mean |q - q_exact| over the
half-unit either side of the interface (cells for the grid, m / rho per particle for SPH), so
both measure the same integral. ``kh``: the McNally et al. (2012) Kelvin-Helmholtz set-up; the
growth rate of the seeded mode, fitted to ln M(t) over :data:`KH_FIT_WINDOW`, against linear
theory (:func:`hydrotools.exact.kelvin_helmholtz.linear_growth_rate`).
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from hydrotools.config import load_config
from hydrotools.errors import InputError
from hydrotools.exact import solve_riemann
from hydrotools.exact.kelvin_helmholtz import linear_growth_rate, mode_amplitude
from hydrotools.grid.config import GridRunConfig
from hydrotools.grid.simulation import floor_report
from hydrotools.grid.simulation import run as grid_run

METHODS = ("sph", "grid")
PROBLEMS = ("sod", "kh")
SOD = ((1.0, 0.0, 1.0), (0.125, 0.0, 0.1))
GAMMA = 5.0 / 3.0
#: the linear phase of the seeded mode: after the initial state has relaxed onto the growing
#: eigenmode (t ~ 0.5) and before M ~ 0.1, where the growth visibly slows (measured on the
#: grid at 64^2 to 256^2)
KH_FIT_WINDOW = (0.7, 1.1)


def growth_rate(t: np.ndarray, amplitude: np.ndarray, window=KH_FIT_WINDOW) -> float:
    """Least-squares slope of ln(amplitude) against t over ``window`` (1/time)."""
    t = np.asarray(t, float)
    sel = (t >= window[0]) & (t <= window[1]) & (np.asarray(amplitude) > 0)
    if np.count_nonzero(sel) < 3:
        raise InputError(f"fewer than 3 amplitudes in the fit window {window}; run longer")
    return float(np.polyfit(t[sel], np.log(np.asarray(amplitude)[sel]), 1)[0])


def _l1(q: np.ndarray, q_exact: np.ndarray, dV: np.ndarray) -> float:
    return float(np.sum(np.abs(q - q_exact) * dV) / np.sum(dV))


def sod_grid(cells: int = 200) -> dict[str, Any]:
    """The grid on the Sod tube in [0, 1] (interface at 0.5), t = 0.2."""
    cfg = load_config(
        GridRunConfig,
        None,
        ["problem=riemann", f"cells=[{cells}]", f"gamma={GAMMA!r}", "t_end=0.2", "n_outputs=1"],
    )
    start = time.perf_counter()
    r = grid_run(cfg)
    seconds = time.perf_counter() - start
    f = r.fields()
    x = r.mesh.centres(0)
    exact = solve_riemann(*SOD, GAMMA).sample((x - 0.5) / r.time)
    dV = np.full_like(x, r.mesh.dx[0])
    return {
        "method": "grid",
        "resolution": f"{cells} cells, {cfg.reconstruction} + {cfg.flux}",
        "elements": cells,
        "seconds": seconds,
        "steps": r.steps,
        "floors": floor_report(r.counters),
        "L1": {
            k: _l1(f[n], e, dV)
            for k, n, e in zip(("rho", "v", "P"), ("rho", "vx", "p"), exact, strict=True)
        },
        "profile": {"x": x, "rho": f["rho"], "v": f["vx"], "P": f["p"]},
        "exact": dict(zip(("rho", "v", "P"), exact, strict=True)),
    }


def _sph_run(overrides: list[str]) -> tuple[list[dict], float, int]:
    """An SPH run with its snapshots in memory: the snapshots, wall-clock seconds, steps."""
    from hydrotools.sph.config import SPHRunConfig
    from hydrotools.sph.simulation import run

    cfg = load_config(SPHRunConfig, None, overrides)
    start = time.perf_counter()
    r = run(cfg)
    seconds = time.perf_counter() - start
    return r.snapshots, seconds, r.steps


def sod_sph(resolution: int = 400) -> dict[str, Any]:
    """SPH on the periodic Sod tube in [0, 2] (interface at 1), t = 0.2, as configs/sph/sod1d."""
    snaps, seconds, steps = _sph_run(
        [
            "problem=sod",
            "dim=1",
            f"resolution={resolution}",
            f"gamma={GAMMA!r}",
            "t_end=0.2",
            "n_snapshots=1",
            "scheme.n_ngb=5",
        ]
    )
    g = snaps[-1]["gas"]
    t = snaps[-1]["time"]
    x = np.asarray(g["Coordinates"], float)[:, 0]
    rho = np.asarray(g["Density"], float)
    v = np.asarray(g["Velocities"], float)[:, 0]
    P = np.asarray(g["Pressure"], float)
    dV = np.asarray(g["Masses"], float) / rho
    sel = (x > 0.5) & (x < 1.5)
    exact = solve_riemann(*SOD, GAMMA).sample((x[sel] - 1.0) / t)
    sim = {"rho": rho[sel], "v": v[sel], "P": P[sel]}
    order = np.argsort(x[sel])
    return {
        "method": "sph",
        "resolution": f"{resolution} particles per unit length (left state)",
        "elements": int(x.size),
        "seconds": seconds,
        "steps": steps,
        "L1": {k: _l1(sim[k], e, dV[sel]) for k, e in zip(("rho", "v", "P"), exact, strict=True)},
        "profile": {"x": x[sel][order] - 0.5, **{k: q[order] for k, q in sim.items()}},
        "exact": {k: e[order] for k, e in zip(("rho", "v", "P"), exact, strict=True)},
    }


def kh_grid(cells: int = 128, t_end: float = 1.2) -> dict[str, Any]:
    """The grid on the McNally et al. KH set-up: the mode amplitude every step."""
    cfg = load_config(
        GridRunConfig,
        None,
        [
            "problem=kh",
            "dim=2",
            f"cells=[{cells},{cells}]",
            "box=[1,1]",
            "boundaries=[periodic,periodic]",
            f"gamma={GAMMA!r}",
            f"t_end={t_end}",
            "n_outputs=1",
        ],
    )
    start = time.perf_counter()
    r = grid_run(cfg)
    seconds = time.perf_counter() - start
    t = r.diagnostics["time"].values
    M = r.diagnostics["kh_amplitude"].values
    return {
        "method": "grid",
        "resolution": f"{cells}^2 cells, {cfg.reconstruction} + {cfg.flux}",
        "elements": cells * cells,
        "seconds": seconds,
        "steps": r.steps,
        "floors": floor_report(r.counters),
        "growth_rate": growth_rate(t, M),
        "t": t,
        "amplitude": M,
    }


def kh_sph(resolution: int = 64, t_end: float = 1.2, every: float = 0.05) -> dict[str, Any]:
    """SPH on the same set-up (lattice, masses following rho(y)); M from snapshots ``every``."""
    n_snap = round(t_end / every)
    snaps, seconds, steps = _sph_run(
        [
            "problem=kh",
            "dim=2",
            f"resolution={resolution}",
            f"gamma={GAMMA!r}",
            f"t_end={t_end}",
            f"n_snapshots={n_snap}",
            "scheme.n_ngb=20",
        ]
    )
    t, M = [0.0], [0.01]  # the seeded amplitude (lattice initial state, v_y = 0.01 sin 4 pi x)
    for s in snaps:
        g = s["gas"]
        pos = np.asarray(g["Coordinates"], float)
        dV = np.asarray(g["Masses"], float) / np.asarray(g["Density"], float)
        t.append(s["time"])
        M.append(mode_amplitude(pos[:, 0], pos[:, 1], np.asarray(g["Velocities"])[:, 1], dV))
    return {
        "method": "sph",
        "resolution": f"{resolution}^2 particles",
        "elements": resolution * resolution,
        "seconds": seconds,
        "steps": steps,
        "growth_rate": growth_rate(np.array(t), np.array(M)),
        "t": np.array(t),
        "amplitude": np.array(M),
    }


def compare(problem: str, methods: tuple[str, ...], **resolution: int) -> dict[str, Any]:
    """Run ``methods`` on ``problem``; returns the reference figures and one result per method.

    ``resolution`` may hold ``grid`` (cells per side) and ``sph`` (particles per unit length).
    """
    if problem not in PROBLEMS:
        raise InputError(f"unknown problem {problem!r}; use one of {', '.join(PROBLEMS)}")
    for m in methods:
        if m not in METHODS:
            raise InputError(f"unknown method {m!r}; use one of {', '.join(METHODS)}")
    out: dict[str, Any] = {"problem": problem, "results": {}}
    if problem == "sod":
        out["reference"] = "exact Riemann solution (Toro 2009 ch. 4), t = 0.2, gamma = 5/3"
        runners = {"grid": sod_grid, "sph": sod_sph}
    else:
        sigma = linear_growth_rate()
        out["reference"] = "linear theory, McNally et al. (2012) set-up"
        out["growth_rate_linear"] = sigma
        out["fit_window"] = list(KH_FIT_WINDOW)
        runners = {"grid": kh_grid, "sph": kh_sph}
    for m in methods:
        kwargs = (
            {}
            if resolution.get(m) is None
            else {"cells" if m == "grid" else "resolution": resolution[m]}
        )
        res = runners[m](**kwargs)
        if problem == "kh":
            res["growth_rate_error"] = res["growth_rate"] / out["growth_rate_linear"] - 1.0
        out["results"][m] = res
    return out


def summary(result: dict[str, Any]) -> dict[str, Any]:
    """The JSON-ready figures of :func:`compare` (arrays dropped)."""
    keep = {k: v for k, v in result.items() if k != "results"}
    keep["results"] = {
        m: {k: v for k, v in r.items() if k not in ("profile", "exact", "t", "amplitude")}
        for m, r in result["results"].items()
    }
    return keep
