"""``python -m wingfield.bench``: run the benchmarks (see :mod:`wingfield.bench.runner`)."""

from __future__ import annotations

import sys

from wingfield.bench.runner import main

sys.exit(main())
