"""The SPH engine: GADGET-2's entropy-conserving, variable-smoothing-length SPH.

Smoothing-length convention (GADGET's and SWIFT's snapshots): ``H`` is the kernel's support
radius, W(r, H) = 0 for r >= H; the seed's h (support 2h for the cubic spline) is H/2.
"""
