"""Positions and flight checks: offsets and distances in degrees and metres, polygons, closest
approaches, waypoint passes in order, flight-time budgets."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Iterable, Optional

if TYPE_CHECKING:
    from .recording import Recorder


def offset_deg(lat_deg: float, lon_deg: float, north_m: float, east_m: float) -> tuple[float, float]:
    """A point north_m/east_m metres from (lat, lon) (flat-earth, fine for a few km)."""
    dlat = north_m / 111_320.0
    dlon = east_m / (111_320.0 * math.cos(math.radians(lat_deg)))
    return lat_deg + dlat, lon_deg + dlon


def distance_m(lat1: float, lon1: float, lat2: float, lon2: float) -> float:
    """Great-circle distance (haversine), metres."""
    r = 6_371_000.0
    p1, p2 = math.radians(lat1), math.radians(lat2)
    dp, dl = p2 - p1, math.radians(lon2 - lon1)
    a = math.sin(dp / 2) ** 2 + math.cos(p1) * math.cos(p2) * math.sin(dl / 2) ** 2
    return 2 * r * math.asin(min(1.0, math.sqrt(a)))


def inside_polygon(lat: float, lon: float, vertices: list[tuple[float, float]]) -> bool:
    """Ray casting in lat/lon (fine for small polygons away from the poles)."""
    inside = False
    j = len(vertices) - 1
    for i in range(len(vertices)):
        (yi, xi), (yj, xj) = vertices[i], vertices[j]
        if (yi > lat) != (yj > lat) and lon < (xj - xi) * (lat - yi) / (yj - yi) + xi:
            inside = not inside
        j = i
    return inside


def closest_approach_m(samples: Iterable[tuple], lat: float, lon: float) -> float:
    """Smallest horizontal distance from any (_, lat, lon, ...) sample to (lat, lon)."""
    return min((distance_m(s[1], s[2], lat, lon) for s in samples), default=math.inf)


def dist3d_m(sample: tuple, lat: float, lon: float, rel_alt_m: float) -> float:
    """3-D distance from a (_, lat, lon, rel_alt) sample to a point with a relative altitude."""
    return math.hypot(distance_m(sample[1], sample[2], lat, lon), sample[3] - rel_alt_m)


def closest_approach_3d_m(samples: Iterable[tuple], lat: float, lon: float,
                          rel_alt_m: float) -> float:
    return min((dist3d_m(s, lat, lon, rel_alt_m) for s in samples), default=math.inf)


def passes_in_order(samples: list[tuple], points: list[tuple[float, float, float, float]]):
    """For each (lat, lon, rel_alt, radius) in order, the index of the first sample within
    radius (3-D) after the previous point's; None where a point was never passed so.
    Also returns each point's closest approach over all samples (for messages)."""
    first: list[Optional[int]] = []
    start = 0
    for lat, lon, alt, radius in points:
        hit = next((i for i in range(start, len(samples))
                    if dist3d_m(samples[i], lat, lon, alt) <= radius), None)
        first.append(hit)
        if hit is not None:
            start = hit
    closest = [closest_approach_3d_m(samples, lat, lon, alt) for lat, lon, alt, _ in points]
    return first, closest


def approach_report(samples: list[tuple], points: list[tuple[float, float, float, float]],
                    reached_wall: dict[int, float], seqs: list[int]) -> list[str]:
    """One line per point: closest 3-D approach (horizontal, vertical there) and the distance
    when the vehicle sent MISSION_ITEM_REACHED for its seq (from `reached_wall`: seq -> time)."""
    lines = []
    for i, ((lat, lon, alt, radius), seq) in enumerate(zip(points, seqs)):
        best = min(samples, key=lambda s: dist3d_m(s, lat, lon, alt))
        h, v = distance_m(best[1], best[2], lat, lon), best[3] - alt
        line = (f"wp{i} (seq {seq}): radius {radius} m, closest {dist3d_m(best, lat, lon, alt):.2f}"
                f" m (horizontal {h:.2f}, vertical {v:+.2f})")
        t = reached_wall.get(seq)
        if t is not None:
            at = min(samples, key=lambda s: abs(s[0] - t))
            line += (f"; at MISSION_ITEM_REACHED: {dist3d_m(at, lat, lon, alt):.2f} m "
                     f"(alt {at[3]:.1f} m)")
        else:
            line += "; no MISSION_ITEM_REACHED"
        lines.append(line)
    return lines


def flight_budget_s(points_ne_alt: list[tuple[float, float, float]], speed_mps: float,
                    factor: float = 2.5, extra_s: float = 120.0) -> float:
    """A generous simulated-time budget for flying home -> points -> (home): straight legs at
    `speed_mps` times `factor` (detours around zones, climbs to flight levels) plus `extra_s`
    for takeoff, landing and accelerations."""
    legs = 0.0
    prev = (0.0, 0.0, 0.0)
    for p in list(points_ne_alt) + [(0.0, 0.0, 0.0)]:
        legs += math.dist(prev, p)
        prev = p
    return legs / speed_mps * factor + extra_s


REACHED_SLACK_M = 1.0  # sample timing around the MISSION_ITEM_REACHED instant


def far_when_reached(samples: list[tuple], rec: Recorder,
                     targets: list[tuple[int, float, float, float, float]]) -> list[str]:
    """For (seq, lat, lon, rel_alt, radius) targets: a line for each whose first
    MISSION_ITEM_REACHED arrived while the nearest-in-time position sample was farther than
    radius + REACHED_SLACK_M (3-D), or that was never reported reached."""
    first: dict[int, float] = {}
    for m in rec.all("MISSION_ITEM_REACHED"):
        first.setdefault(m.seq, m._wall)
    bad = []
    for seq, lat, lon, alt, radius in targets:
        t = first.get(seq)
        if t is None:
            bad.append(f"seq {seq}: never reported reached")
            continue
        at = min(samples, key=lambda s: abs(s[0] - t))
        d = dist3d_m(at, lat, lon, alt)
        if d > radius + REACHED_SLACK_M:
            bad.append(f"seq {seq}: reported reached {d:.1f} m away (radius {radius} m)")
    return bad
