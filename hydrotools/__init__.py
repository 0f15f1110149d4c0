"""hydrotools: primordial cooling, SH03 multiphase star formation and small SPH boxes.

The physics kernels live in the sub-packages (``hydrotools.cooling``, ...); files are touched
only by ``hydrotools.io``; the command line (``hydrotools ...``) is a thin layer in
``hydrotools.cli``.
"""

from hydrotools._version import __version__

__all__ = ["__version__"]
