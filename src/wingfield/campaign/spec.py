"""Campaign specifications: what to sample, fly and measure, validated at construction.

A campaign is ``runs`` encounters, each drawn from the run's own random stream (see
:mod:`wingfield.campaign.sampling`), each flown twice: with the guidance law and
unmitigated (``method = "none"``). Files are parsed into these classes at the edge
(:mod:`wingfield.io.campaign_file`).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Any

from wingfield._validation import require_choice, require_non_negative, require_positive
from wingfield.guidance import GuidanceParams

__all__ = [
    "DEFAULT_BATCH_SIZE",
    "DEFAULT_VOLUMES",
    "INTRUDER_KINDS",
    "CampaignSpec",
    "FaultSpec",
    "MultiEncounter",
    "PairwiseEncounter",
]

#: Runs flown together in one batch (and written to one part file).
DEFAULT_BATCH_SIZE = 4000
#: Intruder kinds of a pairwise encounter.
INTRUDER_KINDS: tuple[str, ...] = ("non-cooperative", "cooperative")
#: Default horizontal safety volumes [m]: near mid-air collision (500 ft) and well clear
#: (2000 ft), counted on the closest approach of each run.
DEFAULT_VOLUMES: tuple[tuple[str, float], ...] = (("nmac", 152.4), ("well_clear", 609.6))


def _range(name: str, value: tuple[float, float], *, positive: bool = False) -> None:
    if len(value) != 2:
        raise ValueError(f"{name} must be a [lo, hi] pair, got {value!r}")
    low, high = value
    for bound in value:
        if positive:
            require_positive(name, bound)
        else:
            require_non_negative(name, bound)
    if low > high:
        raise ValueError(f"{name} must have lo <= hi, got {value!r}")


def _levels(name: str, value: tuple[float, ...]) -> None:
    if not value:
        raise ValueError(f"{name} needs at least one level, got {value!r}")
    for level in value:
        require_non_negative(name, level)


@dataclass(frozen=True, kw_only=True)
class PairwiseEncounter:
    """One own UAV and one intruder, placed so that unmitigated they miss by a set distance.

    Each ``(lo, hi)`` pair is sampled uniformly per run (``lo == hi`` fixes the value).
    Angles are in radians, distances in metres, speeds in m/s, times in seconds.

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
    """

    intruder: str = "non-cooperative"
    own_airspeed: tuple[float, float] = (12.0, 25.0)
    intruder_airspeed: tuple[float, float] = (10.0, 30.0)
    crossing_angle: tuple[float, float] = (0.0, math.pi)
    miss_distance: tuple[float, float] = (0.0, 100.0)
    time_to_cpa: tuple[float, float] = (30.0, 60.0)
    protected_radius: float = 30.0
    time_after_cpa: float = 20.0

    def __post_init__(self) -> None:
        require_choice("intruder", self.intruder, INTRUDER_KINDS)
        _range("own_airspeed", self.own_airspeed, positive=True)
        _range("intruder_airspeed", self.intruder_airspeed, positive=True)
        _range("crossing_angle", self.crossing_angle)
        if self.crossing_angle[1] > math.pi + 1e-12:
            raise ValueError(
                f"crossing_angle must lie within [0, pi], got {self.crossing_angle!r}"
            )
        _range("miss_distance", self.miss_distance)
        _range("time_to_cpa", self.time_to_cpa, positive=True)
        require_positive("protected_radius", self.protected_radius)
        require_positive("time_after_cpa", self.time_after_cpa)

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
        Number of UAVs, at least 2.
    area : float
        Side of the square, centred on the origin [m].
    airspeed : tuple of float
        [m/s], sampled per UAV.
    protected_radius : float
        ``b`` of every UAV [m].
    min_start_separation : float
        Starts closer than this are redrawn [m]; no less than ``protected_radius``.
    min_path_length : float
        Goals closer than this to their start are redrawn [m].
    """

    agents: int = 4
    area: float = 2000.0
    airspeed: tuple[float, float] = (12.0, 25.0)
    protected_radius: float = 30.0
    min_start_separation: float = 200.0
    min_path_length: float = 1000.0

    def __post_init__(self) -> None:
        if isinstance(self.agents, bool) or not isinstance(self.agents, int) or self.agents < 2:
            raise ValueError(f"agents must be an integer of at least 2, got {self.agents!r}")
        require_positive("area", self.area)
        _range("airspeed", self.airspeed, positive=True)
        require_positive("protected_radius", self.protected_radius)
        require_non_negative("min_start_separation", self.min_start_separation)
        if self.min_start_separation < self.protected_radius:
            raise ValueError(
                f"min_start_separation must be at least protected_radius "
                f"({self.protected_radius:g}), got {self.min_start_separation!r}"
            )
        require_positive("min_path_length", self.min_path_length)
        if self.min_path_length > self.area:
            raise ValueError(
                f"min_path_length must not exceed area ({self.area:g}), "
                f"got {self.min_path_length!r}"
            )
        # starts drawn in the square must be able to keep their distance
        if self.agents * (self.min_start_separation**2) > 0.5 * self.area**2:
            raise ValueError(
                f"min_start_separation is too large for {self.agents} UAVs in the area, "
                f"got {self.min_start_separation!r}"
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
        Reports per second [Hz]; 0 means every step. The period is rounded to whole
        steps (at least one).
    dropout_probability : tuple of float
        Probability that a report is lost, in [0, 1).
    """

    position_noise: tuple[float, ...] = (0.0,)
    latency: tuple[float, ...] = (0.0,)
    update_rate: tuple[float, ...] = (0.0,)
    dropout_probability: tuple[float, ...] = (0.0,)

    def __post_init__(self) -> None:
        _levels("position_noise", self.position_noise)
        _levels("latency", self.latency)
        _levels("update_rate", self.update_rate)
        _levels("dropout_probability", self.dropout_probability)
        for level in self.dropout_probability:
            if level >= 1.0:
                raise ValueError(f"dropout_probability must be below 1, got {level!r}")

    @property
    def swept(self) -> tuple[str, ...]:
        """Names of the fields with more than one level."""
        return tuple(name for name, levels in self.fields().items() if len(levels) > 1)

    def fields(self) -> dict[str, tuple[float, ...]]:
        """Field name -> levels, in the fixed order the runs draw them."""
        return {
            "position_noise": self.position_noise,
            "latency": self.latency,
            "update_rate": self.update_rate,
            "dropout_probability": self.dropout_probability,
        }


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
    guidance : GuidanceParams
        The law flown with avoidance (its ``method`` must not be ``"none"``).
    faults : FaultSpec
    dt : float
        Simulation step [s].
    batch_size : int
        Runs per batch and part file. Part of the campaign's identity: a resumed
        campaign must use the same value.
    volumes : tuple of (str, float)
        Named horizontal safety volumes [m] whose breaches the summary counts.
    bootstrap_samples : int
        Resamples of the paired bootstrap of the risk ratio.
    description : str
    """

    name: str
    runs: int
    seed: int
    encounter: PairwiseEncounter | MultiEncounter = field(default_factory=PairwiseEncounter)
    guidance: GuidanceParams = field(default_factory=GuidanceParams)
    faults: FaultSpec = field(default_factory=FaultSpec)
    dt: float = 0.05
    batch_size: int = DEFAULT_BATCH_SIZE
    volumes: tuple[tuple[str, float], ...] = DEFAULT_VOLUMES
    bootstrap_samples: int = 2000
    description: str = ""

    def __post_init__(self) -> None:
        if not self.name.strip():
            raise ValueError("name must not be empty")
        for key in ("runs", "batch_size", "bootstrap_samples"):
            value = getattr(self, key)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ValueError(f"{key} must be a positive integer, got {value!r}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ValueError(f"seed must be a non-negative integer, got {self.seed!r}")
        if self.guidance.method == "none":
            raise ValueError(
                "method must not be 'none': every run is also flown unmitigated for comparison"
            )
        require_positive("dt", self.dt)
        if self.dt > 1.0:
            raise ValueError(f"dt must not exceed 1 s, got {self.dt!r}")
        names = [name for name, _ in self.volumes]
        if len(set(names)) != len(names):
            raise ValueError(f"volumes must have unique names, got {names!r}")
        for volume_name, radius in self.volumes:
            if not volume_name:
                raise ValueError("volumes must have non-empty names")
            require_positive(f"volumes.{volume_name}", radius)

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
        data = asdict(self)
        data["encounter"] = {"kind": self.encounter.kind, **data["encounter"]}
        for key in ("description", "bootstrap_samples", "volumes"):
            data.pop(key)
        result: dict[str, Any] = _plain(data)
        return result


def _plain(value: Any) -> Any:
    if isinstance(value, dict):
        return {str(key): _plain(item) for key, item in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(item) for item in value]
    return value
