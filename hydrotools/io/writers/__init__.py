"""Snapshot writers, one module per format: :mod:`~hydrotools.io.writers.hydrotools` (our
GADGET-4 dialect, and copies of any code's snapshot with fields added),
:mod:`~hydrotools.io.writers.swift` (snapshots in SWIFT's layout, SWIFT initial conditions) and
:mod:`~hydrotools.io.writers.gadget4` (GADGET-4 HDF5 initial conditions).
"""

from hydrotools.io.writers.hydrotools import add_to_copy, write_snapshot

__all__ = ["add_to_copy", "write_snapshot"]
