"""Friends-of-friends over a snapshot streamed chunk by chunk (issue 20, "Scale"): the groups
of :func:`hydrotools.post.fof.friends_of_friends` on the whole set, without holding its
positions at once.

The periodic box is cut into ``S`` slabs along x. For each slab, one pass over the chunks
(:func:`hydrotools.post.chunked.run`, on any scheduler: the tasks read and select) gathers the
particles within the slab or less than l from it (the ghosts); these are linked here
(:func:`~hydrotools.post.fof.link_roots`). Every pair closer than l lies whole in the slab of
either of its particles, so each friendship is found in some slab; the slabs' groups are then
joined through the particles they share (a ghost of one slab is owned by another): a
union-find over the slabs' group keys (the lowest global index of each local group), on the
few keys that ghosts touch. The result is each particle's root, the lowest index of its
group, which :func:`~hydrotools.post.fof.number_groups` numbers exactly as in memory.

Memory: one slab and its ghosts (a fraction 1/S + 2 l / L of the particles' positions), and
one int64 per particle for the keys (the labels the caller needs anyway). I/O: S passes over
the positions.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import Any

import numpy as np
import xarray as xr

from hydrotools.errors import InputError
from hydrotools.post.chunked import Stream, require, run
from hydrotools.post.fof import link_roots, number_groups


def _slab_members(ctx: dict[str, Any], part: dict[str, np.ndarray], offset: int) -> dict:
    """The chunk's particles in slab ``ctx["slab"]`` or within l of it: positions (link
    units, wrapped into the box), global indices, and whether the slab owns them."""
    box, ll, lo, width = ctx["box"], ctx["linking"], ctx["lo"], ctx["width"]
    x = np.mod(np.asarray(part["Coordinates"], dtype=np.float64) * ctx["to_unit"], box)
    x[x >= box] = 0.0
    d = np.mod(x[:, 0] - (lo - ll), box[0])
    keep = np.flatnonzero(d < width + 2 * ll)
    own = (x[keep, 0] >= lo) & (x[keep, 0] < lo + width)
    return {"pos": x[keep], "index": keep.astype(np.int64) + offset, "own": own}


def _gather(into: list[dict[str, np.ndarray]]) -> Callable[[Any], None]:
    def fold(result: Any) -> None:
        if result is not None:
            into.append(result)

    return fold


def _combine(a: dict[str, np.ndarray], b: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    return {k: np.concatenate([a[k], b[k]]) for k in a}


def _root(parent: np.ndarray, i: int) -> int:
    while parent[i] != i:
        parent[i] = parent[parent[i]]
        i = parent[i]
    return i


def streamed_roots(
    ds: xr.Dataset,
    to_unit: float,
    box: np.ndarray,
    linking: float,
    *,
    slabs: int = 8,
    stream: Stream | None = None,
    chunk_size: int | None = None,
    progress: Callable[[str], None] | None = None,
) -> np.ndarray:
    """Each particle's FoF root (the lowest global index of its group), slab by slab.

    Parameters
    ----------
    ds : xarray.Dataset
        Particles with ``Coordinates`` (any length unit; lazily read).
    to_unit : float
        Link units per unit of ``Coordinates`` (box and ``linking`` are in link units).
    box : ndarray, shape (3,)
        The periodic box [link units].
    linking : float
        l [link units].
    slabs : int
        S; fewer if a slab and its ghosts would reach half the box (then 1: one slab holding
        every particle, the in-memory case).
    stream, chunk_size
        As :func:`hydrotools.post.chunked.run`.
    progress : callable, optional
        Called with a line per slab.

    Returns
    -------
    ndarray of int64, shape (N,)
        The root of each particle; :func:`~hydrotools.post.fof.number_groups` of it is
        :func:`~hydrotools.post.fof.friends_of_friends` of the whole set.
    """
    require(ds, ["Coordinates"], "friends-of-friends")
    box = np.asarray(box, dtype=np.float64).reshape(3)
    n = ds.sizes["particle"]
    if not linking > 0 or np.any(box < 2 * linking):
        raise InputError(f"friends-of-friends: linking length {linking!r} and box {box}")
    s = max(1, int(slabs))
    while s > 1 and box[0] / s + 2 * linking >= box[0] / 2:
        s -= 1
    if s == 2:
        s = 1
    stream = stream or Stream()
    chunk = chunk_size or stream.chunk(8 * 8, 0, "friends-of-friends")
    width = box[0] / s
    key = np.full(n, -1, dtype=np.int64)  # owned particle -> its slab group's key
    edges = []  # (ghost's key in its slab, the ghost's global index)
    for k in range(s):
        ctx = {"box": box, "linking": linking, "lo": k * width, "width": width}
        ctx |= {"to_unit": to_unit, "slab": k}
        if s == 1:
            ctx["width"] = box[0] + 2 * linking  # everything, owned
            ctx["lo"] = 0.0
        got: list[dict[str, np.ndarray]] = []
        run(
            ds,
            ["Coordinates"],
            functools.partial(_slab_members, ctx),
            stream,
            chunk,
            combine=_combine,
            fold=_gather(got),
        )
        if not got:
            continue
        members = _combine_all(got)
        if s == 1:
            members["own"][:] = True
        root = link_roots(members["pos"], box, linking, periodic=True)
        index = members["index"]
        lowest = np.full(index.size, np.iinfo(np.int64).max, dtype=np.int64)
        np.minimum.at(lowest, root, index)
        local_key = lowest[root]
        own = members["own"]
        key[index[own]] = local_key[own]
        ghosts = ~own
        edges.append(np.stack([local_key[ghosts], index[ghosts]], axis=1))
        if progress is not None:
            progress(f"slab {k + 1}/{s}: {index.size} particles ({int(ghosts.sum())} ghosts)")
    if np.any(key < 0):
        raise InputError("friends-of-friends: some particles fell in no slab (positions?)")
    if edges:
        pairs = np.concatenate(edges)
        pairs[:, 1] = key[pairs[:, 1]]  # the ghost's key in the slab that owns it
        pairs = pairs[pairs[:, 0] != pairs[:, 1]]
    else:
        pairs = np.empty((0, 2), dtype=np.int64)
    if pairs.size:
        nodes = np.unique(pairs)
        a = np.searchsorted(nodes, pairs[:, 0])
        b = np.searchsorted(nodes, pairs[:, 1])
        parent = np.arange(nodes.size)
        for i, j in zip(a.tolist(), b.tolist(), strict=True):
            ri, rj = _root(parent, i), _root(parent, j)
            if ri != rj:  # the lower key (nodes are sorted) becomes the root
                parent[max(ri, rj)] = min(ri, rj)
        top = np.array([_root(parent, i) for i in range(nodes.size)], dtype=np.int64)
        where = np.searchsorted(nodes, key)
        hit = (where < nodes.size) & (nodes[np.minimum(where, nodes.size - 1)] == key)
        key[hit] = nodes[top[where[hit]]]
    return key


def _combine_all(parts: list[dict[str, np.ndarray]]) -> dict[str, np.ndarray]:
    return {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}


def streamed_friends_of_friends(
    ds: xr.Dataset,
    to_unit: float,
    box: np.ndarray,
    linking: float,
    ids: np.ndarray,
    min_members: int = 32,
    **kw: Any,
) -> np.ndarray:
    """:func:`~hydrotools.post.fof.friends_of_friends` of ``ds``'s positions x ``to_unit``,
    streamed (:func:`streamed_roots`; ``kw`` its options): the same group numbers."""
    root = streamed_roots(ds, to_unit, box, linking, **kw)
    return number_groups(root, np.asarray(ids), min_members)
