"""Halo catalogues: our friends-of-friends on a snapshot, GADGET-4's own catalogues, both as one
dataset layout, and the halo mass function against Sheth & Tormen (1999) and Tinker et al.
(2008) from colossus.

Units (GADGET-4's catalogue units): lengths in comoving kpc/h, masses in 1e10 Msun/h,
velocities peculiar km/s, star formation rates Msun/yr. A halo dataset (dim ``halo``, by
decreasing member count; ``axis`` x, y, z; ``ptype`` 0-5) holds

============================  ==================================================================
``n_members``, ``n_type``     FoF members, per particle type
``mass``, ``mass_type``       their mass, per type (gas ``ptype`` 0, dark matter 1, stars 4)
``sfr``                       star formation rate of the member gas
``centre_of_mass``            periodic centre of mass
``centre``                    potential minimum of the members (GADGET-4: ``GroupPos``, the
                              position of its most bound particle)
``velocity``                  mass-weighted mean peculiar velocity
``M_200c``, ``R_200c``        spherical overdensity of 200 rho_crit(z) about ``centre``, all
``M_200m``, ``R_200m``        particles; 200 rho_mean(z)
``member_ids``, ``offset``    the members' ParticleIDs, group by group (where known)
============================  ==================================================================

and attributes: the catalogue's origin, redshift, scale factor, h, box, cosmology, linking
length.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable
from pathlib import Path
from typing import Any

import h5py
import numpy as np
import xarray as xr

from hydrotools.constants import KPC, M_SUN
from hydrotools.cosmology.config import CosmologyConfig
from hydrotools.errors import DataFileError, InputError
from hydrotools.post import fof

#: catalogue units: comoving kpc/h, 1e10 Msun/h, km/s
LENGTH_UNIT = "kpc h^-1"
MASS_UNIT = "1e10 Msun h^-1"
VELOCITY_UNIT = "km s^-1"
#: the overdensities reported (200 rho_crit, 200 rho_mean)
DELTA = 200.0
#: potential softening when the snapshot states none: this fraction of the mean DM spacing
SOFTENING_OF_SPACING = 1.0 / 30.0

TYPES = np.arange(6)
_ptype_coord = xr.DataArray(
    TYPES,
    dims="ptype",
    attrs={"units": "1", "long_name": "particle type (0 gas, 1 dark matter, 4 stars, 5 BHs)"},
)
_axis_coord = xr.DataArray(
    np.array(["x", "y", "z"]), dims="axis", attrs={"units": "1", "long_name": "axis"}
)


def snapshot_cosmology(meta: Any) -> CosmologyConfig:
    """The flat LCDM cosmology a GADGET-4 snapshot's Parameters state:
    Omega0, OmegaLambda, OmegaBaryon, HubbleParam, Sigma8 and PrimordialIndex (the last
    two: N-GenIC's; the defaults where absent)."""
    p = meta.parameters
    if not meta.comoving:
        raise InputError(f"{meta.path}: not a cosmological snapshot (ComovingIntegrationOn 0)")
    missing = [k for k in ("Omega0", "OmegaLambda", "HubbleParam") if k not in p]
    if missing:
        raise InputError(f"{meta.path}: Parameters has no {', '.join(missing)} (the cosmology)")
    kw = {
        "Omega_m": float(p["Omega0"]),
        "Omega_Lambda": float(p["OmegaLambda"]),
        "h": float(p["HubbleParam"]),
    }
    if "OmegaBaryon" in p:
        kw["Omega_b"] = float(p["OmegaBaryon"])
    if float(p.get("Sigma8", 0) or 0) > 0:
        kw["sigma_8"] = float(p["Sigma8"])
    if float(p.get("PrimordialIndex", 0) or 0) > 0:
        kw["n_s"] = float(p["PrimordialIndex"])
    return CosmologyConfig(**kw)


def reference_densities(cosmo: CosmologyConfig, a: float) -> tuple[float, float]:
    """rho_crit(z) a^3 and rho_mean(z) a^3 [1e10 Msun/h per (comoving kpc/h)^3]: the
    critical and mean matter densities at scale factor ``a`` as comoving densities
    (:class:`hydrotools.cosmology.background.Background` in GADGET's h-scaled units)."""
    from hydrotools.cosmology.background import Background
    from hydrotools.units import UnitSystem

    units = UnitSystem(KPC, 1e10 * M_SUN, 1e5)
    bg = Background(cosmo, units, a_min=min(a, 0.5) * 0.5, a_max=1.0, n_bins=8)
    rho_c0 = bg.critical_density()
    e2 = (bg.hubble(a) / bg.H0) ** 2
    return rho_c0 * e2 * a**3, cosmo.Omega_m * rho_c0


#: codes whose files follow GADGET's comoving conventions: positions comoving L/h, masses M/h,
#: velocities sqrt(a) dx/dt, in the file's unit system
GADGET_DIALECTS = ("GADGET-4", "GADGET", "hydrotools")


def comoving_particles(snap: Any, ptype: int, with_sfr: bool = False) -> dict[str, np.ndarray]:
    """One type's positions [comoving kpc/h], peculiar velocities [km/s], masses
    [1e10 Msun/h], IDs, and (gas, ``with_sfr``) StarFormationRate [Msun/yr].

    GADGET-dialect files are read as stored (comoving h-units already: only the unit system's
    factors and sqrt(a) for the velocities); other codes' through the reader's physical cgs,
    x h / (a kpc) and m h / (1e10 Msun).
    """
    m = snap.meta
    a, h = m.scale_factor, m.hubble
    ids = snap.stored(ptype, "ParticleIDs").astype(np.int64)
    if m.code in GADGET_DIALECTS:
        u = m.units
        out = {
            "pos": snap.stored(ptype, "Coordinates").astype(float) * (u["UnitLength_in_cm"] / KPC),
            "vel": snap.stored(ptype, "Velocities").astype(float)
            * (u["UnitVelocity_in_cm_per_s"] / 1e5 * math.sqrt(a)),
            "mass": snap.stored(ptype, "Masses").astype(float)
            * (u["UnitMass_in_g"] / (1e10 * M_SUN)),
            "ids": ids,
        }
    else:
        ds = snap.particles(ptype, ["Coordinates", "Velocities", "Masses"])
        out = {
            "pos": np.asarray(ds["Coordinates"].values) * (h / (a * KPC)),
            "vel": np.asarray(ds["Velocities"].values) / 1e5,
            "mass": np.asarray(ds["Masses"].values) * (h / (1e10 * M_SUN)),
            "ids": ids,
        }
    if with_sfr and "StarFormationRate" in snap.fields(ptype):
        # Msun/yr in GADGET's files whatever the unit system; SWIFT: internal units, and
        # negative values that encode the last star formation time, not a rate
        sfr = snap.stored(ptype, "StarFormationRate").astype(float)
        if m.code not in GADGET_DIALECTS:
            sfr = np.asarray(snap.particles(ptype, ["StarFormationRate"])["StarFormationRate"])
            sfr = sfr * (365.25 * 86400 / M_SUN)  # g/s -> Msun/yr
        out["sfr"] = np.maximum(sfr, 0.0)
    return out


def _softening(meta: Any, spacing: float) -> tuple[float, str]:
    """Comoving Plummer-equivalent softening of the DM [kpc/h] from GADGET-4's Parameters
    (min(comoving, max physical / a)), else a fraction of the mean spacing."""
    p = meta.parameters
    cls = p.get("SofteningClassOfPartType1")
    if cls is not None and f"SofteningComovingClass{int(cls)}" in p:
        eps = float(p[f"SofteningComovingClass{int(cls)}"])
        maxphys = p.get(f"SofteningMaxPhysClass{int(cls)}")
        if maxphys is not None and float(maxphys) > 0:
            eps = min(eps, float(maxphys) / meta.scale_factor)
        return eps, f"the snapshot's SofteningComovingClass{int(cls)} (comoving, capped)"
    return SOFTENING_OF_SPACING * spacing, "1/30 of the mean DM spacing"


def find_haloes(
    snap: Any,
    b: float = 0.2,
    min_members: int = 32,
    progress: Callable[[str], None] | None = None,
    stream: Any = None,
    slabs: int = 8,
) -> xr.Dataset:
    """Friends-of-friends haloes of a cosmological snapshot, with their properties.

    The dark matter (PartType1) is linked with l = b (V / N_DM)^(1/3); gas, stars and black
    holes join the group of their nearest DM particle within l. ``min_members`` applies to
    the linked DM particles (so that the groups are those of a DM-only FoF). Centres are the
    potential minimum of the members (direct summation with the DM softening): it marks the
    densest, most bound region, as GADGET-4's GroupPos (its most bound particle) does, and
    does not wander with the noisy density estimates of a ~32-particle group. M_Delta /
    R_Delta come from every particle within the sphere, members or not.

    With a ``stream`` (:class:`~hydrotools.post.chunked.Stream`), the DM is linked from the
    files slab by slab (``slabs`` along x; :mod:`hydrotools.post.fof_stream`), giving the
    groups of the whole set; the properties are computed in memory either way.

    Returns
    -------
    xarray.Dataset
        The layout of this module's docstring.
    """
    say = progress or (lambda _msg: None)
    m = snap.meta
    if 1 not in m.counts:
        raise InputError(f"{m.path}: no dark matter (PartType1) to link")
    cosmo = snapshot_cosmology(m)
    a, h = m.scale_factor, m.hubble
    box = m.box_cm * (h / (a * KPC))
    types = sorted(t for t in m.counts if m.counts[t] > 0)
    parts = {t: comoving_particles(snap, t, with_sfr=(t == 0)) for t in types}
    dm = parts[1]
    n_dm = len(dm["mass"])
    ll = fof.linking_length(box, n_dm, b)
    say(f"linking {n_dm} DM particles, l = {ll:.5g} kpc/h comoving (b = {b:g})")
    if stream is None:
        labels = {1: fof.friends_of_friends(dm["pos"], box, ll, dm["ids"], min_members)}
    else:  # linked slab by slab from the files (the same groups: fof_stream)
        from hydrotools.post.fof_stream import streamed_friends_of_friends

        positions = snap.particles(1, ["Coordinates"], comoving=False)
        labels = {
            1: streamed_friends_of_friends(
                positions,
                h / (a * KPC),
                box,
                ll,
                dm["ids"],
                min_members,
                slabs=slabs,
                stream=stream,
                progress=say,
            )
        }
    for t in types:
        if t != 1:
            labels[t] = fof.attach(parts[t]["pos"], dm["pos"], labels[1], box, ll)
    n_groups = int(labels[1].max()) + 1
    say(f"{n_groups} groups of >= {min_members} DM particles; properties")
    cat = {k: np.concatenate([parts[t][k] for t in types]) for k in ("pos", "vel", "mass", "ids")}
    ptype = np.concatenate([np.full(len(parts[t]["mass"]), t) for t in types])
    label = np.concatenate([labels[t] for t in types])
    sfr = np.concatenate([parts[t].get("sfr", np.zeros(len(parts[t]["mass"]))) for t in types])
    eps, eps_why = _softening(m, ll / b)
    props = fof.group_properties(
        np.mod(cat["pos"], box), cat["mass"], cat["vel"], ptype, label, box, eps, sfr
    )
    rho_c, rho_m = reference_densities(cosmo, a)
    mass = props["mass_type"].sum(axis=1)
    r_guess = (3 * mass / (4 * math.pi * DELTA * rho_m)) ** (1 / 3)
    say(f"spherical overdensities of {n_groups} groups")
    radius, so_mass = fof.spherical_overdensity(
        cat["pos"],
        cat["mass"],
        box,
        props["centre"],
        np.array([DELTA * rho_c, DELTA * rho_m]),
        1.5 * r_guess,
    )
    members = props["members"]
    ds = catalogue_dataset(
        n_type=props["n_type"],
        mass_type=props["mass_type"],
        sfr=props["sfr"],
        centre_of_mass=props["centre_of_mass"],
        centre=props["centre"],
        velocity=props["velocity"],
        so={
            "M_200c": so_mass[:, 0],
            "R_200c": radius[:, 0],
            "M_200m": so_mass[:, 1],
            "R_200m": radius[:, 1],
        },
        member_ids=cat["ids"][members],
        member_type=ptype[members],
        offsets=props["offsets"],
    )
    ds.attrs.update(
        catalogue="hydrotools friends-of-friends",
        source=str(m.path),
        linking_length_b=b,
        linking_length=ll,
        linking_length_units="comoving kpc/h",
        linked_type=1,
        attached_types=", ".join(str(t) for t in types if t != 1),
        min_members=min_members,
        min_members_of="linked DM particles",
        centre_definition=f"potential minimum of the members (Plummer softening {eps:.4g} "
        f"kpc/h: {eps_why})",
        rho_crit_comoving=rho_c,
        rho_mean_comoving=rho_m,
        density_units="1e10 Msun/h per (comoving kpc/h)^3",
        **_snapshot_attrs(m, box, cosmo),
    )
    return ds


def _snapshot_attrs(meta: Any, box: np.ndarray, cosmo: CosmologyConfig) -> dict[str, Any]:
    return {
        "redshift": float(1 / meta.scale_factor - 1),
        "scale_factor": float(meta.scale_factor),
        "hubble": float(meta.hubble),
        "box_size": float(box[0]),
        "box_size_units": "comoving kpc/h",
        "Omega_m": cosmo.Omega_m,
        "Omega_b": cosmo.Omega_b,
        "Omega_Lambda": cosmo.Omega_Lambda,
        "sigma_8": cosmo.sigma_8,
        "n_s": cosmo.n_s,
        "units": "comoving kpc/h, 1e10 Msun/h, peculiar km/s (GADGET-4's catalogue units)",
    }


def catalogue_dataset(
    *,
    n_type: np.ndarray,
    mass_type: np.ndarray,
    sfr: np.ndarray | None,
    centre_of_mass: np.ndarray | None,
    centre: np.ndarray,
    velocity: np.ndarray,
    so: dict[str, np.ndarray],
    member_ids: np.ndarray | None = None,
    member_type: np.ndarray | None = None,
    offsets: np.ndarray | None = None,
) -> xr.Dataset:
    """The halo dataset layout from arrays in catalogue units (G haloes)."""
    g = len(centre)
    vec = ("halo", "axis")
    data: dict[str, tuple] = {
        "n_members": ("halo", n_type.sum(axis=1), "1", "FoF members (every type)"),
        "n_type": (("halo", "ptype"), n_type, "1", "FoF members of each particle type"),
        "mass": ("halo", mass_type.sum(axis=1), MASS_UNIT, "FoF mass"),
        "mass_type": (
            ("halo", "ptype"),
            mass_type,
            MASS_UNIT,
            "FoF mass of each particle type (gas 0, stars 4)",
        ),
        "centre": (vec, centre, LENGTH_UNIT, "centre: potential minimum (comoving)"),
        "velocity": (vec, velocity, VELOCITY_UNIT, "mass-weighted mean peculiar velocity"),
    }
    if sfr is not None:
        data["sfr"] = ("halo", sfr, "Msun yr^-1", "star formation rate of the member gas")
    if centre_of_mass is not None:
        data["centre_of_mass"] = (vec, centre_of_mass, LENGTH_UNIT, "centre of mass (comoving)")
    for key, values in so.items():
        kind = "rho_crit(z)" if key.endswith("c") else "rho_mean(z)"
        if key.startswith("M"):
            data[key] = ("halo", values, MASS_UNIT, f"mass within the sphere of 200 {kind}")
        else:
            data[key] = ("halo", values, LENGTH_UNIT, f"radius of mean density 200 {kind}")
    if member_ids is not None:
        data["member_ids"] = ("member", member_ids, "1", "ParticleIDs of the members, by halo")
        data["member_type"] = ("member", member_type, "1", "particle type of each member")
        data["offset"] = ("halo", offsets[:-1], "1", "first member of each halo in member_ids")
    ds = xr.Dataset(
        {
            k: xr.DataArray(v, dims=d, attrs={"units": u, "long_name": ln})
            for k, (d, v, u, ln) in data.items()
        },
        coords={
            "halo": xr.DataArray(
                np.arange(g), dims="halo", attrs={"units": "1", "long_name": "halo number"}
            ),
            "ptype": _ptype_coord,
            "axis": _axis_coord,
        },
    )
    return ds


# -- GADGET-4's catalogues -------------------------------------------------------------------


def catalogue_files(path: str | Path) -> tuple[Path, ...]:
    """Every file of a GADGET-4 ``fof_subhalo_tab_NNN[.K].hdf5`` catalogue."""
    path = Path(path)
    if not path.is_file():
        raise DataFileError(f"catalogue {path} does not exist")
    with h5py.File(path, "r") as f:
        if "Header" not in f or "Ngroups_Total" not in f["Header"].attrs:
            raise InputError(f"{path} is not a GADGET-4 group catalogue (no Header/Ngroups_Total)")
        n_files = int(f["Header"].attrs.get("NumFiles", 1))
    if n_files <= 1:
        return (path,)
    match = re.fullmatch(r"(.*)\.(\d+)\.hdf5", path.name)
    if match is None:
        raise InputError(f"{path}: NumFiles = {n_files} but the name is not BASE.K.hdf5")
    files = tuple(path.with_name(f"{match.group(1)}.{k}.hdf5") for k in range(n_files))
    for f in files:
        if not f.is_file():
            raise DataFileError(f"{path}: NumFiles = {n_files} but {f.name} does not exist")
    return files


def read_gadget4_catalogue(path: str | Path, snap: Any | None = None) -> xr.Dataset:
    """A GADGET-4 FoF/SUBFIND catalogue (``fof_subhalo_tab_*.hdf5``) in the halo layout.

    GADGET-4 writes its internal units (comoving kpc/h and 1e10 Msun/h for the usual unit
    system; its unit attributes are zero for catalogue fields): GroupPos (the most bound
    particle; without SUBFIND the centre of mass), GroupMass, GroupMassType, GroupLenType,
    GroupVel (the mean of the internal velocities w = a^2 dx/dt: divided by a to peculiar
    km/s), Group_M/R_Crit200 and Group_M/R_Mean200 (SUBFIND only; NaN without). ``snap``, if
    given, supplies the cosmology and is checked against the catalogue (time, box).
    """
    files = catalogue_files(path)
    groups: dict[str, list[np.ndarray]] = {}
    ids: list[np.ndarray] = []
    with h5py.File(files[0], "r") as f:
        hdr = dict(f["Header"].attrs)
        params = dict(f["Parameters"].attrs) if "Parameters" in f else {}
    for fp in files:
        with h5py.File(fp, "r") as f:
            if "Group" in f:
                for k, v in f["Group"].items():
                    groups.setdefault(k, []).append(np.asarray(v[...]))
            if "IDs" in f and "ID" in f["IDs"]:
                ids.append(np.asarray(f["IDs/ID"][...], dtype=np.int64))
    g = {k: np.concatenate(v) for k, v in groups.items()}
    n = int(np.asarray(hdr["Ngroups_Total"]).ravel()[0])
    a = float(hdr.get("Time", 1.0))
    if snap is not None:
        m = snap.meta
        if not math.isclose(a, m.scale_factor, rel_tol=1e-6) or not math.isclose(
            float(hdr.get("BoxSize", m.box[0])), float(m.box[0]), rel_tol=1e-6
        ):
            raise InputError(
                f"{path} does not belong to {m.path}: its Time {a:.6g} and BoxSize "
                f"{float(hdr.get('BoxSize', 0)):.6g}, the snapshot's {m.scale_factor:.6g} "
                f"and {float(m.box[0]):.6g}"
            )
    if n == 0 or "GroupLenType" not in g:
        g = {
            "GroupLenType": np.zeros((0, 6), np.int64),
            "GroupMassType": np.zeros((0, 6)),
            "GroupPos": np.zeros((0, 3)),
            "GroupVel": np.zeros((0, 3)),
        }
    nan = np.full(len(g["GroupPos"]), np.nan)
    so = {
        "M_200c": g.get("Group_M_Crit200", nan),
        "R_200c": g.get("Group_R_Crit200", nan),
        "M_200m": g.get("Group_M_Mean200", nan),
        "R_200m": g.get("Group_R_Mean200", nan),
    }
    n_type = np.asarray(g["GroupLenType"], dtype=np.int64)
    offsets = np.concatenate([[0], np.cumsum(n_type.sum(axis=1))])
    member_ids = np.concatenate(ids) if ids else None
    if member_ids is not None and member_ids.size != offsets[-1]:
        member_ids = None
    ds = catalogue_dataset(
        n_type=n_type,
        mass_type=np.asarray(g["GroupMassType"], dtype=float),
        sfr=np.asarray(g["GroupSFR"], dtype=float) if "GroupSFR" in g else None,
        centre_of_mass=None,
        centre=np.asarray(g["GroupPos"], dtype=float),
        velocity=np.asarray(g["GroupVel"], dtype=float) / a,
        so={k: np.asarray(v, dtype=float) for k, v in so.items()},
        member_ids=member_ids,
        member_type=None if member_ids is None else np.full(member_ids.size, -1),
        offsets=offsets,
    )
    h = float(params.get("HubbleParam", snap.meta.hubble if snap is not None else 1.0))
    ds.attrs.update(
        catalogue="GADGET-4 fof_subhalo_tab",
        source=", ".join(str(f) for f in files),
        redshift=float(1 / a - 1),
        scale_factor=a,
        hubble=h,
        box_size=float(hdr.get("BoxSize", np.nan)),
        box_size_units="comoving kpc/h",
        centre_definition="GroupPos (GADGET-4: the most bound particle with SUBFIND)",
        units="comoving kpc/h, 1e10 Msun/h, peculiar km/s (GADGET-4's catalogue units)",
    )
    keys = {
        "Omega0": "Omega_m",
        "OmegaBaryon": "Omega_b",
        "OmegaLambda": "Omega_Lambda",
        "Sigma8": "sigma_8",
        "PrimordialIndex": "n_s",
    }
    for theirs, ours in keys.items():
        if theirs in params:
            ds.attrs[ours] = float(params[theirs])
    if snap is not None:
        c = snapshot_cosmology(snap.meta)
        for ours in keys.values():
            ds.attrs.setdefault(ours, getattr(c, ours))
    return ds


def open_haloes(path: str | Path) -> xr.Dataset:
    """A halo catalogue: a ``post fof`` dataset or a GADGET-4 ``fof_subhalo_tab`` file."""
    from hydrotools.io import open_dataset

    path = Path(path)
    if not path.is_file():
        raise DataFileError(f"halo catalogue {path} does not exist")
    with h5py.File(path, "r") as f:
        gadget = "Header" in f and "Ngroups_Total" in f["Header"].attrs
    if gadget:
        return read_gadget4_catalogue(path)
    ds = open_dataset(path)
    if "M_200c" not in ds or "centre" not in ds:
        raise InputError(f"{path} is not a halo catalogue (no M_200c / centre)")
    return ds


def halo_cosmology(ds: xr.Dataset) -> CosmologyConfig:
    """The cosmology a halo dataset records."""
    keys = ("Omega_m", "Omega_b", "Omega_Lambda", "sigma_8", "n_s")
    missing = [k for k in keys[:1] if k not in ds.attrs]
    if missing:
        raise InputError(f"{ds.attrs.get('source', 'catalogue')}: no cosmology in its attributes")
    kw = {k: float(ds.attrs[k]) for k in keys if k in ds.attrs}
    kw["h"] = float(ds.attrs["hubble"])
    if "Omega_Lambda" not in kw:
        kw["Omega_Lambda"] = 1 - kw["Omega_m"]
    return CosmologyConfig(**kw)


# -- the mass function -----------------------------------------------------------------------


def mass_function(
    masses: np.ndarray, box_size: float, edges: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """dn/dlnM [h^3 Mpc^-3] of halo ``masses`` [Msun/h] in a box of side ``box_size``
    [Mpc/h], in bins ``edges`` [Msun/h]; returns (counts, dn/dlnM, Poisson error sqrt(N)/V
    dlnM)."""
    counts = np.histogram(masses, bins=edges)[0]
    norm = 1.0 / (box_size**3 * np.diff(np.log(edges)))
    return counts, counts * norm, np.sqrt(counts) * norm


def predicted_mass_function(
    cosmo: CosmologyConfig, redshift: float, masses: np.ndarray, model: str, mdef: str
) -> np.ndarray:
    """dn/dlnM [h^3 Mpc^-3] at ``masses`` [Msun/h] from colossus: ``sheth99`` (FoF masses)
    or ``tinker08`` (``200m``/``200c``), the Eisenstein & Hu (1998) linear spectrum."""
    from colossus.cosmology import cosmology
    from colossus.lss import mass_function as mf

    from hydrotools.cosmology.linear import colossus_cosmology

    cosmology.setCurrent(colossus_cosmology(cosmo))
    return np.asarray(
        mf.massFunction(masses, redshift, mdef=mdef, model=model, q_out="dndlnM"), dtype=float
    )


def mass_function_dataset(
    haloes: xr.Dataset, bins_per_dex: float = 4.0, min_particles: int = 100
) -> xr.Dataset:
    """The mass function of the FoF masses and of M_200m, with Sheth & Tormen (1999) beside
    the first and Tinker et al. (2008) beside the second, over bins from the mass of a halo
    of ``min_particles`` DM particles (FoF mass per DM particle of the haloes, baryons
    included) to the largest halo."""
    if haloes.sizes["halo"] == 0:
        raise InputError(f"{haloes.attrs.get('source', 'the catalogue')}: no haloes")
    h_units = 1e10  # catalogue masses are 1e10 Msun/h
    box = float(haloes.attrs["box_size"]) / 1e3  # kpc/h -> Mpc/h
    cosmo = halo_cosmology(haloes)
    z = float(haloes.attrs["redshift"])
    m_fof = haloes["mass"].values * h_units
    m_200m = haloes["M_200m"].values * h_units
    n_dm = haloes["n_type"].values[:, 1]
    # halo mass per DM particle (the DM particle and its share of gas and stars): the bins
    # start at the mass of a halo of ``min_particles`` DM particles
    m_dm = float(m_fof.sum() / n_dm.sum()) if n_dm.sum() else float("nan")
    m_lo = min_particles * m_dm
    top = np.nanmax(m_fof) if m_fof.size else m_lo * 10
    n_bins = max(1, math.ceil(math.log10(top * 1.0001 / m_lo) * bins_per_dex))
    edges = m_lo * 10 ** (np.arange(n_bins + 1) / bins_per_dex)
    centres = np.sqrt(edges[1:] * edges[:-1])
    counts, dn, err = mass_function(m_fof, box, edges)
    counts_m, dn_m, err_m = mass_function(m_200m[np.isfinite(m_200m)], box, edges)
    st = predicted_mass_function(cosmo, z, centres, "sheth99", "fof")
    tk = predicted_mass_function(cosmo, z, centres, "tinker08", "200m")
    dims = "M"
    unit = "h^3 Mpc^-3"
    var = {
        "count_fof": (counts, "1", "haloes per bin (FoF mass)"),
        "dndlnM_fof": (dn, unit, "dn/dlnM of FoF masses"),
        "dndlnM_fof_error": (err, unit, "Poisson error of dndlnM_fof, sqrt(N) / (V dlnM)"),
        "count_200m": (counts_m, "1", "haloes per bin (M_200m)"),
        "dndlnM_200m": (dn_m, unit, "dn/dlnM of M_200m"),
        "dndlnM_200m_error": (err_m, unit, "Poisson error of dndlnM_200m"),
        "sheth_tormen": (st, unit, "Sheth & Tormen (1999) dn/dlnM (FoF), colossus"),
        "tinker08": (tk, unit, "Tinker et al. (2008) dn/dlnM (200m), colossus"),
        "M_lo": (edges[:-1], "Msun h^-1", "lower bin edge"),
        "M_hi": (edges[1:], "Msun h^-1", "upper bin edge"),
    }
    ds = xr.Dataset(
        {
            k: xr.DataArray(v, dims=dims, attrs={"units": u, "long_name": ln})
            for k, (v, u, ln) in var.items()
        },
        coords={
            "M": xr.DataArray(
                centres,
                dims=dims,
                attrs={"units": "Msun h^-1", "long_name": "bin centre (geometric) halo mass"},
            )
        },
    )
    ds.attrs.update(
        {
            k: haloes.attrs[k]
            for k in ("redshift", "scale_factor", "hubble", "catalogue")
            if k in haloes.attrs
        },
        box_size_Mpc_h=box,
        halo_mass_per_dm_particle_Msun_h=float(m_dm),
        min_particles=min_particles,
        mass_range=f"{m_lo:.3g} to {top:.3g} Msun/h: from {min_particles} DM particles to the "
        "largest halo of the box",
        **{k: float(getattr(cosmo, k)) for k in ("Omega_m", "Omega_b", "h", "sigma_8", "n_s")},
    )
    return ds


def halo_row(haloes: xr.Dataset, halo: int) -> dict[str, Any]:
    """One halo's centre [comoving kpc/h], R_200c and members, refusing a missing number."""
    n = haloes.sizes["halo"]
    if not 0 <= halo < n:
        raise InputError(f"--halo {halo}: the catalogue has haloes 0 to {n - 1}")
    out = {
        "centre": haloes["centre"].values[halo],
        "R_200c": float(haloes["R_200c"].values[halo]),
        "member_ids": None,
    }
    if "member_ids" in haloes:
        start = int(haloes["offset"].values[halo])
        out["member_ids"] = haloes["member_ids"].values[
            start : start + int(haloes["n_members"].values[halo])
        ]
    return out
