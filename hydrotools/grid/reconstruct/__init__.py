"""Reconstructions of face values from cell averages, chosen by name.

Every module has the same face: ``STENCIL`` (the cells either side a face value reads) and
``reconstruct(w, lo, hi, wm, wp)``, which fills the left- and right-face primitive values of
cells ``lo..hi-1`` of one row ``w`` (nvar, n); the PLM module's ``reconstruct`` takes the
limiter code as a last argument (:data:`PLM_LIMITERS`). :data:`RECONSTRUCTIONS` maps the
config names to the modules; the row kernel (:mod:`hydrotools.grid.kernels`) selects one by
its index.
"""

from hydrotools.grid.reconstruct import constant, plm, ppm

#: config name -> module, in the order of the kernel's index
RECONSTRUCTIONS = {
    "constant": constant,
    "plm_mc": plm,
    "minmod": plm,
    "vanleer": plm,
    "ppm": ppm,
}
#: config name of a piecewise-linear reconstruction -> its limiter code in :mod:`.plm`
PLM_LIMITERS = {"plm_mc": plm.MC, "minmod": plm.MINMOD, "vanleer": plm.VANLEER}

__all__ = ["PLM_LIMITERS", "RECONSTRUCTIONS"]
