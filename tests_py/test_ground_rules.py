"""The ground rules over real UDP (docs/protocol.md, "Missions, fences, rally" and "Flying"):
a waypoint at ground level is refused at upload naming its item; a vehicle armed on the ground
and left alone disarms after COM_DISARM_PRFLT; Land selected on the ground disarms after
COM_DISARM_LAND; MAVSDK's mission progress reaches total/total on a mission ending in a Return
item."""
import threading

import hexpilot_test as ht
from hexpilot_test import (
    Item, Recorder, command_ack, command_long, home_of, is_armed, mavlink, offset_deg,
    send_gcs_heartbeat, statustexts, upload_mission, wait_for,
)

NAN = float("nan")
REL = mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT


def wait_disarmed(vehicle, timeout_s):
    return wait_for(vehicle.gcs, "HEARTBEAT", timeout_s, src_system=vehicle.sysid,
                    predicate=lambda hb: not is_armed(hb), what="disarmed HEARTBEAT")


def arm(vehicle):
    send_gcs_heartbeat(vehicle.gcs)
    command_long(vehicle.gcs, vehicle.sysid, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, (1,) + (0,) * 6)
    ack = command_ack(vehicle.gcs, vehicle, mavlink.MAV_CMD_COMPONENT_ARM_DISARM)
    assert ack.result == mavlink.MAV_RESULT_ACCEPTED, ack


def test_a_ground_level_waypoint_is_refused_at_upload_with_its_item_number(vehicle):
    lat, lon, _ = home_of(vehicle)
    a, b = offset_deg(lat, lon, 100, 0), offset_deg(lat, lon, 100, 100)
    items = [
        Item(mavlink.MAV_CMD_NAV_TAKEOFF, REL, (0, 0, 0, NAN), lat, lon, 20.0),
        Item(mavlink.MAV_CMD_NAV_WAYPOINT, REL, (0, 0, 0, NAN), *a, 20.0),
        Item(mavlink.MAV_CMD_NAV_WAYPOINT, REL, (0, 0, 0, NAN), *b, 0.0),
    ]
    # STATUSTEXT goes to every ground station: read it on a second one.
    other = ht.udpout_connection(vehicle.api_bind_port)
    try:
        send_gcs_heartbeat(other)
        rec = Recorder(other, vehicle.sysid)
        rec.wait_for("HEARTBEAT", 5.0, what="on the second link")
        ack, _ = upload_mission(vehicle.gcs, vehicle, items)
        assert ack.type == mavlink.MAV_MISSION_INVALID_PARAM7, ack
        rec.run_for(1.0)
        texts = statustexts(rec)
    finally:
        other.close()
    want = "mission item 2: altitude 0.0 m above home is below 1 m"
    assert any(t.startswith(want) for t in texts), texts


def test_armed_on_the_ground_and_left_alone_disarms_after_com_disarm_prflt(vehicle_factory):
    vehicle = vehicle_factory(speedup=4.0)
    arm(vehicle)
    hb = wait_disarmed(vehicle, vehicle.wall_s(10.0 + 5.0, slack_s=3.0))
    assert not is_armed(hb)


def test_land_on_the_ground_disarms_after_com_disarm_land(vehicle_factory):
    vehicle = vehicle_factory(speedup=4.0)
    arm(vehicle)
    command_long(vehicle.gcs, vehicle.sysid, mavlink.MAV_CMD_DO_SET_MODE, (1, 4, 6, 0, 0, 0, 0))
    ack = command_ack(vehicle.gcs, vehicle, mavlink.MAV_CMD_DO_SET_MODE)
    assert ack.result == mavlink.MAV_RESULT_ACCEPTED, ack
    # COM_DISARM_LAND is 2 s, well before COM_DISARM_PRFLT's 10 s.
    wait_disarmed(vehicle, vehicle.wall_s(2.0 + 3.0, slack_s=1.0))


def test_mavsdk_mission_progress_reaches_total_with_a_return_item(flight_vehicle, mavsdk_factory):
    from mavsdk.plugins.action import Action
    from mavsdk.plugins.mission import Mission, MissionPlan
    from mavsdk.plugins.telemetry import Telemetry

    home = home_of(flight_vehicle)
    system = mavsdk_factory(ht.mavsdk_udpin_url(flight_vehicle)).first_autopilot(timeout_s=10.0)
    telemetry, action, mission = Telemetry(system), Action(system), Mission(system)
    ht.wait_until(telemetry.health_all_ok, 10.0, "MAVSDK health_all_ok")
    progress, lock = [], threading.Lock()

    def on_progress(p, _ud=None):
        with lock:
            progress.append((p.current, p.total))

    mission.subscribe_mission_progress(on_progress)
    mission.set_return_to_launch_after_mission(True)  # appends NAV_RETURN_TO_LAUNCH
    items = ht.mavsdk_mission_items(home, [ht.Wp(150, 0, 30), ht.Wp(150, 150, 30)])
    ht.bounded(mission.upload_mission, MissionPlan(items), timeout_s=30, what="upload_mission")
    ht.bounded(action.arm, timeout_s=10, what="arm")
    ht.bounded(mission.start_mission, timeout_s=10, what="start_mission")
    ht.wait_until(telemetry.in_air, flight_vehicle.wall_s(60.0, slack_s=10.0), "in the air")
    ht.wait_landed_disarmed(telemetry, flight_vehicle.wall_s(600.0, slack_s=10.0))
    ht.wait_until(lambda: progress and progress[-1][0] == progress[-1][1], 5.0,
                  f"progress current == total; seen {progress[-5:]}")
    assert mission.is_mission_finished()
