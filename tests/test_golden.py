"""The redesign changed no flight: the compiled engine, the swarm and the campaigns against
the outputs recorded before it (``golden.py``; the numpy engine's built-in flights are
checked in ``test_sim.py``, which flies them anyway)."""

from __future__ import annotations

import hashlib
import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from golden import BASELINE, OTHER_CPU_TOLERANCE, SAME_CPU

from wingfield.bench.cases import compiled_flight, traffic_scenario
from wingfield.campaign import run_batch
from wingfield.campaign.runs import ALERTING_COLUMNS, AVOIDABILITY_COLUMNS
from wingfield.io import load_scenario
from wingfield.io.campaign_file import load_campaign
from wingfield.sim import simulate

ROOT = Path(__file__).resolve().parents[1]
#: Where the compiled engine's flights differ from the baseline's at the last bits, and by
#: how much at most [m]: the redesigned step sums the repulsion of the UAVs of a run with
#: other roundings (1 ulp in a few bank commands of four-uav-crossing; the positions
#: round back to the same bits).
COMPILED_TOLERANCE = 1e-9


@pytest.mark.parametrize("name", sorted(BASELINE["simulate_compiled"]))
def test_the_compiled_engine_flies_the_baseline_flight(name: str) -> None:
    expected = BASELINE["simulate_compiled"][name]
    trajectory = simulate(load_scenario(name), engine="compiled")
    assert trajectory.time.size == expected["samples"]
    np.testing.assert_allclose(
        trajectory.position[-1], expected["final_position"], atol=COMPILED_TOLERANCE, rtol=0.0
    )
    arrivals = [None if math.isnan(t) else t for t in trajectory.time_to_goal.tolist()]
    assert arrivals == pytest.approx(expected["time_to_goal"], abs=1e-9)


def _swarm_flight(scenario_steps: tuple[object, int], **options: object) -> tuple[object, str]:
    scenario, steps = scenario_steps
    flight = compiled_flight(scenario, **options)  # type: ignore[arg-type]
    hashed = hashlib.sha256()
    for _ in range(steps):
        flight.step()
        hashed.update(flight.state.position.tobytes())
        hashed.update(flight.last_command.tobytes())
    return flight, hashed.hexdigest()


SWARMS = {
    # the neighbour ranges, each pair once (1000 UAVs)
    "traffic-1000-300": lambda: (traffic_scenario(1000, 7), 300),
    # the cell grid searched every step (100 UAVs)
    "traffic-100-400": lambda: (traffic_scenario(100, 3), 400),
}


@pytest.mark.parametrize("key", sorted(SWARMS))
def test_the_swarm_flies_the_baseline_flight(key: str) -> None:
    expected = BASELINE["swarm"][key]
    flight, hashed = _swarm_flight(SWARMS[key]())
    if SAME_CPU:
        assert hashed == expected["digest"]
    position = flight.state.position[0]  # type: ignore[attr-defined]
    tolerance = 0.0 if SAME_CPU else OTHER_CPU_TOLERANCE
    np.testing.assert_allclose(position, expected["final_position"], atol=tolerance, rtol=0.0)


def test_the_swarm_counts_the_baseline_separations() -> None:
    expected = BASELINE["swarm"]["traffic-100-400-checked"]
    flight, _ = _swarm_flight((traffic_scenario(100, 3), 400), count_violations=True)
    flight.finish()  # type: ignore[attr-defined]
    assert flight.violations == expected["violations"]  # type: ignore[attr-defined]
    # separations are ratios of order 1: the CPU's rounding moves them by ~1e-11
    rel = 1e-12 if SAME_CPU else 1e-9
    ratio = flight.min_separation_ratio  # type: ignore[attr-defined]
    assert ratio == pytest.approx(expected["min_separation_ratio"], rel=rel)
    closest = np.array([np.inf if v == "inf" else v for v in expected["closest_ratio"]])
    got = flight.closest_ratio  # type: ignore[attr-defined]
    assert np.array_equal(np.isinf(got), np.isinf(closest))
    finite = np.isfinite(closest)
    np.testing.assert_allclose(got[finite], closest[finite], rtol=rel)


#: Campaign columns and how far they may move [their units]: the compiled step of the
#: redesign rounds some last bits differently (it reassociates sums the old campaign
#: kernel did not), which leaves separations and times within 1e-9; UAVs that weave
#: without arriving drift further over their long flights (extra path: 4.3e-6 m measured).
CAMPAIGN_TOLERANCE = {"extra_path_m": 1e-4}


@pytest.mark.parametrize(
    ("path", "runs"),
    [
        ("docs/campaign-example/campaign.toml", 48),
        ("examples/campaigns/cooperative.toml", 32),
        ("examples/campaigns/multi.toml", 8),
    ],
)
def test_a_campaign_batch_flies_the_baseline_rows(path: str, runs: int) -> None:
    expected = BASELINE["campaign"][path]
    spec = replace(load_campaign(ROOT / path), runs=runs, batch_size=runs)
    columns = run_batch(spec, 0)
    # the baseline's columns, and since then the alerting figures at the start and, against
    # a non-cooperative intruder, the avoidability of each run
    added = [*ALERTING_COLUMNS]
    if getattr(spec.encounter, "avoidability", False):
        added += AVOIDABILITY_COLUMNS
    assert sorted(columns) == sorted([*expected, *added])
    for name in expected:
        values = columns[name]
        reference = np.array(
            [np.nan if value is None else value for value in expected[name]], dtype=np.float64
        )
        got = np.asarray(values, dtype=np.float64)
        tolerance = CAMPAIGN_TOLERANCE.get(name, 1e-9)
        np.testing.assert_allclose(got, reference, atol=tolerance, rtol=0.0, err_msg=name)
