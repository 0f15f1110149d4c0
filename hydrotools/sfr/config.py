"""Configuration of the ``hydrotools sfr`` commands (``configs/sh03.yaml``)."""

from __future__ import annotations

import dataclasses

from hydrotools.config import (
    ConfigError,
    non_negative,
    open_unit_interval,
    param,
    positive,
    section,
    unit_interval,
)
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
class Katz96Config:
    """The Katz96 simple star formation scheme."""

    c_star: float = param(0.1, doc="star formation efficiency", check=open_unit_interval)
    n_H_min: float = param(0.1, unit="cm^-3", doc="density floor", check=non_negative)
    E_SN: float = param(1e51, unit="erg", doc="energy per supernova", check=positive)
    imf_slope: float = param(2.35, doc="IMF slope (dN/dm ~ m^-slope)", check=positive)
    m_lo: float = param(0.1, unit="Msun", doc="IMF lower mass", check=positive)
    m_hi: float = param(100.0, unit="Msun", doc="IMF upper mass", check=positive)
    m_sn: float = param(8.0, unit="Msun", doc="lowest SN progenitor mass", check=positive)
    convergent_flow: bool = param(True, doc="form stars only where div v < 0 (Katz96)")

    def model(self) -> Katz96SF:
        """The :class:`~hydrotools.sfr.katz96.Katz96SF` these entries describe."""
        return Katz96SF(
            c_star=self.c_star,
            n_H_min=self.n_H_min,
            E_SN=self.E_SN,
            imf_slope=self.imf_slope,
            m_lo=self.m_lo,
            m_hi=self.m_hi,
            m_sn=self.m_sn,
            convergent_flow=self.convergent_flow,
        )


@dataclasses.dataclass(frozen=True)
class SH03Config:
    """SH03 model parameters, shared by ``hydrotools sfr`` and SPH runs with physics."""

    t0_star: float = param(2.1e9, unit="yr", doc="SF timescale at threshold", check=positive)
    beta: float = param(0.1, doc="mass fraction of massive stars", check=open_unit_interval)
    A0: float = param(1000.0, doc="cloud evaporation efficiency at threshold", check=positive)
    T_SN: float = param(1e8, unit="K", doc="supernova temperature", check=positive)
    T_cold: float = param(1000.0, unit="K", doc="cold cloud temperature", check=positive)
    wind_eta: float = param(2.0, doc="wind mass loading", check=positive)
    wind_chi: float = param(0.25, doc="fraction of SN energy in the wind", check=open_unit_interval)

    def __post_init__(self) -> None:
        if not self.T_cold < self.T_SN:
            raise ConfigError(
                "T_cold", f"must be below T_SN ({self.T_SN!r} K), got {self.T_cold!r} K"
            )

    def model(self, hydrogen_fraction: float, uvb: str, redshift: float) -> SH03Model:
        """The SH03 model with the Katz96 cooling of its hot phase (``uvb`` by name)."""
        from hydrotools.cooling import CoolingModel, uvb_from_name

        params = SH03Params(
            t0_star=self.t0_star,
            beta=self.beta,
            A0=self.A0,
            T_SN=self.T_SN,
            T_cold=self.T_cold,
            hydrogen_fraction=hydrogen_fraction,
        )
        return SH03Model(params, CoolingModel(hydrogen_fraction, uvb_from_name(uvb), redshift))


@dataclasses.dataclass(frozen=True)
class SFRConfig(SH03Config):
    """Everything the ``hydrotools sfr`` commands read; defaults are SH03's."""

    hydrogen_fraction: float = param(0.76, doc="hydrogen mass fraction X", check=open_unit_interval)
    uvb: str = param("none", doc="UV background of the hot phase's cooling")
    redshift: float = param(0.0, doc="redshift of the cooling (UVB, Compton)", check=non_negative)
    eos: EOSConfig = section(EOSConfig)
    evolve: SFREvolveConfig = section(SFREvolveConfig)
    kennicutt: KennicuttConfig = section(KennicuttConfig)
    katz96: Katz96Config = section(Katz96Config)


def build_model(cfg: SFRConfig) -> SH03Model:
    """The SH03 model (with its Katz96 hot-phase cooling) that ``cfg`` describes."""
    return cfg.model(cfg.hydrogen_fraction, cfg.uvb, cfg.redshift)
