"""Compiled kernels: the field, neighbour search and the simulator step, in numba.

An additional engine next to the numpy library; importing this package compiles nothing
until first use (kernels are cached on disk after the first compilation).
"""
