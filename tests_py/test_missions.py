"""Mission upload, download and clear through MAVSDK's Mission plugin and through pymavlink's
legacy and INT messages (docs/protocol.md, "Missions, fences, rally")."""

import math
import time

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
    wait_for,
)


def _mavsdk_items(home):
    from mavsdk.plugins.mission import MissionItem

    lat0, lon0, _ = home
    pts = [offset_deg(lat0, lon0, n, e) for n, e in ((60, 0), (120, 80), (60, 160), (0, 80), (10, 10))]
    specs = [  # (speed, fly_through, acceptance radius, loiter)
        (5.0, False, 1.0, None),
        (7.5, True, 3.0, None),
        (4.0, False, 2.0, 3.0),
        (9.0, True, 4.0, None),
        (3.0, False, 1.5, None),
    ]
    items = []
    for (lat, lon), (speed, fly, acc, loiter) in zip(pts, specs):
        items.append(MissionItem(
            latitude_deg=lat, longitude_deg=lon, relative_altitude_m=25.0, speed_m_s=speed,
            is_fly_through=fly, acceptance_radius_m=acc, loiter_time_s=loiter,
            camera_action=MissionItem.CameraAction.NONE,
            vehicle_action=MissionItem.VehicleAction.NONE,
        ))
    return items


def _assert_mavsdk_items_equal(sent, got):
    assert len(got) == len(sent), f"downloaded {len(got)} MissionItems, uploaded {len(sent)}"
    for i, (s, g) in enumerate(zip(sent, got)):
        w = f"MissionItem {i}"
        assert g.latitude_deg == pytest.approx(s.latitude_deg, abs=2e-7), w
        assert g.longitude_deg == pytest.approx(s.longitude_deg, abs=2e-7), w
        assert g.relative_altitude_m == pytest.approx(s.relative_altitude_m, abs=1e-3), w
        assert g.speed_m_s == pytest.approx(s.speed_m_s, abs=1e-3), f"{w}: speed {g.speed_m_s}"
        assert g.is_fly_through == s.is_fly_through, w
        assert g.acceptance_radius_m == pytest.approx(s.acceptance_radius_m, abs=1e-3), w
        assert g.vehicle_action == s.vehicle_action, w
        if not math.isnan(s.loiter_time_s):
            assert g.loiter_time_s == pytest.approx(s.loiter_time_s, abs=1e-3), w


def test_mavsdk_mission_upload_download_clear(vehicle, drone):
    from mavsdk.plugins.mission import Mission, MissionError, MissionPlan, MissionResult

    home = home_of(vehicle)
    items = _mavsdk_items(home)
    mission = Mission(drone)
    bounded(mission.upload_mission, MissionPlan(items), timeout_s=30, what="upload_mission")
    plan = bounded(mission.download_mission, timeout_s=30, what="download_mission")
    _assert_mavsdk_items_equal(items, plan.mission_items)

    # What the vehicle stored, item by item, as another client sees it: MAVSDK's expansion
    # (NAV_WAYPOINT, DO_CHANGE_SPEED per item, NAV_DELAY after the loiter item).
    count, raw = download_mission(vehicle.gcs, vehicle)
    cmds = [m.command for m in raw]
    wp, spd, delay = (mavlink.MAV_CMD_NAV_WAYPOINT, mavlink.MAV_CMD_DO_CHANGE_SPEED,
                      mavlink.MAV_CMD_NAV_DELAY)
    assert cmds == [wp, spd, wp, spd, wp, spd, delay, wp, spd, wp, spd], cmds
    assert [m.seq for m in raw] == list(range(count.count))
    assert raw[1].param2 == pytest.approx(5.0) and raw[6].param1 == pytest.approx(3.0)

    bounded(mission.clear_mission, timeout_s=15, what="clear_mission")
    count, raw = download_mission(vehicle.gcs, vehicle)
    assert count.count == 0, f"MISSION_COUNT {count.count} after MAVSDK clear_mission"
    try:
        plan = bounded(mission.download_mission, timeout_s=30, what="download_mission (empty)")
        assert plan.mission_items == []
    except MissionError as e:  # MAVSDK reports an empty mission either way
        assert e.result == MissionResult.NO_MISSION_AVAILABLE, str(e)


def test_mavsdk_mission_with_takeoff_and_land_is_accepted(vehicle, drone):
    """MAVSDK's extra items (takeoff, the NAV_WAYPOINT before NAV_LAND, NAV_LAND, RTL) are
    accepted and stored, as PX4 stores them."""
    from mavsdk.plugins.mission import Mission, MissionItem, MissionPlan

    home = home_of(vehicle)
    lat0, lon0, _ = home
    a, b = offset_deg(lat0, lon0, 80, 40), offset_deg(lat0, lon0, 150, -30)
    items = [
        MissionItem(latitude_deg=lat0, longitude_deg=lon0, relative_altitude_m=15.0,
                    speed_m_s=6.0, vehicle_action=MissionItem.VehicleAction.TAKEOFF),
        MissionItem(latitude_deg=a[0], longitude_deg=a[1], relative_altitude_m=15.0,
                    speed_m_s=8.0, is_fly_through=True),
        MissionItem(latitude_deg=b[0], longitude_deg=b[1], relative_altitude_m=15.0,
                    speed_m_s=4.0, vehicle_action=MissionItem.VehicleAction.LAND),
    ]
    mission = Mission(drone)
    mission.set_return_to_launch_after_mission(True)
    bounded(mission.upload_mission, MissionPlan(items), timeout_s=30, what="upload_mission")
    _, raw = download_mission(vehicle.gcs, vehicle)
    cmds = [m.command for m in raw]
    assert cmds[0] == mavlink.MAV_CMD_NAV_TAKEOFF, cmds
    assert mavlink.MAV_CMD_NAV_LAND in cmds, cmds
    assert cmds[-1] == mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH, cmds
    for m in raw:
        assert m.mission_type == 0


@pytest.mark.parametrize("nack_int", [False, True], ids=["any_request", "nack_request_int"])
def test_pymavlink_legacy_upload_download(vehicle, nack_int):
    """Legacy script: MISSION_COUNT, answer every request with MISSION_ITEM (float lat/lon);
    with nack_int, refuse MISSION_REQUEST_INT like MAVSDK refuses legacy requests, so the vehicle
    must fall back to MISSION_REQUEST. Then download with MISSION_REQUEST_LIST/MISSION_REQUEST."""
    conn = vehicle.gcs
    items = sample_mission(home_of(vehicle))
    ack, requests = upload_mission(conn, vehicle, items, legacy=True, nack_int=nack_int)
    assert ack.type == mavlink.MAV_MISSION_ACCEPTED, f"MISSION_ACK type {ack.type}; requests {requests}"
    assert ack.mission_type == 0
    answered = [r for r in requests if not (nack_int and r[0] == "MISSION_REQUEST_INT")]
    assert sorted({r[1] for r in answered}) == list(range(len(items))), requests
    if nack_int:
        assert any(r[0] == "MISSION_REQUEST" for r in requests), (
            f"no fallback to MISSION_REQUEST after UNSUPPORTED: {requests}")
    count, got = download_mission(conn, vehicle, legacy=True)
    assert count.count == len(items)
    assert_items_equal(items, got, legacy=True)


def test_pymavlink_int_upload_download_and_clear(vehicle):
    conn = vehicle.gcs
    items = sample_mission(home_of(vehicle))
    ack, requests = upload_mission(conn, vehicle, items)
    assert ack.type == mavlink.MAV_MISSION_ACCEPTED, f"MISSION_ACK type {ack.type}"
    assert all(r[0] == "MISSION_REQUEST_INT" for r in requests), requests
    _, got = download_mission(conn, vehicle)
    assert_items_equal(items, got, legacy=False)

    conn.mav.mission_clear_all_send(vehicle.sysid, 0, 0)
    ack = wait_for(conn, "MISSION_ACK", 2.0, src_system=vehicle.sysid, what="clear ack")
    assert ack.type == mavlink.MAV_MISSION_ACCEPTED and ack.mission_type == 0, ack.to_dict()
    count, _ = download_mission(conn, vehicle)
    assert count.count == 0


def test_rally_is_empty_and_refused(vehicle):
    conn = vehicle.gcs
    count, _ = download_mission(conn, vehicle, mission_type=mavlink.MAV_MISSION_TYPE_RALLY)
    assert count.count == 0 and count.mission_type == mavlink.MAV_MISSION_TYPE_RALLY
    conn.mav.mission_count_send(vehicle.sysid, 0, 1, mavlink.MAV_MISSION_TYPE_RALLY)
    ack = wait_for(conn, "MISSION_ACK", 2.0, src_system=vehicle.sysid, what="rally upload refusal")
    assert ack.type != mavlink.MAV_MISSION_ACCEPTED, ack.to_dict()
    assert ack.mission_type == mavlink.MAV_MISSION_TYPE_RALLY, ack.to_dict()


def test_failed_upload_keeps_previous_mission(vehicle_factory):
    """An upload abandoned half-way leaves the stored mission untouched (atomic uploads).
    At --speedup 10 so the 5 s (simulated) protocol timeout passes quickly."""
    vehicle = vehicle_factory(speedup=10)
    conn = vehicle.gcs
    items = sample_mission(home_of(vehicle))
    ack, _ = upload_mission(conn, vehicle, items)
    assert ack.type == mavlink.MAV_MISSION_ACCEPTED
    # Start a second upload of 4 items, answer only the first request, then go silent.
    conn.mav.mission_count_send(vehicle.sysid, 0, 4, 0)
    req = wait_for(conn, ["MISSION_REQUEST_INT", "MISSION_REQUEST"], 2.0, src_system=vehicle.sysid)
    assert req.seq == 0
    conn.mav.mission_item_int_send(vehicle.sysid, 0, 0, 3, 16, 1, 1, 0, 0, 0, 0,
                                   int(items[2].lat_deg * 1e7), int(items[2].lon_deg * 1e7), 5.0, 0)
    # Let the protocol time out (5 s of simulated time); the vehicle may or may not NACK.
    time.sleep(vehicle.wall_s(5.0, slack_s=1.5))
    _, got = download_mission(conn, vehicle)
    assert_items_equal(items, got, legacy=False)
