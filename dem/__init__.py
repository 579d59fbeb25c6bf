"""Bonded-particle DEM: packings, bonds and contacts, Numba kernels, explicit stepping,
static solve, fracture indices, energy ledger. Knows nothing of fem."""

try:  # before the first kernel module: a cache folder per version of the kernels
    from brittle.digest import use_kernel_cache
except ImportError:  # numpy or numba absent (an install without its dependencies): no kernels to cache
    pass
else:
    use_kernel_cache()
