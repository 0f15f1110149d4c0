"""The only package that touches files: datasets (netCDF4 via h5netcdf) and atomic writes."""

from hydrotools.io.datasets import atomic_path, check_output, open_dataset, write_dataset

__all__ = ["atomic_path", "check_output", "open_dataset", "write_dataset"]
