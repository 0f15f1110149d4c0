"""Grid runs from a config: outputs over (time, x[, y, z]), diagnostics, restart.

A run writes ``output_NNNN.nc`` at the ``n_outputs + 1`` times t_end k / n_outputs, k = 0..n
(k = 0 is the initial state): one netCDF dataset each, over (time, x[, y, z]) with a time axis
of length one, holding the conserved variables (the restart state, float64) and the velocity
and pressure, with ``units`` and ``long_name`` on every variable. ``diagnostics.nc`` holds per
step the box totals of mass, momentum and energy, dt, the cumulative floor and fallback
counters and, for ``kh``, the amplitude of the seeded mode. :func:`read_outputs` joins the
outputs along time. ``resume=True`` continues from the last output in the folder; the state,
the step count (which orders the split sweeps) and the counters are read back, so a resumed
run reaches the state an uninterrupted one would. The loop over the output times, the
diagnostics dataset and resume are :func:`hydrotools.runloop.run_loop`'s; this module plugs
in the state (:class:`GridSimulation`) and the outputs' layout. Without an output folder the
outputs stay in memory.
"""

from __future__ import annotations

import dataclasses
import json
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
from hydrotools.runloop import DiagnosticsLayout, OutputFormat, run_loop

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
    outputs : list of xarray.Dataset
        Without an output folder, every output in memory (as :func:`state_dataset` makes
        them); empty when they were written.
    """

    U: np.ndarray
    mesh: Mesh
    scheme: Scheme
    time: float
    steps: int
    counters: Counters
    diagnostics: xr.Dataset
    outputs: list[xr.Dataset] = dataclasses.field(default_factory=list)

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
    q = U[mesh.interior].reshape(5, *mesh.cells).copy()  # not a view of the evolving state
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


def _diagnostics_layout() -> DiagnosticsLayout:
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
    return DiagnosticsLayout(units=units, time_units="internal time", long_names=longs)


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


class GridSimulation:
    """A grid run's state as :func:`hydrotools.runloop.run_loop` drives it.

    Parameters
    ----------
    cfg : GridRunConfig
    last : xarray.Dataset, optional
        An output of :func:`run` to restart from (state, step count and counters); None
        starts from the configured initial state.

    Raises
    ------
    InputError
        For a bad initial state, or an output whose mesh is not the configured one.
    """

    def __init__(self, cfg: GridRunConfig, last: xr.Dataset | None = None) -> None:
        self.scheme = scheme = cfg.scheme
        self.mesh = mesh = mesh_from_config(cfg, scheme)
        self.max_steps = cfg.max_steps
        self.kh = cfg.problem == "kh"
        if last is None:
            self.U = initial_state(cfg, mesh)
            self.time, self.steps, self.counters = 0.0, 0, Counters()
            return
        cells = tuple(last.sizes.get(a, 0) for a in AXES[: mesh.dim])
        if cells != mesh.cells:  # an output without stored parameters (RESUME_KEYS)
            name = Path(last.encoding.get("source", "the last output")).name
            raise InputError(f"--resume: {name} has {cells} cells; the config {mesh.cells}")
        self.U = np.zeros(mesh.shape)
        shape = self.U[mesh.interior].shape[1:]
        for v, (name, _, _) in enumerate(CONSERVED):
            self.U[(v, *mesh.interior[1:])] = last[name].values[0].reshape(shape)
        self.time = _output_time(last)
        self.steps = int(last.attrs["step"])
        self.counters = Counters(**{n: int(last.attrs[n]) for n in COUNTER_NAMES})

    def start_row(self) -> dict[str, float]:
        """The diagnostics of the current state (dt = 0)."""
        return _diag_row(self.U, self.mesh, self.scheme, self.time, 0.0, self.counters, self.kh)

    def advance(self, t_target: float, on_step: Callable[[dict[str, float]], None]) -> None:
        """Step to exactly ``t_target`` (:func:`hydrotools.grid.solver.evolve`).

        Raises
        ------
        ConvergenceError
            If the state becomes invalid or ``max_steps`` is exceeded.
        """

        def step_done(_: int, t: float, dt: float) -> None:
            on_step(_diag_row(self.U, self.mesh, self.scheme, t, dt, self.counters, self.kh))

        self.time, self.steps = evolve(
            self.U,
            self.mesh,
            self.scheme,
            self.time,
            t_target,
            self.counters,
            self.steps,
            self.max_steps,
            step_done,
        )

    def output(self) -> xr.Dataset:
        """The current state as one output (:func:`state_dataset`)."""
        return state_dataset(self.U, self.mesh, self.scheme, self.time, self.steps, self.counters)


def _output_time(ds: xr.Dataset) -> float:
    return float(ds["time"].values[0])


def _output_parameters(ds: xr.Dataset) -> dict:
    return json.loads(ds.attrs.get("parameters", "{}"))


#: the parameters a resume may not change: they set the mesh and what its state means
RESUME_KEYS = ("problem", "dim", "cells", "box", "scheme.gamma")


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
        Folder for ``output_NNNN.nc`` and ``diagnostics.nc``; None keeps the outputs in memory
        (:attr:`GridRun.outputs`) and writes nothing.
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
    params = describe(cfg)

    def write(ds: xr.Dataset, path: Path) -> Path:
        return write_dataset(ds, path, parameters=params, command=command)

    outputs = OutputFormat(
        name="output_{:04d}.nc",
        glob="output_*.nc",
        noun="output",
        count_key="n_outputs",
        write=write,
        read=open_dataset,
        time=_output_time,
        parameters=_output_parameters,
    )
    result = run_loop(
        lambda last, _: GridSimulation(cfg, last),
        output_times(cfg),
        outputs,
        _diagnostics_layout(),
        out_dir,
        resume=resume,
        resume_keys=RESUME_KEYS,
        parameters=params,
        command=command,
        progress=progress,
    )
    sim = result.simulation
    return GridRun(
        sim.U,
        sim.mesh,
        sim.scheme,
        sim.time,
        sim.steps,
        sim.counters,
        result.diagnostics,
        result.outputs,
    )


def floor_report(counters: Counters) -> str:
    """One line naming how often the floors and the first-order fallback acted."""
    return ", ".join(f"{k.replace('_', ' ')}: {v}" for k, v in counters.as_dict().items())
