"""Configuration of grid runs (``configs/grid/*.yaml``); the ``scheme:`` section is the
solver's own :class:`~hydrotools.grid.solver.Scheme`."""

from __future__ import annotations

import dataclasses

from hydrotools.config import ConfigError, non_negative, one_of, param, positive, section
from hydrotools.grid.solver import Scheme

PROBLEMS = ("riemann", "advection", "sound_wave", "kh")


@dataclasses.dataclass(frozen=True)
class RiemannConfig:
    """A shock tube along x: (rho, u, p) left and right of x0."""

    left: tuple[float, ...] = param([1.0, 0.0, 1.0], doc="left state rho, u, p")
    right: tuple[float, ...] = param([0.125, 0.0, 0.1], doc="right state rho, u, p")
    x0: float = param(0.5, doc="initial position of the discontinuity")

    def __post_init__(self) -> None:
        for side in ("left", "right"):
            state = getattr(self, side)
            if len(state) != 3:
                raise ConfigError(side, f"needs three numbers rho, u, p; got {list(state)}")
            if not state[0] > 0:
                raise ConfigError(f"{side}[0]", f"density must be > 0, got {state[0]!r}")
            if not state[2] > 0:
                raise ConfigError(f"{side}[2]", f"pressure must be > 0, got {state[2]!r}")


@dataclasses.dataclass(frozen=True)
class WaveConfig:
    """Smooth periodic waves along x for convergence tests.

    ``advection``: rho = rho0 (1 + amplitude sin(2 pi sum_d x_d / L_d)) carried at velocity
    ``velocity`` along every axis (the box diagonal in 2-D and 3-D) through uniform pressure
    ``pressure``. ``sound_wave``: a right-moving linear sound wave of
    relative density amplitude ``amplitude`` on rho0, pressure ``pressure`` at rest.
    """

    rho0: float = param(1.0, doc="background density", check=positive)
    pressure: float = param(1.0, doc="background pressure", check=positive)
    velocity: float = param(1.0, doc="advection velocity (advection only)")
    amplitude: float = param(0.2, doc="relative density amplitude", check=non_negative)

    def __post_init__(self) -> None:
        if self.amplitude >= 1.0:
            raise ConfigError(
                "amplitude", f"must be < 1 (density stays > 0), got {self.amplitude!r}"
            )


@dataclasses.dataclass(frozen=True)
class KHConfig:
    """McNally, Lyra & Passy (2012) smooth-interface Kelvin-Helmholtz set-up in [0, 1]^2."""

    rho1: float = param(1.0, doc="density of the outer stream (|y - 1/2| > 1/4)", check=positive)
    rho2: float = param(2.0, doc="density of the inner stream", check=positive)
    u1: float = param(0.5, doc="x-velocity of the outer stream")
    u2: float = param(-0.5, doc="x-velocity of the inner stream")
    smoothing: float = param(0.025, doc="interface width L", check=positive)
    pressure: float = param(2.5, doc="uniform pressure", check=positive)
    perturbation: float = param(0.01, doc="amplitude of v_y = A sin(4 pi x)", check=non_negative)


@dataclasses.dataclass(frozen=True)
class GridRunConfig:
    """One finite-volume run: the problem, the mesh, the scheme, outputs."""

    problem: str = param("riemann", doc=" | ".join(PROBLEMS), check=one_of(*PROBLEMS))
    dim: int = param(1, doc="dimensions: 1, 2 or 3")
    cells: tuple[int, ...] = param([200], doc="cells per axis (one entry per dimension)")
    box: tuple[float, ...] = param([1.0], doc="box length per axis; the box starts at 0")
    t_end: float = param(0.2, doc="end time", check=positive)
    n_outputs: int = param(4, doc="outputs, evenly spaced up to t_end", check=positive)
    max_steps: int = param(1_000_000, doc="step bound", check=positive)
    scheme: Scheme = section(Scheme)
    riemann: RiemannConfig = section(RiemannConfig)
    wave: WaveConfig = section(WaveConfig)
    kh: KHConfig = section(KHConfig)

    def __post_init__(self) -> None:
        if self.dim not in (1, 2, 3):
            raise ConfigError("dim", f"must be 1, 2 or 3, got {self.dim}")
        for name, value in (
            ("cells", self.cells),
            ("box", self.box),
            ("scheme.boundaries", self.scheme.boundaries),
        ):
            if len(value) != self.dim:
                raise ConfigError(
                    name, f"needs {self.dim} entries (one per axis), got {list(value)}"
                )
        for d, n in enumerate(self.cells):
            if n < 4:
                raise ConfigError(f"cells[{d}]", f"must be >= 4, got {n}")
        for d, L in enumerate(self.box):
            if not L > 0:
                raise ConfigError(f"box[{d}]", f"must be > 0, got {L!r}")
        if self.problem == "kh" and self.dim != 2:
            raise ConfigError("dim", f"kh runs in 2-D, got {self.dim}")
        if self.problem in ("advection", "sound_wave", "kh") and any(
            b != "periodic" for b in self.scheme.boundaries
        ):
            raise ConfigError("scheme.boundaries", f"{self.problem} needs periodic boundaries")
