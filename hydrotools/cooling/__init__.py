"""Primordial H+He cooling from the Katz, Weinberg & Hernquist (1996, ApJS 105, 19) rates.

Layers, bottom up: :mod:`~hydrotools.cooling.rates` (Tables 1-2 as numba functions of T),
:mod:`~hydrotools.cooling.uvb` (photo-ionisation and photo-heating rates),
:mod:`~hydrotools.cooling.equilibrium` (eqs. 25-28), :mod:`~hydrotools.cooling.cooling`
(channels, Lambda_net, mu, u <-> T), :mod:`~hydrotools.cooling.evolve` (implicit isochoric
integration), :mod:`~hydrotools.cooling.tables` (grids as xarray datasets and fast lookups) and
:mod:`~hydrotools.cooling.model` (the :class:`CoolingModel` that users import, and the
:class:`Gas` config section it is made from).
"""

from hydrotools.cooling.model import CoolingModel, Gas
from hydrotools.cooling.uvb import Katz96UVB, NoUVB, TreecoolUVB, UVBackground, uvb_from_name

__all__ = [
    "CoolingModel",
    "Gas",
    "Katz96UVB",
    "NoUVB",
    "TreecoolUVB",
    "UVBackground",
    "uvb_from_name",
]
