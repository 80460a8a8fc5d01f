"""Campaigns over a folder of encounter files (``[encounter] kind = "file"``)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from test_encounter_file import CROSSING

from wingfield.campaign.runs import engine_of, run_batch
from wingfield.campaign.sampling import sample_batch
from wingfield.io.campaign_file import load_campaign
from wingfield.io.encounter_file import load_encounter
from wingfield.io.schema import ScenarioError
from wingfield.metrics import scenario_metrics
from wingfield.sim import simulate

# the intruder of CROSSING shifted 1500 ft west: a closer encounter
CLOSER = CROSSING.replace("6000.0, 5000.0", "4500.0, 5000.0").replace(
    "4649.0, 5000.0", "3149.0, 5000.0"
)
CLOSER = CLOSER.replace("3298.0, 5000.0", "1798.0, 5000.0").replace(
    "3298.0, 6351.0", "1798.0, 6351.0"
)


def _campaign(tmp_path: Path, runs: int = 4, extra: str = "") -> Path:
    folder = tmp_path / "encounters"
    folder.mkdir(exist_ok=True)
    (folder / "a.daa").write_text(CROSSING, encoding="utf-8")
    (folder / "b.daa").write_text(CLOSER, encoding="utf-8")
    (folder / "notes.md").write_text("not an encounter\n", encoding="utf-8")
    spec = tmp_path / "campaign.toml"
    spec.write_text(
        f'name = "files"\nruns = {runs}\nseed = 3\ndt_s = 0.1\n\n[encounter]\nkind = "file"\n'
        f'folder = "encounters"\nspeed_mps = 15.0\n{extra}',
        encoding="utf-8",
    )
    return spec


def test_runs_fly_the_files_in_turn_as_wingfield_run_does(tmp_path: Path) -> None:
    spec = load_campaign(_campaign(tmp_path))
    assert spec.encounter.kind == "file"
    assert spec.encounter.files == ("a.daa", "b.daa")
    assert engine_of(spec) == "numpy"
    rows = run_batch(spec, 0)
    np.testing.assert_array_equal(rows["encounter_index"], [0.0, 1.0, 0.0, 1.0])
    # no faults: a file flown twice gives the same row
    for name in ("min_separation_m", "unmitigated_min_separation_m", "time_to_goal_s"):
        np.testing.assert_array_equal(rows[name][:2], rows[name][2:])
    folder = tmp_path / "encounters"
    for index, file in enumerate(("a.daa", "b.daa")):
        scenario = load_encounter(folder / file, ["scale.speed_mps=15", "dt_s=0.1"])
        metrics = scenario_metrics(simulate(scenario, engine="numpy"))
        assert rows["min_separation_m"][index] == pytest.approx(metrics.min_separation, abs=1e-6)
        assert bool(rows["reached"][index]) == metrics.agents[0].reached_goal
        expected = metrics.agents[0].time_to_goal
        assert rows["time_to_goal_s"][index] == pytest.approx(
            np.nan if expected is None else expected, nan_ok=True
        )
    # the two encounters differ, and the intruders turn in the campaign's worlds too
    assert rows["unmitigated_min_separation_m"][0] != rows["unmitigated_min_separation_m"][1]
    world = sample_batch(spec, np.arange(2, dtype=np.int64)).world
    assert world.obstacle_path is not None
    late = world.obstacle_velocity_at(int(25.0 * 0.2916 / 0.1))
    assert np.all(late[:, 0, 1] > 5.0) and np.all(np.abs(late[:, 0, 0]) < 1e-9)


def test_identity_names_the_files_and_their_digests(tmp_path: Path) -> None:
    path = _campaign(tmp_path)
    first = load_campaign(path).identity()
    assert first["encounter"]["files"] == ["a.daa", "b.daa"]
    (tmp_path / "encounters" / "b.daa").write_text(CROSSING, encoding="utf-8")
    second = load_campaign(path).identity()
    assert second["encounter"]["digests"][0] == first["encounter"]["digests"][0]
    assert second["encounter"]["digests"][1] != first["encounter"]["digests"][1]


def test_the_campaigns_law_and_radius_apply(tmp_path: Path) -> None:
    spec = load_campaign(
        _campaign(tmp_path, extra='protected_radius_m = 12.5\n\n[guidance]\nform = "paper"\n')
    )
    world = sample_batch(spec, np.arange(2, dtype=np.int64)).world
    np.testing.assert_array_equal(world.radius, 12.5)
    law = world.laws[0][0]
    assert law == spec.guidance
    assert law.repulsion.form == "paper"  # type: ignore[attr-defined]


@pytest.mark.parametrize(
    ("runs", "extra", "field", "words"),
    [
        (3, "", "runs", "multiple of the 2 files"),
        (2, 'pattern = "*.nothing"\n', "encounter.folder", "no file matching"),
        (2, "speed_mps = -1.0\n", "encounter.speed_mps", "must lie in [1, 1000] m/s"),
        (2, "colour = 1\n", "encounter.colour", "unknown key"),
    ],
)
def test_bad_file_campaigns_are_refused_naming_the_key(
    tmp_path: Path, runs: int, extra: str, field: str, words: str
) -> None:
    path = _campaign(tmp_path, runs=runs)
    text = path.read_text(encoding="utf-8").replace("speed_mps = 15.0\n", "")
    path.write_text(text + ("speed_mps = 15.0\n" if "speed_mps" not in extra else "") + extra)
    with pytest.raises(ScenarioError) as caught:
        load_campaign(path)
    assert caught.value.field == field
    assert words in str(caught.value)


def test_a_bad_file_in_the_folder_is_named(tmp_path: Path) -> None:
    path = _campaign(tmp_path)
    bad = tmp_path / "encounters" / "c.daa"
    bad.write_text(CROSSING.replace("[s]", "[fortnight]"), encoding="utf-8")
    with pytest.raises(ScenarioError) as caught:
        load_campaign(path)
    assert caught.value.source == str(bad)
    assert caught.value.field == "line 2, column 8 (time)"
