"""The only package that touches files: datasets (netCDF4 via h5netcdf), atomic writes, and
snapshots (:mod:`~hydrotools.io.readers` for every code's, :mod:`~hydrotools.io.writers` for
ours)."""

from hydrotools.io.datasets import (
    atomic_path,
    check_not_input,
    check_output,
    open_dataset,
    write_dataset,
)
from hydrotools.io.readers import open_snapshot, read_snapshot
from hydrotools.io.writers import add_to_copy, write_snapshot

__all__ = [
    "add_to_copy",
    "atomic_path",
    "check_not_input",
    "check_output",
    "open_dataset",
    "open_snapshot",
    "read_snapshot",
    "write_dataset",
    "write_snapshot",
]
