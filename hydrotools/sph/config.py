"""Configuration of SPH runs (``configs/sph/*.yaml``)."""

from __future__ import annotations

import dataclasses

from hydrotools.config import ConfigError, non_negative, one_of, param, positive, section


@dataclasses.dataclass(frozen=True)
class SchemeConfig:
    """The SPH scheme (GADGET-2 defaults)."""

    kernel: str = param("cubic", doc="cubic | wendland_c2", check=one_of("cubic", "wendland_c2"))
    n_ngb: float = param(48.0, doc="N_ngb of the constraint V_d H^d rho = N_ngb m", check=positive)
    viscosity: str = param(
        "signal", doc="signal (GADGET-2) | monaghan", check=one_of("signal", "monaghan")
    )
    alpha: float = param(1.0, doc="viscosity alpha", check=non_negative)
    beta: float = param(2.0, doc="Monaghan beta", check=non_negative)
    balsara: bool = param(True, doc="Balsara switch")
    formulation: str = param("entropy", doc="entropy | energy", check=one_of("entropy", "energy"))
    courant: float = param(0.3, doc="dt = courant min(H / v_sig)", check=positive)


@dataclasses.dataclass(frozen=True)
class UnitsConfig:
    """The run's unit system, in cgs (stored in every snapshot)."""

    length: float = param(1.0, unit="cm", doc="unit length", check=positive)
    mass: float = param(1.0, unit="g", doc="unit mass", check=positive)
    velocity: float = param(1.0, unit="cm/s", doc="unit velocity", check=positive)


@dataclasses.dataclass(frozen=True)
class SPHRunConfig:
    """One SPH run: a test problem, the scheme, outputs."""

    problem: str = param(
        "sod", doc="sod | sedov | gresho | kh", check=one_of("sod", "sedov", "gresho", "kh")
    )
    dim: int = param(1, doc="dimensions (sod: 1 or 3; sedov: 3; gresho: 2)")
    resolution: int = param(
        200, doc="particles per unit length (sod: left state; others: box side)", check=positive
    )
    cross_section: int = param(
        16, doc="sod in 3-D: left-state particles across the tube", check=positive
    )
    gamma: float = param(5.0 / 3.0, doc="adiabatic index", check=positive)
    t_end: float = param(0.2, doc="end time (internal units)", check=positive)
    n_snapshots: int = param(4, doc="snapshots, evenly spaced up to t_end", check=positive)
    max_steps: int = param(1_000_000, doc="step bound", check=positive)
    dt_min: float = param(
        1e-10, doc="time-step floor: a step below it stops the run", check=positive
    )
    ic_file: str = param(
        "", doc="positions from a glass (hydrotools sph ic glass); sedov, gresho, kh"
    )
    glass_steps: int = param(
        0,
        doc="sod in 3-D: relax glass cubes this many steps (0: lattices)",
        check=lambda n: None if n >= 0 else "must be >= 0",
    )
    scheme: SchemeConfig = section(SchemeConfig)
    units: UnitsConfig = section(UnitsConfig)

    def __post_init__(self) -> None:
        if self.gamma <= 1.0:
            raise ConfigError("gamma", f"must be > 1, got {self.gamma!r}")
        if self.ic_file and self.problem == "sod":
            raise ConfigError(
                "ic_file", "the Sod tube is set up on lattices; use it with sedov or gresho"
            )
        allowed = {"sod": (1, 3), "sedov": (3,), "gresho": (2,), "kh": (2,)}[self.problem]
        if self.dim not in allowed:
            raise ConfigError(
                "dim", f"{self.problem} runs in {' or '.join(map(str, allowed))}-D, got {self.dim}"
            )
