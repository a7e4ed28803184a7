"""Great-circle geometry on the sphere of a run's Earth (its equatorial radius ``re_ft``, from
the scenario's [earth]): downrange and crossrange along and across a start's great circle (the
sweeps' results, the fan's turn count), the local north-east-down directions (the 3D scene's
attitude), the distance between two points (the predictor's miss distance) and the point at a
range and bearing (the report's target). Latitudes geocentric, longitudes Earth-relative,
headings from east toward north (the seed's sigma) unless named bearing (from north)."""

from __future__ import annotations

import math

import numpy as np

from sim_core.units import FT_PER_NM


def ned_basis(lat_rad, lon_rad) -> np.ndarray:
    """The local north, east and down directions (columns) in Earth-fixed axes at a geocentric
    latitude and longitude (radians)."""
    sl, cl, so, co = math.sin(lat_rad), math.cos(lat_rad), math.sin(lon_rad), math.cos(lon_rad)
    return np.array([[-sl * co, -so, -cl * co], [-sl * so, co, -cl * so], [cl, 0.0, -sl]])


def great_circle_basis(lat_deg, lon_deg, heading_deg):
    """Unit start point p0 and start direction d (Earth-fixed) of a run's great circle: heading
    from east toward north (great_circle_ranges_nm measures along it)."""
    hd = math.radians(heading_deg)
    basis = ned_basis(math.radians(lat_deg), math.radians(lon_deg))
    north, east, p0 = basis[:, 0], basis[:, 1], -basis[:, 2]
    return p0, math.cos(hd) * east + math.sin(hd) * north


def great_circle_ranges_nm(lat0_deg, lon0_deg, heading0_deg, lat_deg, lon_deg, radius_ft):
    """(downrange, crossrange) of points from a start point and heading (from east toward
    north), on a sphere: along and across the start's great circle; crossrange > 0 to the left.
    Given a track (arrays, in time order), downrange is unwrapped along it, so an entry that flies
    more than half-way round the Earth keeps counting up."""
    la, lo = np.radians(np.asarray(lat_deg, dtype=float)), np.radians(np.asarray(lon_deg, dtype=float))
    p0, d = great_circle_basis(lat0_deg, lon0_deg, heading0_deg)
    pole = np.cross(p0, d)
    p = np.stack([np.cos(la) * np.cos(lo), np.cos(la) * np.sin(lo), np.sin(la)], axis=-1)
    cross = np.arcsin(np.clip(p @ pole, -1.0, 1.0))
    down = np.arctan2(p @ d, p @ p0)
    if down.ndim:
        down = np.unwrap(down)
    scale = radius_ft / FT_PER_NM
    if down.ndim:
        return down * scale, cross * scale
    return float(down) * scale, float(cross) * scale


def great_circle_point_rad(lat0_deg, lon0_deg, heading0_deg, lat_deg, lon_deg):
    """(downrange, crossrange) angles of one point, as great_circle_ranges_nm measures them, in
    plain floats: a results row wants one point, and numpy's call overhead on 3-vectors was a
    quarter of a fan run's cost."""
    (ax, ay, az), (dx, dy, dz) = (tuple(map(float, v)) for v in great_circle_basis(lat0_deg, lon0_deg, heading0_deg))
    la, lo = math.radians(lat_deg), math.radians(lon_deg)
    px, py, pz = math.cos(la) * math.cos(lo), math.cos(la) * math.sin(lo), math.sin(la)
    nx, ny, nz = ay * dz - az * dy, az * dx - ax * dz, ax * dy - ay * dx  # the circle's pole
    cross = math.asin(min(1.0, max(-1.0, px * nx + py * ny + pz * nz)))
    return math.atan2(px * dx + py * dy + pz * dz, px * ax + py * ay + pz * az), cross


def distance_nm(lat_deg, lon_deg, lat2_deg, lon2_deg, radius_ft) -> float:
    """Great-circle distance between two points (haversine: exact for near points too)."""
    p1, p2 = math.radians(lat_deg), math.radians(lat2_deg)
    dl = math.radians(lon_deg - lon2_deg)
    a = math.sin((p2 - p1) / 2) ** 2 + math.cos(p1) * math.cos(p2) * math.sin(dl / 2) ** 2
    return 2 * radius_ft / FT_PER_NM * math.asin(min(1.0, math.sqrt(a)))


def point_at(lat_deg, lon_deg, range_nm, bearing_deg, radius_ft):
    """(lat, lon) in degrees of the point ``range_nm`` away along bearing ``bearing_deg`` (from
    north toward east): the spherical forward problem."""
    lat1, lon1 = math.radians(lat_deg), math.radians(lon_deg)
    d = range_nm * FT_PER_NM / radius_ft
    brg = math.radians(bearing_deg)
    lat2 = math.asin(math.sin(lat1) * math.cos(d) + math.cos(lat1) * math.sin(d) * math.cos(brg))
    lon2 = lon1 + math.atan2(math.sin(brg) * math.sin(d) * math.cos(lat1), math.cos(d) - math.sin(lat1) * math.sin(lat2))
    return math.degrees(lat2), math.degrees(lon2)
