"""Numeric core: the mesh as read, the weld, topology, geometry, nesting, exact predicates.

Everything here measures; nothing decides what is a problem (that is `meshcheck.checks`).
Whole-array numpy, with compiled kernels (`kernels`) for the passes numpy cannot express.
"""
