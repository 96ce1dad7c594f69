"""DO_ORBIT through MAVSDK's action plugin over real UDP (docs/protocol.md, "Orbit"): after a
takeoff, do_orbit around a centre 20 m north at the current altitude; HEARTBEAT shows
POSCTL.ORBIT, ORBIT_EXECUTION_STATUS reports the signed radius and the centre, and the vehicle
circles at the radius (within 2 m once on the circle) in the commanded direction; Hold and
Land end it. MAVSDK sends COMMAND_INT in MAV_FRAME_GLOBAL_RELATIVE_ALT with an AMSL altitude,
which hexpilot (as PX4) reads as AMSL."""

import math
import time

from hexpilot_test import (
    BackgroundRecorder,
    distance_m,
    offset_deg,
    wait_landed_disarmed,
    wait_until,
)

ORBIT_MODE = (3 << 16) | (1 << 24)
RADIUS_M = 15.0
SPEED_MPS = 3.0
RADIUS_TOL_M = 2.0


def bearing_rad(lat0, lon0, lat, lon):
    north = (lat - lat0) * 111_320.0
    east = (lon - lon0) * 111_320.0 * math.cos(math.radians(lat0))
    return math.atan2(east, north)


def test_mavsdk_do_orbit_circles_the_centre(flight_vehicle, flight_drone):
    from mavsdk.plugins.action import Action, OrbitYawBehavior
    from mavsdk.plugins.telemetry import FlightMode, Telemetry

    vehicle = flight_vehicle
    telemetry, action = Telemetry(flight_drone), Action(flight_drone)
    rec = BackgroundRecorder(vehicle.gcs, vehicle.sysid)
    try:
        action.arm()
        action.takeoff()
        alt = action.get_takeoff_altitude()
        wait_until(lambda: telemetry.flight_mode() == FlightMode.HOLD
                   and abs(telemetry.position().relative_altitude_m - alt) < 1.0,
                   vehicle.wall_s(60.0), "took off and holding")
        p = telemetry.position()
        lat_c, lon_c = offset_deg(p.latitude_deg, p.longitude_deg, 20.0, 0.0)
        # Counter-clockwise: a negative radius.
        action.do_orbit(-RADIUS_M, SPEED_MPS, OrbitYawBehavior.HOLD_FRONT_TO_CIRCLE_CENTER,
                        lat_c, lon_c, p.absolute_altitude_m)

        def in_orbit(r):
            hb = r.last("HEARTBEAT")
            return hb is not None and hb.custom_mode == ORBIT_MODE

        rec.wait_until(in_orbit, vehicle.wall_s(3.0), "HEARTBEAT in POSCTL.ORBIT")
        rec.wait_until(lambda r: r.last("ORBIT_EXECUTION_STATUS") is not None,
                       vehicle.wall_s(3.0), "ORBIT_EXECUTION_STATUS")
        s = rec.last("ORBIT_EXECUTION_STATUS")
        assert abs(s.radius + RADIUS_M) < 1e-3, s
        assert abs(s.x / 1e7 - lat_c) < 1e-6 and abs(s.y / 1e7 - lon_c) < 1e-6, s
        assert abs(s.z - p.absolute_altitude_m) < 0.5, s

        def radius_now():
            q = telemetry.position()
            return distance_m(q.latitude_deg, q.longitude_deg, lat_c, lon_c)

        wait_until(lambda: abs(radius_now() - RADIUS_M) < RADIUS_TOL_M, vehicle.wall_s(40.0),
                   f"on the circle (at {radius_now():.1f} m from the centre)")
        time.sleep(vehicle.wall_s(10.0, slack_s=0.0))  # settle on the circle
        t0 = time.monotonic()
        time.sleep(vehicle.wall_s(30.0, slack_s=0.0))
        t1 = time.monotonic()
        samples = [m for m in rec.all("GLOBAL_POSITION_INT") if t0 <= m._wall <= t1]
        assert len(samples) >= 0.5 * 5 * 30.0, f"only {len(samples)} position samples"
        errors = [abs(distance_m(m.lat / 1e7, m.lon / 1e7, lat_c, lon_c) - RADIUS_M)
                  for m in samples]
        assert max(errors) < RADIUS_TOL_M, f"radius error up to {max(errors):.2f} m"
        # Counter-clockwise seen from above: the bearing from the centre decreases.
        turned = 0.0
        prev = bearing_rad(lat_c, lon_c, samples[0].lat / 1e7, samples[0].lon / 1e7)
        for m in samples[1:]:
            b = bearing_rad(lat_c, lon_c, m.lat / 1e7, m.lon / 1e7)
            turned += (b - prev + math.pi) % (2 * math.pi) - math.pi
            prev = b
        want = -SPEED_MPS * 30.0 / RADIUS_M
        assert abs(turned - want) < 0.3 * abs(want), f"turned {turned:.2f} rad, want {want:.2f}"

        action.hold()
        wait_until(lambda: telemetry.flight_mode() == FlightMode.HOLD, 5.0, "Hold ends the orbit")
        rec.wait_until(lambda r: not in_orbit(r), vehicle.wall_s(2.0), "HEARTBEAT left Orbit")
        action.land()
        wait_landed_disarmed(telemetry, vehicle.wall_s(90.0))
    finally:
        rec.stop()
