"""Physical constants as plain cgs floats, taken once from :mod:`astropy.constants`.

numba cannot see astropy objects, so every kernel uses these module-level floats (numba
freezes module globals at compile time).
"""

import astropy.constants as _c
import astropy.units as _u

#: Boltzmann constant [erg K^-1]
K_BOLTZMANN: float = float(_c.k_B.cgs.value)
#: Proton mass [g]
M_PROTON: float = float(_c.m_p.cgs.value)
#: Planck constant [erg s]
H_PLANCK: float = float(_c.h.cgs.value)
#: Gravitational constant [cm^3 g^-1 s^-2]
G_NEWTON: float = float(_c.G.cgs.value)
#: Solar mass [g]
M_SUN: float = float(_c.M_sun.cgs.value)
#: Julian year [s]
YEAR: float = float((1 * _u.yr).to_value(_u.s))
#: Kiloparsec [cm]
KPC: float = float((1 * _u.kpc).to_value(_u.cm))
#: CMB temperature today [K] (Fixsen 2009, ApJ 707, 916)
T_CMB0: float = 2.7255
#: Adiabatic index of a monatomic ideal gas
GAMMA: float = 5.0 / 3.0
