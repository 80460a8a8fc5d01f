"""Fly encounter files with the law and unmitigated, and print a Markdown table.

Each file is imported as ``wingfield run FILE --set scale.speed_mps=V`` does
(:mod:`wingfield.io.encounter_file`), flown with the scenario's law (the default Cauchy
field) and with ``--method none`` (the unmitigated baseline: the UAV flies straight to
its goal), on the numpy engine. For information, the table also gives the recorded
encounter's horizontal closest approach (unscaled, both aircraft on their recorded
tracks) and the vertical separation there, which the 2-D simulation does not fly.

Usage::

    python scripts/encounter_table.py ../shared/data/encounters/mit-ll-uncor/[1-5].txt \\
        [--speed 15]
"""

from __future__ import annotations

import argparse
import math
from dataclasses import replace
from pathlib import Path

import numpy as np

from wingfield.io.encounter_file import Encounter, load_encounter, read_encounter
from wingfield.metrics import scenario_metrics
from wingfield.sim import Scenario, simulate

FOOT = 0.3048


def _recorded_cpa(encounter: Encounter) -> tuple[float, float]:
    """Horizontal closest approach [m] of the recorded tracks (own against the first
    intruder, at the own samples) and the vertical separation there [m] (NaN without
    altitudes)."""
    own, intruder = encounter.aircraft[:2]
    east = np.interp(own.time, intruder.time, intruder.position[:, 0])
    north = np.interp(own.time, intruder.time, intruder.position[:, 1])
    distance = np.hypot(own.position[:, 0] - east, own.position[:, 1] - north)
    closest = int(np.argmin(distance))
    vertical = math.nan
    if own.altitude is not None and intruder.altitude is not None:
        height = np.interp(own.time[closest], intruder.time, intruder.altitude)
        vertical = abs(float(own.altitude[closest] - height))
    return float(distance[closest]), vertical


def _unmitigated(scenario: Scenario) -> Scenario:
    agents = tuple(agent.with_guidance({"method": "none"}) for agent in scenario.agents)
    return replace(scenario, agents=agents)


def _cell(value: float | None, digits: int = 1) -> str:
    return "-" if value is None else f"{value:.{digits}f}"


def main() -> None:
    """Print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("files", nargs="+", type=Path)
    parser.add_argument("--speed", type=float, default=15.0, help="scale.speed_mps [m/s]")
    arguments = parser.parse_args()
    print(
        "| file | k | intruder [m/s] | b [m] | law: reached, time [s] | law: min sep [m] (/ b) "
        "| none: reached, time [s] | none: min sep [m] (/ b) | max bank [deg] "
        "| recorded CPA [ft], scaled [m], vertical [ft] |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    for path in arguments.files:
        scenario = load_encounter(path, [f"scale.speed_mps={arguments.speed!r}"])
        encounter = read_encounter(path)
        own = encounter.aircraft[0]
        k = arguments.speed / float(np.hypot(*own.velocity[0]))
        intruder = scenario.obstacles[0]
        assert intruder.track is not None
        intruder_speed = float(np.hypot(*intruder.velocity))
        rows = []
        for flown in (scenario, _unmitigated(scenario)):
            metrics = scenario_metrics(simulate(flown, engine="numpy"))
            agent = metrics.agents[0]
            rows.append(
                (
                    f"{'yes' if agent.reached_goal else 'no'}, {_cell(agent.time_to_goal)}",
                    f"{metrics.min_separation:.1f} ({metrics.min_separation_ratio:.2f})",
                    math.degrees(agent.max_bank),
                )
            )
        cpa, vertical = _recorded_cpa(encounter)
        print(
            f"| {path.name} | {k:.3f} | {intruder_speed:.1f} | {intruder.protected_radius:g} "
            f"| {rows[0][0]} | {rows[0][1]} | {rows[1][0]} | {rows[1][1]} | {rows[0][2]:.1f} "
            f"| {cpa / FOOT:.0f}, {cpa * k**2:.1f}, {vertical / FOOT:.0f} |"
        )


if __name__ == "__main__":
    main()
