"""Flight state as the vehicle reports it: PX4 modes in HEARTBEAT.custom_mode, armed, mission
state, home; and the --speedup flight tests run at."""

from __future__ import annotations

import os

from .link import command_long, mavlink, wait_for
from .process import Vehicle

# Flight tests run at this --speedup unless HEXPILOT_TEST_SPEEDUP says otherwise (>= 10).
FLIGHT_SPEEDUP = float(os.environ.get("HEXPILOT_TEST_SPEEDUP", "20"))

# PX4's custom_mode: main mode in bits 16-23, sub mode in bits 24-31 (see px4_mode; the AUTO
# sub modes are listed under DO_SET_MODE in docs/protocol.md). Main mode -> allowed sub modes.
PX4_MODES = {
    1: {0},  # Manual
    2: {0},  # Altctl
    3: {0},  # Posctl
    4: {1, 2, 3, 4, 5, 6, 7, 8, 9},  # Auto.*
    5: {0},  # Acro
    6: {0},  # Offboard
    7: {0},  # Stabilized
    8: {0},  # Rattitude
}
PX4_MISSION_MODE = 0x04040000
PX4_HOLD_MODE = 0x03040000

# MISSION_CURRENT.mission_state
MISSION_STATE_ACTIVE = 3
MISSION_STATE_COMPLETE = 5


def px4_mode(custom_mode: int) -> tuple[int, int]:
    """Split a PX4 custom_mode into (main_mode, sub_mode)."""
    return (custom_mode >> 16) & 0xFF, (custom_mode >> 24) & 0xFF


def px4_custom_mode_of(hb) -> int:
    return int(hb.custom_mode)


def is_armed(hb) -> bool:
    return bool(hb.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)


def home_of(vehicle: Vehicle, conn=None, timeout_s: float = 3.0) -> tuple[float, float, float]:
    """(lat_deg, lon_deg, alt_amsl_m) of the vehicle's HOME_POSITION, asked for with
    REQUEST_MESSAGE(242) on the GCS link."""
    conn = conn or vehicle.gcs
    command_long(conn, vehicle.sysid, mavlink.MAV_CMD_REQUEST_MESSAGE,
                 (mavlink.MAVLINK_MSG_ID_HOME_POSITION,))
    m = wait_for(conn, "HOME_POSITION", timeout_s, src_system=vehicle.sysid, what="HOME_POSITION")
    return m.latitude / 1e7, m.longitude / 1e7, m.altitude / 1e3
