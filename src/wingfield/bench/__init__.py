"""Benchmarks: the compiled kernels against plain numpy, numpy + a k-d tree, and the limits.

``python -m wingfield.bench [--quick] [--json]`` (or ``wingfield bench``) runs every case,
each in a fresh subprocess so that its peak resident memory is its own, and prints a
table (or, with ``--json``, a list of records). The cases live in
:mod:`wingfield.bench.cases`; :mod:`wingfield.bench.scaling` draws how the cost of a
step grows with the number of agents.
"""
