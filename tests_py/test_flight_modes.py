"""Flight modes with PX4 semantics, driven as clients drive them (docs/protocol.md, "Flying"):
MAVSDK takeoff -> Hold -> land (disarms by itself), and QGroundControl's mission start order
(SET_MODE message Mission first, then arm)."""

import time

from hexpilot_test import (
    AutopilotTester,
    BackgroundRecorder,
    PX4_MISSION_MODE,
    bounded,
    distance_m,
    drain,
    flight_budget_s,
    home_of,
    is_armed,
    mavlink,
    mission_ne_alt,
    sample_mission,
    upload_mission,
    wait_for,
    wait_landed_disarmed,
    wait_until,
)

TAKEOFF_ALT_TOL_M = 1.0
HOLD_HORIZONTAL_M = 3.0  # drift allowed while holding for HOLD_SIM_S
HOLD_VERTICAL_M = 1.5
HOLD_SIM_S = 10.0
LAND_IN_PLACE_M = 3.0


def test_mavsdk_takeoff_hold_land(flight_vehicle, flight_drone):
    from mavsdk.plugins.action import Action
    from mavsdk.plugins.telemetry import FlightMode, LandedState, Telemetry

    vehicle = flight_vehicle
    system = flight_drone  # connected, health_all_ok
    telemetry, action = Telemetry(system), Action(system)
    takeoff_alt = bounded(action.get_takeoff_altitude, timeout_s=10, what="get_takeoff_altitude")
    assert 2.0 <= takeoff_alt <= 100.0, f"MIS_TAKEOFF_ALT {takeoff_alt}"

    rec = BackgroundRecorder(vehicle.gcs, vehicle.sysid)
    try:
        bounded(action.arm, timeout_s=10, what="arm")
        bounded(action.takeoff, timeout_s=10, what="takeoff")

        def climbed_and_holding():
            alt = telemetry.position().relative_altitude_m
            return (telemetry.in_air() and telemetry.flight_mode() == FlightMode.HOLD
                    and abs(alt - takeoff_alt) <= TAKEOFF_ALT_TOL_M)

        climb_sim_s = takeoff_alt / 0.5 + 30.0  # slower than any sane climb rate
        wait_until(climbed_and_holding, vehicle.wall_s(climb_sim_s),
                   f"in air, Hold, at {takeoff_alt} m ± {TAKEOFF_ALT_TOL_M} after takeoff "
                   f"(mode {telemetry.flight_mode().name}, "
                   f"alt {telemetry.position().relative_altitude_m:.2f} m)")
        assert telemetry.armed()
        assert telemetry.landed_state() == LandedState.IN_AIR, telemetry.landed_state()

        # Hold (MAVSDK's hold(): DO_SET_MODE Auto.Loiter): stays put for HOLD_SIM_S.
        bounded(action.hold, timeout_s=10, what="hold")
        t0 = time.monotonic()
        time.sleep(vehicle.wall_s(HOLD_SIM_S, slack_s=0.0))
        t1 = time.monotonic()
        assert telemetry.flight_mode() == FlightMode.HOLD, telemetry.flight_mode()
        hold = [m for m in rec.all("GLOBAL_POSITION_INT") if t0 <= m._wall <= t1]
        assert len(hold) >= 0.8 * 5 * HOLD_SIM_S, f"only {len(hold)} samples while holding"
        lat0, lon0, alt0 = hold[0].lat / 1e7, hold[0].lon / 1e7, hold[0].relative_alt / 1e3
        drift = max(distance_m(m.lat / 1e7, m.lon / 1e7, lat0, lon0) for m in hold)
        vdrift = max(abs(m.relative_alt / 1e3 - alt0) for m in hold)
        assert drift <= HOLD_HORIZONTAL_M, f"drifted {drift:.2f} m horizontally in Hold"
        assert vdrift <= HOLD_VERTICAL_M, f"drifted {vdrift:.2f} m vertically in Hold"
        assert abs(alt0 - takeoff_alt) <= TAKEOFF_ALT_TOL_M, f"holding at {alt0:.2f} m"

        # Land: descends in place, touches down and disarms by itself (COM_DISARM_LAND).
        bounded(action.land, timeout_s=10, what="land")
        wait_until(lambda: telemetry.flight_mode() == FlightMode.LAND, 2.0, "flight mode Land")
        land_sim_s = takeoff_alt / 0.3 + 30.0
        wait_landed_disarmed(telemetry, vehicle.wall_s(land_sim_s), "landed and disarmed")
        time.sleep(vehicle.wall_s(0.5, slack_s=0.2))
    finally:
        rec.stop()
    last = rec.last("GLOBAL_POSITION_INT")
    moved = distance_m(last.lat / 1e7, last.lon / 1e7, lat0, lon0)
    assert moved <= LAND_IN_PLACE_M, f"landed {moved:.1f} m from where it held"
    assert abs(last.relative_alt / 1e3) <= 2.0, f"on ground at {last.relative_alt / 1e3:.2f} m"
    ess = rec.last("EXTENDED_SYS_STATE")
    assert ess.landed_state == mavlink.MAV_LANDED_STATE_ON_GROUND, ess.to_dict()


def test_qgc_order_set_mode_mission_then_arm(flight_vehicle):
    """QGC (PX4 flavour) starts a mission with the SET_MODE message (no ACK; it watches the
    heartbeat), then arms. The mission must start on arming and run to completion."""
    vehicle = flight_vehicle
    conn = vehicle.gcs
    home = home_of(vehicle)
    items = sample_mission(home, alt_m=35.0)  # low altitudes: test_flight_pymavlink
    ack, _ = upload_mission(conn, vehicle, items)
    assert ack.type == mavlink.MAV_MISSION_ACCEPTED, ack.to_dict()

    drain(conn)
    conn.mav.set_mode_send(vehicle.sysid, mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
                           PX4_MISSION_MODE)
    hbs = [wait_for(conn, "HEARTBEAT", vehicle.wall_s(2.0), src_system=vehicle.sysid,
                    what="heartbeat after SET_MODE") for _ in range(2)]
    modes = [hex(h.custom_mode) for h in hbs]
    # The one right after (allowing one heartbeat already on its way when SET_MODE was sent).
    assert hbs[1].custom_mode == PX4_MISSION_MODE, f"heartbeats after SET_MODE Mission: {modes}"
    assert not is_armed(hbs[1]), "SET_MODE armed the vehicle"

    t = AutopilotTester(vehicle, conn)
    rec = t.record()
    t.arm()  # in Mission mode

    t.wait_mission_active(10.0, "mission ACTIVE after arming")
    budget = flight_budget_s(mission_ne_alt(home, items), 5.0, extra_s=240.0)
    t.wait_mission_complete(budget)
    t.wait_landed_disarmed(60.0, 10.0)

    reached = [m.seq for m in rec.all("MISSION_ITEM_REACHED")]
    assert set(range(len(items))) <= set(reached), f"MISSION_ITEM_REACHED {sorted(set(reached))}"
    flying = [h for h in rec.all("HEARTBEAT") if is_armed(h)]
    assert flying and all(h.custom_mode == PX4_MISSION_MODE for h in flying), \
        f"modes while armed: {sorted({hex(h.custom_mode) for h in flying})}"
    top = max(m.relative_alt / 1e3 for m in rec.all("GLOBAL_POSITION_INT"))
    assert top >= 20.0, f"highest relative altitude {top:.1f} m: the mission was not flown"
    last = rec.all("GLOBAL_POSITION_INT")[-1]
    land_lat, land_lon = items[-1].lat_deg, items[-1].lon_deg
    d = distance_m(last.lat / 1e7, last.lon / 1e7, land_lat, land_lon)
    assert d <= LAND_IN_PLACE_M, f"landed {d:.1f} m from the NAV_LAND point"
