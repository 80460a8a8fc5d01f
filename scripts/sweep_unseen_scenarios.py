"""Fly many random unseen scenarios with the defaults and report every broken promise.

Usage (from the repository root)::

    .venv/bin/python scripts/sweep_unseen_scenarios.py SEED COUNT [KEY=VALUE,KEY=VALUE ...]

Each extra argument is a comma-separated set of ``--set`` overrides flown as its own
row after the defaults, e.g. ``guidance.k_rep0=45``. The scenarios are those of
``tests/unseen.py`` (the test suite flies 32 of them with seed 20261212).
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))

from unseen import write_random_scenarios

from wingfield.io import load_scenario
from wingfield.metrics import scenario_metrics
from wingfield.sim import simulate


def main(arguments: list[str]) -> None:
    seed, count = int(arguments[0]), int(arguments[1])
    override_sets = ["", *arguments[2:]]
    with tempfile.TemporaryDirectory() as folder:
        paths = write_random_scenarios(Path(folder), count, seed)
        for override_set in override_sets:
            overrides = [item for item in override_set.split(",") if item]
            failures = []
            for path in paths:
                scenario = load_scenario(path, overrides)
                metrics = scenario_metrics(simulate(scenario))
                if metrics.violations or not metrics.all_reached:
                    speeds = {a.id: a.airspeed for a in scenario.agents}
                    speeds.update(
                        {
                            o.id: float(sum(v * v for v in o.velocity) ** 0.5)
                            for o in scenario.obstacles
                        }
                    )
                    broken = [
                        f"{p.first}({speeds[p.first]:.1f} m/s)-{p.second}"
                        f"({speeds[p.second]:.1f} m/s) at "
                        f"{p.min_distance / p.protected_radius:.2f} b"
                        for p in metrics.pairs
                        if p.violated
                    ]
                    failures.append(f"{path.stem}: reached={metrics.all_reached} {broken}")
            label = override_set or "defaults"
            print(f"{label}: {count - len(failures)} of {count} kept every promise")
            for failure in failures:
                print(f"  {failure}")


if __name__ == "__main__":
    main(sys.argv[1:])
