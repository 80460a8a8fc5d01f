"""Campaign specifications: what to sample, fly and measure, validated at construction.

A campaign is ``runs`` encounters, each drawn from the run's own random stream (see
:mod:`wingfield.campaign.sampling`), each flown twice: with the guidance law and
unmitigated (the law ``"none"``). Files are parsed into these classes at the edge
(:mod:`wingfield.io.campaign_file`); every field declares its constraint
(:mod:`wingfield.validation`).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Any

from wingfield.guidance.protocol import GuidanceLaw
from wingfield.guidance.registry import build_law, law_values
from wingfield.metrics.avoidability import DEFAULT_SENSING_RANGE
from wingfield.models.protocol import VehicleModel
from wingfield.models.registry import build_vehicle, vehicle_values
from wingfield.sim.scenario import COORDINATE_LIMIT, MIN_AIRSPEED, SPEED_LIMIT, Scenario
from wingfield.validation import (
    FieldError,
    check_fields,
    choice,
    count,
    flag,
    levels,
    quantity,
    span,
    text,
)

__all__ = [
    "DEFAULT_BATCH_SIZE",
    "DEFAULT_VOLUMES",
    "INTRUDER_KINDS",
    "MAX_BATCHES",
    "MAX_CAMPAIGN_AGENTS",
    "MAX_ENCOUNTER_TIME",
    "MAX_LATENCY",
    "MAX_RUNS",
    "MAX_UPDATE_RATE",
    "MIN_UPDATE_RATE",
    "CampaignSpec",
    "FaultSpec",
    "FileEncounter",
    "MultiEncounter",
    "PairwiseEncounter",
    "spec_from_identity",
]

#: The longest time to the closest approach, and after it, that an encounter may sample [s].
MAX_ENCOUNTER_TIME = 3600.0
#: The most UAVs of a multi-UAV encounter: each adds five columns to every row, and its
#: start is drawn clear of all the others'.
MAX_CAMPAIGN_AGENTS = 100
#: The longest surveillance latency a fault may sample [s].
MAX_LATENCY = 60.0
#: The highest surveillance update rate a fault may sample [Hz].
MAX_UPDATE_RATE = 1000.0
#: The lowest non-zero one [Hz]: a report an hour, the longest encounter.
MIN_UPDATE_RATE = 1.0 / MAX_ENCOUNTER_TIME

#: Runs flown together in one batch (and written to one part file).
DEFAULT_BATCH_SIZE = 4000
#: Intruder kinds of a pairwise encounter.
INTRUDER_KINDS: tuple[str, ...] = ("non-cooperative", "cooperative")
#: Default horizontal safety volumes [m]: near mid-air collision (500 ft) and well clear
#: (2000 ft), counted on the closest approach of each run.
DEFAULT_VOLUMES: tuple[tuple[str, float], ...] = (("nmac", 152.4), ("well_clear", 609.6))


@dataclass(frozen=True, kw_only=True)
class PairwiseEncounter:
    """One own UAV and one intruder, placed so that unmitigated they miss by a set distance.

    Each ``(lo, hi)`` pair is sampled uniformly per run (``lo == hi`` fixes the value).
    Angles are in radians, distances in metres, speeds in m/s, times in seconds; speeds
    are at most :data:`~wingfield.sim.scenario.SPEED_LIMIT`, distances at most
    :data:`~wingfield.sim.scenario.COORDINATE_LIMIT` and times at most
    :data:`MAX_ENCOUNTER_TIME`.

    Parameters
    ----------
    intruder : {"non-cooperative", "cooperative"}
        A constant-velocity obstacle, or a second UAV that runs the same law.
    own_airspeed, intruder_airspeed : tuple of float
        [m/s], positive.
    crossing_angle : tuple of float
        Angle between the two velocity vectors [rad], within [0, pi].
    miss_distance : tuple of float
        Closest approach if nobody avoided [m].
    time_to_cpa : tuple of float
        When that closest approach happens [s], positive.
    protected_radius : float
        ``b`` of the intruder and of the own UAV [m].
    time_after_cpa : float
        The goals lie on the straight tracks this long past the closest approach [s].
    sensing_range : float
        The range at which the own UAV first knows of a non-cooperative intruder [m]:
        where the avoidability search of a violated run starts
        (:mod:`wingfield.metrics.avoidability`).
    avoidability : bool
        Whether each violated run against a non-cooperative intruder is searched for an
        escape (the ``avoidable`` columns; a fraction of a second per violated run).
    """

    intruder: str = choice("non-cooperative", INTRUDER_KINDS)
    own_airspeed: tuple[float, float] = span(
        (12.0, 25.0), unit="m/s", low=MIN_AIRSPEED, high=SPEED_LIMIT
    )
    intruder_airspeed: tuple[float, float] = span(
        (10.0, 30.0), unit="m/s", low=MIN_AIRSPEED, high=SPEED_LIMIT
    )
    crossing_angle: tuple[float, float] = span((0.0, math.pi), unit="rad", low=0.0, high=math.pi)
    miss_distance: tuple[float, float] = span(
        (0.0, 100.0), unit="m", low=0.0, high=COORDINATE_LIMIT
    )
    time_to_cpa: tuple[float, float] = span(
        (30.0, 60.0), unit="s", low=0.0, high=MAX_ENCOUNTER_TIME, low_open=True
    )
    protected_radius: float = quantity(
        30.0, unit="m", low=0.0, high=COORDINATE_LIMIT, low_open=True
    )
    time_after_cpa: float = quantity(
        20.0, unit="s", low=0.0, high=MAX_ENCOUNTER_TIME, low_open=True
    )
    sensing_range: float = quantity(
        DEFAULT_SENSING_RANGE, unit="m", low=0.0, high=COORDINATE_LIMIT, low_open=True
    )
    avoidability: bool = flag(False)

    def __post_init__(self) -> None:
        check_fields(self)

    @property
    def kind(self) -> str:
        """``"pairwise"``."""
        return "pairwise"

    @property
    def n_agents(self) -> int:
        """UAVs that run a law: 1, or 2 with a cooperative intruder."""
        return 2 if self.intruder == "cooperative" else 1

    @property
    def n_obstacles(self) -> int:
        """Constant-velocity obstacles: 1 with a non-cooperative intruder, else 0."""
        return 0 if self.intruder == "cooperative" else 1


@dataclass(frozen=True, kw_only=True)
class MultiEncounter:
    """N UAVs with random starts and goals in a square area, all running the law.

    Parameters
    ----------
    agents : int
        Number of UAVs, from 2 to :data:`MAX_CAMPAIGN_AGENTS`.
    area : float
        Side of the square, centred on the origin [m].
    airspeed : tuple of float
        [m/s], sampled per UAV.
    protected_radius : float
        ``b`` of every UAV [m].
    min_start_separation : float
        Starts closer than this are redrawn [m]; no less than ``protected_radius``.
    min_path_length : float
        Goals closer than this to their start are redrawn [m]; no more than ``area``.
    """

    agents: int = count(4, low=2, high=MAX_CAMPAIGN_AGENTS)
    area: float = quantity(2000.0, unit="m", low=0.0, high=2.0 * COORDINATE_LIMIT, low_open=True)
    airspeed: tuple[float, float] = span(
        (12.0, 25.0), unit="m/s", low=MIN_AIRSPEED, high=SPEED_LIMIT
    )
    protected_radius: float = quantity(
        30.0, unit="m", low=0.0, high=COORDINATE_LIMIT, low_open=True
    )
    min_start_separation: float = quantity(200.0, unit="m", low=0.0, high=COORDINATE_LIMIT)
    min_path_length: float = quantity(
        1000.0, unit="m", low=0.0, high=COORDINATE_LIMIT, low_open=True
    )

    def __post_init__(self) -> None:
        check_fields(self)
        if self.min_start_separation < self.protected_radius:
            raise FieldError(
                "min_start_separation",
                self.min_start_separation,
                f"must be at least protected_radius ({self.protected_radius:g} m)",
            )
        if self.min_path_length > self.area:
            raise FieldError(
                "min_path_length",
                self.min_path_length,
                f"must not exceed area ({self.area:g} m)",
            )
        # starts drawn in the square must be able to keep their distance
        if self.agents * (self.min_start_separation**2) > 0.5 * self.area**2:
            raise FieldError(
                "min_start_separation",
                self.min_start_separation,
                f"is too large for {self.agents} UAVs in the area",
            )

    @property
    def kind(self) -> str:
        """``"multi"``."""
        return "multi"

    @property
    def n_agents(self) -> int:
        """Number of UAVs."""
        return self.agents

    @property
    def n_obstacles(self) -> int:
        """No obstacles."""
        return 0


@dataclass(frozen=True, kw_only=True)
class FileEncounter:
    """Recorded encounters: a folder of encounter files, flown in turn (run ``i`` flies
    file ``i mod F`` of the ``F`` files, sorted by name).

    Each file is imported as ``wingfield run FILE`` does
    (:mod:`wingfield.io.encounter_file`): the own aircraft flies the law toward where its
    track ends, the others replay their tracks. The campaign file parser reads the files
    (``scenarios``); every file of a folder must hold as many aircraft as the others.

    Parameters
    ----------
    folder : str
        As written in the campaign file (relative to it).
    pattern : str
        Which files of the folder (a glob pattern).
    speed : float or None
        Scale each encounter so that the own UAV flies at this speed [m/s] (``None``:
        unscaled).
    own : str
        The aircraft that flies the law (``""``: the first of each file).
    protected_radius : float
        ``b`` of the own UAV and of every intruder [m].
    files : tuple of str
        The files' names, in run order.
    digests : tuple of str
        The SHA-256 of each file's bytes (part of the campaign's identity).
    scenarios : tuple of Scenario
        The imported encounters, one per file, flown with the campaign's law and vehicle.
    """

    folder: str = text()
    pattern: str = text("*.daa", required=False)
    speed: float | None = quantity(
        None, unit="m/s", low=MIN_AIRSPEED, high=SPEED_LIMIT, optional=True
    )
    own: str = text("", required=False)
    protected_radius: float = quantity(
        30.0, unit="m", low=0.0, high=COORDINATE_LIMIT, low_open=True
    )
    files: tuple[str, ...] = ()
    digests: tuple[str, ...] = ()
    scenarios: tuple[Scenario, ...] = ()

    def __post_init__(self) -> None:
        check_fields(self)
        if not self.scenarios:
            raise FieldError("folder", self.folder, f"holds no file matching {self.pattern!r}")
        if not len(self.files) == len(self.digests) == len(self.scenarios):
            raise FieldError("files", list(self.files), "needs one digest and scenario each")

    @property
    def kind(self) -> str:
        """``"file"``."""
        return "file"

    @property
    def n_agents(self) -> int:
        """The own UAV."""
        return 1

    @property
    def n_obstacles(self) -> int:
        """The intruders of each file."""
        return len(self.scenarios[0].obstacles)

    def identity(self) -> dict[str, Any]:
        """What determines the runs: the options, and each file's name and digest."""
        return {
            "kind": self.kind,
            "folder": self.folder,
            "pattern": self.pattern,
            "speed": self.speed,
            "own": self.own,
            "protected_radius": self.protected_radius,
            "files": list(self.files),
            "digests": list(self.digests),
        }


@dataclass(frozen=True, kw_only=True)
class FaultSpec:
    """Surveillance faults on what each UAV perceives of the others (its tracks).

    Every field is a tuple of levels; each run draws one level of each field, all
    equally likely, from its own stream (one level: fixed). All default to no fault.

    Parameters
    ----------
    position_noise : tuple of float
        1-sigma Gaussian error per axis on each reported position [m].
    latency : tuple of float
        Delay from measurement to reception [s], rounded to whole steps.
    update_rate : tuple of float
        Reports per second [Hz]; 0 means every step; otherwise from
        :data:`MIN_UPDATE_RATE` to :data:`MAX_UPDATE_RATE`. The period is rounded to whole
        steps (at least one).
    dropout_probability : tuple of float
        Probability that a report is lost, in [0, 1).
    """

    position_noise: tuple[float, ...] = levels((0.0,), unit="m", low=0.0, high=COORDINATE_LIMIT)
    latency: tuple[float, ...] = levels((0.0,), unit="s", low=0.0, high=MAX_LATENCY)
    update_rate: tuple[float, ...] = levels((0.0,), unit="Hz", low=0.0, high=MAX_UPDATE_RATE)
    dropout_probability: tuple[float, ...] = levels((0.0,), low=0.0, high=1.0, high_open=True)

    def __post_init__(self) -> None:
        check_fields(self)
        slow = [rate for rate in self.update_rate if 0.0 < rate < MIN_UPDATE_RATE]
        if slow:
            raise FieldError(
                "update_rate",
                slow[0],
                f"must be 0 (every step) or at least {MIN_UPDATE_RATE:.3g} Hz (a report an hour)",
            )

    @property
    def swept(self) -> tuple[str, ...]:
        """Names of the fields with more than one level."""
        return tuple(name for name, values in self.fields().items() if len(values) > 1)

    def fields(self) -> dict[str, tuple[float, ...]]:
        """Field name -> levels, in the fixed order the runs draw them."""
        return {
            "position_noise": self.position_noise,
            "latency": self.latency,
            "update_rate": self.update_rate,
            "dropout_probability": self.dropout_probability,
        }


def _default_law() -> GuidanceLaw:
    law: GuidanceLaw = build_law()
    return law


#: The most runs a campaign may have (at a millisecond a run, eleven days).
MAX_RUNS = 1_000_000_000
#: The most batches: each is a part file and an entry in the resume bookkeeping.
MAX_BATCHES = 1_000_000


def _default_vehicle() -> VehicleModel:
    vehicle: VehicleModel = build_vehicle()
    return vehicle


@dataclass(frozen=True, kw_only=True)
class CampaignSpec:
    """A whole campaign.

    Parameters
    ----------
    name : str
    runs : int
        Number of encounters, positive.
    seed : int
        Root seed, non-negative; a run is reproducible from ``(seed, run_id)`` alone.
    encounter : PairwiseEncounter or MultiEncounter
    guidance : GuidanceLaw
        The law flown with avoidance (not ``"none"``).
    vehicle : VehicleModel
        How every UAV flies.
    faults : FaultSpec
    dt : float
        Simulation step [s], at most 1 s.
    batch_size : int
        Runs per batch and part file. Part of the campaign's identity: a resumed
        campaign must use the same value.
    volumes : tuple of (str, float)
        Named horizontal safety volumes [m] whose breaches the summary counts.
    bootstrap_samples : int
        Resamples of the paired bootstrap of the risk ratio.
    description : str
    """

    name: str = text()
    runs: int = count()
    seed: int = count(low=0)
    encounter: PairwiseEncounter | MultiEncounter | FileEncounter = field(
        default_factory=PairwiseEncounter
    )
    guidance: GuidanceLaw = field(default_factory=_default_law)
    vehicle: VehicleModel = field(default_factory=_default_vehicle)
    faults: FaultSpec = field(default_factory=FaultSpec)
    dt: float = quantity(0.05, unit="s", low=0.0, high=1.0, low_open=True)
    batch_size: int = count(DEFAULT_BATCH_SIZE)
    volumes: tuple[tuple[str, float], ...] = DEFAULT_VOLUMES
    bootstrap_samples: int = count(2000)
    description: str = text("", required=False)

    def __post_init__(self) -> None:
        check_fields(self)
        if self.guidance.name == "none":
            raise FieldError(
                "method",
                "none",
                "must not be 'none': every run is also flown unmitigated for comparison",
            )
        self._check_step()
        if isinstance(self.encounter, FileEncounter) and self.runs % len(self.encounter.files):
            count = len(self.encounter.files)
            raise FieldError(
                "runs",
                self.runs,
                f"must be a multiple of the {count} files of {self.encounter.folder!r} (run i "
                "flies file i mod that count)",
            )
        if self.runs > MAX_RUNS:
            raise FieldError("runs", self.runs, f"must be at most {MAX_RUNS:.0e}")
        if self.n_batches > MAX_BATCHES:
            raise FieldError(
                "batch_size",
                self.batch_size,
                f"gives {self.n_batches} batches of the {self.runs} runs; at most "
                f"{MAX_BATCHES:.0e}: raise batch_size",
            )
        names = [name for name, _ in self.volumes]
        if len(set(names)) != len(names):
            raise FieldError("volumes", names, "must have unique names")
        for volume_name, radius in self.volumes:
            if not volume_name:
                raise FieldError("volumes", volume_name, "must have non-empty names")
            if not (math.isfinite(radius) and radius > 0.0):
                raise FieldError(f"volumes.{volume_name}", radius, "must be a positive radius")

    def _check_step(self) -> None:
        """Two bodies closing at their top speeds cover at most the protected radius in
        one step (the rule of :meth:`~wingfield.sim.scenario.Scenario.longest_step`)."""
        encounter = self.encounter
        if isinstance(encounter, FileEncounter):
            return  # each imported scenario checked its own (Scenario.longest_step)
        if isinstance(encounter, PairwiseEncounter):
            closing = encounter.own_airspeed[1] + encounter.intruder_airspeed[1]
        else:
            closing = 2.0 * encounter.airspeed[1]
        longest = encounter.protected_radius / closing
        if self.dt > longest:
            raise FieldError(
                "dt",
                self.dt,
                f"is too long a step for the encounter's speeds: at most {longest:.3g} s, so "
                f"that two bodies closing at {closing:g} m/s cover no more than the protected "
                f"radius ({encounter.protected_radius:g} m) in one step",
            )

    @property
    def n_batches(self) -> int:
        """Number of batches."""
        return -(-self.runs // self.batch_size)

    def batch_range(self, index: int) -> tuple[int, int]:
        """Run ids ``[start, stop)`` of batch ``index``."""
        start = index * self.batch_size
        return start, min(start + self.batch_size, self.runs)

    def identity(self) -> dict[str, Any]:
        """Everything that determines the per-run results, as plain JSON-able data.

        Two specs with the same identity produce the same rows; ``--resume`` checks it.
        """
        data: dict[str, Any] = {
            "name": self.name,
            "runs": self.runs,
            "seed": self.seed,
            "encounter": self.encounter.identity()
            if isinstance(self.encounter, FileEncounter)
            else {"kind": self.encounter.kind, **asdict(self.encounter)},
            "guidance": {"method": self.guidance.name, **law_values(self.guidance)},
            "vehicle": {"model": self.vehicle.name, **vehicle_values(self.vehicle)},
            "faults": asdict(self.faults),
            "dt": self.dt,
            "batch_size": self.batch_size,
        }
        result: dict[str, Any] = _plain(data)
        return result


def _plain(value: Any) -> Any:
    if isinstance(value, dict):
        return {str(key): _plain(item) for key, item in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(item) for item in value]
    return value


def _tuples(value: Any) -> Any:
    """JSON lists back to the tuples of the spec's fields."""
    if isinstance(value, list):
        return tuple(_tuples(item) for item in value)
    return value


def spec_from_identity(identity: dict[str, Any]) -> CampaignSpec:
    """The spec of a campaign folder's identity (:meth:`CampaignSpec.identity`, stored
    in ``DIR/campaign.json``): every field that determines the runs, so that
    ``sample_batch`` and the flights of any run can be made again. The volumes, the
    bootstrap and the description are not part of the identity and take their defaults.

    Raises
    ------
    ValueError
        An identity that does not describe a valid spec.
    """
    try:
        encounter = {key: _tuples(value) for key, value in identity["encounter"].items()}
        kind = encounter.pop("kind")
        encounter_type = PairwiseEncounter if kind == "pairwise" else MultiEncounter
        guidance = {key: _tuples(value) for key, value in identity["guidance"].items()}
        vehicle = {key: _tuples(value) for key, value in identity["vehicle"].items()}
        return CampaignSpec(
            name=identity["name"],
            runs=identity["runs"],
            seed=identity["seed"],
            encounter=encounter_type(**encounter),
            guidance=build_law(guidance.pop("method"), guidance),
            vehicle=build_vehicle(vehicle.pop("model"), vehicle),
            faults=FaultSpec(**{key: _tuples(value) for key, value in identity["faults"].items()}),
            dt=identity["dt"],
            batch_size=identity["batch_size"],
        )
    except (KeyError, TypeError, FieldError) as error:
        raise ValueError(f"not a campaign identity: {error}") from None
