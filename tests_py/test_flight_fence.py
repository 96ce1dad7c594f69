"""No-flight zones in flight (docs/protocol.md, "Flying"): a MAVSDK Geofence exclusion polygon
across the direct route is flown around without one GLOBAL_POSITION_INT inside it (mission and
return), and a mission with a waypoint inside a zone is refused at upload, the vehicle staying on
the ground."""

import os
import time

from hexpilot_test import (
    BackgroundRecorder,
    Item,
    MISSION_STATE_ACTIVE,
    PX4_MISSION_MODE,
    Recorder,
    command_long,
    is_armed,
    capture,
    download_mission,
    wait_for,
    Wp,
    approach_report,
    bounded,
    distance_m,
    dump_timeline,
    far_when_reached,
    flight_budget_s,
    home_of,
    inside_polygon,
    mavlink,
    mavsdk_mission_items,
    offset_deg,
    passes_in_order,
    set_message_rate,
    statustexts,
    upload_mission,
    wait_landed_disarmed,
    wait_until,
)

# The zone: a 60 m x 240 m rectangle east of home, across A -> B and across B -> home.
ZONE_NE = [(-80, 60), (-80, 120), (160, 120), (160, 60)]
A = Wp(40, -60, 30, speed_m_s=10.0, fly_through=False, radius_m=3.0)
B = Wp(40, 240, 30, speed_m_s=10.0, fly_through=False, radius_m=3.0)
POSITION_RATE_HZ = 25.0
# GLOBAL_POSITION_INT carries estimator noise: on the ground relative_alt wanders about ±1.3 m
# and lat/lon about ±0.6 m over 10 s. A takeoff would climb to MIS_TAKEOFF_ALT (10 m).
GROUND_NOISE_M = 2.0


def _zone(home):
    return [offset_deg(home[0], home[1], n, e) for n, e in ZONE_NE]


def _segment_crosses(p, q, polygon, steps=200):
    return any(inside_polygon(p[0] + (q[0] - p[0]) * k / steps, p[1] + (q[1] - p[1]) * k / steps,
                              polygon) for k in range(steps + 1))


def _upload_zone(system, polygon):
    from mavsdk.plugins.geofence import FenceType, Geofence, GeofenceData, Point, Polygon

    zone = Polygon(points=[Point(lat, lon) for lat, lon in polygon],
                   fence_type=FenceType.EXCLUSION)
    bounded(Geofence(system).upload_geofence, GeofenceData(polygons=[zone], circles=[]),
            timeout_s=30, what="upload_geofence")


def test_zone_across_route_is_flown_around(flight_vehicle, flight_drone):
    from mavsdk.plugins.action import Action
    from mavsdk.plugins.mission import Mission, MissionPlan
    from mavsdk.plugins.telemetry import Telemetry

    vehicle = flight_vehicle
    home = home_of(vehicle)
    polygon = _zone(home)
    a, b = A.latlon(home), B.latlon(home)
    # The test means something only if the direct routes cross the zone.
    assert _segment_crosses(a, b, polygon) and _segment_crosses(b, home[:2], polygon)
    assert not inside_polygon(home[0], home[1], polygon)

    system = flight_drone  # connected, health_all_ok
    telemetry, action, mission = Telemetry(system), Action(system), Mission(system)
    rec = BackgroundRecorder(vehicle.gcs, vehicle.sysid)
    try:
        set_message_rate(vehicle.gcs, vehicle, mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT,
                         POSITION_RATE_HZ)
        _upload_zone(system, polygon)
        mission.set_return_to_launch_after_mission(False)
        bounded(mission.upload_mission, MissionPlan(mavsdk_mission_items(home, [A, B])),
                timeout_s=30, what="upload_mission")
        bounded(action.arm, timeout_s=10, what="arm")
        t_start = time.monotonic()
        bounded(mission.start_mission, timeout_s=10, what="start_mission")
        budget = flight_budget_s([(A.north_m, A.east_m, 30), (B.north_m, B.east_m, 30)], 5.0)
        wait_until(mission.is_mission_finished, vehicle.wall_s(budget),
                   f"is_mission_finished ({budget:.0f} s sim); STATUSTEXT {statustexts(rec)}")
        t_finished = time.monotonic()
        bounded(action.return_to_launch, timeout_s=10, what="return_to_launch")
        wait_landed_disarmed(telemetry, vehicle.wall_s(budget), "landed and disarmed after RTL")
    finally:
        rec.stop()

    samples = [(m._wall, m.lat / 1e7, m.lon / 1e7, m.relative_alt / 1e3)
               for m in rec.all("GLOBAL_POSITION_INT")]
    assert len(samples) > 200, f"only {len(samples)} position samples"
    inside = [s for s in samples if inside_polygon(s[1], s[2], polygon)]
    assert not inside, (f"{len(inside)} of {len(samples)} position samples inside the exclusion "
                        f"zone, first at lat {inside[0][1]:.7f} lon {inside[0][2]:.7f} "
                        f"alt {inside[0][3]:.1f} m")
    flight = [s for s in samples if t_start <= s[0] <= t_finished]
    points = [(*w.latlon(home), w.rel_alt_m, w.radius_m) for w in (A, B)]
    first, _ = passes_in_order(flight, points)
    reached = {}
    for m in rec.all("MISSION_ITEM_REACHED"):
        reached.setdefault(m.seq, m._wall)
    assert all(f is not None for f in first), \
        "waypoint not passed within its acceptance radius:\n" + \
        "\n".join(approach_report(flight, points, reached, [0, 2]))
    far = far_when_reached(samples, rec, [(seq, *pt) for seq, pt in zip([0, 2], points)])
    assert not far, "MISSION_ITEM_REACHED away from the waypoint: " + "; ".join(far)
    last = samples[-1]
    d_home = distance_m(last[1], last[2], home[0], home[1])
    assert d_home <= 3.0, f"return ended {d_home:.1f} m from home"


def test_mission_into_zone_refused_at_upload_mavsdk(flight_vehicle, flight_drone):
    """MAVSDK: the upload fails (the vehicle answers MAV_MISSION_INVALID_PARAM5_X), nothing is
    stored, and arming plus start_mission does not fly anywhere."""
    from mavsdk.plugins.action import Action, ActionError
    from mavsdk.plugins.mission import Mission, MissionError, MissionPlan, MissionResult
    from mavsdk.plugins.telemetry import LandedState, Telemetry

    vehicle = flight_vehicle
    home = home_of(vehicle)
    polygon = _zone(home)
    into = Wp(40, 90, 30)  # inside the zone
    assert inside_polygon(*into.latlon(home), polygon)

    system = flight_drone  # connected, health_all_ok
    telemetry, action, mission = Telemetry(system), Action(system), Mission(system)
    rec = BackgroundRecorder(vehicle.gcs, vehicle.sysid)
    try:
        texts = []
        telemetry.subscribe_status_text(lambda st, _ud=None: texts.append(st.text))
        _upload_zone(system, polygon)
        plan = MissionPlan(mavsdk_mission_items(home, [A, into, B]))
        try:
            bounded(mission.upload_mission, plan, timeout_s=30, what="upload_mission")
            raise AssertionError("mission with a waypoint inside the exclusion zone was accepted")
        except MissionError as e:
            assert e.result in (MissionResult.INVALID_ARGUMENT, MissionResult.UNSUPPORTED), str(e)
        # The reason reaches the client that uploaded (MAVSDK's status_text, on its link).
        try:
            wait_until(lambda: any("zone" in t.lower() or "fence" in t.lower() for t in texts),
                       2.0, "a STATUSTEXT naming the zone")
        except AssertionError as e:
            raise AssertionError(f"{e}; MAVSDK status texts: {texts}; "
                                 f"GCS link: {statustexts(rec)}") from None

        # Arming may be allowed (home is outside the zone) but the start must not fly.
        armed = True
        try:
            bounded(action.arm, timeout_s=10, what="arm")
        except ActionError:
            armed = False
        try:
            bounded(mission.start_mission, timeout_s=10, what="start_mission")
            started = True
        except MissionError:
            started = False
        time.sleep(vehicle.wall_s(10.0, slack_s=0.2))
        assert telemetry.landed_state() == LandedState.ON_GROUND, telemetry.landed_state()
        if armed:
            bounded(action.disarm, timeout_s=10, what="disarm")
        wait_until(lambda: not telemetry.armed(), 2.0, "disarmed")
    finally:
        rec.stop()
    if os.environ.get("HEXPILOT_TEST_DUMP"):
        dump_timeline(rec, home, os.environ["HEXPILOT_TEST_DUMP"])
    top = max(m.relative_alt / 1e3 for m in rec.all("GLOBAL_POSITION_INT"))
    assert top < GROUND_NOISE_M, f"climbed to {top:.1f} m after a refused upload (start accepted: {started})"
    moved = max(distance_m(m.lat / 1e7, m.lon / 1e7, home[0], home[1])
                for m in rec.all("GLOBAL_POSITION_INT"))
    assert moved < GROUND_NOISE_M, f"moved {moved:.1f} m on the ground"
    states = {m.landed_state for m in rec.all("EXTENDED_SYS_STATE")}
    assert states == {mavlink.MAV_LANDED_STATE_ON_GROUND}, f"landed states seen: {states}"
    assert not started, "start_mission accepted with no valid mission stored"
    assert not [m for m in rec.all("MISSION_CURRENT") if m.mission_state == MISSION_STATE_ACTIVE]


def test_mission_into_zone_refused_at_upload_pymavlink(flight_vehicle):
    """pymavlink: the final MISSION_ACK is MAV_MISSION_INVALID_PARAM5_X, with a STATUSTEXT, and
    the mission store stays empty."""
    vehicle = flight_vehicle
    conn = vehicle.gcs
    home = home_of(vehicle)
    polygon = _zone(home)
    vertex = mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION
    fence = [Item(vertex, mavlink.MAV_FRAME_GLOBAL, (float(len(polygon)), 0, 0, 0), lat, lon, 0.0,
                  autocontinue=0) for lat, lon in polygon]
    ack, _ = upload_mission(conn, vehicle, fence, mission_type=mavlink.MAV_MISSION_TYPE_FENCE)
    assert ack.type == mavlink.MAV_MISSION_ACCEPTED, ack.to_dict()

    rel = mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT
    nan = float("nan")
    lat_in, lon_in = offset_deg(home[0], home[1], 40, 90)
    items = [
        Item(mavlink.MAV_CMD_NAV_TAKEOFF, rel, (0, 0, 0, nan), home[0], home[1], 30.0),
        Item(mavlink.MAV_CMD_NAV_WAYPOINT, rel, (0, 2, 0, nan), *A.latlon(home), 30.0),
        Item(mavlink.MAV_CMD_NAV_WAYPOINT, rel, (0, 2, 0, nan), lat_in, lon_in, 30.0),
        Item(mavlink.MAV_CMD_NAV_LAND, rel, (0, 0, 0, nan), *A.latlon(home), 0.0),
    ]
    texts = capture(conn, "STATUSTEXT")
    ack, _ = upload_mission(conn, vehicle, items)
    assert ack.type == mavlink.MAV_MISSION_INVALID_PARAM5_X, \
        f"MISSION_ACK {ack.type} for a waypoint inside the zone (expected INVALID_PARAM5_X)"
    assert ack.mission_type == mavlink.MAV_MISSION_TYPE_MISSION
    wait_for(conn, "HEARTBEAT", 1.0, src_system=vehicle.sysid)  # let a late STATUSTEXT in
    assert texts, "no STATUSTEXT giving the reason for the refusal"
    count, _ = download_mission(conn, vehicle)
    assert count.count == 0, f"refused mission stored: {count.count} items"


# A waypoint walled in on all four sides (30 m thick walls; HEX_CELL_M is 20 m): not inside any
# zone, so the upload is accepted, but no path reaches it.
BOXED = Wp(40, 200, 30)
WALLS_NE = [  # (north min, north max, east min, east max) relative to BOXED
    (30, 60, -60, 60), (-60, -30, -60, 60), (-60, 60, 30, 60), (-60, 60, -60, -30),
]


def _walls(home):
    out = []
    for n0, n1, e0, e1 in WALLS_NE:
        corners = [(n0, e0), (n0, e1), (n1, e1), (n1, e0)]
        out.append([offset_deg(home[0], home[1], BOXED.north_m + n, BOXED.east_m + e)
                    for n, e in corners])
    return out


def test_unreachable_mission_refused_at_start(flight_vehicle, flight_drone):
    """Refused at start (DENIED + STATUSTEXT) and the vehicle stays where it is: on the ground,
    then (after a takeoff) hovering in Hold."""
    from mavsdk.plugins.action import Action
    from mavsdk.plugins.geofence import FenceType, Geofence, GeofenceData, Point, Polygon
    from mavsdk.plugins.mission import Mission, MissionError, MissionPlan
    from mavsdk.plugins.telemetry import FlightMode, LandedState, Telemetry

    vehicle = flight_vehicle
    home = home_of(vehicle)
    walls = _walls(home)
    target = BOXED.latlon(home)
    assert not any(inside_polygon(*target, w) for w in walls)

    system = flight_drone  # connected, health_all_ok
    telemetry, action, mission = Telemetry(system), Action(system), Mission(system)
    texts = []
    telemetry.subscribe_status_text(lambda st, _ud=None: texts.append(st.text))
    rec = BackgroundRecorder(vehicle.gcs, vehicle.sysid)
    try:
        polys = [Polygon(points=[Point(lat, lon) for lat, lon in w],
                         fence_type=FenceType.EXCLUSION) for w in walls]
        bounded(Geofence(system).upload_geofence, GeofenceData(polygons=polys, circles=[]),
                timeout_s=30, what="upload_geofence")
        bounded(mission.upload_mission, MissionPlan(mavsdk_mission_items(home, [A, BOXED])),
                timeout_s=30, what="upload_mission (not inside any zone: accepted)")

        def refused(where: str):
            n_texts = len(texts)
            try:
                bounded(mission.start_mission, timeout_s=10, what="start_mission")
            except MissionError as e:
                wait_until(lambda: len(texts) > n_texts, 2.0, f"a STATUSTEXT ({where})")
                return e.result, texts[n_texts:]
            raise AssertionError(f"start_mission of an unreachable mission accepted ({where})")

        # On the ground.
        bounded(action.arm, timeout_s=10, what="arm")
        result, why = refused("on the ground")
        time.sleep(vehicle.wall_s(5.0, slack_s=0.2))
        assert telemetry.landed_state() == LandedState.ON_GROUND, telemetry.landed_state()
        assert telemetry.flight_mode() != FlightMode.MISSION, telemetry.flight_mode()
        ground = rec.all("GLOBAL_POSITION_INT")
        top = max(m.relative_alt / 1e3 for m in ground)
        assert top < GROUND_NOISE_M, f"climbed to {top:.1f} m after the refused start ({why})"

        # Hovering in Hold after a takeoff. Left armed on the ground, the vehicle has disarmed
        # by now (COM_DISARM_PRFLT, as PX4): arm again.
        bounded(action.arm, timeout_s=10, what="arm")
        bounded(action.takeoff, timeout_s=10, what="takeoff")
        wait_until(lambda: telemetry.in_air() and telemetry.flight_mode() == FlightMode.HOLD
                   and telemetry.position().relative_altitude_m > 8.0,
                   vehicle.wall_s(60.0), "in Hold after takeoff")
        p0 = telemetry.position()
        t0 = time.monotonic()
        result_air, why_air = refused("hovering in Hold")
        time.sleep(vehicle.wall_s(10.0, slack_s=0.0))
        assert telemetry.flight_mode() == FlightMode.HOLD, telemetry.flight_mode()
        hover = [m for m in rec.all("GLOBAL_POSITION_INT") if m._wall >= t0]
        drift = max(distance_m(m.lat / 1e7, m.lon / 1e7, p0.latitude_deg, p0.longitude_deg)
                    for m in hover)
        vdrift = max(abs(m.relative_alt / 1e3 - p0.relative_altitude_m) for m in hover)
        assert drift <= 3.0 and vdrift <= 1.5, \
            f"moved {drift:.1f} m / {vdrift:.1f} m after the refused start ({why_air})"
        bounded(action.land, timeout_s=10, what="land")
        wait_landed_disarmed(telemetry, vehicle.wall_s(60.0))
    finally:
        rec.stop()
    assert not [m for m in rec.all("MISSION_CURRENT") if m.mission_state == MISSION_STATE_ACTIVE]
    assert result.name == "DENIED" and result_air.name == "DENIED", (result, result_air)


def test_unreachable_mission_qgc_order(flight_vehicle):
    """QGC's order (SET_MODE Mission, then arm) with an unreachable mission: whatever the arm
    ACK says, the vehicle tells the truth about it (no "Armed" with a DENIED, heartbeat armed
    bit matching the ACK) and stays on the ground."""
    vehicle = flight_vehicle
    conn = vehicle.gcs
    home = home_of(vehicle)
    vertex = mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION
    fence = [Item(vertex, mavlink.MAV_FRAME_GLOBAL, (4.0, 0, 0, 0), lat, lon, 0.0, autocontinue=0)
             for w in _walls(home) for lat, lon in w]
    ack, _ = upload_mission(conn, vehicle, fence, mission_type=mavlink.MAV_MISSION_TYPE_FENCE)
    assert ack.type == mavlink.MAV_MISSION_ACCEPTED, ack.to_dict()
    rel, nan = mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT, float("nan")
    items = [Item(mavlink.MAV_CMD_NAV_TAKEOFF, rel, (0, 0, 0, nan), home[0], home[1], 30.0),
             Item(mavlink.MAV_CMD_NAV_WAYPOINT, rel, (0, 2, 0, nan), *BOXED.latlon(home), 30.0),
             Item(mavlink.MAV_CMD_NAV_LAND, rel, (0, 0, 0, nan), *BOXED.latlon(home), 0.0)]
    ack, _ = upload_mission(conn, vehicle, items)
    assert ack.type == mavlink.MAV_MISSION_ACCEPTED, ack.to_dict()

    conn.mav.set_mode_send(vehicle.sysid, mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
                           PX4_MISSION_MODE)
    rec = Recorder(conn, vehicle.sysid)
    rec.wait_for("HEARTBEAT", vehicle.wall_s(3.0), lambda m: m.custom_mode == PX4_MISSION_MODE,
                 "heartbeat in Mission after SET_MODE")
    command_long(conn, vehicle.sysid, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, (1.0,))
    arm = rec.wait_for("COMMAND_ACK", 2.0,
                       lambda m: m.command == mavlink.MAV_CMD_COMPONENT_ARM_DISARM, "arm ack")
    t_ack = arm._wall
    rec.run_for(vehicle.wall_s(5.0, slack_s=0.2))
    texts = statustexts(rec)
    after = [h for h in rec.all("HEARTBEAT") if h._wall > t_ack + vehicle.wall_s(1.0, 0.05)]
    assert after, "no heartbeat after the arm ack"
    if arm.result == mavlink.MAV_RESULT_ACCEPTED:
        assert any("refused" in t.lower() or "denied" in t.lower() for t in texts), texts
    else:
        assert not any(is_armed(h) for h in after), f"arm ACK {arm.result} but heartbeat armed"
        assert "Armed" not in texts, f"arm ACK {arm.result} but STATUSTEXT {texts}"
    top = max(m.relative_alt / 1e3 for m in rec.all("GLOBAL_POSITION_INT"))
    assert top < GROUND_NOISE_M, f"climbed to {top:.1f} m (arm ACK {arm.result}, {texts})"
    ess = {m.landed_state for m in rec.all("EXTENDED_SYS_STATE")}
    assert ess == {mavlink.MAV_LANDED_STATE_ON_GROUND}, ess
