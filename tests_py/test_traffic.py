"""ADS-B traffic avoidance (docs/protocol.md, "Traffic (ADS-B)"): a pymavlink script sends
ADSB_VEHICLE for a target on the route of a mission being flown; the vehicle says PX4's traffic
alert, replans, and no GLOBAL_POSITION_INT comes inside the NAV_TRAFF_A_HOR / NAV_TRAFF_A_VER
cylinder; `hexpilot fly --events` flies the example with wind, an intruder and a mid-mission
fence, completes outside every zone and reports the incidents with time, place and action."""

import json
import struct
import subprocess
import time
from pathlib import Path

from hexpilot_test import (
    AutopilotTester,
    Item,
    MISSION_STATE_COMPLETE,
    distance_m,
    hexpilot_bin,
    mavlink,
    offset_deg,
    set_message_rate,
    statustexts,
)

ROOT = Path(__file__).resolve().parent.parent
HOR_M, VER_M = 30.0, 15.0
ALT_M = 30.0
# A target standing 150 m north of home at the mission's altitude, on the way to 300 m north.
TARGET_NE = (150.0, 0.0)
ICAO = 0x00C0FFEE & 0xFFFFFF


def _set_param(conn, vehicle, name: str, value: float, int32: bool):
    if int32:
        raw = struct.unpack("<f", struct.pack("<i", int(value)))[0]
        conn.mav.param_set_send(vehicle.sysid, 1, name.encode(), raw, mavlink.MAV_PARAM_TYPE_INT32)
    else:
        conn.mav.param_set_send(vehicle.sysid, 1, name.encode(), value, mavlink.MAV_PARAM_TYPE_REAL32)


def _send_adsb(conn, lat, lon, alt_amsl_m):
    flags = (mavlink.ADSB_FLAGS_VALID_COORDS | mavlink.ADSB_FLAGS_VALID_ALTITUDE
             | mavlink.ADSB_FLAGS_VALID_HEADING | mavlink.ADSB_FLAGS_VALID_VELOCITY
             | mavlink.ADSB_FLAGS_VALID_CALLSIGN)
    conn.mav.adsb_vehicle_send(ICAO, int(round(lat * 1e7)), int(round(lon * 1e7)),
                               mavlink.ADSB_ALTITUDE_TYPE_GEOMETRIC, int(round(alt_amsl_m * 1000)),
                               0, 0, 0, b"HOVER1", mavlink.ADSB_EMITTER_TYPE_ROTOCRAFT, 1, flags,
                               1200)


def test_pymavlink_adsb_target_on_the_route_is_flown_around(flight_vehicle):
    vehicle = flight_vehicle
    t = AutopilotTester(vehicle)
    home = t.home()
    rec = t.record()
    for name, value, int32 in (("NAV_TRAFF_A_HOR", HOR_M, False), ("NAV_TRAFF_A_VER", VER_M, False),
                               ("NAV_TRAFF_COLL_T", 40, True), ("NAV_TRAFF_AVOID", 1, True)):
        _set_param(t.conn, vehicle, name, value, int32)
        t.wait("PARAM_VALUE", 5.0, lambda m, n=name: m.param_id == n, f"PARAM_VALUE {name}")
    lat0, lon0, alt0 = home
    end = offset_deg(lat0, lon0, 300.0, 0.0)
    rel = mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT
    nan = float("nan")
    items = [
        Item(mavlink.MAV_CMD_NAV_TAKEOFF, rel, (0.0, 0.0, 0.0, nan), lat0, lon0, ALT_M),
        Item(mavlink.MAV_CMD_NAV_WAYPOINT, rel, (0.0, 2.0, 0.0, nan), *end, ALT_M),
        Item(mavlink.MAV_CMD_NAV_LAND, rel, (0.0, 0.0, 0.0, nan), *end, 0.0),
    ]
    t.upload(items)
    set_message_rate(t.conn, vehicle, mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, 25.0)
    t.arm()
    t.start_mission(0, len(items) - 1)
    t.wait_mission_active(5.0)

    target = offset_deg(lat0, lon0, *TARGET_NE)
    target_amsl = alt0 + ALT_M
    # Report the target every simulated second until the mission is complete (state, not one
    # datagram: the target expires after 10 s without a report).
    deadline = time.monotonic() + vehicle.wall_s(300.0, slack_s=10.0)
    next_report = 0.0
    done = False
    while time.monotonic() < deadline and not done:
        if time.monotonic() >= next_report:
            _send_adsb(t.conn, target[0], target[1], target_amsl)
            next_report = time.monotonic() + vehicle.wall_s(1.0, slack_s=0.0)
        m = rec.pump(0.02)
        done = m is not None and m.get_type() == "MISSION_CURRENT" \
            and m.mission_state == MISSION_STATE_COMPLETE
    texts = statustexts(rec)
    assert done, f"mission not complete; STATUSTEXT {texts}"
    alert = f"Traffic alert - ICAO Address {ICAO}! Separation Distance"
    assert any(s.startswith(alert) and s.endswith("replanning around it") for s in texts), texts

    samples = rec.all("GLOBAL_POSITION_INT")
    assert samples, "no GLOBAL_POSITION_INT"
    # GLOBAL_POSITION_INT carries estimator noise (about a metre): 2 m of slack.
    inside = [(round(distance_m(m.lat / 1e7, m.lon / 1e7, *target), 1), m.relative_alt / 1e3)
              for m in samples
              if distance_m(m.lat / 1e7, m.lon / 1e7, *target) < HOR_M - 2.0
              and abs(m.relative_alt / 1e3 - ALT_M) < VER_M - 2.0]
    assert not inside, f"inside the target's cylinder: {inside[:5]}"
    last = samples[-1]
    assert distance_m(last.lat / 1e7, last.lon / 1e7, *end) < 5.0, "the mission ended elsewhere"


def test_fly_events_example_completes_and_reports_the_incidents(tmp_path):
    report, svg = tmp_path / "r.json", tmp_path / "f.svg"
    r = subprocess.run([str(hexpilot_bin()), "fly", "examples/traffic_fence_wind.plan", "--events",
                        "examples/traffic_fence_wind.events.toml", "--report", str(report),
                        "--svg", str(svg)], capture_output=True, text=True, timeout=600, cwd=ROOT)
    assert r.returncode == 0, f"{r.stdout}\n{r.stderr}"
    rep = json.loads(report.read_text())
    assert rep["completed"] is True
    assert rep["zone_violations"] == 0 and rep["traffic_violations"] == 0, rep
    assert any("fence uploaded" in line for line in rep["scenario"]), rep["scenario"]
    assert any("PARAM_SET SIM_WIND_SPD = 6" in line for line in rep["scenario"]), rep["scenario"]
    incidents = rep["incidents"]
    assert incidents, "no incident reported"
    first = incidents[0]
    assert first["text"].startswith("Traffic alert - ICAO Address 11259375!"), first
    assert first["t_s"] >= 20.0 and first["action"] in ("none", "warning"), first
    assert "incidents (" in r.stdout and "Traffic alert" in r.stdout, r.stdout
    text = svg.read_text()
    assert text.count('stroke="#e08000" stroke-width="2"/><text') == len(incidents), \
        "one numbered mark per incident"
    assert 'stroke-dasharray="3,3"' in text, "the ADS-B track is drawn"


def test_fly_events_refuses_a_bad_file_with_one_readable_line(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('[[param]]\nat_s = 0\nname = "NO_SUCH_PARAM"\nvalue = 1\n')
    r = subprocess.run([str(hexpilot_bin()), "fly", "examples/short_hop.plan", "--events", str(bad)],
                       capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert r.returncode != 0
    assert "NO_SUCH_PARAM: no such parameter" in r.stderr, r.stderr
