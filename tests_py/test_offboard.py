"""Offboard mode over real UDP with real clients (docs/protocol.md, "Offboard"): MAVSDK's offboard
plugin in its position-NED, velocity-NED, velocity-body and attitude forms (connect, arm, start
offboard on the ground as the MAVSDK examples do, fly a square, stop offboard, land), and a
pymavlink SET_POSITION_TARGET_GLOBAL_INT goto whose stream then stops: the loss failsafe holds.

MAVSDK streams the last setpoint at 20 Hz of wall clock, so these vehicles run at --speedup 2
(10 Hz simulated, well above the 2 Hz entry rule) and COM_OF_LOSS_T is raised to 3 s so that a
loaded machine stalling MAVSDK's sender cannot fire the loss failsafe. Every wait is on state
(telemetry polled until it holds), with simulated-time budgets scaled by the speedup."""

import math
import threading
import time

from hexpilot_test import (
    AutopilotTester,
    mavlink,
    mavsdk_udpin_url,
    offset_deg,
    statustexts,
    wait_landed_disarmed,
    wait_until,
)
from hexpilot_test.waits import bounded

SPEEDUP = 2.0
LOSS_T_S = 3.0
ALT_M = 10.0
SIDE_M = 20.0
NEAR_M = 1.5  # sensed position (GPS noise, wind) within this of a position setpoint


def session(vehicle_factory, mavsdk_factory):
    """A vehicle at SPEEDUP with COM_OF_LOSS_T raised, and MAVSDK's plugins for it."""
    from mavsdk.plugins.action import Action
    from mavsdk.plugins.offboard import Offboard
    from mavsdk.plugins.param import Param
    from mavsdk.plugins.telemetry import Telemetry

    v = vehicle_factory(speedup=SPEEDUP)
    system = mavsdk_factory(mavsdk_udpin_url(v)).first_autopilot(timeout_s=10.0)
    tel, act, off, par = Telemetry(system), Action(system), Offboard(system), Param(system)
    wait_until(tel.health_all_ok, 10.0, "MAVSDK health_all_ok")
    bounded(par.set_param_float, "COM_OF_LOSS_T", LOSS_T_S, timeout_s=10, what="COM_OF_LOSS_T")
    return v, tel, act, off


def ned(tel):
    p = tel.position_velocity_ned().position
    return (p.north_m, p.east_m, p.down_m)


def vel(tel):
    v = tel.position_velocity_ned().velocity
    return (v.north_m_s, v.east_m_s, v.down_m_s)


def wait_near(v, tel, target, sim_s, tol=NEAR_M, what=""):
    def near():
        return math.dist(ned(tel), target) <= tol
    try:
        wait_until(near, v.wall_s(sim_s), what or f"within {tol} m of {target}", poll_s=0.05)
    except AssertionError as e:
        raise AssertionError(f"{e}: at {ned(tel)}, mode {tel.flight_mode().name}") from None


def start_on_ground(tel, act, off, first_setpoint):
    """MAVSDK's example order: arm, one setpoint, start() at once."""
    from mavsdk.plugins.telemetry import FlightMode

    bounded(act.arm, timeout_s=10, what="arm")
    first_setpoint()
    bounded(off.start, timeout_s=10, what="offboard start")
    wait_until(lambda: tel.flight_mode() == FlightMode.OFFBOARD, 5.0, "flight mode OFFBOARD")
    assert off.is_active()


def stop_and_land(v, tel, act, off):
    from mavsdk.plugins.telemetry import FlightMode

    bounded(off.stop, timeout_s=10, what="offboard stop")
    wait_until(lambda: tel.flight_mode() == FlightMode.HOLD, 5.0, "Hold after offboard stop")
    bounded(act.land, timeout_s=10, what="land")
    wait_landed_disarmed(tel, v.wall_s(60.0, slack_s=5.0))


SQUARE = [(0.0, 0.0), (SIDE_M, 0.0), (SIDE_M, SIDE_M), (0.0, SIDE_M), (0.0, 0.0)]


def test_mavsdk_offboard_position_ned_square(vehicle_factory, mavsdk_factory):
    from mavsdk.plugins.offboard import PositionNedYaw

    v, tel, act, off = session(vehicle_factory, mavsdk_factory)
    start_on_ground(tel, act, off, lambda: off.set_position_ned(PositionNedYaw(0, 0, 0, 0)))
    for i, (n, e) in enumerate(SQUARE):
        off.set_position_ned(PositionNedYaw(n, e, -ALT_M, 90.0 * i))
        wait_near(v, tel, (n, e, -ALT_M), 40.0, what=f"corner {i} ({n}, {e})")
    assert tel.armed() and tel.in_air()
    stop_and_land(v, tel, act, off)


def test_mavsdk_offboard_velocity_ned_square(vehicle_factory, mavsdk_factory):
    from mavsdk.plugins.offboard import VelocityNedYaw

    v, tel, act, off = session(vehicle_factory, mavsdk_factory)
    start_on_ground(tel, act, off, lambda: off.set_velocity_ned(VelocityNedYaw(0, 0, 0, 0)))
    off.set_velocity_ned(VelocityNedYaw(0, 0, -2.0, 0))
    wait_until(lambda: -ned(tel)[2] > ALT_M, v.wall_s(20.0), "climbed at 2 m/s")
    start = ned(tel)
    for vn, ve in [(3.0, 0.0), (0.0, 3.0), (-3.0, 0.0), (0.0, -3.0)]:
        off.set_velocity_ned(VelocityNedYaw(vn, ve, 0.0, 0.0))
        wait_until(lambda: math.dist(vel(tel)[:2], (vn, ve)) < 0.5, v.wall_s(10.0),
                   f"velocity ({vn}, {ve}) within 0.5 m/s", poll_s=0.05)
        time.sleep(v.wall_s(5.0, slack_s=0.0))
    off.set_velocity_ned(VelocityNedYaw(0, 0, 0, 0))
    wait_until(lambda: math.hypot(*vel(tel)[:2]) < 0.3, v.wall_s(10.0), "stopped")
    end = ned(tel)
    assert math.dist(start[:2], end[:2]) < 6.0, f"the square closes: {start} -> {end}"
    assert abs(end[2] - start[2]) < 2.0, f"altitude kept at vz 0: {start} -> {end}"
    stop_and_land(v, tel, act, off)


def test_mavsdk_offboard_velocity_body_square(vehicle_factory, mavsdk_factory):
    from mavsdk.plugins.offboard import VelocityBodyYawspeed

    v, tel, act, off = session(vehicle_factory, mavsdk_factory)
    start_on_ground(tel, act, off,
                    lambda: off.set_velocity_body(VelocityBodyYawspeed(0, 0, 0, 0)))
    off.set_velocity_body(VelocityBodyYawspeed(0, 0, -2.0, 0))
    wait_until(lambda: -ned(tel)[2] > ALT_M, v.wall_s(20.0), "climbed")
    off.set_velocity_body(VelocityBodyYawspeed(0, 0, 0, 0))
    headings = []
    for _ in range(4):
        off.set_velocity_body(VelocityBodyYawspeed(3.0, 0, 0, 0))
        wait_until(lambda: math.hypot(*vel(tel)[:2]) > 2.5, v.wall_s(10.0), "forward 3 m/s")
        time.sleep(v.wall_s(4.0, slack_s=0.0))
        # Forward means along the heading.
        vn, ve, _ = vel(tel)
        yaw = math.radians(tel.heading().heading_deg)
        course = math.atan2(ve, vn)
        off_by = abs((course - yaw + math.pi) % (2 * math.pi) - math.pi)
        assert off_by < math.radians(20), f"course {course:.2f} vs heading {yaw:.2f}"
        headings.append(tel.heading().heading_deg)
        off.set_velocity_body(VelocityBodyYawspeed(0, 0, 0, 30.0))
        time.sleep(v.wall_s(3.0, slack_s=0.0))
        off.set_velocity_body(VelocityBodyYawspeed(0, 0, 0, 0))
        time.sleep(v.wall_s(2.0, slack_s=0.0))
    turns = [(b - a) % 360 for a, b in zip(headings, headings[1:])]
    assert all(60 < t < 120 for t in turns), f"each turn about 90°: {headings}"
    stop_and_land(v, tel, act, off)


def test_mavsdk_offboard_attitude_square(vehicle_factory, mavsdk_factory):
    from mavsdk.plugins.offboard import Attitude, PositionNedYaw

    v, tel, act, off = session(vehicle_factory, mavsdk_factory)
    start_on_ground(tel, act, off, lambda: off.set_position_ned(PositionNedYaw(0, 0, 0, 0)))
    off.set_position_ned(PositionNedYaw(0, 0, -ALT_M, 0))
    wait_near(v, tel, (0, 0, -ALT_M), 30.0, what="climbed in position form")
    pitch = -6.0
    thrust = 0.5 / math.cos(math.radians(pitch))
    gained = []
    for yaw in (0.0, 90.0, 180.0, 270.0):
        off.set_attitude(Attitude(0.0, pitch, yaw, thrust))

        def reached():
            e = tel.attitude_euler()
            return (abs(e.pitch_deg - pitch) < 2.0
                    and abs((e.yaw_deg - yaw + 180) % 360 - 180) < 3.0)
        wait_until(reached, v.wall_s(10.0), f"attitude pitch {pitch} yaw {yaw}", poll_s=0.05)
        before = vel(tel)
        time.sleep(v.wall_s(3.0, slack_s=0.0))
        after = vel(tel)
        # Nose down accelerates forward: the velocity gained points along the heading.
        nose = (math.cos(math.radians(yaw)), math.sin(math.radians(yaw)))
        gained.append((after[0] - before[0]) * nose[0] + (after[1] - before[1]) * nose[1])
        # Attitude mode does not hold altitude: forward flight adds translational lift, as on a
        # real helicopter. The thrust near hover must neither drop it nor let it run away.
        alt = -ned(tel)[2]
        assert 3.0 < alt < 30.0, f"altitude near the thrust's hover: {alt} m"
        off.set_attitude(Attitude(0.0, 0.0, yaw, 0.5))
        time.sleep(v.wall_s(2.0, slack_s=0.0))
    assert all(g > 1.0 for g in gained), f"speed gained along the nose per leg: {gained}"
    stop_and_land(v, tel, act, off)


def test_pymavlink_global_int_goto_then_loss_holds(vehicle_factory):
    v = vehicle_factory(speedup=SPEEDUP)
    t = AutopilotTester(v)
    t.connect()
    rec = t.record()
    lat0, lon0, alt0 = t.home()
    t.command(mavlink.MAV_CMD_NAV_TAKEOFF, (math.nan,) * 6 + (alt0 + 15.0,), "takeoff")
    t.arm()
    t.wait("EXTENDED_SYS_STATE", 30.0,
           lambda m: m.landed_state == mavlink.MAV_LANDED_STATE_IN_AIR, "in air")
    t.wait("GLOBAL_POSITION_INT", 30.0, lambda m: m.relative_alt > 14_000, "at 15 m")
    lat, lon = offset_deg(lat0, lon0, 30.0, -20.0)
    stop = threading.Event()

    def stream():
        while not stop.is_set():
            v.gcs.mav.set_position_target_global_int_send(
                0, v.sysid, 1, mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, 0x0DF8,
                int(round(lat * 1e7)), int(round(lon * 1e7)), 20.0,
                0, 0, 0, 0, 0, 0, 0, 0)
            time.sleep(0.1 / SPEEDUP)  # 10 Hz simulated

    sender = threading.Thread(target=stream, daemon=True)
    sender.start()
    try:
        time.sleep(v.wall_s(1.2, slack_s=0.0))  # a second of stream before the switch
        t.command(mavlink.MAV_CMD_DO_SET_MODE, (1.0, 6.0, 0.0), "DO_SET_MODE Offboard")
        t.wait("HEARTBEAT", 5.0, lambda m: (m.custom_mode >> 16) & 0xFF == 6, "in Offboard")

        def arrived(m):
            n = (m.lat / 1e7 - lat) * 111_320.0
            e = (m.lon / 1e7 - lon) * 111_320.0 * math.cos(math.radians(lat))
            return math.hypot(n, e) < NEAR_M and abs(m.relative_alt / 1e3 - 20.0) < NEAR_M
        t.wait("GLOBAL_POSITION_INT", 60.0, arrived, "at the SET_POSITION_TARGET_GLOBAL_INT")
        target = t.wait("POSITION_TARGET_GLOBAL_INT", 5.0, None, "the target streamed back")
        assert abs(target.lat_int / 1e7 - lat) < 1e-6 and abs(target.lon_int / 1e7 - lon) < 1e-6
    finally:
        stop.set()
        sender.join(2.0)
    # The stream stopped: after COM_OF_LOSS_T (1 s) the failsafe holds, saying so.
    t.wait("HEARTBEAT", 10.0, lambda m: m.custom_mode == 0x03040000, "Hold after the loss")
    rec.run_for(v.wall_s(0.5, slack_s=0.1))
    said = statustexts(rec)
    assert any(s.startswith("Failsafe enabled: no offboard") for s in said), said
