"""Small snapshots written for the post-processing tests."""

import numpy as np

from hydrotools.io import write_snapshot
from hydrotools.sph.ics import cubic_lattice

#: H / spacing where the cubic spline's lattice moments match the continuum (test_estimates)
ETA = 2.6475


def lattice_snapshot(path, n=16, u=1.0, units=None, extra=None):
    """A uniform periodic lattice, rho = 1 in a unit box (internal units), as a snapshot."""
    pos = cubic_lattice((n, n, n), (0, 0, 0), (1, 1, 1))
    N = len(pos)
    gas = {
        "Coordinates": pos,
        "Velocities": np.zeros((N, 3)),
        "Masses": np.full(N, 1.0 / N),
        "ParticleIDs": np.arange(1, N + 1, dtype=np.uint64),
        "Density": np.ones(N),
        "SmoothingLength": np.full(N, ETA / n),
        "InternalEnergy": np.broadcast_to(u, N).astype(float),
        **(extra or {}),
    }
    units = units or {
        "UnitLength_in_cm": 1.0,
        "UnitMass_in_g": 1.0,
        "UnitVelocity_in_cm_per_s": 1.0,
    }
    return write_snapshot(
        path,
        time=0.0,
        box=np.ones(3),
        periodic=True,
        dim=3,
        units=units,
        gas=gas,
        parameters={"kernel": "cubic"},
    )
