"""hydrotools: primordial cooling, SH03 multiphase star formation and small SPH boxes.

The physics kernels live in the sub-packages (``hydrotools.cooling``, ...); files are touched
only by ``hydrotools.io``; the command line (``hydrotools ...``) is a thin layer in
``hydrotools.cli``. Importing hydrotools chooses numba's threading layer unless the
environment names one (:mod:`hydrotools.threads`).
"""

from hydrotools._version import __version__
from hydrotools.threads import quiet_threading

quiet_threading()  # before any numba kernel starts its threads: see hydrotools.threads

__all__ = ["__version__"]
