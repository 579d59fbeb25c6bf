"""Bonded-particle DEM: packings, bonds and contacts, Numba kernels, explicit stepping,
static solve, fracture indices, energy ledger. Knows nothing of fem."""

from brittle.digest import use_kernel_cache

use_kernel_cache()  # before the first kernel module: a cache folder per version of the kernels
