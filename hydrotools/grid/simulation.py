"""Grid runs from a config: outputs over (time, x[, y, z]), diagnostics, restart.

A run writes ``output_NNNN.nc`` at the ``n_outputs + 1`` times t_end k / n_outputs, k = 0..n
(k = 0 is the initial state): one netCDF dataset each, over (time, x[, y, z]) with a time axis
of length one, holding the conserved variables (the restart state, float64) and the velocity
and pressure, with ``units`` and ``long_name`` on every variable. ``diagnostics.nc`` holds per
step the box totals of mass, momentum and energy, dt, the cumulative floor and fallback
counters and, for ``kh``, the amplitude of the seeded mode. :func:`read_outputs` joins the
outputs along time. ``resume=True`` continues from the last output in the folder; the state,
the step count (which orders the split sweeps) and the counters are read back, so a resumed
run reaches the state an uninterrupted one would.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from pathlib import Path

import numpy as np
import xarray as xr

from hydrotools.config import describe
from hydrotools.errors import DataFileError, InputError
from hydrotools.exact.kelvin_helmholtz import mode_amplitude
from hydrotools.grid.config import GridRunConfig
from hydrotools.grid.problems import initial_state, mesh_from_config
from hydrotools.grid.solver import (
    COUNTER_NAMES,
    Counters,
    Mesh,
    Scheme,
    evolve,
    primitive_fields,
    totals,
)
from hydrotools.io.datasets import open_dataset, write_dataset

AXES = ("x", "y", "z")
CONSERVED = (
    ("density", "mass density", "internal density"),
    ("momentum_x", "x momentum density", "internal momentum density"),
    ("momentum_y", "y momentum density", "internal momentum density"),
    ("momentum_z", "z momentum density", "internal momentum density"),
    ("energy", "total energy density", "internal energy density"),
)
TOTALS = ("mass", "momentum_x", "momentum_y", "momentum_z", "total_energy")


@dataclasses.dataclass
class GridRun:
    """The state at the end of :func:`run`.

    Attributes
    ----------
    U : numpy.ndarray
        Conserved state with ghosts, ``mesh.shape``.
    mesh : Mesh
    scheme : Scheme
    time : float
    steps : int
    counters : Counters
    diagnostics : xarray.Dataset
    """

    U: np.ndarray
    mesh: Mesh
    scheme: Scheme
    time: float
    steps: int
    counters: Counters
    diagnostics: xr.Dataset

    def fields(self) -> dict[str, np.ndarray]:
        """Interior rho, vx, vy, vz, p (each of shape ``mesh.cells``)."""
        return primitive_fields(self.U, self.mesh, self.scheme.gamma)


def output_times(cfg: GridRunConfig) -> np.ndarray:
    """Output times t_end k / n_outputs, k = 0..n_outputs."""
    return cfg.t_end * np.arange(cfg.n_outputs + 1) / cfg.n_outputs


def kh_amplitude(U: np.ndarray, mesh: Mesh, gamma: float) -> float:
    """McNally et al. mode amplitude of a 2-D state (:mod:`hydrotools.exact.kelvin_helmholtz`)."""
    f = primitive_fields(U, mesh, gamma)
    x, y = np.meshgrid(mesh.centres(0), mesh.centres(1), indexing="ij")
    return mode_amplitude(x, y, f["vy"], np.full(x.shape, mesh.cell_volume))


def state_dataset(
    U: np.ndarray, mesh: Mesh, scheme: Scheme, t: float, steps: int, counters: Counters
) -> xr.Dataset:
    """One output: conserved and primitive fields over (time, x[, y, z]) with units."""
    dims = ("time", *AXES[: mesh.dim])
    q = U[mesh.interior].reshape(5, *mesh.cells)
    data = {
        name: (dims, q[k][None], {"long_name": long, "units": unit})
        for k, (name, long, unit) in enumerate(CONSERVED)
    }
    f = primitive_fields(U, mesh, scheme.gamma)
    for axis in AXES:
        data[f"velocity_{axis}"] = (
            dims,
            f[f"v{axis}"][None],
            {"long_name": f"{axis} velocity", "units": "internal velocity"},
        )
    data["pressure"] = (dims, f["p"][None], {"long_name": "pressure", "units": "internal pressure"})
    coords = {"time": ("time", [t], {"long_name": "simulation time", "units": "internal time"})}
    for d in range(mesh.dim):
        coords[AXES[d]] = (
            AXES[d],
            mesh.centres(d),
            {"long_name": f"cell-centre {AXES[d]}", "units": "internal length"},
        )
    ds = xr.Dataset(data, coords=coords)
    ds.attrs.update(
        step=steps,
        reconstruction=scheme.reconstruction,
        flux=scheme.flux,
        integrator=scheme.integrator,
        splitting=scheme.splitting,
        gamma=scheme.gamma,
        **{k: v for k, v in counters.as_dict().items()},
    )
    return ds


def _diag_row(
    U: np.ndarray, mesh: Mesh, scheme: Scheme, t: float, dt: float, c: Counters, kh: bool
) -> dict[str, float]:
    row = dict(zip(TOTALS, map(float, totals(U, mesh)), strict=True))
    row.update(time=t, dt=dt, **{k: float(v) for k, v in c.as_dict().items()})
    row["kh_amplitude"] = kh_amplitude(U, mesh, scheme.gamma) if kh else float("nan")
    return row


DIAG_FIELDS = (*TOTALS, "dt", *COUNTER_NAMES, "kh_amplitude")


def _diag_dataset(rows: list[dict[str, float]]) -> xr.Dataset:
    units = {n: "internal" for n in TOTALS}
    units.update(dt="internal time", kh_amplitude="internal velocity")
    units.update({n: "1" for n in COUNTER_NAMES})
    longs = {n: f"box total {n.replace('_', ' ')}" for n in TOTALS}
    longs.update(
        dt="time step",
        kh_amplitude="McNally et al. (2012) amplitude of the k = 4 pi v_y mode (kh only)",
        density_floor="cells raised to the density floor so far",
        pressure_floor="cells raised to the pressure floor so far",
        first_order_fallback="cells reconstructed at first order after unphysical face values",
    )
    t = np.array([r["time"] for r in rows])
    data = {
        n: ("time", np.array([r[n] for r in rows]), {"long_name": longs[n], "units": units[n]})
        for n in DIAG_FIELDS
    }
    coords = {"time": ("time", t, {"long_name": "simulation time", "units": "internal time"})}
    return xr.Dataset(data, coords=coords)


def read_outputs(out_dir: str | Path) -> xr.Dataset:
    """All ``output_NNNN.nc`` of a run folder joined along time.

    Raises
    ------
    DataFileError
        If the folder holds no outputs.
    """
    files = sorted(Path(out_dir).glob("output_*.nc"))
    if not files:
        raise DataFileError(f"no output_*.nc in {out_dir}")
    return xr.concat([open_dataset(f) for f in files], dim="time", combine_attrs="drop_conflicts")


def _resume_state(
    cfg: GridRunConfig, out_dir: Path, mesh: Mesh, times: np.ndarray
) -> tuple[np.ndarray, float, int, Counters, list[dict[str, float]], int]:
    files = sorted(out_dir.glob("output_*.nc"))
    if not files:
        raise DataFileError(f"--resume: no output in {out_dir}")
    last = open_dataset(files[-1])
    t = float(last["time"].values[0])
    k = len(files) - 1
    if k >= len(times) or not np.isclose(times[k], t, rtol=1e-12, atol=0.0):
        at = f"{times[k]:g}" if k < len(times) else "nowhere (too few outputs)"
        raise InputError(
            f"--resume: {files[-1].name} is at t = {t:g}, but the config puts output {k} at "
            f"t = {at}; keep t_end / n_outputs so that the earlier output times stay the same"
        )
    cells = tuple(last.sizes[a] for a in AXES[: mesh.dim])
    if cells != mesh.cells:
        raise InputError(f"--resume: {files[-1].name} has {cells} cells; the config {mesh.cells}")
    U = np.zeros(mesh.shape)
    shape = U[mesh.interior].shape[1:]
    for v, (name, _, _) in enumerate(CONSERVED):
        U[(v, *mesh.interior[1:])] = last[name].values[0].reshape(shape)
    counters = Counters(**{n: int(last.attrs[n]) for n in COUNTER_NAMES})
    rows: list[dict[str, float]] = []
    diag = out_dir / "diagnostics.nc"
    if diag.exists():
        old = open_dataset(diag)
        old = old.sel(time=old["time"] <= t * (1 + 1e-14))
        rows = [
            {"time": float(tt), **{n: float(old[n].values[i]) for n in DIAG_FIELDS}}
            for i, tt in enumerate(old["time"].values)
        ]
    return U, t, int(last.attrs["step"]), counters, rows, k + 1


def run(
    cfg: GridRunConfig,
    out_dir: str | Path | None = None,
    resume: bool = False,
    progress: Callable[[int, float, float], None] | None = None,
    command: str = "",
) -> GridRun:
    """Run the configured problem; write outputs into ``out_dir`` unless it is None.

    Parameters
    ----------
    cfg : GridRunConfig
    out_dir : str or Path, optional
        Folder for ``output_NNNN.nc`` and ``diagnostics.nc``; None keeps everything in memory.
    resume : bool
        Continue from the last output in ``out_dir``.
    progress : callable, optional
        ``progress(step, t, dt)`` after every step.
    command : str
        Command line stored in the outputs' provenance.

    Raises
    ------
    InputError
        For a bad initial state (density or pressure not > 0) or a resume that does not fit.
    ConvergenceError
        If the state becomes invalid or ``max_steps`` is exceeded.
    """
    scheme = cfg.scheme
    mesh = mesh_from_config(cfg, scheme)
    times = output_times(cfg)
    params = describe(cfg)
    kh = cfg.problem == "kh"
    out = Path(out_dir) if out_dir is not None else None
    if resume:
        if out is None:
            raise InputError("resume needs an output folder")
        U, t, steps, counters, rows, next_out = _resume_state(cfg, out, mesh, times)
    else:
        U = initial_state(cfg, mesh)
        t, steps, counters, rows, next_out = 0.0, 0, Counters(), [], 0
    if not rows:
        rows.append(_diag_row(U, mesh, scheme, t, 0.0, counters, kh))

    def on_step(n: int, time: float, dt: float) -> None:
        rows.append(_diag_row(U, mesh, scheme, time, dt, counters, kh))
        if progress is not None:
            progress(n, time, dt)

    def write(k: int) -> None:
        if out is None:
            return
        ds = state_dataset(U, mesh, scheme, t, steps, counters)
        write_dataset(ds, out / f"output_{k:04d}.nc", parameters=params, command=command)
        write_dataset(
            _diag_dataset(rows),
            out / "diagnostics.nc",
            parameters=params,
            command=command,
            force=True,
        )

    for k in range(next_out, len(times)):
        t, steps = evolve(
            U, mesh, scheme, t, float(times[k]), counters, steps, cfg.max_steps, on_step
        )
        write(k)
    return GridRun(U, mesh, scheme, t, steps, counters, _diag_dataset(rows))


def floor_report(counters: Counters) -> str:
    """One line naming how often the floors and the first-order fallback acted."""
    return ", ".join(f"{k.replace('_', ' ')}: {v}" for k, v in counters.as_dict().items())
