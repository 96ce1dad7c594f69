"""The airspace changing in flight (docs/protocol.md, "Airspace in flight"): a MAVSDK Geofence
upload during a mission, with a no-flight zone across the rest of the route, is accepted, the
vehicle replans around it (holding while the runtime plans) and finishes the mission without
one GLOBAL_POSITION_INT inside the new zone."""

import time

from hexpilot_test import (
    BackgroundRecorder,
    Wp,
    bounded,
    distance_m,
    flight_budget_s,
    home_of,
    inside_polygon,
    mavlink,
    mavsdk_mission_items,
    offset_deg,
    set_message_rate,
    statustexts,
    wait_until,
)

# The mission: 300 m north, then 100 m east. The new zone lies across the first leg.
A = Wp(300, 0, 30, speed_m_s=10.0, fly_through=False, radius_m=3.0)
B = Wp(300, 100, 30, speed_m_s=10.0, fly_through=False, radius_m=3.0)
ZONE_NE = [(140, -60), (200, -60), (200, 60), (140, 60)]
POSITION_RATE_HZ = 25.0
# The fence goes up once the vehicle is this far north (well short of the zone's margin and
# its braking distance at 10 m/s).
UPLOAD_AT_NORTH_M = 30.0


def _north_m(home, msg):
    return (msg.lat / 1e7 - home[0]) * 111_320.0


def test_geofence_upload_during_a_mission_replans_around_the_new_zone(flight_vehicle,
                                                                       flight_drone):
    from mavsdk.plugins.action import Action
    from mavsdk.plugins.geofence import FenceType, Geofence, GeofenceData, Point, Polygon
    from mavsdk.plugins.mission import Mission, MissionPlan

    vehicle = flight_vehicle
    home = home_of(vehicle)
    polygon = [offset_deg(home[0], home[1], n, e) for n, e in ZONE_NE]
    system = flight_drone
    action, mission = Action(system), Mission(system)
    rec = BackgroundRecorder(vehicle.gcs, vehicle.sysid)
    try:
        set_message_rate(vehicle.gcs, vehicle, mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT,
                         POSITION_RATE_HZ)
        mission.set_return_to_launch_after_mission(False)
        bounded(mission.upload_mission, MissionPlan(mavsdk_mission_items(home, [A, B])),
                timeout_s=30, what="upload_mission")
        bounded(action.arm, timeout_s=10, what="arm")
        bounded(mission.start_mission, timeout_s=10, what="start_mission")

        def far_enough(r):
            m = r.last("GLOBAL_POSITION_INT")
            return m is not None and _north_m(home, m) > UPLOAD_AT_NORTH_M

        rec.wait_until(far_enough, vehicle.wall_s(120.0),
                       f"{UPLOAD_AT_NORTH_M} m north on the first leg")
        at_upload = rec.last("GLOBAL_POSITION_INT")
        t_upload = time.monotonic()
        assert _north_m(home, at_upload) < ZONE_NE[0][0] - 60.0, "uploaded well short of the zone"
        zone = Polygon(points=[Point(lat, lon) for lat, lon in polygon],
                       fence_type=FenceType.EXCLUSION)
        bounded(Geofence(system).upload_geofence, GeofenceData(polygons=[zone], circles=[]),
                timeout_s=30, what="upload_geofence in flight")

        budget = flight_budget_s([(A.north_m, A.east_m, 30), (B.north_m, B.east_m, 30)], 5.0)
        wait_until(mission.is_mission_finished, vehicle.wall_s(budget),
                   f"is_mission_finished ({budget:.0f} s sim); STATUSTEXT {statustexts(rec)}")
    finally:
        rec.stop()

    texts = statustexts(rec)
    assert any("Planning mission; holding" in t for t in texts), texts
    samples = [(m._wall, m.lat / 1e7, m.lon / 1e7) for m in rec.all("GLOBAL_POSITION_INT")]
    after = [s for s in samples if s[0] >= t_upload]
    assert len(after) > 200, f"only {len(after)} position samples after the upload"
    inside = [s for s in after if inside_polygon(s[1], s[2], polygon)]
    assert not inside, (f"{len(inside)} of {len(after)} position samples inside the new zone, "
                        f"first at lat {inside[0][1]:.7f} lon {inside[0][2]:.7f}")
    b = B.latlon(home)
    d_b = distance_m(samples[-1][1], samples[-1][2], b[0], b[1])
    assert d_b <= 5.0, f"the mission ended {d_b:.1f} m from its last waypoint"
