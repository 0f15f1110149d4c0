"""Interface fluxes from left and right primitive states, one module each, chosen by name.

Every module has the same face: ``flux(rho_l, u_l, v_l, w_l, p_l, rho_r, u_r, v_r, w_r, p_r,
gamma)`` returning the five normal flux densities (mass, normal and two transverse momenta,
energy) through the interface at x/t = 0. :data:`FLUXES` maps the config names to the modules.
"""

from hydrotools.grid.flux import exact, hllc, hlle

#: config name -> module, in the order of the kernel's index
FLUXES = {"exact": exact, "hllc": hllc, "hlle": hlle}

__all__ = ["FLUXES"]
