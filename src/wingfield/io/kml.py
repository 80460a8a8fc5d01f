"""KML for Google Earth: one time-stamped track (``gx:Track``) per body, and read back.

Each body is a ``Placemark`` named by its id with a ``gx:Track``: its ``when`` times (UTC,
ISO 8601, from the reference time), its ``gx:coord`` positions (``longitude latitude
altitude``, degrees and metres above the WGS-84 ellipsoid, ``altitudeMode`` absolute) and
its ``gx:angles`` (heading clockwise from north, tilt 0, roll positive to the right, in
degrees). UAVs are drawn blue, intruders red, static obstacles grey; a placemark's
``ExtendedData`` holds its ``kind`` and ``protected_radius_m``, the document's its
``geo_origin`` (``LAT,LON``) and ``reference_time``, so that a reader needs nothing else.
Which samples are written: see :mod:`wingfield.io.tracks`.

Viewers take absolute altitudes as above mean sea level, which differs from the ellipsoid
by the geoid height (about 45 m at the default origin): tracks then show that much higher
or lower, never shifted sideways.
"""

from __future__ import annotations

import math
import os
import xml.etree.ElementTree as ElementTree
from collections.abc import Sequence
from dataclasses import dataclass
from datetime import UTC, datetime, timedelta
from pathlib import Path

import numpy as np

from wingfield.atomic import write_text_atomic
from wingfield.io.geodesy import DEFAULT_GEO_ORIGIN, GeoOrigin
from wingfield.io.tracks import DEFAULT_REFERENCE_TIME, GeoTrack

__all__ = ["KML_NAMESPACES", "KmlDocument", "kml_text", "parse_kml", "read_kml", "write_kml"]

#: The namespaces of KML 2.2 and of Google's extensions (``gx:``).
KML_NAMESPACES = {
    "kml": "http://www.opengis.net/kml/2.2",
    "gx": "http://www.google.com/kml/ext/2.2",
}
_DEGREE_DIGITS = 10
_METRE_DIGITS = 4
_ANGLE_DIGITS = 4
#: KML colours are aabbggrr.
_STYLES = {"agent": "ffd07020", "intruder": "ff2020e0", "obstacle": "ff808080"}


@dataclass(frozen=True)
class KmlDocument:
    """What :func:`read_kml` found.

    Attributes
    ----------
    name : str
    origin : GeoOrigin or None
        The document's ``geo_origin``, if it has one.
    reference_time : datetime
        The document's ``reference_time``, else the earliest ``when``.
    tracks : tuple of GeoTrack
        One per placemark with a ``gx:Track``, times in seconds from ``reference_time``;
        roll and heading NaN without ``gx:angles``.
    """

    name: str
    origin: GeoOrigin | None
    reference_time: datetime
    tracks: tuple[GeoTrack, ...]


def _number(value: float, digits: int) -> str:
    text = f"{value:.{digits}f}".rstrip("0").rstrip(".")
    return "0" if text in ("-0", "") else text


def _timestamp(moment: datetime) -> str:
    text = moment.astimezone(UTC).strftime("%Y-%m-%dT%H:%M:%S.%f").rstrip("0")
    return text.rstrip(".") + "Z"


def _data(parent: ElementTree.Element, values: dict[str, str]) -> None:
    extended = ElementTree.SubElement(parent, "ExtendedData")
    for name, value in values.items():
        data = ElementTree.SubElement(extended, "Data", name=name)
        ElementTree.SubElement(data, "value").text = value


def kml_text(
    tracks: Sequence[GeoTrack],
    *,
    origin: GeoOrigin = DEFAULT_GEO_ORIGIN,
    reference_time: datetime = DEFAULT_REFERENCE_TIME,
    name: str = "wingfield",
) -> str:
    """A KML document with one ``gx:Track`` per track.

    Parameters
    ----------
    tracks : sequence of GeoTrack
    origin : GeoOrigin
        Recorded as the document's ``geo_origin``.
    reference_time : datetime
        The UTC time of ``t = 0``.
    name : str
        The document's name.
    """
    ElementTree.register_namespace("", KML_NAMESPACES["kml"])
    ElementTree.register_namespace("gx", KML_NAMESPACES["gx"])
    kml, gx = (f"{{{KML_NAMESPACES[key]}}}" for key in ("kml", "gx"))
    root = ElementTree.Element(f"{kml}kml")
    document = ElementTree.SubElement(root, f"{kml}Document")
    ElementTree.SubElement(document, f"{kml}name").text = name
    _data(
        document,
        {
            "geo_origin": f"{origin.latitude_deg!r},{origin.longitude_deg!r}",
            "reference_time": _timestamp(reference_time),
        },
    )
    for kind, colour in _STYLES.items():
        style = ElementTree.SubElement(document, f"{kml}Style", id=kind)
        line = ElementTree.SubElement(style, f"{kml}LineStyle")
        ElementTree.SubElement(line, f"{kml}color").text = colour
        ElementTree.SubElement(line, f"{kml}width").text = "2"
        icon = ElementTree.SubElement(style, f"{kml}IconStyle")
        ElementTree.SubElement(icon, f"{kml}color").text = colour
    for track in tracks:
        placemark = ElementTree.SubElement(document, f"{kml}Placemark")
        ElementTree.SubElement(placemark, f"{kml}name").text = track.id
        if track.kind in _STYLES:
            ElementTree.SubElement(placemark, f"{kml}styleUrl").text = f"#{track.kind}"
        _data(
            placemark,
            {"kind": track.kind, "protected_radius_m": _number(track.protected_radius, 4)},
        )
        element = ElementTree.SubElement(placemark, f"{gx}Track")
        ElementTree.SubElement(element, f"{kml}altitudeMode").text = "absolute"
        for moment in track.time:
            ElementTree.SubElement(element, f"{kml}when").text = _timestamp(
                reference_time + timedelta(seconds=float(moment))
            )
        for latitude, longitude, altitude in zip(
            track.latitude_deg, track.longitude_deg, track.altitude, strict=True
        ):
            ElementTree.SubElement(element, f"{gx}coord").text = (
                f"{_number(float(longitude), _DEGREE_DIGITS)} "
                f"{_number(float(latitude), _DEGREE_DIGITS)} "
                f"{_number(float(altitude), _METRE_DIGITS)}"
            )
        for heading, roll in zip(track.heading_deg, track.roll_deg, strict=True):
            ElementTree.SubElement(
                element, f"{gx}angles"
            ).text = (
                f"{_number(float(heading), _ANGLE_DIGITS)} 0 {_number(float(roll), _ANGLE_DIGITS)}"
            )
    ElementTree.indent(root, space=" ")
    body = ElementTree.tostring(root, encoding="unicode")
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + body + "\n"


def write_kml(
    tracks: Sequence[GeoTrack],
    path: str | os.PathLike[str],
    *,
    origin: GeoOrigin = DEFAULT_GEO_ORIGIN,
    reference_time: datetime = DEFAULT_REFERENCE_TIME,
    name: str = "wingfield",
) -> Path:
    """Write :func:`kml_text` to ``path`` atomically and return the path."""
    return write_text_atomic(
        path, kml_text(tracks, origin=origin, reference_time=reference_time, name=name)
    )


# ------------------------------------------------------------------------------ reading


def _parse_time(text: str) -> datetime:
    moment = datetime.fromisoformat(text.strip().replace("Z", "+00:00"))
    return moment if moment.tzinfo is not None else moment.replace(tzinfo=UTC)


def _extended(element: ElementTree.Element) -> dict[str, str]:
    return {
        data.get("name", ""): (data.findtext("kml:value", "", KML_NAMESPACES) or "").strip()
        for data in element.findall("kml:ExtendedData/kml:Data", KML_NAMESPACES)
    }


def parse_kml(text: str, source: str = "<kml>") -> KmlDocument:
    """Read the ``gx:Track`` placemarks of a KML document.

    Raises
    ------
    ValueError
        Not KML, or a track whose ``when`` and ``gx:coord`` counts differ.
    """
    try:
        root = ElementTree.fromstring(text.encode("utf-8"))
    except ElementTree.ParseError as error:
        raise ValueError(f"{source}: not XML: {error}") from None
    if root.tag != f"{{{KML_NAMESPACES['kml']}}}kml":
        raise ValueError(f"{source}: not a KML 2.2 document (root {root.tag!r})")
    document = root.find("kml:Document", KML_NAMESPACES)
    container = document if document is not None else root
    metadata = _extended(container)
    origin = None
    if "geo_origin" in metadata:
        latitude, _, longitude = metadata["geo_origin"].partition(",")
        origin = GeoOrigin(float(latitude), float(longitude))
    raw = []
    for placemark in root.iter(f"{{{KML_NAMESPACES['kml']}}}Placemark"):
        track = placemark.find("gx:Track", KML_NAMESPACES)
        if track is None:
            continue
        name = placemark.findtext("kml:name", "", KML_NAMESPACES).strip()
        times = [_parse_time(w.text or "") for w in track.findall("kml:when", KML_NAMESPACES)]
        coords = [
            [float(value) for value in (c.text or "").split()]
            for c in track.findall("gx:coord", KML_NAMESPACES)
        ]
        if len(times) != len(coords) or any(len(c) != 3 for c in coords):
            raise ValueError(
                f"{source}: placemark {name!r}: {len(times)} when and {len(coords)} gx:coord "
                "(each 'longitude latitude altitude')"
            )
        angles = [
            [float(value) for value in (a.text or "").split()]
            for a in track.findall("gx:angles", KML_NAMESPACES)
        ]
        raw.append((name, _extended(placemark), times, coords, angles))
    if "reference_time" in metadata:
        reference = _parse_time(metadata["reference_time"])
    else:
        moments = [moment for _, _, times, _, _ in raw for moment in times]
        reference = min(moments) if moments else DEFAULT_REFERENCE_TIME
    tracks = []
    for name, data, times, coords, angles in raw:
        position = np.array(coords, dtype=np.float64).reshape(-1, 3)
        angle = np.full((len(times), 3), math.nan)
        if len(angles) == len(times) and all(len(a) == 3 for a in angles):
            angle = np.array(angles, dtype=np.float64).reshape(-1, 3)
        radius = data.get("protected_radius_m", "")
        tracks.append(
            GeoTrack(
                id=name,
                kind=data.get("kind", ""),
                time=np.array([(moment - reference).total_seconds() for moment in times]),
                latitude_deg=position[:, 1],
                longitude_deg=position[:, 0],
                altitude=position[:, 2],
                heading_deg=angle[:, 0],
                roll_deg=angle[:, 2],
                protected_radius=float(radius) if radius else math.nan,
            )
        )
    name = container.findtext("kml:name", "", KML_NAMESPACES).strip()
    return KmlDocument(name=name, origin=origin, reference_time=reference, tracks=tuple(tracks))


def read_kml(path: str | os.PathLike[str]) -> KmlDocument:
    """Read a KML file (:func:`parse_kml`)."""
    return parse_kml(Path(path).read_text(encoding="utf-8"), str(path))
