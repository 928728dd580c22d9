"""Positions on the globe (pure: no LCM, no Rerun, no file): the scenario's `mission.origin` and the
conversions of NED positions about it, and the GeoJSON of a mission.

The simulator works in a local NED frame whose (0, 0, 0) is the scenario's origin on the surface.
With `mission.origin` (latitude, longitude on WGS 84) that frame is the local tangent plane at the
origin, and a NED position is a latitude, longitude and height: pymap3d's `ned2geodetic` (and its
inverse `geodetic2ned`, which the navigation bridge uses for latitude/longitude datagrams) with the
origin at height 0 on the ellipsoid. No formula of our own.

GeoJSON (RFC 7946): coordinates are [longitude, latitude] in degrees (WGS 84), rounded to 1e-8 deg
(about a millimetre); a polygon's ring is closed and runs counter-clockwise seen from above.
`mission_geojson` builds a FeatureCollection from what a run drew; every feature has a `kind`
property: origin, track (truth or navigation), leg, rectangle, survey_area, detection,
hidden_target.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Iterable, Optional, Sequence

import numpy as np

COORDINATE_DECIMALS = 8     # [deg]: 1e-8 deg of latitude is 1.1 mm


@dataclass(frozen=True)
class GeoOrigin:
    """Where NED (0, 0, 0) is: latitude and longitude [deg] on WGS 84, on the ellipsoid (height 0)."""
    latitude_deg: float
    longitude_deg: float

    def __post_init__(self) -> None:
        if not (math.isfinite(self.latitude_deg) and -90.0 <= self.latitude_deg <= 90.0):
            raise ValueError(f"origin latitude_deg {self.latitude_deg!r}: expected a number in [-90, 90]")
        if not (math.isfinite(self.longitude_deg) and -180.0 <= self.longitude_deg <= 180.0):
            raise ValueError(f"origin longitude_deg {self.longitude_deg!r}: expected a number in [-180, 180]")

    @staticmethod
    def from_mission(mission: Optional[dict]) -> Optional["GeoOrigin"]:
        """The `origin` of a scenario's (resolved) `mission` section, None when it is not set."""
        origin = (mission or {}).get("origin") or {}
        lat, lon = origin.get("latitude_deg"), origin.get("longitude_deg")
        if lat is None or lon is None:
            return None
        return GeoOrigin(float(lat), float(lon))

    def lat_lon(self, ned_m: Sequence[Sequence[float]] | np.ndarray) -> np.ndarray:
        """(n, 2 or 3) NED positions [m] -> (n, 2) latitude, longitude [deg]; a missing down is 0."""
        import pymap3d  # only where positions are put on the globe

        p = np.atleast_2d(np.asarray(ned_m, dtype=np.float64))
        down = p[:, 2] if p.shape[1] > 2 else np.zeros(len(p))
        lat, lon, _h = pymap3d.ned2geodetic(p[:, 0], p[:, 1], down, self.latitude_deg, self.longitude_deg, 0.0)
        return np.column_stack([np.atleast_1d(lat), np.atleast_1d(lon)])

    def ned(self, latitude_deg: float, longitude_deg: float, height_m: float = 0.0) -> tuple[float, float, float]:
        """Latitude, longitude [deg] and height above the ellipsoid [m] -> NED about the origin [m]."""
        import pymap3d

        n, e, d = pymap3d.geodetic2ned(latitude_deg, longitude_deg, height_m, self.latitude_deg,
                                       self.longitude_deg, 0.0)
        return float(n), float(e), float(d)


def rectangle_ne(center_ne_m: Sequence[float], length_m: float, width_m: float, heading_rad: float) -> np.ndarray:
    """The 4 corners (north, east) [m] of an oriented rectangle, counter-clockwise seen from above
    (north up, east right): its length along `heading_rad` (from north clockwise)."""
    c, s = math.cos(heading_rad), math.sin(heading_rad)
    along, across = np.array([c, s]), np.array([-s, c])   # across: heading + 90 deg (to starboard)
    hl, hw = 0.5 * length_m, 0.5 * width_m
    centre = np.asarray(center_ne_m[:2], dtype=np.float64)
    # back-left, back-right, front-right, front-left: for heading 0 south-west, south-east, north-east,
    # north-west, counter-clockwise in (east, north) = (x right, y up)
    return np.array([centre - hl * along - hw * across, centre - hl * along + hw * across,
                     centre + hl * along + hw * across, centre + hl * along - hw * across])


def _lon_lat(origin: GeoOrigin, ned: np.ndarray) -> list[list[float]]:
    ll = origin.lat_lon(ned)
    return [[round(float(lon), COORDINATE_DECIMALS), round(float(lat), COORDINATE_DECIMALS)] for lat, lon in ll]


def _feature(geometry: dict, **properties) -> dict:
    return {"type": "Feature", "geometry": geometry, "properties": properties}


@dataclass
class MissionGeometry:
    """What a run drew, in NED [m] (the recorder's and the GeoJSON's common input)."""
    track_truth_ned: Optional[np.ndarray] = None        # (n, 3)
    track_nav_ned: Optional[np.ndarray] = None           # (n, 3)
    waypoints_ned: Sequence[Sequence[float]] = ()       # the last plan's polyline
    leg_poi: Sequence[int] = ()                          # per waypoint: the POI its leg maps, -1 none
    pois: Sequence[tuple] = ()                           # (id, centre ned, length, width, heading rad)
    poi_coverage: dict = None                            # POI id -> final coverage [0..1]
    detections: Sequence[tuple] = ()                     # (poi id, time s, ned, target id or None, error m or None)
    hidden_targets: Sequence[tuple] = ()                 # (id, north, east, found: bool or None)
    survey_area: Optional[tuple] = None                  # (centre ne, length, width, heading rad)


def mission_geojson(origin: GeoOrigin, g: MissionGeometry, name: str = "") -> dict:
    """The FeatureCollection of a mission about `origin` (see the module's doc)."""
    feats = [_feature({"type": "Point", "coordinates": _lon_lat(origin, [[0.0, 0.0, 0.0]])[0]},
                      kind="origin", name="NED origin")]
    for source, track in (("truth", g.track_truth_ned), ("navigation", g.track_nav_ned)):
        if track is not None and len(track) >= 2:
            feats.append(_feature({"type": "LineString", "coordinates": _lon_lat(origin, track)},
                                  kind="track", source=source))
    wps = [list(map(float, w)) for w in g.waypoints_ned]
    for i in range(1, len(wps)):
        poi = int(g.leg_poi[i]) if i < len(g.leg_poi) else -1
        feats.append(_feature({"type": "LineString", "coordinates": _lon_lat(origin, [wps[i - 1], wps[i]])},
                              kind="leg", index=i, poi_id=poi if poi >= 0 else None,
                              purpose="mapping" if poi >= 0 else "survey or transit"))
    cover = g.poi_coverage or {}
    for pid, centre, length, width, heading in g.pois:
        ring = _lon_lat(origin, rectangle_ne(centre, length, width, heading))
        feats.append(_feature({"type": "Polygon", "coordinates": [ring + [ring[0]]]}, kind="rectangle",
                              poi_id=int(pid), length_m=float(length), width_m=float(width),
                              heading_deg=round(math.degrees(heading), 1),
                              coverage=round(float(cover[pid]), 3) if pid in cover else None))
    if g.survey_area is not None:
        centre, length, width, heading = g.survey_area
        ring = _lon_lat(origin, rectangle_ne(centre, length, width, heading))
        feats.append(_feature({"type": "Polygon", "coordinates": [ring + [ring[0]]]}, kind="survey_area",
                              length_m=float(length), width_m=float(width),
                              heading_deg=round(math.degrees(heading), 1)))
    for pid, time_s, ned, target, error in g.detections:
        feats.append(_feature({"type": "Point", "coordinates": _lon_lat(origin, [ned])[0]}, kind="detection",
                              poi_id=int(pid), time_s=round(float(time_s), 2),
                              target_id=None if target is None else int(target),
                              error_m=None if error is None else round(float(error), 2)))
    for tid, north, east, found in g.hidden_targets:
        feats.append(_feature({"type": "Point", "coordinates": _lon_lat(origin, [[north, east, 0.0]])[0]},
                              kind="hidden_target", id=int(tid), found=found))
    return {"type": "FeatureCollection", "name": name,
            "origin": {"latitude_deg": origin.latitude_deg, "longitude_deg": origin.longitude_deg},
            "features": feats}


def nearest_target(targets: Iterable[tuple], north: float, east: float,
                   exclude: Iterable[int] = ()) -> Optional[tuple[int, float]]:
    """(id, horizontal distance [m]) of the hidden target (id, north, east, ...) nearest to a point,
    skipping `exclude`; None without one."""
    skip = set(exclude)
    best = None
    for t in targets:
        if t[0] in skip:
            continue
        d = math.hypot(t[1] - north, t[2] - east)
        if best is None or d < best[1]:
            best = (int(t[0]), d)
    return best
