"""Numba kernels shared by the coordinate schemes (per-point loops, no validation)."""
