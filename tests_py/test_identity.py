"""Heartbeat identity and the basic request/command answers (docs/protocol.md, "Links and ports" and
"Commands")."""

import statistics
import struct
import time

import pytest

from hexpilot_test import (
    PX4_MODES,
    collect,
    command_ack,
    command_long,
    drain,
    mavlink,
    px4_mode,
    udpout_connection,
    wait_for,
)

NAN = float("nan")


def test_heartbeat_identity(vehicle):
    hb = wait_for(vehicle.gcs, "HEARTBEAT", 3.0, src_system=vehicle.sysid, src_component=1,
                  what="vehicle heartbeat")
    assert hb.get_srcSystem() == 1 + vehicle.instance
    assert hb.get_srcComponent() == 1
    assert hb.autopilot == mavlink.MAV_AUTOPILOT_PX4 == 12
    assert hb.type == mavlink.MAV_TYPE_HELICOPTER == 4
    assert hb.base_mode & mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, f"base_mode {hb.base_mode:#x}"
    assert not hb.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED, "armed at boot"
    main, sub = px4_mode(hb.custom_mode)
    assert main in PX4_MODES and sub in PX4_MODES[main], (
        f"custom_mode {hb.custom_mode:#010x} is not a PX4 mode (main {main}, sub {sub})"
    )
    assert hb.system_status == mavlink.MAV_STATE_STANDBY, f"system_status {hb.system_status}"
    # MAVLink 2 on the wire: the frame starts with magic 0xFD.
    assert hb.get_msgbuf()[0] == 0xFD, f"HEARTBEAT frame magic {hb.get_msgbuf()[0]:#x}"


def test_heartbeat_rate_is_1hz(vehicle):
    hbs = collect(vehicle.gcs, "HEARTBEAT", 5.5, src_system=vehicle.sysid)
    ours = [m for m in hbs if m.get_srcComponent() == 1]
    assert 4 <= len(ours) <= 7, f"{len(ours)} heartbeats from compid 1 in 5.5 s"
    gaps = [b._wall - a._wall for a, b in zip(ours, ours[1:])]
    med = statistics.median(gaps)
    assert 0.8 <= med <= 1.2, f"median heartbeat interval {med:.3f} s (gaps {gaps})"
    # Any other component heartbeating must not look like an autopilot (MAVSDK takes compid 1 with a
    # non-zero sysid for one).
    for m in hbs:
        if m.get_srcComponent() != 1:
            assert m.autopilot == mavlink.MAV_AUTOPILOT_INVALID and m.base_mode == 0, m.to_dict()


@pytest.mark.parametrize("target_component", [0, 1])
def test_autopilot_version_via_request_message(vehicle, target_component):
    conn = vehicle.gcs
    drain(conn)
    command_long(conn, vehicle.sysid, mavlink.MAV_CMD_REQUEST_MESSAGE,
                 (mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION, NAN, NAN, NAN, NAN, NAN, NAN),
                 target_component=target_component)
    ack = command_ack(conn, vehicle, mavlink.MAV_CMD_REQUEST_MESSAGE)
    assert ack.get_srcComponent() == 1
    assert ack.result == mavlink.MAV_RESULT_ACCEPTED, f"result {ack.result}"
    # Addressed back to the sender (pymavlink: 255/0).
    assert (ack.target_system, ack.target_component) == (255, 0), ack.to_dict()
    av = wait_for(conn, "AUTOPILOT_VERSION", 2.0, src_system=vehicle.sysid, src_component=1)
    need = {
        "MISSION_INT": mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_INT,
        "COMMAND_INT": mavlink.MAV_PROTOCOL_CAPABILITY_COMMAND_INT,
        "MAVLINK2": mavlink.MAV_PROTOCOL_CAPABILITY_MAVLINK2,
        "MISSION_FENCE": mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_FENCE,
        "PARAM_ENCODE_BYTEWISE": mavlink.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE,
    }
    missing = [n for n, bit in need.items() if not av.capabilities & bit]
    assert not missing, f"capabilities {av.capabilities:#x} lack {missing}"
    assert not av.capabilities & mavlink.MAV_PROTOCOL_CAPABILITY_FTP, "FTP advertised"
    major, minor = (av.flight_sw_version >> 24) & 0xFF, (av.flight_sw_version >> 16) & 0xFF
    assert (major, minor) >= (1, 0), f"flight_sw_version {av.flight_sw_version:#010x}"


def test_autopilot_version_via_legacy_command_520(vehicle):
    conn = vehicle.gcs
    command_long(conn, vehicle.sysid, mavlink.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES, (1,))
    ack = command_ack(conn, vehicle, mavlink.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES)
    assert ack.result == mavlink.MAV_RESULT_ACCEPTED
    av = wait_for(conn, "AUTOPILOT_VERSION", 2.0, src_system=vehicle.sysid, src_component=1)
    assert av.capabilities & mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_INT


def _raw_v2(m) -> tuple[int, int, bytes]:
    """(sysid, compid, zero-extended payload) of a frame pymavlink could not decode."""
    buf = bytes(m.data)
    assert buf[0] == 0xFD, f"not a MAVLink 2 frame (magic {buf[0]:#x})"
    mlen, sysid, compid = buf[1], buf[5], buf[6]
    return sysid, compid, buf[10:10 + mlen]


def test_protocol_version_answered(vehicle):
    """PROTOCOL_VERSION (300), as a MAVLink 2 frame. pymavlink 2.4.50's dialects lack this
    message, so it arrives as UNKNOWN_300 and is decoded here (version, min, max: uint16)."""
    conn = vehicle.gcs
    command_long(conn, vehicle.sysid, mavlink.MAV_CMD_REQUEST_MESSAGE, (300,))
    ack = command_ack(conn, vehicle, mavlink.MAV_CMD_REQUEST_MESSAGE)
    assert ack.result == mavlink.MAV_RESULT_ACCEPTED, f"result {ack.result}"
    m = wait_for(conn, "UNKNOWN_300", 2.0, what="PROTOCOL_VERSION")
    sysid, compid, payload = _raw_v2(m)
    assert (sysid, compid) == (vehicle.sysid, 1)
    version, min_v, max_v = struct.unpack("<HHH", (payload + bytes(22))[:6])
    assert version == 200, f"PROTOCOL_VERSION.version {version}"
    assert min_v <= 200 <= max_v, f"min_version {min_v}, max_version {max_v}"


def test_protocol_version_via_legacy_command_519(vehicle):
    conn = vehicle.gcs
    command_long(conn, vehicle.sysid, 519, (1,))  # MAV_CMD_REQUEST_PROTOCOL_VERSION
    ack = command_ack(conn, vehicle, 519)
    assert ack.result == mavlink.MAV_RESULT_ACCEPTED, f"result {ack.result}"
    m = wait_for(conn, "UNKNOWN_300", 2.0, what="PROTOCOL_VERSION")
    assert _raw_v2(m)[:2] == (vehicle.sysid, 1)


def test_unknown_command_unsupported_quickly(vehicle):
    conn = vehicle.gcs
    drain(conn)
    unknown = 39999  # not a MAV_CMD in common.xml
    t0 = time.monotonic()
    command_long(conn, vehicle.sysid, unknown, (1, 2, 3, 4, 5, 6, 7))
    ack = command_ack(conn, vehicle, unknown, timeout_s=2.0)
    elapsed = time.monotonic() - t0
    assert ack.result == mavlink.MAV_RESULT_UNSUPPORTED, f"result {ack.result}"
    assert ack.get_srcComponent() == 1
    # At once, not after some internal timeout: MAVSDK re-sends after 0.5 s and gives up after
    # ~2 s. The bound leaves room for a loaded 2-core machine.
    assert elapsed < 1.0, f"UNSUPPORTED came after {elapsed:.3f} s"


def test_unknown_request_message_unsupported(vehicle):
    conn = vehicle.gcs
    command_long(conn, vehicle.sysid, mavlink.MAV_CMD_REQUEST_MESSAGE,
                 (397,))  # COMPONENT_METADATA
    ack = command_ack(conn, vehicle, mavlink.MAV_CMD_REQUEST_MESSAGE)
    assert ack.result == mavlink.MAV_RESULT_UNSUPPORTED, f"result {ack.result}"


def test_command_for_other_system_is_ignored(vehicle):
    conn = vehicle.gcs
    drain(conn)
    other = vehicle.sysid + 100
    command_long(conn, other, 39999)
    acks = [m for m in collect(conn, "COMMAND_ACK", 1.0) if m.command == 39999]
    assert not acks, f"vehicle acked a command addressed to system {other}: {acks[0].to_dict()}"


def test_answers_a_client_that_speaks_first(vehicle):
    """pymavlink udpout to the bound GCS port, heartbeat first: the vehicle replies to it."""
    out = udpout_connection(vehicle.gcs_bind_port, source_system=254, source_component=190)
    try:
        hb = wait_for(out, "HEARTBEAT", 3.0, src_system=vehicle.sysid, src_component=1)
        assert hb.autopilot == mavlink.MAV_AUTOPILOT_PX4
        command_long(out, vehicle.sysid, mavlink.MAV_CMD_REQUEST_MESSAGE,
                     (mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION,), target_component=1)
        ack = command_ack(out, vehicle, mavlink.MAV_CMD_REQUEST_MESSAGE)
        assert ack.result == mavlink.MAV_RESULT_ACCEPTED
        assert (ack.target_system, ack.target_component) == (254, 190), ack.to_dict()
        # The default GCS remote keeps being served too (several ground stations at once).
        wait_for(vehicle.gcs, "HEARTBEAT", 3.0, src_system=vehicle.sysid)
    finally:
        out.close()
