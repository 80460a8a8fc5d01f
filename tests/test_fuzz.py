"""Property-based fuzzing of everything that takes input from a user.

Scenario and campaign files (TOML documents generated key by key, mutated copies of the
shipped files, random bytes), ``--set`` overrides and the public constructors: every
input is either accepted, and then runs (a scenario flies a few steps with finite
numbers; a campaign draws its first runs), or refused with the documented exception
(:class:`~wingfield.io.schema.ScenarioError` from the files, exit code 2 on the command
line; :class:`~wingfield.validation.FieldError` or ``TypeError`` from a constructor).
Nothing else may escape, no input may take longer than :data:`SECONDS_PER_INPUT` nor
allocate more than :data:`BYTES_PER_INPUT`, and none may raise a numerical warning
(overflow, invalid value) on the way.

CI runs :data:`DEFAULT_EXAMPLES` derandomized inputs per test. To fuzz longer, with fresh
randomness, set ``WINGFIELD_FUZZ_EXAMPLES=10000 WINGFIELD_HYPOTHESIS=explore`` (see
docs/reliability.md).
"""

from __future__ import annotations

import json
import math
import os
import re
import time
import tracemalloc
import warnings
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, event, example, given, settings
from hypothesis import strategies as st

from wingfield.campaign.sampling import sample_batch
from wingfield.campaign.spec import CampaignSpec, FaultSpec, MultiEncounter, PairwiseEncounter
from wingfield.guidance import METHODS
from wingfield.io import load_scenario
from wingfield.io.campaign_file import load_campaign, parse_campaign
from wingfield.io.scenario_file import (
    builtin_scenario_names,
    builtin_scenario_path_text,
    parse_scenario,
    parse_toml,
)
from wingfield.io.schema import ScenarioError
from wingfield.models import VEHICLES
from wingfield.sim import simulate
from wingfield.sim.scenario import AgentSpec, ObstacleSpec, Scenario
from wingfield.validation import FieldError

#: Inputs per test in CI.
DEFAULT_EXAMPLES = 40
EXAMPLES = int(os.environ.get("WINGFIELD_FUZZ_EXAMPLES", DEFAULT_EXAMPLES))
#: The longest an input may take to be parsed and, if accepted, run [s].
SECONDS_PER_INPUT = 10.0
#: The most memory an input may allocate (tracemalloc's peak) [bytes].
BYTES_PER_INPUT = 256 * 2**20
#: Steps an accepted scenario is flown.
STEPS_FLOWN = 10
#: Runs an accepted campaign draws.
RUNS_DRAWN = 2

EXAMPLES_FOLDER = Path(__file__).resolve().parent.parent / "examples" / "campaigns"

# derandomized or not as the suite's profile says (tests/conftest.py)
fuzz = settings(
    max_examples=EXAMPLES,
    deadline=None,  # bounded below, with a margin that a loaded machine does not break
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)


@contextmanager
def bounded() -> Iterator[None]:
    """Fail if the block takes longer than SECONDS_PER_INPUT, allocates past
    BYTES_PER_INPUT, or warns of an overflow or an invalid value (a number that went
    wrong on the way, even where the result came out finite)."""
    tracemalloc.start()
    started = time.perf_counter()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error", RuntimeWarning)
            yield
    finally:
        _, peak = tracemalloc.get_traced_memory()
        tracemalloc.stop()
    elapsed = time.perf_counter() - started
    assert elapsed < SECONDS_PER_INPUT, f"took {elapsed:.1f} s"
    assert peak < BYTES_PER_INPUT, f"allocated {peak / 2**20:.0f} MiB"


# --- what an accepted input must do ----------------------------------------------------------


def fly_briefly(scenario: Scenario) -> None:
    """Fly the first steps of an accepted scenario; every number must be finite."""
    duration = min(scenario.duration, STEPS_FLOWN * scenario.dt)
    trajectory = simulate(replace(scenario, duration=duration), engine="numpy")
    assert np.isfinite(trajectory.position).all()
    assert np.isfinite(trajectory.bank).all()


def draw_briefly(spec: CampaignSpec) -> None:
    """Draw the first runs of an accepted campaign; every sampled figure must be finite."""
    setup = sample_batch(spec, np.arange(min(RUNS_DRAWN, spec.runs), dtype=np.int64))
    for name, values in setup.parameters.items():
        assert np.isfinite(values).all(), name


SOURCE = "fuzz.toml"


def parse_and_run(
    text: str, parse: Callable[[Any, str], Any], run: Callable[[Any], None], ran: str
) -> None:
    """Parse a file's text with ``parse``: accepted, then ``run`` (the event ``ran``), or
    refused with a ScenarioError that names the file."""
    with bounded():
        try:
            accepted = parse(parse_toml(text, SOURCE), SOURCE)
        except ScenarioError as error:
            assert str(error).startswith(SOURCE), error
            event("refused")
            return
        event(ran)
        run(accepted)


def scenario_text(text: str) -> None:
    """A scenario text: accepted and flown briefly, or refused."""
    parse_and_run(text, parse_scenario, fly_briefly, "accepted and flown")


def campaign_text(text: str) -> None:
    """A campaign text: accepted and drawn briefly, or refused."""
    parse_and_run(text, parse_campaign, draw_briefly, "accepted and drawn")


# --- TOML documents, written from generated values ---------------------------------------


def toml_value(value: Any) -> str:
    """A value as TOML text: tables inline, strings as JSON escapes them (control
    characters as ``\\u00XX``, which TOML reads too)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)
    if isinstance(value, list):
        return "[" + ", ".join(toml_value(item) for item in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{toml_key(k)} = {toml_value(v)}" for k, v in value.items()) + "}"
    raise TypeError(type(value))


def toml_key(key: str) -> str:
    return key if re.fullmatch(r"[A-Za-z0-9_-]+", key) else json.dumps(key, ensure_ascii=False)


def toml_document(data: dict[str, Any]) -> str:
    return "".join(f"{toml_key(key)} = {toml_value(value)}\n" for key, value in data.items())


numbers = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(min_value=-(2**70), max_value=2**70),
    st.sampled_from([0, 1, -1, 0.05, 0.5, 15, 30, 35.0, 100, 1e-9, 1e6, 1e9, 1e300, -0.0]),
)
texts = st.text(max_size=12)


def nested(children: st.SearchStrategy[Any]) -> st.SearchStrategy[Any]:
    """Lists and tables of ``children``."""
    return st.one_of(
        st.lists(children, max_size=3), st.dictionaries(st.text(max_size=6), children, max_size=3)
    )


anything = st.recursive(st.one_of(numbers, texts, st.booleans()), nested, max_leaves=8)


def sometimes(plausible: st.SearchStrategy[Any]) -> st.SearchStrategy[Any]:
    """A plausible value, one time in eight a number or anything at all (so that a
    document of a dozen keys is accepted often enough to be flown)."""
    return st.floats(min_value=0.0, max_value=1.0).flatmap(
        lambda pick: plausible if pick < 0.875 else st.one_of(numbers, anything)
    )


coordinate = st.floats(min_value=-3000.0, max_value=3000.0)
positions = sometimes(st.lists(coordinate, min_size=2, max_size=2))
velocities = sometimes(
    st.lists(st.floats(min_value=-40.0, max_value=40.0), min_size=2, max_size=2)
)
guidance_tables = st.fixed_dictionaries(
    {},
    optional={
        "method": sometimes(st.sampled_from([*METHODS, "bogus"])),
        "max_bank_deg": sometimes(st.floats(min_value=1.0, max_value=80.0)),
        "form": sometimes(st.sampled_from(["gradient", "paper", "other"])),
        "k_rep0": sometimes(st.floats(min_value=1.0, max_value=100.0)),
        "gamma": numbers,
        "jitter_suppression": sometimes(st.booleans()),
        "heading_gain": numbers,
    },
)
vehicle_tables = st.fixed_dictionaries(
    {},
    optional={
        "model": sometimes(st.sampled_from([*VEHICLES, "bogus"])),
        "roll_stiffness": numbers,
        "roll_damping": numbers,
        "max_substep_s": numbers,
    },
)
agents = st.fixed_dictionaries(
    {
        "id": sometimes(st.sampled_from(["uav1", "uav2", "uav3"])),
        "start": positions,
        "goal": positions,
    },
    optional={
        "airspeed_mps": sometimes(st.floats(min_value=8.0, max_value=30.0)),
        "protected_radius_m": sometimes(st.floats(min_value=5.0, max_value=60.0)),
        "heading_deg": numbers,
        "goal_radius_m": numbers,
        "guidance": sometimes(guidance_tables),
        "vehicle": sometimes(vehicle_tables),
    },
)
obstacles = st.fixed_dictionaries(
    {"id": sometimes(st.sampled_from(["tower", "intruder", "uav1", "x"]))},
    optional={
        "position": positions,
        "velocity": velocities,
        "protected_radius_m": sometimes(st.floats(min_value=1.0, max_value=60.0)),
    },
)
scenario_documents = st.fixed_dictionaries(
    {
        "name": sometimes(st.sampled_from(["fuzz", "a b"])),
        "duration_s": sometimes(st.floats(min_value=1.0, max_value=300.0)),
        "agents": sometimes(st.lists(agents, min_size=1, max_size=4)),
    },
    optional={
        "dt_s": sometimes(st.sampled_from([0.05, 0.1, 0.25, 1.0, 50.0])),
        "description": texts,
        "guidance": sometimes(guidance_tables),
        "vehicle": sometimes(vehicle_tables),
        "obstacles": sometimes(st.lists(obstacles, max_size=4)),
    },
)
spans = sometimes(
    st.lists(st.floats(min_value=0.0, max_value=200.0), min_size=2, max_size=2).map(sorted)
)
encounters = st.fixed_dictionaries(
    {},
    optional={
        "kind": sometimes(st.sampled_from(["pairwise", "multi", "other"])),
        "intruder": sometimes(st.sampled_from(["non-cooperative", "cooperative", "x"])),
        "own_airspeed_mps": spans,
        "intruder_airspeed_mps": spans,
        "crossing_angle_deg": spans,
        "miss_distance_m": spans,
        "time_to_cpa_s": spans,
        "protected_radius_m": sometimes(st.floats(min_value=1.0, max_value=100.0)),
        "sensing_range_m": numbers,
        "avoidability": sometimes(st.booleans()),
        "agents": sometimes(st.integers(min_value=0, max_value=12)),
        "area_m": sometimes(st.floats(min_value=100.0, max_value=5000.0)),
        "airspeed_mps": spans,
        "min_start_separation_m": numbers,
        "min_path_length_m": numbers,
    },
)
levels = sometimes(st.lists(st.floats(min_value=0.0, max_value=5.0), min_size=1, max_size=3))
fault_tables = st.fixed_dictionaries(
    {},
    optional={
        "position_noise_m": levels,
        "latency_s": levels,
        "update_rate_hz": levels,
        "dropout_probability": levels,
    },
)
campaign_documents = st.fixed_dictionaries(
    {
        "name": sometimes(st.just("fuzz")),
        "runs": sometimes(st.integers(min_value=0, max_value=10**13)),
        "seed": sometimes(st.integers(min_value=-5, max_value=2**64)),
    },
    optional={
        "encounter": sometimes(encounters),
        "faults": sometimes(fault_tables),
        "guidance": sometimes(guidance_tables),
        "vehicle": sometimes(vehicle_tables),
        "dt_s": sometimes(st.sampled_from([0.05, 0.1, 0.5, 1.0, 2.0])),
        "batch_size": sometimes(st.integers(min_value=0, max_value=10**7)),
        "volumes": sometimes(st.dictionaries(texts, numbers, max_size=3)),
        "bootstrap_samples": numbers,
    },
)


@fuzz
@given(scenario_documents)
@example(  # a roll loop of stiffness 8.7e80 overflowed its integration: NaN positions
    {
        "name": "fuzz",
        "duration_s": 1.0,
        "agents": [
            {"id": "uav1", "start": [0.0, 0.0], "goal": [0.0, 99.0]},
            {"id": "uav2", "start": [0.0, 99.0], "goal": [0.0, 0.0]},
        ],
        "vehicle": {"roll_stiffness": 8.705318207695486e80},
    }
)
def test_generated_scenario_documents(document: dict[str, Any]) -> None:
    scenario_text(toml_document(document))


@fuzz
@given(campaign_documents)
@example({"name": "fuzz", "runs": 0, "seed": 0, "encounter": {"kind": []}})  # was a TypeError
@example(  # a report every 1e300 s overflowed the period into a garbage step count
    {"name": "fuzz", "runs": 2, "seed": 0, "faults": {"update_rate_hz": [1e-300]}}
)
def test_generated_campaign_documents(document: dict[str, Any]) -> None:
    campaign_text(toml_document(document))


# --- mutated copies of the shipped files --------------------------------------------------

SCENARIO_TEXTS = [builtin_scenario_path_text(name) for name in builtin_scenario_names()]
CAMPAIGN_TEXTS = [path.read_text() for path in sorted(EXAMPLES_FOLDER.glob("*.toml"))]
NUMBER = re.compile(r"-?[0-9][0-9_.eE+-]*")


@st.composite
def mutated(draw: Callable[..., Any], texts: list[str]) -> str:
    """One of ``texts`` with a few edits: a number replaced, a line dropped or repeated,
    characters deleted or inserted."""
    text = draw(st.sampled_from(texts))
    for _ in range(draw(st.integers(min_value=1, max_value=4))):
        edit = draw(st.sampled_from(["number", "drop", "repeat", "delete", "insert"]))
        lines = text.splitlines(keepends=True)
        if edit == "number":
            found = list(NUMBER.finditer(text))
            if found:
                match = draw(st.sampled_from(found))
                new = toml_value(draw(numbers))
                text = text[: match.start()] + new + text[match.end() :]
        elif edit in ("drop", "repeat") and lines:
            index = draw(st.integers(min_value=0, max_value=len(lines) - 1))
            extra = [lines[index]] if edit == "repeat" else []
            text = "".join(lines[:index] + extra + lines[index + 1 :])
        elif edit == "delete" and text:
            start = draw(st.integers(min_value=0, max_value=len(text) - 1))
            text = text[:start] + text[start + draw(st.integers(1, 8)) :]
        else:
            start = draw(st.integers(min_value=0, max_value=len(text)))
            text = text[:start] + draw(st.text(max_size=6)) + text[start:]
    return text


@fuzz
@given(mutated(SCENARIO_TEXTS))
@example(  # a denormal airspeed: g / V overflowed, NaN positions
    builtin_scenario_path_text("head-on").replace("airspeed_mps = 15.0", "airspeed_mps = 2.2e-313")
)
def test_mutated_builtin_scenarios(text: str) -> None:
    scenario_text(text)


@fuzz
@given(mutated(CAMPAIGN_TEXTS))
@example(  # min_start_separation squared overflowed (OverflowError)
    'name = "six"\nruns = 20\nseed = 3\n[encounter]\nkind = "multi"\nagents = 6\n'
    "min_start_separation_m = 1.3407807929942597e+154\n"
)
def test_mutated_example_campaigns(text: str) -> None:
    campaign_text(text)


# --- random bytes, read as files ------------------------------------------------------------


@pytest.fixture(scope="module")
def folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("fuzz")


@fuzz
@given(
    st.one_of(
        st.binary(max_size=200),
        st.sampled_from(SCENARIO_TEXTS).map(lambda text: b"\xef\xbb\xbf" + text.encode()),
        st.text(max_size=200).map(lambda text: text.encode("utf-8", "surrogatepass")),
    )
)
def test_random_bytes_as_files(folder: Path, content: bytes) -> None:
    path = folder / "bytes.toml"
    path.write_bytes(content)
    for load in (load_scenario, load_campaign):
        with bounded():
            try:
                load(path)
            except ScenarioError as error:
                assert str(error).startswith(str(path)), error


# --- --set overrides ------------------------------------------------------------------------

OVERRIDE_KEYS = [
    "name",
    "duration_s",
    "dt_s",
    "agents.0.start",
    "agents.0.goal",
    "agents.uav1.airspeed_mps",
    "agents.uav2.protected_radius_m",
    "agents.7.start",
    "agents.nobody.start",
    "agents.-1.start",
    "agents",
    "obstacles.0.velocity",
    "obstacles.0",
    "guidance.method",
    "guidance.max_bank_deg",
    "guidance.form",
    "vehicle.model",
    "vehicle.roll_stiffness",
    "agents.0.guidance.method",
    "",
    ".",
    "a..b",
    "name.x",
]


@fuzz
@given(
    st.sampled_from(builtin_scenario_names()),
    st.lists(
        st.tuples(
            st.one_of(st.sampled_from(OVERRIDE_KEYS), st.text(max_size=10)),
            st.one_of(st.text(max_size=12), numbers.map(toml_value), anything.map(toml_value)),
            st.booleans(),
        ).map(lambda part: f"{part[0]}={part[1]}" if part[2] else part[0] + part[1]),
        min_size=1,
        max_size=3,
    ),
)
def test_overrides(name: str, overrides: list[str]) -> None:
    with bounded():
        try:
            scenario = load_scenario(name, overrides)
        except ScenarioError as error:
            assert str(error).startswith(name), error
            event("refused")
            return
        event("accepted and flown")
        fly_briefly(scenario)


# --- the public constructors ---------------------------------------------------------------

values = st.one_of(numbers, texts, st.none(), st.booleans(), st.tuples(numbers, numbers))


@fuzz
@given(
    st.fixed_dictionaries(
        {"id": values, "start": values, "goal": values},
        optional={
            "airspeed": values,
            "protected_radius": values,
            "course": values,
            "goal_radius": values,
        },
    ),
    st.fixed_dictionaries(
        {"id": values, "position": values, "protected_radius": values},
        optional={"velocity": values},
    ),
    st.fixed_dictionaries({"name": values, "duration": values}, optional={"dt": values}),
)
def test_scenario_constructors(
    agent: dict[str, Any], obstacle: dict[str, Any], scenario: dict[str, Any]
) -> None:
    with bounded():
        try:
            built = Scenario(
                **scenario, agents=(AgentSpec(**agent),), obstacles=(ObstacleSpec(**obstacle),)
            )
        except FieldError:
            event("refused")
            return
        event("accepted and flown")
        fly_briefly(built)


@fuzz
@given(
    st.fixed_dictionaries(
        {},
        optional={
            "own_airspeed": values,
            "intruder_airspeed": values,
            "crossing_angle": values,
            "miss_distance": values,
            "time_to_cpa": values,
            "protected_radius": values,
            "sensing_range": values,
        },
    ),
    st.fixed_dictionaries({}, optional={"position_noise": values, "latency": values}),
    st.fixed_dictionaries({"runs": values, "seed": values}, optional={"dt": values}),
    st.fixed_dictionaries({}, optional={"agents": values, "area": values, "airspeed": values}),
)
def test_campaign_constructors(
    encounter: dict[str, Any],
    faults: dict[str, Any],
    spec: dict[str, Any],
    multi: dict[str, Any],
) -> None:
    with bounded():
        try:
            pairwise = CampaignSpec(
                name="fuzz",
                encounter=PairwiseEncounter(**encounter),
                faults=FaultSpec(**faults),
                **spec,
            )
        except FieldError:
            pairwise = None
        if pairwise is not None:
            draw_briefly(pairwise)
        try:
            swarm = CampaignSpec(name="fuzz", runs=2, seed=1, encounter=MultiEncounter(**multi))
        except FieldError:
            return
        draw_briefly(swarm)
