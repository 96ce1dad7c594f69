"""Telemetry streams per link and their control (docs/protocol.md, "Streams")."""

import pytest

from hexpilot_test import (
    collect,
    command_ack,
    command_long,
    mavlink,
    mavutil,
    wait_for,
)

STREAMED = ["HEARTBEAT", "SYS_STATUS", "EXTENDED_SYS_STATE", "GPS_RAW_INT", "HOME_POSITION",
            "GLOBAL_POSITION_INT", "ATTITUDE", "ATTITUDE_QUATERNION", "LOCAL_POSITION_NED",
            "VFR_HUD", "BATTERY_STATUS", "MISSION_CURRENT"]
HEALTH_BITS = 0x1000002F  # gyro, accel, mag, baro, GPS, pre-arm check: what MAVSDK health needs


def _by_type(msgs):
    out = {}
    for m in msgs:
        out.setdefault(m.get_type(), []).append(m)
    return out


def test_gcs_link_streams(vehicle):
    msgs = _by_type(collect(vehicle.gcs, STREAMED, 4.5, src_system=vehicle.sysid))
    missing = [t for t in STREAMED if t not in msgs]
    assert not missing, f"not streamed on the GCS link within 4.5 s: {missing}"
    ss = msgs["SYS_STATUS"][-1]
    for field in ("onboard_control_sensors_present", "onboard_control_sensors_enabled",
                  "onboard_control_sensors_health"):
        v = getattr(ss, field)
        assert v & HEALTH_BITS == HEALTH_BITS, f"SYS_STATUS.{field} {v:#x} lacks {HEALTH_BITS:#x}"
    gps = msgs["GPS_RAW_INT"][-1]
    assert 3 <= gps.fix_type <= 6, f"GPS fix_type {gps.fix_type}"
    assert gps.satellites_visible >= 6
    ess = msgs["EXTENDED_SYS_STATE"][-1]
    assert ess.landed_state == mavlink.MAV_LANDED_STATE_ON_GROUND, ess.to_dict()
    for m in msgs["GLOBAL_POSITION_INT"]:
        assert m.lat != 0 or m.lon != 0, "GLOBAL_POSITION_INT at 0,0"
    home = msgs["HOME_POSITION"][-1]
    gp = msgs["GLOBAL_POSITION_INT"][-1]
    assert abs(home.latitude - gp.lat) < 100 and abs(home.longitude - gp.lon) < 100, (
        "standing vehicle not at home", home.to_dict(), gp.to_dict())
    # Rough default rates (PX4 NORMAL set, docs/protocol.md "Streams"): GLOBAL_POSITION_INT 5-10 Hz.
    n = len(msgs["GLOBAL_POSITION_INT"])
    assert 3 * 4.5 <= n <= 60 * 4.5, f"{n} GLOBAL_POSITION_INT in 4.5 s"


def test_api_link_streams_to_its_remote(vehicle_factory):
    """The API link sends to 127.0.0.1:14540+N by default; a plain udpin there hears it."""
    v = vehicle_factory(start=False)
    api = mavutil.mavlink_connection(f"udpin:127.0.0.1:{v.api_remote_port}", dialect="common")
    try:
        v.start()
        msgs = _by_type(collect(api, STREAMED, 3.0, src_system=v.sysid))
        for t in ("HEARTBEAT", "SYS_STATUS", "GLOBAL_POSITION_INT", "ATTITUDE",
                  "ATTITUDE_QUATERNION", "EXTENDED_SYS_STATE"):
            assert t in msgs, f"{t} not streamed on the API link within 3 s"
        # ONBOARD rates are higher than NORMAL ones (docs/protocol.md "Streams").
        assert len(msgs["ATTITUDE"]) >= 10 * 3.0, f"{len(msgs['ATTITUDE'])} ATTITUDE in 3 s"
    finally:
        api.close()


def test_set_and_get_message_interval_per_link(vehicle_factory):
    v = vehicle_factory(start=False)
    api = mavutil.mavlink_connection(f"udpin:127.0.0.1:{v.api_remote_port}", dialect="common")
    try:
        v.start()
        gpi = mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT
        command_long(v.gcs, v.sysid, mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, (gpi, 1_000_000))
        ack = command_ack(v.gcs, v, mavlink.MAV_CMD_SET_MESSAGE_INTERVAL)
        assert ack.result == mavlink.MAV_RESULT_ACCEPTED, f"result {ack.result}"
        collect(v.gcs, "GLOBAL_POSITION_INT", 0.5)  # let the old schedule go
        n_gcs = len(collect(v.gcs, "GLOBAL_POSITION_INT", 4.0, src_system=v.sysid))
        n_api = len(collect(api, "GLOBAL_POSITION_INT", 2.0, src_system=v.sysid))
        assert 2 <= n_gcs <= 6, f"{n_gcs} GLOBAL_POSITION_INT in 4 s on the GCS link at 1 Hz"
        assert n_api >= 8, f"API link rate changed too: {n_api} GLOBAL_POSITION_INT in 2 s"

        command_long(v.gcs, v.sysid, mavlink.MAV_CMD_GET_MESSAGE_INTERVAL, (gpi,))
        mi = wait_for(v.gcs, "MESSAGE_INTERVAL", 2.0, predicate=lambda m: m.message_id == gpi,
                      src_system=v.sysid)
        assert mi.interval_us == 1_000_000, mi.to_dict()

        # -1 disables the stream on this link only.
        command_long(v.gcs, v.sysid, mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, (gpi, -1))
        assert command_ack(v.gcs, v, mavlink.MAV_CMD_SET_MESSAGE_INTERVAL).result == 0
        collect(v.gcs, "GLOBAL_POSITION_INT", 1.2)
        assert not collect(v.gcs, "GLOBAL_POSITION_INT", 2.5, src_system=v.sysid), "still streaming"
    finally:
        api.close()


@pytest.mark.parametrize("command", [39999, mavlink.MAV_CMD_REQUEST_MESSAGE])
def test_identical_retry_acked_each_time(vehicle, command):
    """MAVSDK re-sends a command byte-identically (confirmation stays 0): ACK every copy."""
    conn = vehicle.gcs
    collect(conn, "COMMAND_ACK", 0.2)
    msg = conn.mav.command_long_encode(vehicle.sysid, 1, command, 0,
                                       mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION, 0, 0, 0, 0, 0, 0)
    buf = msg.pack(conn.mav)
    for _ in range(3):
        conn.write(buf)
    acks = [m for m in collect(conn, "COMMAND_ACK", 1.5, src_system=vehicle.sysid)
            if m.command == command]
    assert len(acks) == 3, f"{len(acks)} ACKs for 3 identical copies of command {command}"
    assert len({a.result for a in acks}) == 1, [a.result for a in acks]
