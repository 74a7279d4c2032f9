"""Graphs → C code → compiled, cached batch kernels; the NumPy boundary."""
