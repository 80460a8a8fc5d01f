"""Tacview's ACMI 2.2 text flight recordings: written from a flight, and read back.

The file (UTF-8 text, one statement a line):

.. code-block:: text

    FileType=text/acmi/tacview
    FileVersion=2.2
    0,ReferenceTime=2025-01-01T00:00:00Z
    0,ReferenceLongitude=5
    0,ReferenceLatitude=52
    0,DataSource=wingfield 0.1.0
    0,Title=four-uav-crossing
    #0
    1,T=-0.0058|-0.0036|120.1|-0|0|45,Name=uav1,Type=Air+FixedWing,Coalition=Allies,...
    #0.05
    1,T=...

``#t`` starts the frame at ``t`` seconds after the reference time; an object line sets
its properties from that moment on, ids in hexadecimal. ``T=`` is
``longitude|latitude|altitude|roll|pitch|yaw``, longitude and latitude as offsets from the
reference (added to get the coordinates), altitude above the ellipsoid [m], roll positive
to the right, yaw clockwise from north [deg]. Each UAV is an ``Air+FixedWing`` of the
coalition ``Allies`` (colour blue), each intruder an ``Air+FixedWing`` of ``Enemies``
(red), each static obstacle a ``Ground+Static+Building``; ``Radius`` is the protected
radius ``b`` [m]. Which samples are written: see :mod:`wingfield.io.tracks`.

:func:`read_acmi` reads such files, and the statements of other tools' that this module
needs: partial ``T=`` updates (empty fields keep their value; 3, 5, 6 or 9 fields),
escaped commas (``\\,``), lines continued with a trailing backslash, object removals
(``-id``), a byte-order mark and CRLF line ends. Zipped recordings (``.zip.acmi``) are
not read.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path

import numpy as np

from wingfield.atomic import write_text_atomic
from wingfield.io.geodesy import DEFAULT_GEO_ORIGIN, GeoOrigin
from wingfield.io.tracks import DEFAULT_REFERENCE_TIME, GeoTrack

__all__ = ["AcmiRecording", "acmi_text", "parse_acmi", "read_acmi", "write_acmi"]

_FILE_TYPE = "text/acmi/tacview"
_FILE_VERSION = "2.2"
#: Decimal places: degrees of latitude and longitude (1e-10 deg is about 0.01 mm),
#: metres, degrees of angle, seconds.
_DEGREE_DIGITS = 10
_METRE_DIGITS = 4
_ANGLE_DIGITS = 4
_TIME_DIGITS = 6
_TYPES = {
    "agent": "Air+FixedWing",
    "intruder": "Air+FixedWing",
    "obstacle": "Ground+Static+Building",
}
_COALITIONS = {"agent": "Allies", "intruder": "Enemies"}
_COLOURS = {"agent": "Blue", "intruder": "Red"}


@dataclass(frozen=True)
class AcmiRecording:
    """What :func:`read_acmi` found in a recording.

    Attributes
    ----------
    reference_time : datetime or None
        ``ReferenceTime`` (UTC).
    reference_latitude_deg, reference_longitude_deg : float
        ``ReferenceLatitude`` and ``ReferenceLongitude`` (0 when absent).
    properties : dict
        The other global properties (``Title``, ``DataSource``, ...) as text.
    tracks : tuple of GeoTrack
        One per object with a position, in the order of first appearance; coordinates
        with the reference added; ``kind`` from its type and coalition ("" if neither
        says), NaN where the file gave no roll or yaw.
    """

    reference_time: datetime | None
    reference_latitude_deg: float
    reference_longitude_deg: float
    properties: dict[str, str]
    tracks: tuple[GeoTrack, ...]

    @property
    def origin(self) -> GeoOrigin:
        """The reference point as a :class:`GeoOrigin` (the writer puts the ENU origin
        there)."""
        return GeoOrigin(self.reference_latitude_deg, self.reference_longitude_deg)


def _number(value: float, digits: int) -> str:
    text = f"{value:.{digits}f}".rstrip("0").rstrip(".")
    return "0" if text in ("-0", "") else text


def _escaped(text: str) -> str:
    return text.replace("\r", " ").replace("\n", " ").replace(",", "\\,")


def _timestamp(moment: datetime) -> str:
    text = moment.astimezone(UTC).strftime("%Y-%m-%dT%H:%M:%S.%f").rstrip("0")
    return text.rstrip(".") + "Z"


def acmi_text(
    tracks: Sequence[GeoTrack],
    *,
    origin: GeoOrigin = DEFAULT_GEO_ORIGIN,
    reference_time: datetime = DEFAULT_REFERENCE_TIME,
    title: str = "",
    data_source: str = "wingfield",
) -> str:
    """An ACMI 2.2 text recording of the tracks.

    Parameters
    ----------
    tracks : sequence of GeoTrack
        Ids are written as ``Name``; objects are numbered 1, 2, ... in this order.
    origin : GeoOrigin
        Written as ``ReferenceLatitude`` and ``ReferenceLongitude``.
    reference_time : datetime
        The UTC time of ``#0``.
    title, data_source : str
        ``Title`` and ``DataSource``.

    Returns
    -------
    str
    """
    lines = [
        f"FileType={_FILE_TYPE}",
        f"FileVersion={_FILE_VERSION}",
        f"0,ReferenceTime={_timestamp(reference_time)}",
        f"0,ReferenceLongitude={_number(origin.longitude_deg, _DEGREE_DIGITS)}",
        f"0,ReferenceLatitude={_number(origin.latitude_deg, _DEGREE_DIGITS)}",
        f"0,DataSource={_escaped(data_source)}",
    ]
    if title:
        lines.append(f"0,Title={_escaped(title)}")
    frames: dict[float, list[str]] = {}
    for number, track in enumerate(tracks, start=1):
        identifier = f"{number:x}"
        for sample in range(track.time.size):
            position = "|".join(
                (
                    _number(
                        float(track.longitude_deg[sample]) - origin.longitude_deg,
                        _DEGREE_DIGITS,
                    ),
                    _number(
                        float(track.latitude_deg[sample]) - origin.latitude_deg, _DEGREE_DIGITS
                    ),
                    _number(float(track.altitude[sample]), _METRE_DIGITS),
                    _number(float(track.roll_deg[sample]), _ANGLE_DIGITS),
                    "0",
                    _number(float(track.heading_deg[sample]), _ANGLE_DIGITS),
                )
            )
            line = f"{identifier},T={position}"
            if sample == 0:
                line += _first_properties(track)
            moment = round(float(track.time[sample]), _TIME_DIGITS)
            frames.setdefault(moment, []).append(line)
    for moment in sorted(frames):
        lines.append(f"#{_number(moment, _TIME_DIGITS)}")
        lines.extend(frames[moment])
    return "\n".join(lines) + "\n"


def _first_properties(track: GeoTrack) -> str:
    properties = [f"Name={_escaped(track.id)}", f"Type={_TYPES.get(track.kind, 'Air')}"]
    if track.kind in _COALITIONS:
        properties.append(f"Coalition={_COALITIONS[track.kind]}")
        properties.append(f"Color={_COLOURS[track.kind]}")
    if math.isfinite(track.protected_radius):
        properties.append(f"Radius={_number(track.protected_radius, _METRE_DIGITS)}")
    return "," + ",".join(properties)


def write_acmi(
    tracks: Sequence[GeoTrack],
    path: str | os.PathLike[str],
    *,
    origin: GeoOrigin = DEFAULT_GEO_ORIGIN,
    reference_time: datetime = DEFAULT_REFERENCE_TIME,
    title: str = "",
) -> Path:
    """Write :func:`acmi_text` to ``path`` atomically and return the path."""
    from wingfield import __version__

    text = acmi_text(
        tracks,
        origin=origin,
        reference_time=reference_time,
        title=title,
        data_source=f"wingfield {__version__}",
    )
    return write_text_atomic(path, text)


# ------------------------------------------------------------------------------ reading


def _statements(text: str) -> list[str]:
    """Lines joined where one ends with a backslash (a continued value)."""
    statements: list[str] = []
    pending = ""
    for line in text.lstrip("\ufeff").splitlines():
        if line.endswith("\\") and not line.endswith("\\\\"):
            pending += line[:-1] + "\n"
            continue
        statements.append(pending + line)
        pending = ""
    if pending:
        statements.append(pending)
    return statements


def _fields(statement: str) -> list[str]:
    """Split at commas not escaped with a backslash; unescape them."""
    parts, current, index = [], [], 0
    while index < len(statement):
        character = statement[index]
        if character == "\\" and index + 1 < len(statement) and statement[index + 1] == ",":
            current.append(",")
            index += 2
            continue
        if character == ",":
            parts.append("".join(current))
            current = []
        else:
            current.append(character)
        index += 1
    parts.append("".join(current))
    return parts


@dataclass
class _Object:
    properties: dict[str, str] = field(default_factory=dict)
    #: the latest longitude, latitude, altitude, roll, pitch, yaw (NaN: not given yet)
    state: list[float] = field(default_factory=lambda: [math.nan] * 6)
    samples: list[tuple[float, ...]] = field(default_factory=list)


#: Which of (longitude, latitude, altitude, roll, pitch, yaw) each field of ``T=`` sets,
#: by the number of fields (None: a field this reader does not keep, u, v or heading).
_T_LAYOUTS: dict[int, tuple[int | None, ...]] = {
    3: (0, 1, 2),
    5: (0, 1, 2, None, None),
    6: (0, 1, 2, 3, 4, 5),
    9: (0, 1, 2, 3, 4, 5, None, None, None),
}


def _update_position(item: _Object, value: str, moment: float, where: str) -> None:
    parts = value.split("|")
    layout = _T_LAYOUTS.get(len(parts))
    if layout is None:
        raise ValueError(f"{where}: T= has {len(parts)} fields; expected 3, 5, 6 or 9")
    for slot, text in zip(layout, parts, strict=True):
        if slot is None or text.strip() == "":
            continue
        try:
            item.state[slot] = float(text)
        except ValueError:
            raise ValueError(f"{where}: not a number in T=: {text!r}") from None
    item.samples.append((moment, *item.state))


def _kind(properties: dict[str, str]) -> str:
    tags = set(properties.get("Type", "").split("+"))
    if "Static" in tags or "Ground" in tags:
        return "obstacle"
    coalition = properties.get("Coalition", "")
    if coalition == _COALITIONS["intruder"]:
        return "intruder"
    if coalition == _COALITIONS["agent"] or "Air" in tags:
        return "agent"
    return ""


def parse_acmi(text: str, source: str = "<acmi>") -> AcmiRecording:
    """Read an ACMI 2.x text recording.

    Parameters
    ----------
    text : str
        The file's content.
    source : str
        Named in errors.

    Raises
    ------
    ValueError
        Not an ACMI text recording, or a statement it cannot read (naming the line).
    """
    statements = _statements(text)
    if not statements or statements[0].strip() != f"FileType={_FILE_TYPE}":
        raise ValueError(f"{source}: not a text ACMI recording (no FileType={_FILE_TYPE})")
    moment = 0.0
    globals_: dict[str, str] = {}
    objects: dict[str, _Object] = {}
    for number, statement in enumerate(statements, start=1):
        line = statement.strip()
        where = f"{source}, line {number}"
        if not line or line.startswith("//") or line.startswith("FileType="):
            continue
        if line.startswith("FileVersion="):
            continue
        if line.startswith("#"):
            try:
                moment = float(line[1:])
            except ValueError:
                raise ValueError(f"{where}: not a time: {line!r}") from None
            continue
        if line.startswith("-"):
            continue  # the object leaves; its track ends with its last sample
        identifier, *assignments = _fields(line)
        identifier = identifier.strip().lower()
        for assignment in assignments:
            name, separator, value = assignment.partition("=")
            if not separator:
                raise ValueError(f"{where}: not a property: {assignment!r}")
            if identifier == "0":
                globals_[name] = value
                continue
            item = objects.setdefault(identifier, _Object())
            if name == "T":
                _update_position(item, value, moment, where)
            else:
                item.properties[name] = value
    reference_latitude = float(globals_.pop("ReferenceLatitude", 0.0))
    reference_longitude = float(globals_.pop("ReferenceLongitude", 0.0))
    reference_text = globals_.pop("ReferenceTime", None)
    reference_time = (
        datetime.fromisoformat(reference_text.replace("Z", "+00:00")) if reference_text else None
    )
    tracks = []
    for identifier, item in objects.items():
        if not item.samples:
            continue
        samples = np.array(item.samples, dtype=np.float64)
        radius = item.properties.get("Radius")
        tracks.append(
            GeoTrack(
                id=item.properties.get("Name", identifier),
                kind=_kind(item.properties),
                time=samples[:, 0],
                latitude_deg=samples[:, 2] + reference_latitude,
                longitude_deg=samples[:, 1] + reference_longitude,
                altitude=samples[:, 3],
                heading_deg=samples[:, 6],
                roll_deg=samples[:, 4],
                protected_radius=float(radius) if radius else math.nan,
            )
        )
    return AcmiRecording(
        reference_time=reference_time,
        reference_latitude_deg=reference_latitude,
        reference_longitude_deg=reference_longitude,
        properties=globals_,
        tracks=tuple(tracks),
    )


def read_acmi(path: str | os.PathLike[str]) -> AcmiRecording:
    """Read an ACMI 2.x text file (:func:`parse_acmi`)."""
    return parse_acmi(Path(path).read_text(encoding="utf-8"), str(path))
