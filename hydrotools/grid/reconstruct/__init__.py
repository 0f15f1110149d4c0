"""Reconstructions of face values from cell averages, one module each, chosen by name.

Every module has the same face: ``STENCIL`` (the cells either side a face value reads) and
``reconstruct(w, lo, hi, wm, wp)``, which fills the left- and right-face primitive values of
cells ``lo..hi-1`` of one row ``w`` (nvar, n). :data:`RECONSTRUCTIONS` maps the config names
to the modules; the row kernel (:mod:`hydrotools.grid.kernels`) selects one by its index.
"""

from hydrotools.grid.reconstruct import constant, minmod, plm_mc, ppm, vanleer

#: config name -> module, in the order of the kernel's index
RECONSTRUCTIONS = {
    "constant": constant,
    "plm_mc": plm_mc,
    "minmod": minmod,
    "vanleer": vanleer,
    "ppm": ppm,
}

__all__ = ["RECONSTRUCTIONS"]
