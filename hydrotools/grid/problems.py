"""Initial states of the configured problems on a mesh."""

from __future__ import annotations

import math

import numpy as np

from hydrotools.exact.kelvin_helmholtz import profiles
from hydrotools.grid.config import GridRunConfig
from hydrotools.grid.solver import Mesh, Scheme, from_primitive


def mesh_from_config(cfg: GridRunConfig, scheme: Scheme) -> Mesh:
    """The Mesh a config describes, with the ghosts its reconstruction needs."""
    return Mesh(cells=tuple(cfg.cells), box=tuple(cfg.box), ng=scheme.n_ghost)


def sound_wave_state(
    x: np.ndarray, t: float, rho0: float, p0: float, amplitude: float, gamma: float, L: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A right-moving linear sound wave: rho0 (1 + A sin(k (x - c t))), v = c A sin(...),
    p = p0 + c^2 rho0 A sin(...), c = sqrt(gamma p0 / rho0), k = 2 pi / L."""
    c = math.sqrt(gamma * p0 / rho0)
    s = amplitude * np.sin(2 * np.pi * (x - c * t) / L)
    return rho0 * (1 + s), c * s, p0 + c * c * rho0 * s


def initial_state(cfg: GridRunConfig, mesh: Mesh) -> np.ndarray:
    """The conserved state array of the configured problem at t = 0.

    Raises
    ------
    InputError
        If a cell would start with a density or pressure that is not > 0.
    """
    grids = np.meshgrid(*[mesh.centres(d) for d in range(mesh.dim)], indexing="ij")
    x = grids[0]
    zeros = np.zeros(mesh.cells)
    g = cfg.scheme.gamma
    if cfg.problem == "riemann":
        r = cfg.riemann
        left = x < r.x0
        rho = np.where(left, r.left[0], r.right[0])
        vx = np.where(left, r.left[1], r.right[1])
        p = np.where(left, r.left[2], r.right[2])
        return from_primitive(mesh, rho, (vx,), p, g)
    if cfg.problem == "advection":
        w = cfg.wave
        phase = sum(grids[d] / mesh.box[d] for d in range(mesh.dim))
        rho = w.rho0 * (1 + w.amplitude * np.sin(2 * np.pi * phase))
        vel = tuple(zeros + w.velocity for _ in range(mesh.dim))
        return from_primitive(mesh, rho, vel, zeros + w.pressure, g)
    if cfg.problem == "sound_wave":
        w = cfg.wave
        rho, vx, p = sound_wave_state(x, 0.0, w.rho0, w.pressure, w.amplitude, g, mesh.box[0])
        return from_primitive(mesh, rho, (vx,), p, g)
    k = cfg.kh
    y = grids[1]
    rho, vx = profiles(y, k.rho1, k.rho2, k.u1, k.u2, k.smoothing)
    vy = k.perturbation * np.sin(4 * np.pi * x)
    return from_primitive(mesh, rho, (vx, vy), zeros + k.pressure, g)
