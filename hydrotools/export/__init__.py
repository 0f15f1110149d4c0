"""Hand a hydrotools set-up to the production codes: :mod:`~hydrotools.export.gadget4` and
:mod:`~hydrotools.export.swift` (run folders: initial conditions, parameter files,
compile-time options, job scripts, a README of how every option maps) and
:mod:`~hydrotools.export.cooling_tables` (Katz96 cooling as SWIFT's EAGLE tables or a
GADGET-4 TREECOOL). The file formats themselves are written by :mod:`hydrotools.io.writers`.
"""
