"""numba kernels: jitted functions on numpy arrays and scalars only."""
