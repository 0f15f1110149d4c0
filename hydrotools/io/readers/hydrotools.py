"""Snapshots written by hydrotools (:mod:`hydrotools.io.writers.hydrotools`).

The GADGET-4 dialect without per-dataset unit attributes (the :data:`GADGET_DIMENSIONS` table
gives them, in the run's unit system), plus hydrotools' own:

* ``Header/Code`` = ``"hydrotools <version>"`` (how the file is recognised);
* ``Header/BoxSizeXYZ`` (boxes need not be cubic) and ``Header/Dimension``;
* ``Parameters/Periodic`` and ``Parameters/hydrotools_parameters``, the run's parameter set as
  JSON, which names the SPH kernel (``kernel``; support radius H stored, so gamma_K = 1);
* a SWIFT-style ``Units`` group beside ``Parameters``' unit system;
* fields that :func:`~hydrotools.io.writers.add_to_copy` added to a copy of any code's
  snapshot carry ``units``, ``long_name`` and ``written_by`` (read by every reader).
"""

from __future__ import annotations

from typing import Any

import h5py

from hydrotools.io.readers.base import hydrotools_parameters, scalar, text
from hydrotools.io.readers.gadget import GadgetReader


class HydrotoolsReader(GadgetReader):
    code = "hydrotools"

    @classmethod
    def claims(cls, f: h5py.File) -> bool:
        return text(f["Header"].attrs.get("Code", b"")).startswith("hydrotools")

    def code_of(self, f: h5py.File) -> str:
        return self.code

    def parameters(self, f: h5py.File) -> dict[str, Any]:
        return hydrotools_parameters(f) or {}

    def comoving(self, f: h5py.File, parameters: dict[str, Any]) -> bool:
        return bool(int(scalar(f["Parameters"].attrs.get("ComovingIntegrationOn", 0)) or 0))

    def periodic(self, f: h5py.File, parameters: dict[str, Any]) -> bool:
        return bool(int(scalar(f["Parameters"].attrs.get("Periodic", 1))))

    def kernel(self, f: h5py.File, parameters: dict[str, Any]) -> tuple[str, float]:
        return str(parameters.get("kernel", "cubic")), 1.0
