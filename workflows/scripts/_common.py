"""Helpers shared by the workflow scripts: reading the CLI's JSON, writing outputs atomically."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from hydrotools.io import atomic_path


def read_json(path: str | Path) -> dict[str, Any]:
    """Read one JSON file written by a ``hydrotools ... --json`` command.

    Parameters
    ----------
    path : str or Path
        The file.

    Returns
    -------
    dict
        Its content.
    """
    with open(path) as f:
        return json.load(f)


def write_json(data: dict[str, Any], path: str | Path) -> Path:
    """Write ``data`` as indented JSON, atomically.

    Parameters
    ----------
    data : dict
        JSON-ready content.
    path : str or Path
        Target file.

    Returns
    -------
    Path
        The written file.
    """
    path = Path(path)
    with atomic_path(path) as tmp:
        tmp.write_text(json.dumps(data, indent=2) + "\n")
    return path


def save_figure(fig: plt.Figure, path: str | Path) -> Path:
    """Save ``fig`` as PNG atomically and close it.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure.
    path : str or Path
        Target file.

    Returns
    -------
    Path
        The written file.
    """
    path = Path(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=120)
    plt.close(fig)
    return path
