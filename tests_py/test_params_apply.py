"""Parameters apply when set, and an ACK means stored (real pymavlink client over UDP).

- MIS_ITEMS_MAX set at run time refuses the next longer upload with NO_SPACE, no restart.
- With the state directory made unwritable after start (replaced by a regular file, which
  stops writes even as root), an upload gets MISSION_ACK ERROR and a PARAM_SET gets
  PARAM_ERROR with the unchanged value; a STATUSTEXT names the path; nothing changes.
"""

import shutil

import pytest

from hexpilot_test import (
    Item,
    download_mission,
    home_of,
    mavlink,
    offset_deg,
    param_id_str,
    read_param,
    upload_mission,
    wait_for,
)


def line_mission(home, n: int) -> list[Item]:
    lat0, lon0, _ = home
    rel = mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT
    return [Item(mavlink.MAV_CMD_NAV_WAYPOINT, rel, (0, 0, 0, float("nan")),
                 *offset_deg(lat0, lon0, 20.0 * (i + 1), 0.0), 40.0) for i in range(n)]


def set_param(conn, vehicle, name: str, value: float, ptype: int):
    conn.mav.param_set_send(vehicle.sysid, 1, name.encode(), value, ptype)


def int_bytes(v: int) -> float:
    """An INT32 value sent byte-wise in the float field, as PX4 and hexpilot expect."""
    import struct
    return struct.unpack("<f", struct.pack("<i", v))[0]


def test_mis_items_max_applies_without_restart(vehicle):
    conn = vehicle.gcs
    home = home_of(vehicle)
    ack, _ = upload_mission(conn, vehicle, line_mission(home, 10))
    assert ack.type == mavlink.MAV_MISSION_ACCEPTED
    set_param(conn, vehicle, "MIS_ITEMS_MAX", int_bytes(5), mavlink.MAV_PARAM_TYPE_INT32)
    wait_for(conn, "PARAM_VALUE", vehicle.wall_s(2.0, 2.0),
             predicate=lambda m: param_id_str(m) == "MIS_ITEMS_MAX", src_system=vehicle.sysid)
    ack, _ = upload_mission(conn, vehicle, line_mission(home, 10))
    assert ack.type == mavlink.MAV_MISSION_NO_SPACE, ack
    ack, _ = upload_mission(conn, vehicle, line_mission(home, 5))
    assert ack.type == mavlink.MAV_MISSION_ACCEPTED


def statustexts_until(conn, vehicle, needle: str, timeout_s: float) -> str:
    seen = []
    def has(m):
        seen.append(m.text)
        return needle in "".join(seen)
    wait_for(conn, "STATUSTEXT", timeout_s, predicate=has, src_system=vehicle.sysid,
             what=f"STATUSTEXT with {needle!r}")
    return "".join(seen)


def test_unwritable_state_dir_answers_error_and_keeps_state(vehicle):
    conn = vehicle.gcs
    home = home_of(vehicle)
    ack, _ = upload_mission(conn, vehicle, line_mission(home, 3))
    assert ack.type == mavlink.MAV_MISSION_ACCEPTED
    before = read_param(conn, vehicle, "RTL_RETURN_ALT").param_value

    shutil.rmtree(vehicle.state_dir)
    vehicle.state_dir.write_text("not a directory")
    try:
        ack, _ = upload_mission(conn, vehicle, line_mission(home, 4))
        assert ack.type == mavlink.MAV_MISSION_ERROR, ack
        _, got = download_mission(conn, vehicle)
        assert len(got) == 3, "the stored mission is unchanged"

        new = before + 5.0
        set_param(conn, vehicle, "RTL_RETURN_ALT", new, mavlink.MAV_PARAM_TYPE_REAL32)
        err = wait_for(conn, "PARAM_ERROR", vehicle.wall_s(2.0, 2.0),
                       predicate=lambda m: param_id_str(m) == "RTL_RETURN_ALT",
                       src_system=vehicle.sysid)
        assert err.error == mavlink.MAV_PARAM_ERROR_PERMISSION_DENIED
        text = statustexts_until(conn, vehicle, "os error", vehicle.wall_s(2.0, 2.0))
        assert "RTL_RETURN_ALT not stored" in text and str(vehicle.state_dir) in text, text
        assert read_param(conn, vehicle, "RTL_RETURN_ALT").param_value == pytest.approx(before)
    finally:
        vehicle.state_dir.unlink()
        vehicle.state_dir.mkdir()
