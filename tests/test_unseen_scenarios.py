"""Scenarios the defaults were never tuned on: the paper's promises must hold for them too."""

from __future__ import annotations

from pathlib import Path

import pytest
from unseen import write_random_scenarios

from wingfield.io import load_scenario
from wingfield.metrics import scenario_metrics
from wingfield.sim import simulate

SEED = 20261212
COUNT = 32


@pytest.fixture(scope="module")
def scenario_files(tmp_path_factory: pytest.TempPathFactory) -> list[Path]:
    return write_random_scenarios(tmp_path_factory.mktemp("unseen"), COUNT, SEED)


@pytest.mark.parametrize("index", range(COUNT))
def test_unseen_scenario_flown_with_defaults_keeps_separation_and_arrives(
    scenario_files: list[Path], index: int
) -> None:
    scenario = load_scenario(scenario_files[index])
    metrics = scenario_metrics(simulate(scenario))
    violated = [(p.first, p.second, round(p.min_distance, 1)) for p in metrics.pairs if p.violated]
    assert violated == []
    assert metrics.all_reached, [a.id for a in metrics.agents if not a.reached_goal]
