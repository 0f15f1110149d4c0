"""xarray datasets on disk: netCDF4 through h5netcdf, written atomically, self-describing.

Conventions every output follows:

* every data variable and coordinate carries CF-style ``units`` and ``long_name`` attributes
  (:func:`write_dataset` refuses a dataset that lacks one: that is a bug, not a user error);
* global attributes ``hydrotools_version``, ``created`` (UTC, ISO 8601), ``command`` and
  ``parameters`` (the full parameter set as JSON, itself a valid config file);
* the file is written to a temporary name in the target folder and renamed into place, so an
  interrupted or failed write never replaces a good file with half of one.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import json
import os
import tempfile
from collections.abc import Iterable, Iterator, Mapping
from pathlib import Path
from typing import Any

import xarray as xr

from hydrotools import interrupt
from hydrotools._version import __version__
from hydrotools.errors import DataFileError, InputError


def check_output(path: str | Path, force: bool) -> Path:
    """Refuse to overwrite ``path`` unless ``force``; create its parent folders.

    Call it before the work starts, so that a refused output costs nothing.
    """
    path = Path(path)
    if path.exists() and not force:
        raise InputError(f"{path} exists; pass --force to overwrite it")
    if path.exists() and path.is_dir():
        raise InputError(f"{path} is a directory, not a file")
    check_folder(path.parent)
    return path


def check_not_input(
    outputs: Iterable[str | Path | None], inputs: Iterable[str | Path | None]
) -> None:
    """Refuse an output that is one of the inputs, whatever path names it (links included).

    ``--force`` allows overwriting an earlier output, never the data a command reads: the
    write is atomic, so the input would be replaced by the result. None entries (an option
    not given) are skipped.

    Raises
    ------
    InputError
        Naming the output and the input it would replace.
    """
    ins = [Path(p) for p in inputs if p is not None]
    for out in (Path(p) for p in outputs if p is not None):
        for src in ins:
            same = out.resolve() == src.resolve() or (
                out.exists() and src.exists() and os.path.samefile(out, src)
            )
            if same:
                raise InputError(
                    f"output {out} is the input {src}; write the result to another file"
                )


def check_folder(folder: str | Path) -> Path:
    """Create ``folder`` (and its parents) if needed and check that files can be made in it,
    by making and removing one; a folder that cannot take the outputs raises InputError."""
    folder = Path(folder)
    above = next((p for p in (folder, *folder.parents) if p.exists()), None)
    if above is not None and not above.is_dir():
        raise InputError(f"cannot write into {folder}: {above} is a file, not a folder")
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(prefix=".hydrotools-", suffix=".probe", dir=folder)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        why = exc.strerror or str(exc)
        raise InputError(f"cannot write into {folder}: {why}") from None
    return folder


@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it onto ``path`` if the block succeeds.

    On any exception the temporary file is removed and ``path`` is left untouched; so it is
    when a Ctrl-C was swallowed meanwhile (:func:`hydrotools.interrupt.check`).
    """
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    except OSError as exc:
        raise InputError(f"cannot write {path}: {exc.strerror or exc}") from None
    os.close(fd)
    tmp_path = Path(tmp)
    os.chmod(tmp_path, 0o666 & ~_umask())  # mkstemp makes 0600; outputs get the usual mode
    try:
        yield tmp_path
        interrupt.check()
        os.replace(tmp_path, path)
    finally:
        if tmp_path.exists():
            tmp_path.unlink()


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _check_attrs(ds: xr.Dataset) -> None:
    missing = [
        name
        for name, var in {**ds.coords, **ds.data_vars}.items()
        if "units" not in var.attrs or "long_name" not in var.attrs
    ]
    if missing:
        raise ValueError(
            f"dataset variables without units/long_name: {', '.join(map(str, missing))}"
        )


def write_dataset(
    ds: xr.Dataset,
    path: str | Path,
    *,
    parameters: Mapping[str, Any],
    command: str = "",
    force: bool = False,
) -> Path:
    """Write ``ds`` to netCDF4 (h5netcdf engine) atomically, with provenance attributes.

    Parameters
    ----------
    ds : xarray.Dataset
        Every variable and coordinate must have ``units`` and ``long_name``.
    path : str or Path
        Target file; parent folders are created.
    parameters : mapping
        The full parameter set that produced ``ds`` (stored as JSON).
    command : str
        The command line or API call that produced it.
    force : bool
        Overwrite an existing file.

    Returns
    -------
    Path
        The written file.
    """
    _check_attrs(ds)
    path = check_output(path, force)
    ds = ds.copy()
    ds.attrs.update(
        hydrotools_version=__version__,
        created=_dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
        command=command,
        parameters=json.dumps(parameters, sort_keys=True),
    )
    encoding = {name: {"zlib": True, "complevel": 4} for name in ds.data_vars}
    with atomic_path(path) as tmp:
        ds.to_netcdf(tmp, engine="h5netcdf", encoding=encoding, invalid_netcdf=False)
    return path


def open_dataset(path: str | Path) -> xr.Dataset:
    """Read a dataset written by hydrotools (or any netCDF4 file) fully into memory."""
    path = Path(path)
    if not path.is_file():
        raise DataFileError(f"{path} does not exist")
    try:
        with xr.open_dataset(path, engine="h5netcdf") as ds:
            return ds.load()
    except (OSError, ValueError, RuntimeError, KeyError) as exc:  # h5py's for damaged files
        raise DataFileError(f"cannot read {path} as a netCDF4 dataset: {exc}") from None
