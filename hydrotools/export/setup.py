"""What the exporters share: the run's starting particles, the table of how each config option
maps to the target code, the refusal of what the code cannot express, and the files of an
export folder (written atomically)."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from hydrotools.config import describe
from hydrotools.errors import InputError
from hydrotools.io.datasets import atomic_path
from hydrotools.sph.config import SPHRunConfig

#: How an option maps: exactly, approximately (listed in the README), or not at all (refused
#: without ``--allow-approximate``, then listed with what the export does instead).
EXACT, APPROXIMATE, NONE = "exact", "approximate", "none"


@dataclasses.dataclass(frozen=True)
class Item:
    """One line of an export's mapping table."""

    option: str  #: dotted config key (``physics.winds``)
    ours: str  #: its value in the run
    theirs: str  #: what the target code gets (parameter, compile-time option)
    status: str  #: EXACT, APPROXIMATE or NONE
    note: str = ""


@dataclasses.dataclass
class StartState:
    """The particles a hydrotools run starts with, in its internal units.

    ``parts`` maps GADGET/SWIFT particle types to datasets by GADGET-4 name: 0 the gas
    (Coordinates, Velocities, Masses, ParticleIDs, InternalEnergy, SmoothingLength = support
    radius H, Density), 4 the stars a restart holds. Collisionless particles (type 1, dark
    matter) join here from the run's initial conditions once SPH configs have gravity; the
    exporters write every type they find.
    """

    cfg: SPHRunConfig
    box: np.ndarray
    dim: int
    units: dict[str, float]
    parts: dict[int, dict[str, np.ndarray]]
    parameters: dict

    @property
    def n_gas(self) -> int:
        """Gas particles (0 in a collisionless set-up)."""
        return len(self.parts[0]["Masses"]) if 0 in self.parts else 0


#: the datasets of dark matter and stars in exported initial conditions
COLLISIONLESS_FIELDS = ("Coordinates", "Velocities", "Masses", "ParticleIDs")

GAS_FIELDS = (
    "Coordinates",
    "Velocities",
    "Masses",
    "ParticleIDs",
    "InternalEnergy",
    "SmoothingLength",
    "Density",
)


def start_state(cfg: SPHRunConfig) -> StartState:
    """The particles of ``cfg`` as :func:`hydrotools.sph.simulation.run` starts them (after
    the first density and force pass, which sets H, rho and, for boxes, u at exactly T0)."""
    from hydrotools.sph.simulation import SPHSimulation

    sim = SPHSimulation(cfg)
    out = sim.output()
    parts = {}
    if len(out["gas"]["Masses"]):
        parts[0] = {k: out["gas"][k] for k in GAS_FIELDS}
    for ptype, name in ((1, "dark_matter"), (4, "stars")):
        if out.get(name) and len(out[name]["Masses"]):
            parts[ptype] = {k: out[name][k] for k in COLLISIONLESS_FIELDS}
    return StartState(cfg, out["box"], out["dim"], out["units"], parts, describe(cfg))


def refuse_inexpressible(items: list[Item], code: str, allow_approximate: bool) -> None:
    """Raise InputError naming every option ``code`` has no equivalent for, unless
    ``allow_approximate``."""
    missing = [i for i in items if i.status == NONE]
    if missing and not allow_approximate:
        what = "; ".join(f"{i.option} = {i.ours} ({i.note})" for i in missing)
        raise InputError(
            f"{code} has no equivalent of {what}. Pass --allow-approximate to export anyway "
            "(every approximation is listed in the exported README)"
        )


def prepare_folder(out: Path, force: bool) -> None:
    """Refuse an existing, non-empty export folder without ``force``."""
    if out.exists() and any(out.iterdir()) and not force:
        raise InputError(f"{out} already exists; pass --force to write into it")
    out.mkdir(parents=True, exist_ok=True)


def write_text(path: Path, text: str, executable: bool = False) -> Path:
    """Write a text file atomically."""
    with atomic_path(path) as tmp:
        tmp.write_text(text)
        if executable:
            tmp.chmod(tmp.stat().st_mode | 0o111)
    return path


def mapping_table(items: list[Item]) -> str:
    """The README's Markdown tables: exact, approximate, no equivalent."""
    out = []
    for status, title in (
        (EXACT, "Maps exactly"),
        (APPROXIMATE, "Maps approximately"),
        (NONE, "No equivalent (exported with --allow-approximate: what the export does instead)"),
    ):
        rows = [i for i in items if i.status == status]
        if not rows:
            continue
        out.append(f"### {title}\n\n| option | hydrotools | target | note |\n|---|---|---|---|")
        out.extend(f"| `{i.option}` | {i.ours} | {i.theirs} | {i.note} |" for i in rows)
        out.append("")
    return "\n".join(out)


def slurm_script(name: str, command: str, nodes: int = 1, tasks_per_node: int = 16) -> str:
    """A SLURM job script that runs ``command`` under mpiexec (sizes are starting points)."""
    return f"""#!/bin/bash -l
#SBATCH --job-name={name}
#SBATCH --nodes={nodes}
#SBATCH --ntasks-per-node={tasks_per_node}
#SBATCH --time=24:00:00
# set your account and partition:
##SBATCH --account=...
##SBATCH --partition=...

echo "Running on $SLURM_NNODES nodes ($SLURM_NTASKS tasks): $SLURM_NODELIST"
cd "$SLURM_SUBMIT_DIR"
{command}
"""


def box_power_of_two_bits(box: np.ndarray) -> list[int] | None:
    """GADGET-4's LONG_X/Y/Z_BITS of a periodic box: side_i = max(box) / 2^bits_i, or None
    when a ratio is not a power of two."""
    big = float(np.max(box))
    bits = []
    for side in box:
        k = np.log2(big / float(side))
        if abs(k - round(k)) > 1e-9:
            return None
        bits.append(round(k))
    return bits


def particle_counts(st: StartState) -> str:
    """``"4096 gas particles, 12 star particles"``."""
    names = {0: "gas", 1: "dark matter", 4: "star"}
    return ", ".join(
        f"{len(f['Masses'])} {names.get(t, f'type-{t}')} particles" for t, f in st.parts.items()
    )
