"""Results at the edge: metrics as JSON-ready dicts (file units) and trajectory tables."""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any

import numpy as np

from wingfield.atomic import atomic_path
from wingfield.metrics import AgentMetrics, PairMetrics, ScenarioMetrics
from wingfield.sim.trajectory import Trajectory

__all__ = [
    "TRAJECTORY_COLUMNS",
    "TRAJECTORY_FORMATS",
    "metrics_to_dict",
    "trajectory_table",
    "write_trajectory",
]

#: Columns of the trajectory table, one row per body per sample.
TRAJECTORY_COLUMNS = (
    "time_s",
    "id",
    "kind",
    "x_m",
    "y_m",
    "course_deg",
    "bank_deg",
    "bank_command_deg",
    "roll_rate_deg_s",
    "active",
)
#: File formats of :func:`write_trajectory`.
TRAJECTORY_FORMATS = ("csv", "parquet")


def _finite_or_none(value: float | None, digits: int = 6) -> float | None:
    if value is None or not math.isfinite(value):
        return None
    return round(float(value), digits)


def _agent_dict(agent: AgentMetrics) -> dict[str, Any]:
    return {
        "id": agent.id,
        "reached_goal": agent.reached_goal,
        "time_to_goal_s": _finite_or_none(agent.time_to_goal),
        "path_length_m": _finite_or_none(agent.path_length),
        "extra_path_length_m": _finite_or_none(agent.extra_path_length),
        "max_cross_track_m": _finite_or_none(agent.max_cross_track),
        "rms_cross_track_m": _finite_or_none(agent.rms_cross_track),
        "max_bank_deg": _finite_or_none(math.degrees(agent.max_bank)),
        "fraction_at_bank_limit": _finite_or_none(agent.fraction_at_bank_limit),
        "bank_reversals_per_min": _finite_or_none(agent.bank_reversals_per_min),
        "rms_roll_rate_deg_s": _finite_or_none(math.degrees(agent.rms_roll_rate)),
    }


#: The alerting figures of a pair, each with the unit of its JSON key.
_ALERTING_UNITS = (
    ("range", "m"),
    ("time_to_cpa", "s"),
    ("distance_at_cpa", "m"),
    ("horizontal_miss_distance", "m"),
    ("tau_mod", "s"),
    ("closure_rate", "mps"),
)


def _pair_dict(pair: PairMetrics) -> dict[str, Any]:
    return {
        "ids": [pair.first, pair.second],
        "min_distance_m": _finite_or_none(pair.min_distance),
        "time_of_min_distance_s": _finite_or_none(pair.time_of_min_distance),
        "protected_radius_m": _finite_or_none(pair.protected_radius),
        "violated": pair.violated,
        "at_start": {
            f"{name}_{unit}": _finite_or_none(float(getattr(pair.at_start, name)))
            for name, unit in _ALERTING_UNITS
        },
        "well_clear_distance_m": _finite_or_none(pair.well_clear.distance),
        "well_clear_tau_mod_s": _finite_or_none(pair.well_clear.tau_mod),
        "first_loss_of_well_clear_s": _finite_or_none(pair.first_loss_of_well_clear),
    }


def _pair_ids(pair: PairMetrics | None) -> list[str] | None:
    return None if pair is None else [pair.first, pair.second]


def metrics_to_dict(metrics: ScenarioMetrics) -> dict[str, Any]:
    """The metrics as one JSON-ready dict, in file units (metres, seconds, degrees).

    Keys: ``scenario``, ``method``, ``all_reached``, ``violations``;
    ``min_separation_m`` (the smallest closest approach over all pairs) and
    ``min_separation_ids`` (its pair); ``min_separation_ratio`` (the smallest closest
    approach over the pair's protected radius, over all pairs) and
    ``min_separation_ratio_ids`` (its pair, not always the same); these four are ``None``
    when the scenario has no pair (a single agent and no obstacle).
    ``fleet_bank_reversals_per_min`` (all agents' reversals over all their flight
    minutes), ``worst_agent_bank_reversals_per_min`` and
    ``worst_agent_bank_reversals_id`` (the largest per-agent figure and its agent);
    ``agents`` and ``pairs``. No value is NaN or infinite: a figure that does not exist
    is ``None`` (JSON ``null``). docs/outputs.md documents every key.
    """
    return {
        "scenario": metrics.scenario,
        "method": metrics.method,
        "all_reached": metrics.all_reached,
        "violations": metrics.violations,
        "min_separation_m": _finite_or_none(metrics.min_separation),
        "min_separation_ids": _pair_ids(metrics.min_separation_pair),
        "min_separation_ratio": _finite_or_none(metrics.min_separation_ratio),
        "min_separation_ratio_ids": _pair_ids(metrics.min_separation_ratio_pair),
        "fleet_bank_reversals_per_min": _finite_or_none(metrics.fleet_reversals_per_min),
        "worst_agent_bank_reversals_per_min": _finite_or_none(
            metrics.worst_agent_reversals_per_min
        ),
        "worst_agent_bank_reversals_id": metrics.worst_agent_reversals_id,
        "agents": [_agent_dict(agent) for agent in metrics.agents],
        "pairs": [_pair_dict(pair) for pair in metrics.pairs],
    }


def trajectory_table(trajectory: Trajectory) -> dict[str, np.ndarray]:
    """The trajectory as columns (:data:`TRAJECTORY_COLUMNS`), agents then obstacles.

    Agents have a row per sample while flying and at the sample where they arrived;
    obstacles a row per sample, with NaN in the columns that do not apply to them.
    """
    columns: dict[str, list[np.ndarray]] = {name: [] for name in TRAJECTORY_COLUMNS}
    time = trajectory.time
    for index, agent in enumerate(trajectory.scenario.agents):
        flying = trajectory.active[:, index]
        rows = slice(0, trajectory.last_flown_sample(index) + 1)
        count = time[rows].size
        columns["time_s"].append(time[rows])
        columns["id"].append(np.full(count, agent.id, dtype=object))
        columns["kind"].append(np.full(count, "agent", dtype=object))
        columns["x_m"].append(trajectory.position[rows, index, 0])
        columns["y_m"].append(trajectory.position[rows, index, 1])
        columns["course_deg"].append(np.degrees(trajectory.course[rows, index]))
        columns["bank_deg"].append(np.degrees(trajectory.bank[rows, index]))
        columns["bank_command_deg"].append(np.degrees(trajectory.bank_command[rows, index]))
        columns["roll_rate_deg_s"].append(np.degrees(trajectory.roll_rate[rows, index]))
        columns["active"].append(flying[rows])
    for index, obstacle in enumerate(trajectory.scenario.obstacles):
        count = time.size
        nothing = np.full(count, np.nan)
        columns["time_s"].append(time)
        columns["id"].append(np.full(count, obstacle.id, dtype=object))
        columns["kind"].append(np.full(count, "obstacle", dtype=object))
        columns["x_m"].append(trajectory.obstacle_position[:, index, 0])
        columns["y_m"].append(trajectory.obstacle_position[:, index, 1])
        velocity = obstacle.velocity_at(time)
        columns["course_deg"].append(np.degrees(np.arctan2(velocity[:, 1], velocity[:, 0])))
        columns["bank_deg"].append(nothing)
        columns["bank_command_deg"].append(nothing)
        columns["roll_rate_deg_s"].append(nothing)
        columns["active"].append(np.ones(count, dtype=bool))
    return {name: np.concatenate(parts) for name, parts in columns.items()}


def write_trajectory(
    trajectory: Trajectory, path: str | os.PathLike[str], *, file_format: str = "csv"
) -> Path:
    """Write the trajectory table atomically as CSV or Parquet.

    Parameters
    ----------
    trajectory : Trajectory
    path : path-like
        Target file.
    file_format : {"csv", "parquet"}
        Parquet needs the ``parquet`` extra (``pip install 'wingfield[parquet]'``).

    Returns
    -------
    Path
    """
    if file_format not in TRAJECTORY_FORMATS:
        raise ValueError(f"file_format must be one of {TRAJECTORY_FORMATS}, got {file_format!r}")
    table = trajectory_table(trajectory)
    if file_format == "parquet":
        try:
            import pyarrow as pa
            import pyarrow.parquet as pq
        except ImportError as error:  # pragma: no cover - depends on the environment
            raise RuntimeError(
                "Parquet output needs pyarrow: pip install 'wingfield[parquet]'"
            ) from error
        arrow_table = pa.table(
            {
                name: list(values) if values.dtype == object else values
                for name, values in table.items()
            }
        )
        with atomic_path(path) as temporary:
            pq.write_table(arrow_table, temporary)
        return Path(path)
    text = "\n".join(",".join(row) for row in zip(*_text_columns(table), strict=True))
    with atomic_path(path) as temporary:
        temporary.write_text(",".join(TRAJECTORY_COLUMNS) + "\n" + text + "\n", encoding="utf-8")
    return Path(path)


def _quoted(value: str) -> str:
    """CSV quoting (RFC 4180) for a text field that needs it."""
    if any(character in value for character in ',"\r\n'):
        return '"' + value.replace('"', '""') + '"'
    return value


def _text_columns(table: dict[str, np.ndarray]) -> list[list[str]]:
    """Each column as text: numbers with 12 significant digits (negative zero as 0), NaN
    as empty."""
    result = []
    for name in TRAJECTORY_COLUMNS:
        values = table[name]
        if values.dtype == object:
            text = np.array([_quoted(str(value)) for value in values], dtype=object)
        elif values.dtype == bool:
            text = np.where(values, "true", "false")
        else:
            text = np.where(np.isnan(values), "", np.char.mod("%.12g", values + 0.0))
        result.append(text.tolist())
    return result
