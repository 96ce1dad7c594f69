"""Failsafes over real UDP with a pymavlink ground station (docs/protocol.md, "Failsafes").

- Data link loss: the ground station heart-beats (MAV_TYPE_GCS, as pymavlink scripts send it)
  while the vehicle flies a mission, then stops; COM_DL_LOSS_T later NAV_DLL_ACT 2 switches to
  Return (HEARTBEAT custom mode, STATUSTEXT "GCS connection loss: switching to Return") and the
  vehicle lands at home and disarms.
- Battery: a small BAT1_CAPACITY at a speedup; COM_LOW_BAT_ACT 3 returns at BAT_CRIT_THR, the
  vehicle ends landed and disarmed at home, and BATTERY_STATUS / SYS_STATUS report the drain.

Every wait is on state (a HEARTBEAT mode, EXTENDED_SYS_STATE) with budgets in the vehicle's own
simulated time (GLOBAL_POSITION_INT time_boot_ms), so a loaded machine slows the vehicle, not
the test's verdict; the heartbeat period (0.1 s wall) is a small fraction of COM_DL_LOSS_T.
"""

from __future__ import annotations

import struct
import time

from hexpilot_test import (
    AutopilotTester,
    Item,
    distance_m,
    is_armed,
    mavlink,
    offset_deg,
    param_id_str,
    px4_custom_mode_of,
    px4_mode,
    send_gcs_heartbeat,
    statustexts,
)

SPEEDUP = 10.0
RETURN_MODE = (4, 5)  # PX4 AUTO / RTL
NAN = float("nan")


def int_bytes(v: int) -> float:
    """An INT32 value sent byte-wise in the float field, as PX4 and hexpilot expect."""
    return struct.unpack("<f", struct.pack("<i", v))[0]


def set_params(t: AutopilotTester, values: dict[str, tuple[float, int]]) -> None:
    """PARAM_SET each value and wait for its PARAM_VALUE echo (an echo means stored)."""
    for name, (value, ptype) in values.items():
        sent = int_bytes(int(value)) if ptype == mavlink.MAV_PARAM_TYPE_INT32 else value
        t.conn.mav.param_set_send(t.vehicle.sysid, 1, name.encode(), sent, ptype)
        t.wait("PARAM_VALUE", 5.0, lambda m, n=name: param_id_str(m) == n, f"{name} echo")


def out_and_loiter(home, north_m: float, loiter_s: float) -> list[Item]:
    lat0, lon0, _ = home
    rel = mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT
    lat, lon = offset_deg(lat0, lon0, north_m, 0.0)
    return [
        Item(mavlink.MAV_CMD_NAV_TAKEOFF, rel, (0.0, 0.0, 0.0, NAN), lat0, lon0, 40.0),
        Item(mavlink.MAV_CMD_NAV_WAYPOINT, rel, (0.0, 2.0, 0.0, NAN), lat, lon, 40.0),
        Item(mavlink.MAV_CMD_NAV_LOITER_TIME, rel, (loiter_s, 0.0, 0.0, NAN), lat, lon, 40.0),
    ]


def mode_of(hb) -> tuple[int, int]:
    return px4_mode(px4_custom_mode_of(hb)) if hb is not None else (0, 0)


def sim_now_s(rec) -> float:
    """The vehicle's simulated time, s (time_boot_ms of its latest GLOBAL_POSITION_INT)."""
    p = last(rec, "GLOBAL_POSITION_INT")
    return p.time_boot_ms / 1e3 if p is not None else 0.0


def fly_until(t: AutopilotTester, sim_s: float, done, beating: bool, what: str):
    """Pump the recorder until `done(t.rec)` holds, heart-beating every 0.1 s of wall time
    while `beating`; fails once the vehicle's own clock has run `sim_s` simulated seconds (a
    loaded machine slows the vehicle, not the budget), or after a generous wall-clock cap."""
    start_sim = sim_now_s(t.rec)
    cap = time.monotonic() + t.vehicle.wall_s(sim_s) * 6 + 60.0
    last_beat = 0.0
    while time.monotonic() < cap and sim_now_s(t.rec) - start_sim < sim_s:
        if beating and time.monotonic() - last_beat >= 0.1:
            send_gcs_heartbeat(t.conn)
            last_beat = time.monotonic()
        t.rec.pump(0.05)
        if done(t.rec):
            return
    bat, hb = last(t.rec, "BATTERY_STATUS"), last(t.rec, "HEARTBEAT")
    raise AssertionError(
        f"not {what} within {sim_s:.0f} s sim; mode {mode_of(hb)}, battery "
        f"{bat.battery_remaining if bat else None} % {bat.to_dict() if bat else None}; "
        f"at {last(t.rec, 'GLOBAL_POSITION_INT')}; STATUSTEXT {statustexts(t.rec)}")


def last(rec, msg_type: str):
    msgs = rec.all(msg_type)
    return msgs[-1] if msgs else None


def north_of_home_m(rec, home) -> float:
    p = last(rec, "GLOBAL_POSITION_INT")
    if p is None:
        return 0.0
    sign = 1.0 if p.lat / 1e7 >= home[0] else -1.0
    return sign * distance_m(home[0], home[1], p.lat / 1e7, home[1])


def airborne(rec) -> bool:
    p = last(rec, "GLOBAL_POSITION_INT")
    return p is not None and p.relative_alt > 30_000


def landed_disarmed(rec) -> bool:
    ext, hb = last(rec, "EXTENDED_SYS_STATE"), last(rec, "HEARTBEAT")
    return (ext is not None and ext.landed_state == mavlink.MAV_LANDED_STATE_ON_GROUND
            and hb is not None and not is_armed(hb))


def distance_home_m(rec, home) -> float:
    p = last(rec, "GLOBAL_POSITION_INT")
    return distance_m(home[0], home[1], p.lat / 1e7, p.lon / 1e7)


def test_ground_station_silence_returns_home_and_lands(vehicle_factory):
    vehicle = vehicle_factory(speedup=SPEEDUP)
    t = AutopilotTester(vehicle)
    home = t.home()
    t.record()
    i32 = mavlink.MAV_PARAM_TYPE_INT32
    set_params(t, {"NAV_DLL_ACT": (2, i32), "COM_DL_LOSS_T": (30, i32)})
    t.upload(out_and_loiter(home, 150.0, 900.0))
    send_gcs_heartbeat(t.conn)
    t.arm()
    t.start_mission(0, 2)
    # Planning runs beside the simulation: on a loaded machine it takes longer in sim time.
    fly_until(t, 600.0, airborne, True, "airborne (planned and taken off)")
    fly_until(t, 120.0, lambda r: north_of_home_m(r, home) > 140.0, True, "150 m north")
    hb = last(t.rec, "HEARTBEAT")
    assert mode_of(hb) == (4, 4), f"flying the mission with the link: {mode_of(hb)}"

    silent_at_s = sim_now_s(t.rec)
    fly_until(t, 90.0, lambda r: mode_of(last(r, "HEARTBEAT")) == RETURN_MODE, False,
              "in Return after COM_DL_LOSS_T of silence")
    silent_s = sim_now_s(t.rec) - silent_at_s
    assert silent_s > 27.0, f"Return after {silent_s:.0f} s sim of silence, COM_DL_LOSS_T is 30 s"
    texts = statustexts(t.rec)
    assert "GCS connection loss: switching to Return" in texts, texts

    fly_until(t, 240.0, landed_disarmed, False, "landed and disarmed after the Return")
    assert distance_home_m(t.rec, home) < 8.0, f"landed {distance_home_m(t.rec, home):.1f} m from home"


def test_small_battery_returns_at_critical_and_ends_landed_at_home(vehicle_factory):
    vehicle = vehicle_factory(speedup=2 * SPEEDUP)
    t = AutopilotTester(vehicle)
    home = t.home()
    t.record()
    f32 = mavlink.MAV_PARAM_TYPE_REAL32
    set_params(t, {
        "BAT1_CAPACITY": (60000.0, f32),  # about 8 minutes of hover
        "BAT_CRIT_THR": (0.25, f32),
        "BAT_EMERGEN_THR": (0.03, f32),
        "COM_LOW_BAT_ACT": (3, mavlink.MAV_PARAM_TYPE_INT32),
    })
    t.upload(out_and_loiter(home, 150.0, 900.0))
    t.arm()
    t.start_mission(0, 2)
    fly_until(t, 600.0, airborne, False, "airborne (planned and taken off)")
    fly_until(t, 600.0, lambda r: mode_of(last(r, "HEARTBEAT")) == RETURN_MODE, False,
              "in Return at the critical battery level")
    bat = t.wait("BATTERY_STATUS", 5.0,
                 lambda m: m.charge_state >= mavlink.MAV_BATTERY_CHARGE_STATE_CRITICAL,
                 "charge state CRITICAL")
    assert bat.battery_remaining <= 26, bat.to_dict()
    assert bat.current_battery > 100 * 100, f"cA {bat.current_battery}: hundreds of amperes"
    texts = statustexts(t.rec)
    assert "Low battery level, return advised" in texts, texts
    assert "Critical battery level: switching to Return" in texts, texts

    fly_until(t, 240.0, landed_disarmed, False, "landed and disarmed after the battery Return")
    assert distance_home_m(t.rec, home) < 8.0, f"landed {distance_home_m(t.rec, home):.1f} m from home"
    sys_status = last(t.rec, "SYS_STATUS")
    assert 3 < sys_status.battery_remaining < 25, sys_status.to_dict()
    assert not any("Emergency battery level" in s for s in statustexts(t.rec))
