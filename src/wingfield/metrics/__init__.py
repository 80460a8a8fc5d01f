"""Metrics: separation, violations, path and control figures, one definition each.

- :mod:`~wingfield.metrics.steps`: the quantities of one step every metric is built from;
- :mod:`~wingfield.metrics.scenario`: the figures of a flown scenario, from its trajectory;
- :mod:`~wingfield.metrics.running`: the same figures accumulated step by step (campaigns).
"""

from wingfield.metrics.running import RunningMetrics, agent_pairs
from wingfield.metrics.scenario import (
    AgentMetrics,
    PairMetrics,
    ScenarioMetrics,
    agent_metrics,
    extreme_pairs,
    pair_metrics,
    pair_min_distances,
    scenario_metrics,
    separation_ratio,
)
from wingfield.metrics.steps import (
    DEFAULT_REVERSAL_DEADBAND,
    count_reversals,
    extra_path_length,
    path_increment,
    reversal_sign,
    step_separation,
    update_reversals,
)

__all__ = [
    "DEFAULT_REVERSAL_DEADBAND",
    "AgentMetrics",
    "PairMetrics",
    "RunningMetrics",
    "ScenarioMetrics",
    "agent_metrics",
    "agent_pairs",
    "count_reversals",
    "extra_path_length",
    "extreme_pairs",
    "pair_metrics",
    "pair_min_distances",
    "path_increment",
    "reversal_sign",
    "scenario_metrics",
    "separation_ratio",
    "step_separation",
    "update_reversals",
]
