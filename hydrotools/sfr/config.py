"""Configuration of the ``hydrotools sfr`` commands (``configs/sh03.yaml``).

The model sections are the models' own dataclasses: ``gas`` (:class:`~hydrotools.cooling.Gas`),
``sh03`` (:class:`~hydrotools.sfr.sh03.SH03Params`) and ``katz96``
(:class:`~hydrotools.sfr.katz96.Katz96SF`), the same sections an SPH run's ``physics`` holds.
"""

from __future__ import annotations

import dataclasses

from hydrotools.config import ConfigError, param, positive, section, unit_interval
from hydrotools.cooling.model import Gas
from hydrotools.sfr.katz96 import Katz96SF
from hydrotools.sfr.sh03 import SH03Model, SH03Params


@dataclasses.dataclass(frozen=True)
class EOSConfig:
    """Density grid of ``hydrotools sfr eos``."""

    nH_min: float = param(1e-3, unit="cm^-3", doc="lowest hydrogen density", check=positive)
    nH_max: float = param(1e4, unit="cm^-3", doc="highest hydrogen density", check=positive)
    n_points: int = param(
        351, doc="log-spaced points", check=lambda n: None if n >= 2 else "must be >= 2"
    )

    def __post_init__(self) -> None:
        if not self.nH_max > self.nH_min:
            raise ConfigError("nH_max", f"must exceed nH_min ({self.nH_min!r} cm^-3)")


@dataclasses.dataclass(frozen=True)
class SFREvolveConfig:
    """``hydrotools sfr evolve``: a multiphase parcel at fixed volume."""

    nH: float = param(1.0, unit="cm^-3", doc="initial hydrogen density", check=positive)
    T_hot0: float = param(1e6, unit="K", doc="initial hot-phase temperature", check=positive)
    x0: float = param(0.0, doc="initial cold mass fraction, in [0, 1)", check=unit_interval)
    t_end: float = param(1e9, unit="yr", doc="end time", check=positive)
    n_output: int = param(400, doc="log-spaced output times", check=positive)

    def __post_init__(self) -> None:
        if self.x0 >= 1.0:
            raise ConfigError("x0", "must be below 1 (some hot gas is needed)")


@dataclasses.dataclass(frozen=True)
class KennicuttConfig:
    """``hydrotools sfr kennicutt``: midplane densities from just above the threshold."""

    nH_max: float = param(1e4, unit="cm^-3", doc="densest midplane", check=positive)
    n_points: int = param(
        60, doc="log-spaced midplane densities", check=lambda n: None if n >= 4 else "must be >= 4"
    )


@dataclasses.dataclass(frozen=True)
class SFRConfig:
    """Everything the ``hydrotools sfr`` commands read; defaults are SH03's."""

    gas: Gas = section(Gas)
    sh03: SH03Params = section(SH03Params)
    eos: EOSConfig = section(EOSConfig)
    evolve: SFREvolveConfig = section(SFREvolveConfig)
    kennicutt: KennicuttConfig = section(KennicuttConfig)
    katz96: Katz96SF = section(Katz96SF)

    def model(self) -> SH03Model:
        """The SH03 model with the Katz96 cooling of its hot phase (``gas``)."""
        return SH03Model(self.sh03, self.gas.cooling())
