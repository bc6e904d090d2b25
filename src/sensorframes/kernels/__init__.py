"""The compiled-speed kernels behind the public rotation functions: each a block kernel beside a short
per-sample reference the tests compare it with (NumPy only)."""
