"""Snapshot writers, one module per format: :mod:`~hydrotools.io.writers.hydrotools` (our
GADGET-4 dialect, and copies of any code's snapshot with fields added). Formats of other codes
(SWIFT's, GADGET-4 initial conditions) are new modules here.
"""

from hydrotools.io.writers.hydrotools import add_to_copy, write_snapshot

__all__ = ["add_to_copy", "write_snapshot"]
