"""Finite elements: gmsh geometry and meshing, scikit-fem plane elasticity, platen bodies,
the reference continuum. Knows nothing of dem."""
