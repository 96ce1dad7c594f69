"""The airspace changing in flight (docs/protocol.md, "Airspace in flight"): a MAVSDK Geofence
upload during a mission, with a no-flight zone across the rest of the route, is accepted, the
vehicle replans around it (holding while the runtime plans) and finishes the mission without
one GLOBAL_POSITION_INT inside the new zone; a MAVSDK Offboard velocity stream aimed at a
no-flight zone stops the vehicle short of it (the fence guard), with a STATUSTEXT naming it."""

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


# Offboard: a MAVSDK velocity stream aimed at a no-flight square 40 m north.
OFFBOARD_SPEEDUP = 2.0
WALL_NE = [(40, -60), (100, -60), (100, 60), (40, 60)]
MARGIN_M = 5.0  # HEX_MARGIN_M's default
GPS_NOISE_M = 1.5


def test_offboard_velocity_stream_at_a_zone_stops_short_of_it(vehicle_factory, mavsdk_factory):
    import math

    from mavsdk.plugins.action import Action
    from mavsdk.plugins.geofence import FenceType, Geofence, GeofenceData, Point, Polygon
    from mavsdk.plugins.offboard import Offboard, VelocityNedYaw
    from mavsdk.plugins.param import Param
    from mavsdk.plugins.telemetry import FlightMode, Telemetry

    from hexpilot_test import mavsdk_udpin_url

    v = vehicle_factory(speedup=OFFBOARD_SPEEDUP)
    system = mavsdk_factory(mavsdk_udpin_url(v)).first_autopilot(timeout_s=10.0)
    tel, act, off, par = Telemetry(system), Action(system), Offboard(system), Param(system)
    wait_until(tel.health_all_ok, 10.0, "MAVSDK health_all_ok")
    bounded(par.set_param_float, "COM_OF_LOSS_T", 3.0, timeout_s=10, what="COM_OF_LOSS_T")
    home = home_of(v)
    polygon = [offset_deg(home[0], home[1], n, e) for n, e in WALL_NE]
    zone = Polygon(points=[Point(lat, lon) for lat, lon in polygon],
                   fence_type=FenceType.EXCLUSION)
    bounded(Geofence(system).upload_geofence, GeofenceData(polygons=[zone], circles=[]),
            timeout_s=30, what="upload_geofence")

    def ned():
        p = tel.position_velocity_ned().position
        return (p.north_m, p.east_m, p.down_m)

    def speed():
        w = tel.position_velocity_ned().velocity
        return math.hypot(w.north_m_s, w.east_m_s)

    rec = BackgroundRecorder(v.gcs, v.sysid)
    try:
        set_message_rate(v.gcs, v, mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, POSITION_RATE_HZ)
        bounded(act.arm, timeout_s=10, what="arm")
        off.set_velocity_ned(VelocityNedYaw(0, 0, 0, 0))
        bounded(off.start, timeout_s=10, what="offboard start")
        wait_until(lambda: tel.flight_mode() == FlightMode.OFFBOARD, 5.0, "flight mode OFFBOARD")
        off.set_velocity_ned(VelocityNedYaw(0, 0, -2.0, 0))
        wait_until(lambda: -ned()[2] > 10.0, v.wall_s(20.0), "climbed to 10 m")
        off.set_velocity_ned(VelocityNedYaw(5.0, 0, 0, 0))
        wait_until(lambda: ned()[0] > 15.0, v.wall_s(20.0), "flying north at 5 m/s")
        # Still asked for 5 m/s north: it must come to a stop short of the zone and stay.
        wait_until(lambda: speed() < 0.3, v.wall_s(40.0), "stopped short of the zone")
        time.sleep(v.wall_s(5.0, slack_s=0.0))
        end = ned()
        assert speed() < 0.5, f"stays stopped: {speed():.2f} m/s"
        bounded(off.stop, timeout_s=10, what="offboard stop")
    finally:
        rec.stop()

    gap = WALL_NE[0][0] - end[0]
    assert gap > 0.8 * MARGIN_M - GPS_NOISE_M, f"stopped {gap:.1f} m short of the zone"
    assert gap < MARGIN_M + 6.0, f"stopped {gap:.1f} m short: too far (it was asked to go on)"
    texts = statustexts(rec)
    assert any("Fence: setpoint limited" in t for t in texts), texts
    samples = [(m.lat / 1e7, m.lon / 1e7) for m in rec.all("GLOBAL_POSITION_INT")]
    assert len(samples) > 100, f"only {len(samples)} position samples"
    inside = [s for s in samples if inside_polygon(s[0], s[1], polygon)]
    assert not inside, f"{len(inside)} position samples inside the zone, first {inside[0]}"
