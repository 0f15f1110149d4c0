"""SPH schemes, one folder each after SWIFT's ``src/hydro/<scheme>/``.

A scheme owns the thermal variable and its conversions (``hydro``), the particle fields and
constants the numba loops take, its per-particle hooks (``end_density``, ``prepare_force``,
``end_force``, ``time_step``), its pair interaction (``iact.pair``) and its snapshot fields
(``io``). The engine (:mod:`hydrotools.sph.step`, :mod:`hydrotools.sph.timebins`, the subgrid
coupling and the run) reaches a scheme only through :func:`of`, by the ``name`` of the run's
scheme parameters. The force loop (:func:`hydrotools.sph.forces.force_loop`) is compiled
against the one scheme's ``pair`` and ``end_force``, as SWIFT's are at configure time.

A second scheme (SPHENIX, MFM) is a new folder with the same face, its parameters a config
dataclass with its own ``name``, and an entry in :data:`SCHEMES`.
"""

from __future__ import annotations

from types import ModuleType
from typing import TYPE_CHECKING

from hydrotools.sph.schemes import gadget2

if TYPE_CHECKING:
    from hydrotools.sph.particles import SPHParams

#: the schemes by name
SCHEMES: dict[str, ModuleType] = {"gadget2": gadget2}


def of(params: SPHParams) -> ModuleType:
    """The scheme of a run's parameters (by ``params.scheme.name``)."""
    return SCHEMES[params.scheme.name]
