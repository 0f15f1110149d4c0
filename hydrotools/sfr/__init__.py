"""Star formation and feedback: the Springel & Hernquist (2003) multiphase model, the Katz96
simple scheme, SH03 kinetic winds and the Kennicutt law the model is tuned to."""

from hydrotools.sfr.sh03 import SH03Model, SH03Params

__all__ = ["SH03Model", "SH03Params"]
