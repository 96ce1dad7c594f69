"""Fence upload through MAVSDK's Geofence plugin, checked item by item over pymavlink with
mission_type FENCE (docs/protocol.md, "Missions, fences, rally")."""

import pytest

from hexpilot_test import (
    assert_items_equal,
    bounded,
    download_mission,
    home_of,
    mavlink,
    offset_deg,
    sample_mission,
    upload_mission,
)

FENCE = mavlink.MAV_MISSION_TYPE_FENCE


def test_geofence_upload_download(vehicle, drone):
    from mavsdk.plugins.geofence import Circle, FenceType, Geofence, GeofenceData, Point, Polygon

    conn = vehicle.gcs
    home = home_of(vehicle)
    lat0, lon0, _ = home
    mission = sample_mission(home)
    ack, _ = upload_mission(conn, vehicle, mission)
    assert ack.type == mavlink.MAV_MISSION_ACCEPTED

    corners = [offset_deg(lat0, lon0, n, e) for n, e in ((100, 100), (100, 200), (200, 200),
                                                         (200, 100))]
    polygon = Polygon(points=[Point(lat, lon) for lat, lon in corners],
                      fence_type=FenceType.EXCLUSION)
    radius_m = 800.0
    circle = Circle(point=Point(lat0, lon0), radius=radius_m, fence_type=FenceType.INCLUSION)
    geofence = Geofence(drone)
    bounded(geofence.upload_geofence, GeofenceData(polygons=[polygon], circles=[circle]),
            timeout_s=30, what="upload_geofence")

    count, items = download_mission(conn, vehicle, mission_type=FENCE)
    assert count.count == 5, f"fence MISSION_COUNT {count.count}, expected 4 vertices + 1 circle"
    assert count.mission_type == FENCE
    for i, m in enumerate(items[:4]):
        w = f"fence item {i}"
        assert m.mission_type == FENCE, f"{w}: mission_type {m.mission_type}"
        assert m.command == mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION, f"{w}: {m.command}"
        assert m.param1 == pytest.approx(4.0), f"{w}: vertex count p1 {m.param1}"
        assert m.frame in (mavlink.MAV_FRAME_GLOBAL, mavlink.MAV_FRAME_GLOBAL_INT), m.frame
        assert abs(m.x - round(corners[i][0] * 1e7)) <= 1, f"{w}: lat {m.x}"
        assert abs(m.y - round(corners[i][1] * 1e7)) <= 1, f"{w}: lon {m.y}"
    c = items[4]
    assert c.mission_type == FENCE
    assert c.command == mavlink.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION, c.command
    assert c.param1 == pytest.approx(radius_m), f"circle radius p1 {c.param1}"
    assert abs(c.x - round(lat0 * 1e7)) <= 1 and abs(c.y - round(lon0 * 1e7)) <= 1

    # MAVSDK reads it back the same way.
    back = bounded(geofence.download_geofence, timeout_s=30, what="download_geofence")
    assert len(back.polygons) == 1 and len(back.circles) == 1, str(back)
    assert back.polygons[0].fence_type == FenceType.EXCLUSION
    got_pts = [c for p in back.polygons[0].points for c in (p.latitude_deg, p.longitude_deg)]
    assert got_pts == pytest.approx([c for pt in corners for c in pt], abs=2e-7)
    assert back.circles[0].radius == pytest.approx(radius_m)

    # The mission is a separate store: untouched by the fence upload.
    _, got = download_mission(conn, vehicle)
    assert_items_equal(mission, got, legacy=False)

    bounded(geofence.clear_geofence, timeout_s=15, what="clear_geofence")
    count, _ = download_mission(conn, vehicle, mission_type=FENCE)
    assert count.count == 0
    _, got = download_mission(conn, vehicle)
    assert len(got) == len(mission), "clearing the fence touched the mission"


def test_inconsistent_polygon_refused(vehicle):
    """A polygon whose vertex count (p1) disagrees with its items is refused, not stored."""
    conn = vehicle.gcs
    lat0, lon0, _ = home_of(vehicle)
    from hexpilot_test import Item

    pts = [offset_deg(lat0, lon0, n, e) for n, e in ((50, 50), (50, 90), (90, 90))]
    vertex = mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION
    bad = [Item(vertex, mavlink.MAV_FRAME_GLOBAL, (4.0, 0, 0, 0), lat, lon, 0.0, autocontinue=0)
           for lat, lon in pts]  # says 4 vertices, has 3
    ack, _ = upload_mission(conn, vehicle, bad, mission_type=FENCE)
    assert ack.type != mavlink.MAV_MISSION_ACCEPTED, "inconsistent polygon accepted"
    assert ack.mission_type == FENCE, ack.to_dict()
    count, _ = download_mission(conn, vehicle, mission_type=FENCE)
    assert count.count == 0
