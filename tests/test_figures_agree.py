"""One meaning per figure: the table, the JSON and the map's title give the same numbers.

``wingfield run SCENARIO --out DIR`` prints the table, writes the JSON summary and draws
the map; the minimum separation (with its pair), the minimum separation ratio (with its
pair) and the violations must be the same figures in all three, and the reversal figures
of the table the fleet's and the worst agent's of the JSON.
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path
from typing import Any

import pytest

import wingfield.viz
from wingfield.cli import main

#: ``min sep 42.2 m (uav1–building3) · min sep / b 3.83 (uav1–intruder) · violations: 0``
TITLE = re.compile(
    r"min sep (?P<distance>[\d.]+) m \((?P<closest>[^)]+)\) \u00b7 "
    r"min sep / b (?P<ratio>[\d.]+) \((?P<tightest>[^)]+)\) \u00b7 violations: (?P<violations>\d+)"
)


def table_row(text: str) -> dict[str, str]:
    """The table's one data row as {header: cell}; the two ``pair`` columns are told
    apart by the column before them."""
    lines = [line for line in text.splitlines() if not line.startswith("wrote ")]
    header, rule, row = lines
    # columns from the rule: runs of dashes
    spans = [match.span() for match in re.finditer(r"-+", rule)]
    names = [header[start:end].strip() for start, end in spans]
    cells = [row[start:end].strip() for start, end in spans]
    names = [
        f"{names[index - 1]} pair" if name == "pair" else name for index, name in enumerate(names)
    ]
    return dict(zip(names, cells, strict=True))


@pytest.mark.parametrize("name", ["buildings-and-intruder", "dense-traffic"])
def test_table_json_and_title_report_the_same_figures(
    name: str,
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    titles: list[str] = []
    plot = wingfield.viz.plot_trajectories

    def recording(*args: Any, **kwargs: Any) -> Any:
        figure = plot(*args, **kwargs)
        titles.append(figure.axes[0].get_title())
        return figure

    monkeypatch.setattr(wingfield.viz, "plot_trajectories", recording)
    assert main(["run", name, "--out", str(tmp_path)]) == 0
    row = table_row(capsys.readouterr().out)
    data = json.loads((tmp_path / f"{name}-summary.json").read_text(encoding="utf-8"))
    (title,) = titles
    match = TITLE.search(title)
    assert match is not None, title

    # the JSON's pairs are the pairs whose figures these are
    pairs = {tuple(pair["ids"]): pair for pair in data["pairs"]}
    closest = pairs[tuple(data["min_separation_ids"])]
    tightest = pairs[tuple(data["min_separation_ratio_ids"])]
    assert closest["min_distance_m"] == data["min_separation_m"]
    assert data["min_separation_m"] == min(pair["min_distance_m"] for pair in pairs.values())
    ratios = [pair["min_distance_m"] / pair["protected_radius_m"] for pair in pairs.values()]
    assert data["min_separation_ratio"] == pytest.approx(min(ratios), abs=1e-6)
    assert data["min_separation_ratio"] == pytest.approx(
        tightest["min_distance_m"] / tightest["protected_radius_m"], abs=1e-6
    )

    distance = f"{data['min_separation_m']:.1f}"
    ratio = f"{data['min_separation_ratio']:.2f}"
    closest_ids = "-".join(data["min_separation_ids"])
    tightest_ids = "-".join(data["min_separation_ratio_ids"])
    assert row["min sep [m]"] == match["distance"] == distance
    assert row["min sep [m] pair"] == match["closest"].replace("\u2013", "-") == closest_ids
    assert row["min sep / b"] == match["ratio"] == ratio
    assert row["min sep / b pair"] == match["tightest"].replace("\u2013", "-") == tightest_ids
    assert row["violations"] == match["violations"] == str(data["violations"])

    assert row["reversals/min fleet"] == f"{data['fleet_bank_reversals_per_min']:.1f}"
    worst = data["worst_agent_bank_reversals_per_min"]
    assert row["worst agent"] == f"{worst:.1f} ({data['worst_agent_bank_reversals_id']})"
    assert worst == max(agent["bank_reversals_per_min"] for agent in data["agents"])
    assert not any(math.isinf(value) for value in _numbers(data))
    assert "inf" not in " ".join(row.values()) and "inf" not in title


def _numbers(value: Any) -> list[float]:
    if isinstance(value, float):
        return [value]
    if isinstance(value, dict):
        return [number for item in value.values() for number in _numbers(item)]
    if isinstance(value, list):
        return [number for item in value for number in _numbers(item)]
    return []


def test_a_single_agent_run_prints_no_inf(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    scenario = tmp_path / "solo.toml"
    scenario.write_text(
        'name = "solo"\nduration_s = 20.0\ndt_s = 0.1\n\n'
        '[[agents]]\nid = "uav1"\nstart = [0.0, 0.0]\ngoal = [200.0, 0.0]\n',
        encoding="utf-8",
    )
    assert main(["run", str(scenario), "--out", str(tmp_path / "out")]) == 0
    row = table_row(capsys.readouterr().out)
    assert row["min sep [m]"] == row["min sep / b"] == "-"
    assert row["min sep [m] pair"] == row["min sep / b pair"] == "-"
    data = json.loads((tmp_path / "out" / "solo-summary.json").read_text(encoding="utf-8"))
    assert data["min_separation_m"] is None and data["min_separation_ratio_ids"] is None
    assert data["worst_agent_bank_reversals_id"] == "uav1"
