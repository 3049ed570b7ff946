"""Compiled hot paths (Numba). Functions here take flat arrays and never validate input."""
