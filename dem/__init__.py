"""Bonded-particle DEM: packings, bonds and contacts, Numba kernels, explicit stepping,
static solve, fracture indices, energy ledger. Knows nothing of fem."""
