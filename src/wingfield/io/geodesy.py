"""The local ENU frame on the Earth: WGS-84 geodetic coordinates to and from ENU.

The simulator flies in a local east-north-up (ENU) tangent plane in metres. The file
formats of other tools (Tacview's ACMI, Google Earth's KML) want longitude, latitude and
altitude. :class:`GeoOrigin` places the ENU origin on the WGS-84 ellipsoid, and the
conversions go through Earth-centred, Earth-fixed (ECEF) coordinates exactly (no
flat-earth approximation), so that a round trip is exact to rounding (well below a
millimetre over the few kilometres of a scenario).

Pure numpy; angles in degrees only in the names that say so.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from wingfield.geometry import FloatArray

__all__ = [
    "DEFAULT_GEO_ORIGIN",
    "WGS84_A",
    "WGS84_F",
    "GeoOrigin",
    "ecef_to_geodetic",
    "geodetic_to_ecef",
]

#: WGS-84 semi-major axis [m].
WGS84_A = 6_378_137.0
#: WGS-84 flattening.
WGS84_F = 1.0 / 298.257223563
_E2 = WGS84_F * (2.0 - WGS84_F)  # first eccentricity squared
#: Fixed-point iterations of :func:`ecef_to_geodetic` (each gains about three orders of
#: magnitude near the surface; five reach rounding).
_ITERATIONS = 6


def geodetic_to_ecef(
    latitude_deg: ArrayLike, longitude_deg: ArrayLike, altitude: ArrayLike
) -> FloatArray:
    """WGS-84 geodetic coordinates to ECEF.

    Parameters
    ----------
    latitude_deg, longitude_deg : array_like
        [deg], broadcast together.
    altitude : array_like
        Height above the ellipsoid [m].

    Returns
    -------
    ndarray, shape (..., 3)
        ECEF x, y, z [m].

    Examples
    --------
    >>> geodetic_to_ecef(0.0, 0.0, 0.0).tolist()
    [6378137.0, 0.0, 0.0]
    """
    lat = np.radians(np.asarray(latitude_deg, dtype=np.float64))
    lon = np.radians(np.asarray(longitude_deg, dtype=np.float64))
    height = np.asarray(altitude, dtype=np.float64)
    sin_lat = np.sin(lat)
    normal = WGS84_A / np.sqrt(1.0 - _E2 * sin_lat**2)  # prime-vertical radius
    x = (normal + height) * np.cos(lat) * np.cos(lon)
    y = (normal + height) * np.cos(lat) * np.sin(lon)
    z = (normal * (1.0 - _E2) + height) * sin_lat
    return np.stack(np.broadcast_arrays(x, y, z), axis=-1)


def ecef_to_geodetic(ecef: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
    """ECEF to WGS-84 geodetic coordinates (fixed-point iteration on the latitude).

    Parameters
    ----------
    ecef : array_like, shape (..., 3)
        [m], not at the Earth's centre.

    Returns
    -------
    latitude_deg, longitude_deg : ndarray, shape (...)
        [deg]
    altitude : ndarray, shape (...)
        Height above the ellipsoid [m].
    """
    point = np.asarray(ecef, dtype=np.float64)
    x, y, z = point[..., 0], point[..., 1], point[..., 2]
    longitude = np.arctan2(y, x)
    radius = np.hypot(x, y)
    latitude = np.arctan2(z, radius * (1.0 - _E2))
    for _ in range(_ITERATIONS):
        sin_lat = np.sin(latitude)
        normal = WGS84_A / np.sqrt(1.0 - _E2 * sin_lat**2)
        latitude = np.arctan2(z + _E2 * normal * sin_lat, radius)
    sin_lat, cos_lat = np.sin(latitude), np.cos(latitude)
    normal = WGS84_A / np.sqrt(1.0 - _E2 * sin_lat**2)
    # the height along the normal, well conditioned at every latitude
    altitude = radius * cos_lat + z * sin_lat - WGS84_A**2 / normal
    return np.degrees(latitude), np.degrees(longitude), altitude


@dataclass(frozen=True)
class GeoOrigin:
    """Where the local ENU frame's origin is on the Earth.

    Parameters
    ----------
    latitude_deg : float
        [deg], within [-90, 90].
    longitude_deg : float
        [deg], within [-180, 180].
    altitude : float
        Height of the origin above the WGS-84 ellipsoid [m] (default 0).

    Raises
    ------
    ValueError
        A latitude or longitude out of range, or a value that is not finite.

    Examples
    --------
    >>> origin = GeoOrigin(52.0, 5.0)
    >>> lat, lon, alt = origin.to_geodetic([[1000.0, 2000.0]], 120.0)
    >>> origin.to_enu(lat, lon, alt).round(9).tolist()
    [[1000.0, 2000.0, 120.0]]
    """

    latitude_deg: float
    longitude_deg: float
    altitude: float = 0.0

    def __post_init__(self) -> None:
        for name in ("latitude_deg", "longitude_deg", "altitude"):
            if not math.isfinite(getattr(self, name)):
                raise ValueError(f"{name} must be finite, got {getattr(self, name)!r}")
        if not -90.0 <= self.latitude_deg <= 90.0:
            raise ValueError(f"latitude must be within [-90, 90] deg, got {self.latitude_deg:g}")
        if not -180.0 <= self.longitude_deg <= 180.0:
            raise ValueError(
                f"longitude must be within [-180, 180] deg, got {self.longitude_deg:g}"
            )

    def _rotation(self) -> FloatArray:
        """Rows: the east, north and up unit vectors in ECEF, shape (3, 3)."""
        lat, lon = math.radians(self.latitude_deg), math.radians(self.longitude_deg)
        return np.array(
            [
                [-math.sin(lon), math.cos(lon), 0.0],
                [-math.sin(lat) * math.cos(lon), -math.sin(lat) * math.sin(lon), math.cos(lat)],
                [math.cos(lat) * math.cos(lon), math.cos(lat) * math.sin(lon), math.sin(lat)],
            ]
        )

    def to_geodetic(
        self, position: ArrayLike, up: ArrayLike = 0.0
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """ENU positions to geodetic coordinates.

        Parameters
        ----------
        position : array_like, shape (..., 2)
            East, north [m].
        up : array_like, shape (...)
            Height above the origin's tangent plane [m], broadcast with ``position``.

        Returns
        -------
        latitude_deg, longitude_deg, altitude : ndarray, shape (...)
            [deg], [deg], height above the ellipsoid [m].
        """
        plane = np.asarray(position, dtype=np.float64)
        height = np.broadcast_to(np.asarray(up, dtype=np.float64), plane.shape[:-1])
        enu = np.concatenate((plane, height[..., None]), axis=-1)
        centre = geodetic_to_ecef(self.latitude_deg, self.longitude_deg, self.altitude)
        return ecef_to_geodetic(centre + enu @ self._rotation())

    def to_enu(
        self, latitude_deg: ArrayLike, longitude_deg: ArrayLike, altitude: ArrayLike
    ) -> FloatArray:
        """Geodetic coordinates to ENU.

        Parameters
        ----------
        latitude_deg, longitude_deg : array_like
            [deg]
        altitude : array_like
            Height above the ellipsoid [m].

        Returns
        -------
        ndarray, shape (..., 3)
            East, north, up [m].
        """
        centre = geodetic_to_ecef(self.latitude_deg, self.longitude_deg, self.altitude)
        offset = geodetic_to_ecef(latitude_deg, longitude_deg, altitude) - centre
        result: FloatArray = offset @ self._rotation().T
        return result


#: The default origin of exports: 52.0 N, 5.0 E, on flat, low land (the Netherlands, near
#: Utrecht, about sea level), so that the default flight altitude is above the ground in
#: every viewer. Any point will do; ``--geo-origin LAT,LON`` chooses another.
DEFAULT_GEO_ORIGIN = GeoOrigin(52.0, 5.0)
