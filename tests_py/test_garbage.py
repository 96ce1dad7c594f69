"""Bad input never stops the vehicle (docs/protocol.md, "Robustness"): 5,000 garbage datagrams at
the GCS port, then it still heartbeats, answers, and its mission is intact."""

import random
import socket
import struct
import time

from pymavlink.dialects.v20 import common as mav2

from hexpilot_test import (
    assert_items_equal,
    download_mission,
    drain,
    home_of,
    mavlink,
    read_param,
    sample_mission,
    upload_mission,
    wait_for,
)

N_DATAGRAMS = 5000


def _frame(msg, src_system=200, src_component=1) -> bytes:
    m = mav2.MAVLink(None, srcSystem=src_system, srcComponent=src_component)
    return msg.pack(m)


def _garbage(rng: random.Random, sysid: int) -> list[bytes]:
    valid = [
        _frame(mav2.MAVLink_heartbeat_message(6, 8, 0, 0, 4, 3)),
        _frame(mav2.MAVLink_command_long_message(sysid, 1, 512, 0, 148, 0, 0, 0, 0, 0, 0)),
        _frame(mav2.MAVLink_param_request_read_message(sysid, 1, b"MIS_TAKEOFF_ALT", -1)),
        _frame(mav2.MAVLink_mission_request_list_message(sysid, 1, 0)),
    ]
    absurd = [
        # Absurd counts, for every mission type and a bogus one.
        _frame(mav2.MAVLink_mission_count_message(sysid, 1, 65535, 0)),
        _frame(mav2.MAVLink_mission_count_message(sysid, 0, 60000, 1)),
        _frame(mav2.MAVLink_mission_count_message(sysid, 1, 40000, 2)),
        _frame(mav2.MAVLink_mission_count_message(sysid, 1, 1, 255)),
        _frame(mav2.MAVLink_mission_count_message(sysid, 1, 30000, 77)),
        # Items nobody asked for, out of range fields.
        _frame(mav2.MAVLink_mission_item_int_message(sysid, 1, 9999, 3, 16, 0, 1, 0, 0, 0, 0,
                                                     2_000_000_000, -2_000_000_000,
                                                     float("nan"), 0)),
        _frame(mav2.MAVLink_mission_item_message(sysid, 1, 0, 99, 65535, 7, 9, float("inf"), 0, 0,
                                                 0, 1e30, -1e30, 0, 0)),
        _frame(mav2.MAVLink_mission_request_int_message(sysid, 1, 65000, 0)),
        _frame(mav2.MAVLink_mission_set_current_message(sysid, 1, 65000)),
        _frame(mav2.MAVLink_param_set_message(sysid, 1, b"\xff" * 16, float("nan"), 200)),
        _frame(mav2.MAVLink_param_request_read_message(sysid, 1, b"", 32767)),
        _frame(mav2.MAVLink_command_long_message(sysid, 1, 176, 0, *([float("nan")] * 7))),
        _frame(mav2.MAVLink_command_int_message(sysid, 1, 99, 192, 0, 0, float("nan"), 1, 0, 0,
                                                2**31 - 1, -(2**31), float("inf"))),
        _frame(mav2.MAVLink_set_mode_message(sysid, 255, 0xFFFFFFFF)),
        _frame(mav2.MAVLink_request_data_stream_message(sysid, 1, 255, 65535, 7)),
    ]
    out = []
    for i in range(N_DATAGRAMS):
        kind = i % 6
        if kind == 0:  # random bytes
            out.append(rng.randbytes(rng.randint(1, 600)))
        elif kind == 1:  # truncated valid frames
            f = rng.choice(valid + absurd)
            out.append(f[: rng.randint(1, len(f) - 1)])
        elif kind == 2:  # valid-looking frames with a bad CRC
            f = bytearray(rng.choice(valid + absurd))
            f[-1] ^= 0x5A
            f[-2] ^= 0xA5
            out.append(bytes(f))
        elif kind == 3:  # unknown message ids (v2 header, 24-bit id), random payload and CRC
            payload = rng.randbytes(rng.randint(0, 255))
            msgid = rng.choice([0xFFFFFF, 0xABCDE, 60000, 12000, 299])
            hdr = struct.pack("<BBBBBBBHB", 0xFD, len(payload), 0, 0, i & 0xFF, 200, 1,
                              msgid & 0xFFFF, msgid >> 16)
            out.append(hdr + payload + rng.randbytes(2))
        elif kind == 4:  # absurd but well-formed messages
            out.append(rng.choice(absurd))
        else:  # a valid frame glued to junk, several frames in one datagram, a lone magic byte
            out.append(rng.choice([
                rng.choice(valid) + rng.randbytes(rng.randint(1, 40)),
                b"".join(rng.choice(valid + absurd) for _ in range(rng.randint(2, 8))),
                b"\xfd",
                b"\xfe" + rng.randbytes(7),
                b"\xfd\xff" + b"\x00" * 8,
            ]))
    return out


def test_garbage_burst_leaves_vehicle_serving(vehicle):
    conn = vehicle.gcs
    mission = sample_mission(home_of(vehicle))
    ack, _ = upload_mission(conn, vehicle, mission)
    assert ack.type == mavlink.MAV_MISSION_ACCEPTED

    rng = random.Random(20240611)
    datagrams = _garbage(rng, vehicle.sysid)
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        for i, d in enumerate(datagrams):
            s.sendto(d, ("127.0.0.1", vehicle.gcs_bind_port))
            if i % 200 == 199:
                time.sleep(0.005)  # let it breathe a little; still ~5,000 in well under 1 s
    finally:
        s.close()
    assert vehicle.running(), f"vehicle died during the burst:\n{vehicle.stderr_text()[-3000:]}"

    # Any upload the garbage started times out after 5 s of simulated time.
    time.sleep(vehicle.wall_s(5.0, slack_s=1.0))
    assert vehicle.running(), f"vehicle died after the burst:\n{vehicle.stderr_text()[-3000:]}"
    drain(conn)
    hb = wait_for(conn, "HEARTBEAT", 3.0, src_system=vehicle.sysid, src_component=1,
                  what="heartbeat after the burst")
    assert hb.autopilot == mavlink.MAV_AUTOPILOT_PX4
    assert not hb.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED, "garbage armed the vehicle"
    read_param(conn, vehicle, "MIS_TAKEOFF_ALT")
    _, got = download_mission(conn, vehicle)
    assert_items_equal(mission, got, legacy=False)
    assert "panicked" not in vehicle.stderr_text()
