"""Hostile and loaded conditions over real UDP (docs/protocol.md: rate floor and budget, peers,
planning while connected):

- a peer flooding 1 us SET_MESSAGE_INTERVALs and 65535 Hz REQUEST_DATA_STREAMs cannot livelock
  the vehicle: heartbeats on both links keep gaps of at most 1.2 s, RSS stays under 50 MB and
  SIGTERM ends the process within 3 s;
- a plan that takes seconds (a goal 25 km away sealed off by zones) runs off the event loop:
  the arm command is answered IN_PROGRESS, heartbeats keep coming on both links, the final
  answer follows;
- a spoofed HEARTBEAT (the ground station's sysid/compid from another source port) does not
  divert the retries of an upload the real ground station started.
"""

from __future__ import annotations

import signal
import socket
import sys
import threading
import time
from pathlib import Path

from pymavlink.dialects.v20 import common as mav2

from hexpilot_test import (
    Item,
    mavlink,
    offset_deg,
    read_param,
    udpout_connection,
    upload_mission,
    wait_for,
)
from hexpilot_test.state import home_of

sys.path.insert(0, str(Path(__file__).resolve().parent / "fuzz"))

import soak  # noqa: E402

MAX_GAP_S = 1.2
PX4_MISSION_MODE = (4 << 16) | (4 << 24)


def _watch_both(vehicle):
    """Heartbeat watches on the GCS socket and on a socket at the API link's remote port."""
    api = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    api.bind(("127.0.0.1", vehicle.api_remote_port))
    watches = [soak.HeartbeatWatch(vehicle.gcs.port, vehicle.sysid, "gcs"),
               soak.HeartbeatWatch(api, vehicle.sysid, "api")]
    for w in watches:
        w.start()
    return watches, api


def _set_param(vehicle, name: str, value: float) -> None:
    conn = vehicle.gcs
    conn.mav.param_set_send(vehicle.sysid, 1, name.encode(), value, mavlink.MAV_PARAM_TYPE_REAL32)
    wait_for(conn, "PARAM_VALUE", 3.0,
             lambda m: m.param_id == name and abs(m.param_value - value) < 1e-3,
             what=f"{name} echoed as {value}")


def test_interval_flood_does_not_livelock(vehicle_factory):
    vehicle = vehicle_factory()
    watches, api = _watch_both(vehicle)
    rss = soak.RssSampler(vehicle.proc.pid)
    rss.start()
    stop = threading.Event()
    flood = threading.Thread(target=soak.interval_flood, args=(vehicle, stop), daemon=True)
    flood.start()
    try:
        time.sleep(8.0)
        for w in watches:
            w.stop()
        assert vehicle.running(), vehicle.stderr_text()[-2000:]
        gaps = {w.name: round(w.max_gap_s, 3) for w in watches}
        counts = {w.name: w.heartbeats for w in watches}
        assert all(g <= MAX_GAP_S for g in gaps.values()), f"heartbeat gaps {gaps}, {counts}"
        assert all(n >= 6 for n in counts.values()), f"heartbeats in 8 s: {counts}"
        # SIGTERM while the flood goes on.
        t0 = time.monotonic()
        vehicle.proc.send_signal(signal.SIGTERM)
        rc = vehicle.proc.wait(timeout=10)
        took = time.monotonic() - t0
        assert rc == 0, f"exit code {rc}: {vehicle.stderr_text()[-2000:]}"
        assert took <= 3.0, f"SIGTERM took {took:.2f} s"
    finally:
        stop.set()
        flood.join(timeout=2)
        rss.stop()
        api.close()
    assert rss.peak_kb / 1024 < 50.0, f"peak RSS {rss.peak_kb / 1024:.1f} MB"


def _sealed_goal_fence(home, goal_n: float, goal_e: float) -> list[Item]:
    """Four exclusion walls boxing the goal in (the goal itself is in none of them)."""
    vertex = mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION
    walls = [(200, 400, -400, 400), (-400, -200, -400, 400), (-400, 400, 200, 400),
             (-400, 400, -400, -200)]
    items = []
    for n0, n1, e0, e1 in walls:
        for n, e in ((n0, e0), (n0, e1), (n1, e1), (n1, e0)):
            lat, lon = offset_deg(home[0], home[1], goal_n + n, goal_e + e)
            items.append(Item(vertex, mavlink.MAV_FRAME_GLOBAL, (4.0, 0, 0, 0), lat, lon, 0.0,
                              autocontinue=0))
    return items


def test_a_long_plan_keeps_heartbeats_on_both_links(vehicle_factory):
    vehicle = vehicle_factory()
    conn = vehicle.gcs
    home = home_of(vehicle)
    _set_param(vehicle, "MIS_DIST_1WP", 0.0)
    _set_param(vehicle, "MIS_DIST_WPS", 0.0)
    goal_n, goal_e = 25_000.0, 0.0
    fence = _sealed_goal_fence(home, goal_n, goal_e)
    ack, _ = upload_mission(conn, vehicle, fence, mission_type=mavlink.MAV_MISSION_TYPE_FENCE)
    assert ack.type == mavlink.MAV_MISSION_ACCEPTED, ack.to_dict()
    rel, nan = mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT, float("nan")
    goal = offset_deg(home[0], home[1], goal_n, goal_e)
    items = [Item(mavlink.MAV_CMD_NAV_TAKEOFF, rel, (0, 0, 0, nan), home[0], home[1], 30.0),
             Item(mavlink.MAV_CMD_NAV_WAYPOINT, rel, (0, 2, 0, nan), goal[0], goal[1], 30.0)]
    ack, _ = upload_mission(conn, vehicle, items)
    assert ack.type == mavlink.MAV_MISSION_ACCEPTED, ack.to_dict()

    conn.mav.set_mode_send(vehicle.sysid, mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
                           PX4_MISSION_MODE)
    wait_for(conn, "HEARTBEAT", vehicle.wall_s(3.0), lambda m: m.custom_mode == PX4_MISSION_MODE,
             what="heartbeat in Mission after SET_MODE")
    # A second client sends the command and reads the answers (the watches read the GCS
    # socket and the API socket, nothing else may read those).
    cmd = udpout_connection(vehicle.gcs_bind_port)
    watches, api = _watch_both(vehicle)
    try:
        t0 = time.monotonic()
        cmd.mav.command_long_send(vehicle.sysid, 1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0,
                                   1, 0, 0, 0, 0, 0, 0)
        arm = mavlink.MAV_CMD_COMPONENT_ARM_DISARM
        first = wait_for(cmd, "COMMAND_ACK", 3.0, lambda m: m.command == arm,
                         what="first arm ACK")
        assert first.result == mavlink.MAV_RESULT_IN_PROGRESS, first.to_dict()
        final = wait_for(cmd, "COMMAND_ACK", 90.0,
                         lambda m: m.command == arm and m.result != mavlink.MAV_RESULT_IN_PROGRESS,
                         what="final arm ACK")
        planning_s = time.monotonic() - t0
        print(f"planning took {planning_s:.1f} s; final ACK {final.result}")
        for w in watches:
            w.stop()
    finally:
        for w in watches:
            if not w.stop_flag.is_set():
                w.stop()
        api.close()
    # The goal cannot be reached: the final answer refuses, and the vehicle stays disarmed.
    assert final.result == mavlink.MAV_RESULT_DENIED, final.to_dict()
    hb = wait_for(cmd, "HEARTBEAT", 3.0, src_system=vehicle.sysid,
                  what="heartbeat after the final ACK")
    assert not hb.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED
    cmd.close()
    gaps = {w.name: round(w.max_gap_s, 3) for w in watches}
    assert all(g <= MAX_GAP_S for g in gaps.values()), \
        f"heartbeat gaps {gaps} while planning for {planning_s:.1f} s"
    assert all(w.heartbeats >= int(planning_s) - 1 for w in watches), \
        f"heartbeats {[w.heartbeats for w in watches]} in {planning_s:.1f} s"


def test_a_spoofed_heartbeat_does_not_divert_upload_retries(vehicle_factory):
    vehicle = vehicle_factory()
    conn = vehicle.gcs
    spoof = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    spoof.bind(("127.0.0.1", 0))
    spoof.settimeout(0.05)
    try:
        me = mav2.MAVLink(None, srcSystem=conn.mav.srcSystem, srcComponent=conn.mav.srcComponent)
        hb = mav2.MAVLink_heartbeat_message(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID,
                                            0, 0, mavlink.MAV_STATE_ACTIVE, 3).pack(me)
        # The real ground station starts an upload and then stays silent: the vehicle retries.
        conn.mav.mission_count_send(vehicle.sysid, 1, 2, 0)
        wait_for(conn, "MISSION_REQUEST_INT", 3.0, lambda m: m.seq == 0, what="first request")
        requests_gcs, requests_spoof = 0, 0
        end = time.monotonic() + 2.0
        while time.monotonic() < end:
            spoof.sendto(hb, ("127.0.0.1", vehicle.gcs_bind_port))
            m = conn.recv_match(type=["MISSION_REQUEST_INT", "MISSION_REQUEST"], blocking=True,
                                timeout=0.05)
            if m is not None and m.get_srcSystem() == vehicle.sysid:
                requests_gcs += 1
            try:
                data = spoof.recv(4096)
            except (socket.timeout, BlockingIOError):
                continue
            if len(data) >= 10 and data[0] == 0xFD:
                msgid = data[7] | data[8] << 8 | data[9] << 16
                if msgid in (40, 51):  # MISSION_REQUEST, MISSION_REQUEST_INT
                    requests_spoof += 1
        assert requests_spoof == 0, f"{requests_spoof} retries went to the spoofer"
        assert requests_gcs >= 2, f"the ground station saw {requests_gcs} retries in 2 s"
        # The real ground station can still finish a transfer.
        home = home_of(vehicle)
        rel, nan = mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT, float("nan")
        items = [Item(mavlink.MAV_CMD_NAV_TAKEOFF, rel, (0, 0, 0, nan), home[0], home[1], 20.0)]
        ack, _ = upload_mission(conn, vehicle, items)
        assert ack.type == mavlink.MAV_MISSION_ACCEPTED, ack.to_dict()
        assert read_param(conn, vehicle, "MIS_ITEMS_MAX") is not None
    finally:
        spoof.close()
