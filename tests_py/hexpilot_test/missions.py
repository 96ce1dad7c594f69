"""Missions over pymavlink, spoken as clients speak them: upload (INT or legacy MISSION_ITEM,
any mission_type, optionally refusing MISSION_REQUEST_INT), download with client-like retries,
item comparison to storage precision, and a sample mission."""

from __future__ import annotations

import ctypes
import math
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING

from .geometry import offset_deg
from .link import drain, mavlink, wait_for

if TYPE_CHECKING:
    from .process import Vehicle


@dataclass
class Item:
    """One mission item, MISSION_ITEM_INT shaped; lat/lon in degrees (converted per message)."""

    command: int
    frame: int = mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT
    params: tuple = (0.0, 0.0, 0.0, 0.0)
    lat_deg: float = 0.0
    lon_deg: float = 0.0
    z: float = 0.0
    autocontinue: int = 1


def f32(x: float) -> float:
    return ctypes.c_float(x).value


def upload_mission(
    conn,
    vehicle: Vehicle,
    items: list[Item],
    mission_type: int = 0,
    legacy: bool = False,
    nack_int: bool = False,
    timeout_s: float = 10.0,
):
    """Upload as a client would: MISSION_COUNT, then answer each request.

    legacy: answer with MISSION_ITEM (float lat/lon degrees), like old pymavlink scripts;
    otherwise with MISSION_ITEM_INT (degE7). nack_int: answer MISSION_REQUEST_INT with
    MISSION_ACK UNSUPPORTED (as MAVSDK does to legacy requests, the other way round) and expect
    the vehicle to fall back to MISSION_REQUEST. Returns (final MISSION_ACK, requests seen)."""
    drain(conn)  # a stale MISSION_ACK of an earlier transfer must not pass for this one's
    conn.mav.mission_count_send(vehicle.sysid, 0, len(items), mission_type)
    requests = []
    deadline = time.monotonic() + timeout_s
    while True:
        remaining = deadline - time.monotonic()
        if remaining <= 0:
            raise AssertionError(
                f"mission upload ({len(items)} items, type {mission_type}) did not finish within "
                f"{timeout_s:.0f} s; requests seen: {requests}"
            )
        m = wait_for(
            conn,
            ["MISSION_REQUEST", "MISSION_REQUEST_INT", "MISSION_ACK"],
            remaining,
            src_system=vehicle.sysid,
            what="mission upload request or ack",
        )
        if m.get_type() == "MISSION_ACK":
            return m, requests
        requests.append((m.get_type(), m.seq, m.mission_type))
        if nack_int and m.get_type() == "MISSION_REQUEST_INT":
            conn.mav.mission_ack_send(
                vehicle.sysid, 0, mavlink.MAV_MISSION_UNSUPPORTED, mission_type
            )
            continue
        if not 0 <= m.seq < len(items):
            raise AssertionError(f"vehicle requested seq {m.seq} outside 0..{len(items) - 1}")
        send_item(conn, vehicle, items[m.seq], m.seq, mission_type, legacy)


def send_item(conn, vehicle: Vehicle, it: Item, seq: int, mission_type: int, legacy: bool):
    current = 1 if seq == 0 else 0
    if legacy:
        conn.mav.mission_item_send(
            vehicle.sysid, 0, seq, it.frame, it.command, current, it.autocontinue,
            *it.params, it.lat_deg, it.lon_deg, it.z, mission_type,
        )
    else:
        conn.mav.mission_item_int_send(
            vehicle.sysid, 0, seq, it.frame, it.command, current, it.autocontinue,
            *it.params, round(it.lat_deg * 1e7), round(it.lon_deg * 1e7), it.z, mission_type,
        )


def download_mission(
    conn, vehicle: Vehicle, mission_type: int = 0, legacy: bool = False, timeout_s: float = 10.0
):
    """Download as a client would: MISSION_REQUEST_LIST, MISSION_COUNT, one request per seq
    (MISSION_REQUEST when legacy, else MISSION_REQUEST_INT), then MISSION_ACK ACCEPTED.
    Returns (count message, list of item messages)."""
    def echoes_type(m):
        return m.mission_type == mission_type

    # Like MAVSDK (0.5 s x 5) and QGroundControl (1.5 s x 5), re-send the request when no
    # MISSION_COUNT comes back, and first drop what queued up while the test was not reading:
    # at --speedup 10 the GCS stream fills a socket buffer that nobody drains within a second,
    # and the kernel then drops new datagrams, the reply among them.
    count = None
    for attempt in range(3):
        drain(conn)
        conn.mav.mission_request_list_send(vehicle.sysid, 0, mission_type)
        try:
            count = wait_for(
                conn, "MISSION_COUNT", timeout_s / 3, predicate=echoes_type, src_system=vehicle.sysid,
                what=f"MISSION_COUNT with mission_type {mission_type} (request {attempt + 1} of 3)",
            )
            break
        except AssertionError:
            if attempt == 2:
                raise
    items = []
    want = "MISSION_ITEM" if legacy else "MISSION_ITEM_INT"
    for seq in range(count.count):
        got = None
        for _attempt in range(3):
            if legacy:
                conn.mav.mission_request_send(vehicle.sysid, 0, seq, mission_type)
            else:
                conn.mav.mission_request_int_send(vehicle.sysid, 0, seq, mission_type)
            try:
                got = wait_for(
                    conn, want, 1.0, predicate=lambda m: m.seq == seq, src_system=vehicle.sysid,
                    what=f"{want} seq {seq}",
                )
                break
            except AssertionError:
                continue
        if got is None:
            raise AssertionError(f"no {want} seq {seq} of {count.count} after 3 requests")
        items.append(got)
    conn.mav.mission_ack_send(vehicle.sysid, 0, mavlink.MAV_MISSION_ACCEPTED, mission_type)
    return count, items


def assert_items_equal(sent: list[Item], got: list, legacy: bool) -> None:
    """Downloaded items equal the uploaded ones (lat/lon to storage precision)."""
    assert len(got) == len(sent), f"downloaded {len(got)} items, uploaded {len(sent)}"
    for i, (s, g) in enumerate(zip(sent, got)):
        where = f"item {i}"
        assert g.seq == i, f"{where}: seq {g.seq}"
        assert g.command == s.command, f"{where}: command {g.command}, uploaded {s.command}"
        assert g.frame == s.frame, f"{where}: frame {g.frame}, uploaded {s.frame}"
        assert g.autocontinue == s.autocontinue, f"{where}: autocontinue {g.autocontinue}"
        for k, p in enumerate(s.params, start=1):
            gv = getattr(g, f"param{k}")
            assert _same_f32(gv, p), f"{where}: param{k} {gv}, uploaded {p}"
        if legacy:
            lat, lon = g.x, g.y
            tol = 2e-5  # float32 degrees at ~47 deg: ulp ~4e-6
        else:
            lat, lon = g.x / 1e7, g.y / 1e7
            tol = 1.5e-7
        assert abs(lat - s.lat_deg) <= tol, f"{where}: lat {lat}, uploaded {s.lat_deg}"
        assert abs(lon - s.lon_deg) <= tol, f"{where}: lon {lon}, uploaded {s.lon_deg}"
        assert _same_f32(g.z, s.z), f"{where}: z {g.z}, uploaded {s.z}"


def _same_f32(a: float, b: float) -> bool:
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    return abs(a - f32(b)) <= 1e-5 * max(1.0, abs(b))


def sample_mission(home: tuple[float, float, float], alt_m: float = 20.0) -> list[Item]:
    """Takeoff, speed change, three waypoints (hold, radius, yaw), land: what scripts send.
    Positions within ~300 m of home."""
    lat0, lon0, _ = home
    nan = float("nan")
    wp = [offset_deg(lat0, lon0, n, e) for n, e in ((120, 40), (180, 220), (20, 260))]
    rel = mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT
    return [
        Item(mavlink.MAV_CMD_NAV_TAKEOFF, rel, (0.0, 0.0, 0.0, nan), lat0, lon0, alt_m),
        Item(mavlink.MAV_CMD_DO_CHANGE_SPEED, mavlink.MAV_FRAME_MISSION, (1.0, 8.0, -1.0, 0.0)),
        Item(mavlink.MAV_CMD_NAV_WAYPOINT, rel, (0.0, 2.0, 0.0, nan), *wp[0], alt_m),
        Item(mavlink.MAV_CMD_NAV_WAYPOINT, rel, (3.0, 5.0, 0.0, 90.0), *wp[1], alt_m + 10),
        Item(mavlink.MAV_CMD_NAV_WAYPOINT, rel, (0.0, 1.0, 0.0, nan), *wp[2], alt_m),
        Item(mavlink.MAV_CMD_NAV_LAND, rel, (0.0, 0.0, 0.0, nan), *wp[2], 0.0),
    ]


def mission_ne_alt(home, items: list[Item]) -> list[tuple[float, float, float]]:
    """(north, east, z) metres from home of the positional items (for flight_budget_s)."""
    k = 111_320.0 * math.cos(math.radians(home[0]))
    return [((it.lat_deg - home[0]) * 111_320.0, (it.lon_deg - home[1]) * k, it.z)
            for it in items if it.lat_deg or it.lon_deg]
