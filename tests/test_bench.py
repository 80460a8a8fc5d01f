"""The benchmark suite: its cases produce well-formed records; nothing here is timed."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from wingfield.cli import main

cases = pytest.importorskip("wingfield.bench.cases")
runner = pytest.importorskip("wingfield.bench.runner")

KEYS = {"case", "n_agents", "steps", "agent_steps_per_s", "pair_evals_per_s", "all_reached",
        "violations"}  # fmt: skip


def _check(record: dict[str, object], case: str) -> None:
    assert set(record) >= KEYS
    assert record["case"] == case
    json.dumps(record, allow_nan=False)
    for key in ("agent_steps_per_s", "pair_evals_per_s"):
        value = record[key]
        assert value is None or (isinstance(value, float) and math.isfinite(value) and value > 0)


@pytest.mark.parametrize("engine", ["kernel", "numpy", "probe"])
def test_allpairs_case_reports_pair_evaluations(engine: str) -> None:
    (record,) = cases.allpairs(60, engine, quick=True)
    _check(record, "allpairs")
    assert record["n_agents"] == 60 and record["pair_evals_per_s"] is not None


@pytest.mark.parametrize("engine", ["kernel", "numpy+ckdtree"])
def test_swarm_case_reports_agent_steps(engine: str) -> None:
    (record,) = cases.swarm(24, engine, quick=True)
    _check(record, "swarm")
    assert record["steps"] == 50 and record["agent_steps_per_s"] is not None
    if engine == "kernel":
        assert record["violations"] == 0


def test_numpy_baseline_flies_the_same_law_as_the_kernel_on_a_swarm() -> None:
    # the swarm case's ratio compares two engines of one law, not two laws: they agree to
    # rounding (which the crowded circle then amplifies tenfold every 10 steps, so the
    # comparison stops after 3 s, 45 m of flight, with the bodies within the cutoff)
    scenario = cases.circle_scenario(40, duration=10_000.0)
    compiled = cases.compiled_flight(scenario)
    reference = cases.numpy_flight(scenario)
    compiled.advance(60)
    reference.advance(60)
    start = np.array([agent.start for agent in scenario.agents])
    flown = np.asarray(compiled.state.position)[0]
    assert float(np.min(np.hypot(*(flown - start).T))) > 40.0
    np.testing.assert_allclose(flown, reference.state.position[0], atol=1e-9, rtol=0.0)
    assert float(np.max(np.abs(compiled.state.bank))) > 0.1
    np.testing.assert_allclose(compiled.state.bank, reference.state.bank, atol=1e-9, rtol=0.0)


def test_rvo2_flies_the_same_circle_and_keeps_its_agents_apart(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    rvo2 = pytest.importorskip("wingfield.bench.rvo2")
    try:
        sources = rvo2.rvo2_sources()
    except rvo2.RVO2UnavailableError as error:
        pytest.skip(str(error))
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    program, seconds = rvo2.build_circle(sources)
    assert program.parent == tmp_path / "wingfield" and seconds > 0.0
    # built once: the second call finds the program
    assert rvo2.build_circle(sources) == (program, 0.0)
    flown = rvo2.fly_circle(40, 20, 2, threads=1)
    assert flown.threads == 1 and flown.steps == 20 and len(flown.seconds) == 2
    assert all(value > 0.0 for value in flown.seconds)
    # 40 agents 320 m out, 50 m apart: ORCA keeps them beyond two radii
    assert flown.violations == 0 and 1.0 < flown.closest_over_b < 2.0
    (record,) = cases.swarm(40, "rvo2", quick=True)
    _check(record, "swarm")
    assert record["engine"] == "rvo2" and record["agent_steps_per_s"] is not None


def test_rvo2_without_its_sources_gives_a_record_that_says_why(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    rvo2 = pytest.importorskip("wingfield.bench.rvo2")
    monkeypatch.setenv(rvo2.SOURCE_VARIABLE, str(tmp_path))
    with pytest.raises(rvo2.RVO2UnavailableError, match="RVO2's sources not found"):
        rvo2.rvo2_sources()
    (record,) = cases.swarm(40, "rvo2", quick=True)
    _check(record, "swarm")
    assert record["agent_steps_per_s"] is None and "pip install" in record["unavailable"]
    assert "not run" in runner.format_table([record])


def test_rvo2_build_failure_is_reported_not_raised_as_a_traceback(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    rvo2 = pytest.importorskip("wingfield.bench.rvo2")
    for unit in rvo2._UNITS:
        (tmp_path / unit).write_text("this is not C++\n")
    monkeypatch.setenv(rvo2.SOURCE_VARIABLE, str(tmp_path))
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    try:
        rvo2._compiler()
    except rvo2.RVO2UnavailableError as error:
        pytest.skip(str(error))
    with pytest.raises(rvo2.RVO2UnavailableError, match="building RVO2's circle failed"):
        rvo2.build_circle()
    # nothing half-built is left to be mistaken for the program
    assert not list((tmp_path / "cache" / "wingfield").glob("rvo2-circle-*"))


def test_traffic_case_flies_until_every_uav_arrives() -> None:
    (record,) = cases.traffic(12, "kernel")
    _check(record, "traffic")
    assert isinstance(record["all_reached"], bool)
    assert isinstance(record["violations"], int)
    assert record["arrived"] <= 12
    assert 0 <= record["near_misses_1_2b"] <= record["near_misses_1_5b"] <= 12


def test_near_misses_count_uavs_strictly_inside_each_threshold() -> None:
    # exactly at a threshold is not a near miss; inf (no body ever close) is none
    closest = np.array([0.9, 1.19, 1.2, 1.3, 1.5, 2.0, np.inf])
    assert cases.near_misses(closest) == {"near_misses_1_2b": 2, "near_misses_1_5b": 4}
    assert cases.near_misses(np.array([])) == {"near_misses_1_2b": 0, "near_misses_1_5b": 0}


@pytest.mark.parametrize("engine", ["kernel", "numpy"])
def test_latency_case_reports_percentiles(engine: str) -> None:
    (record,) = cases.latency(20, engine, quick=True)
    _check(record, "latency")
    assert 0.0 < record["p50_us"] <= record["p99_us"]


def test_encounters_case_reports_encounters_per_second() -> None:
    (record,) = cases.encounters(4, "kernel")
    _check(record, "encounters")
    assert record["encounters"] == 4 and record["encounters_per_s"] > 0


def test_unknown_engine_is_refused() -> None:
    with pytest.raises(ValueError, match="engine"):
        cases.swarm(10, "orca")


def test_circle_scenario_puts_each_uav_opposite_its_goal() -> None:
    scenario = cases.circle_scenario(10, 100.0)
    start = np.array([a.start for a in scenario.agents])
    goal = np.array([a.goal for a in scenario.agents])
    np.testing.assert_allclose(np.hypot(*start.T), 80.0)
    np.testing.assert_allclose(goal, -start)
    assert scenario.dt == cases.SWARM_DT


def test_traffic_scenario_keeps_starts_and_goals_apart_and_is_reproducible() -> None:
    first = cases.traffic_scenario(60)
    second = cases.traffic_scenario(60)
    assert first == second
    for points in (
        np.array([a.start for a in first.agents]),
        np.array([a.goal for a in first.agents]),
    ):
        distance = np.hypot(*(points[:, None] - points[None]).transpose(2, 0, 1))
        np.fill_diagonal(distance, np.inf)
        assert distance.min() >= 4 * cases.RADIUS
        assert points.min() >= 0.0 and points.max() <= 200.0 * math.sqrt(60)


def test_ratios_compare_kernels_to_their_baselines() -> None:
    def record(case: str, engine: str, n: int, **values: float) -> dict[str, object]:
        base: dict[str, object] = {"case": case, "engine": engine, "n_agents": n}
        base.update(values)
        return base

    records = runner.add_ratios(
        [
            record("allpairs", "kernel", 1000, pair_evals_per_s=6e8),
            record("allpairs", "numpy", 1000, pair_evals_per_s=2e7),
            record("allpairs", "probe", 1000, pair_evals_per_s=8e8),
            record("swarm", "kernel", 5000, agent_steps_per_s=5e6),
            record("swarm", "numpy+ckdtree", 5000, agent_steps_per_s=1e6),
            record("swarm", "rvo2", 5000, agent_steps_per_s=4e6),
            record("swarm", "kernel-1-thread", 5000, agent_steps_per_s=3e6),
            record("swarm", "rvo2-1-thread", 5000, agent_steps_per_s=2e6),
            record("swarm", "kernel", 1000, agent_steps_per_s=2e6),
            record("swarm", "rvo2", 1000, agent_steps_per_s=None),
        ]
    )
    assert records[0]["ratios"] == {"vs_numpy": 30.0, "vs_probe": 0.75, "vs_bound_9e8": 0.667}
    assert records[3]["ratios"]["vs_numpy_ckdtree"] == 5.0
    assert records[3]["ratios"]["vs_rvo2_2_threads_4.9e6"] == pytest.approx(1.02, abs=1e-3)
    # RVO2 measured in the run: each kernel against RVO2 on as many threads
    assert records[3]["ratios"]["vs_rvo2_measured"] == 1.25
    assert records[6]["ratios"]["vs_rvo2_measured"] == 1.5
    assert "vs_rvo2_measured" not in records[8]["ratios"]  # RVO2 was not available
    assert "ratios" not in records[1]
    table = runner.format_table(records)
    assert "vs_numpy = 30" in table


def test_repeated_jobs_keep_their_best_round_and_are_compared_round_by_round() -> None:
    def record(engine: str, rate: float | None, started: float) -> dict[str, object]:
        return {"case": "swarm", "engine": engine, "n_agents": 5000,
                "agent_steps_per_s": rate, "started_s": started}  # fmt: skip

    rounds = [
        record("kernel", 4e6, 0.0),
        record("rvo2", 5e6, 10.0),
        record("kernel", 3e6, 20.0),  # a slow minute: both engines slow
        record("rvo2", 2e6, 30.0),
        record("kernel", 5e6, 40.0),
        record("rvo2", 4e6, 50.0),
    ]
    merged = runner.add_ratios(runner.merge_rounds(rounds))
    assert [(r["engine"], r["agent_steps_per_s"]) for r in merged] == [
        ("kernel", 5e6),
        ("rvo2", 5e6),
    ]
    kernel = merged[0]
    assert kernel["round_rates"] == [4e6, 3e6, 5e6]
    assert kernel["round_seconds"] == [0.0, 20.0, 40.0]
    assert kernel["ratios"]["vs_rvo2_measured"] == 1.0
    # round by round: 0.8, 1.5, 1.25
    assert kernel["ratios"]["vs_rvo2_measured_round_median"] == 1.25
    # an unavailable engine (no rate) in every round stays one record without rates
    missing = runner.merge_rounds([record("rvo2", None, 0.0), record("rvo2", None, 5.0)])
    assert len(missing) == 1 and missing[0]["round_rates"] == [None, None]
    alone = runner.add_ratios([*missing, record("kernel", 1e6, 1.0)])[1]
    assert "vs_rvo2_measured" not in alone["ratios"]
    assert "vs_rvo2_measured_round_median" not in alone["ratios"]
    # the full run alternates the swarm comparison, each job once per round
    swarm = [job for job in runner.FULL_JOBS if job == ("swarm", "rvo2", 5000)]
    assert len(swarm) == runner.COMPARISON_ROUNDS > 1


def test_cli_bench_refuses_unknown_case(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["bench", "--case", "nope"]) == 2
    error = capsys.readouterr().err
    assert error.startswith("wingfield: error: --case") and "nope" in error


def test_cli_bench_json_runs_cases_in_subprocesses(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["bench", "--quick", "--json", "--case", "latency"]) == 0
    records = json.loads(capsys.readouterr().out)
    assert [r["engine"] for r in records] == ["kernel", "numpy"]
    for item in records:
        _check(item, "latency")
        assert item["peak_rss_mb"] > 0 and item["quick"] is True
        assert item["load_average"] >= 0.0 and item["started_s"] >= 0.0
