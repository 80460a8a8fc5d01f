"""Tracks of the bodies of a flight, the common ground of the export formats.

A :class:`BodyTrack` is one body's samples in the local ENU frame (what a flight
recorded), a :class:`GeoTrack` the same on the Earth (what a file of another tool holds):
:func:`body_tracks` takes them from a trajectory, :func:`to_geo` and :func:`to_body`
convert between the two about a :class:`~wingfield.io.geodesy.GeoOrigin`.

Which samples a track has: an agent every sample up to and including the one where it
stopped (its arrival); an obstacle, static or moving on its straight line, the first and
the last sample of the run (every viewer interpolates linearly between the samples of a
track, which is exactly the obstacle's motion); an intruder replaying a recorded track,
every sample, with its course along the recorded segment.
"""

from __future__ import annotations

from dataclasses import dataclass
from datetime import UTC, datetime

import numpy as np

from wingfield.geometry import FloatArray
from wingfield.io.geodesy import GeoOrigin
from wingfield.sim.trajectory import Trajectory

__all__ = [
    "BODY_KINDS",
    "DEFAULT_ALTITUDE",
    "DEFAULT_REFERENCE_TIME",
    "BodyTrack",
    "GeoTrack",
    "body_tracks",
    "geo_tracks",
    "to_body",
    "to_geo",
]

#: Kinds of body: a guided UAV, a non-cooperative moving obstacle, a static obstacle.
BODY_KINDS = ("agent", "intruder", "obstacle")
#: Height of the flights above the origin's tangent plane in exports [m]: 120 m, the
#: usual ceiling of small UAVs (the simulation is in the plane; the height only places it).
DEFAULT_ALTITUDE = 120.0
#: The UTC time of the start of every exported flight (files are reproducible; the
#: simulation has no clock of its own).
DEFAULT_REFERENCE_TIME = datetime(2025, 1, 1, tzinfo=UTC)


@dataclass(frozen=True)
class BodyTrack:
    """One body's samples in the local ENU frame.

    Attributes
    ----------
    id : str
    kind : {"agent", "intruder", "obstacle"}
    time : ndarray, shape (T,)
        [s] from the start of the flight.
    position : ndarray, shape (T, 2)
        East, north [m].
    up : ndarray, shape (T,)
        Height above the origin's tangent plane [m].
    course : ndarray, shape (T,)
        [rad] from east, counter-clockwise.
    bank : ndarray, shape (T,)
        [rad], positive for a counter-clockwise (left) turn; 0 for obstacles.
    protected_radius : float
        ``b`` [m].
    """

    id: str
    kind: str
    time: FloatArray
    position: FloatArray
    up: FloatArray
    course: FloatArray
    bank: FloatArray
    protected_radius: float


@dataclass(frozen=True)
class GeoTrack:
    """One body's samples on the Earth, in the units of the file formats.

    Attributes
    ----------
    id : str
    kind : str
        One of :data:`BODY_KINDS` (read from a file: what its type says, or ``""``).
    time : ndarray, shape (T,)
        [s] from the reference time.
    latitude_deg, longitude_deg : ndarray, shape (T,)
        WGS-84 [deg].
    altitude : ndarray, shape (T,)
        Height above the WGS-84 ellipsoid [m].
    heading_deg : ndarray, shape (T,)
        Clockwise from north [deg], in [0, 360).
    roll_deg : ndarray, shape (T,)
        Positive rolling to the right (right wing down) [deg].
    protected_radius : float
        ``b`` [m] (NaN when a file does not say).
    """

    id: str
    kind: str
    time: FloatArray
    latitude_deg: FloatArray
    longitude_deg: FloatArray
    altitude: FloatArray
    heading_deg: FloatArray
    roll_deg: FloatArray
    protected_radius: float


def body_tracks(trajectory: Trajectory, *, altitude: float = DEFAULT_ALTITUDE) -> list[BodyTrack]:
    """The track of every body of a flight, agents first, then obstacles.

    Parameters
    ----------
    trajectory : Trajectory
    altitude : float
        Height of the agents and intruders above the tangent plane [m]; static
        obstacles stand on it (0).
    """
    tracks = []
    for index, agent in enumerate(trajectory.scenario.agents):
        rows = slice(0, trajectory.last_flown_sample(index) + 1)
        time = trajectory.time[rows]
        tracks.append(
            BodyTrack(
                id=agent.id,
                kind="agent",
                time=time.copy(),
                position=trajectory.position[rows, index].copy(),
                up=np.full(time.size, float(altitude)),
                course=trajectory.course[rows, index].copy(),
                bank=trajectory.bank[rows, index].copy(),
                protected_radius=float(agent.protected_radius),
            )
        )
    ends = [0, trajectory.time.size - 1] if trajectory.time.size > 1 else [0]
    for index, obstacle in enumerate(trajectory.scenario.obstacles):
        moving = not obstacle.static
        # a straight line needs its two ends; a recorded track every sample
        samples = ends if obstacle.track is None else list(range(trajectory.time.size))
        time = trajectory.time[samples]
        velocity = obstacle.velocity_at(time)
        course = np.arctan2(velocity[:, 1], velocity[:, 0]) if moving else np.zeros(time.size)
        tracks.append(
            BodyTrack(
                id=obstacle.id,
                kind="intruder" if moving else "obstacle",
                time=time.copy(),
                position=trajectory.obstacle_position[samples, index].copy(),
                up=np.full(time.size, float(altitude) if moving else 0.0),
                course=course,
                bank=np.zeros(time.size),
                protected_radius=float(obstacle.protected_radius),
            )
        )
    return tracks


def to_geo(track: BodyTrack, origin: GeoOrigin) -> GeoTrack:
    """A track on the Earth: geodetic position, heading from north, roll to the right.

    The heading is taken against the ENU frame's north (the meridian through the origin);
    a kilometre east of the origin true north differs from it by about
    ``sin(latitude)`` kilometres / Earth radius, 0.01 degrees at 52 degrees.
    """
    latitude, longitude, altitude = origin.to_geodetic(track.position, track.up)
    return GeoTrack(
        id=track.id,
        kind=track.kind,
        time=track.time,
        latitude_deg=latitude,
        longitude_deg=longitude,
        altitude=altitude,
        heading_deg=np.mod(90.0 - np.degrees(track.course), 360.0),
        roll_deg=-np.degrees(track.bank),
        protected_radius=track.protected_radius,
    )


def to_body(track: GeoTrack, origin: GeoOrigin) -> BodyTrack:
    """The inverse of :func:`to_geo`: a track of a file in the local ENU frame."""
    enu = origin.to_enu(track.latitude_deg, track.longitude_deg, track.altitude)
    course = np.radians(90.0 - track.heading_deg)
    return BodyTrack(
        id=track.id,
        kind=track.kind,
        time=track.time,
        position=enu[..., :2],
        up=enu[..., 2],
        course=np.arctan2(np.sin(course), np.cos(course)),
        bank=-np.radians(track.roll_deg),
        protected_radius=track.protected_radius,
    )


def geo_tracks(
    trajectory: Trajectory, origin: GeoOrigin, *, altitude: float = DEFAULT_ALTITUDE
) -> list[GeoTrack]:
    """:func:`body_tracks` on the Earth (:func:`to_geo`), agents first."""
    return [to_geo(track, origin) for track in body_tracks(trajectory, altitude=altitude)]
