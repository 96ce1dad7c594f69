"""pymavlink connections and waits: receive with a timeout that names what was awaited and what
arrived instead, drain, send commands, hook a message type.

Importing this module sets MAVLink 2 (pymavlink picks its wire version at import time) and the
`common` dialect; every other module gets `mavutil` and `mavlink` from here.
"""

from __future__ import annotations

import os
import time
from typing import TYPE_CHECKING, Callable, Optional

# pymavlink picks its wire version at import time: MAVLink 2 like the vehicle.
os.environ.setdefault("MAVLINK20", "1")
from pymavlink import mavutil  # noqa: E402

mavutil.set_dialect("common")
mavlink = mavutil.mavlink

if TYPE_CHECKING:
    from .process import Vehicle


def wait_for(
    conn,
    msg_type,
    timeout_s: float,
    predicate: Optional[Callable] = None,
    src_system: Optional[int] = None,
    src_component: Optional[int] = None,
    what: str = "",
):
    """The next message of `msg_type` (str or list) satisfying `predicate`, within `timeout_s`
    wall seconds; raises AssertionError naming what was awaited and what was seen instead."""
    types = [msg_type] if isinstance(msg_type, str) else list(msg_type)
    deadline = time.monotonic() + timeout_s
    seen: dict[str, int] = {}
    rejected = []
    while True:
        remaining = deadline - time.monotonic()
        if remaining <= 0:
            break
        m = conn.recv_match(type=types, blocking=True, timeout=min(remaining, 0.5))
        if m is None:
            continue
        if m.get_type() == "BAD_DATA":
            continue
        seen[m.get_type()] = seen.get(m.get_type(), 0) + 1
        if src_system is not None and m.get_srcSystem() != src_system:
            continue
        if src_component is not None and m.get_srcComponent() != src_component:
            continue
        if predicate is None or predicate(m):
            return m
        if len(rejected) < 3:
            rejected.append(m)
    detail = f" ({what})" if what else ""
    raise AssertionError(
        f"no {'/'.join(types)}{detail} within {timeout_s:.1f} s; "
        f"matching-type messages seen: {seen or 'none'}; first rejected: "
        f"{[m.to_dict() for m in rejected] or 'none'}"
    )


def collect(conn, msg_type, duration_s: float, src_system: Optional[int] = None) -> list:
    """All messages of `msg_type` received during `duration_s` wall seconds, with arrival times
    in `m._wall` (time.monotonic)."""
    types = [msg_type] if isinstance(msg_type, str) else list(msg_type)
    out = []
    deadline = time.monotonic() + duration_s
    while True:
        remaining = deadline - time.monotonic()
        if remaining <= 0:
            return out
        m = conn.recv_match(type=types, blocking=True, timeout=min(remaining, 0.2))
        if m is None:
            continue
        if src_system is not None and m.get_srcSystem() != src_system:
            continue
        m._wall = time.monotonic()
        out.append(m)


def drain(conn) -> None:
    """Drop everything already received."""
    while conn.recv_match(blocking=False) is not None:
        pass


def udpout_connection(port: int, source_system: int = 255, source_component: int = 0):
    """pymavlink `udpout` to the vehicle's bound port. It sends nothing by itself, so we send a GCS
    heartbeat first; the vehicle answers every address it hears a valid frame from
    (docs/protocol.md, "Links and ports")."""
    conn = mavutil.mavlink_connection(
        f"udpout:127.0.0.1:{port}",
        dialect="common",
        source_system=source_system,
        source_component=source_component,
    )
    send_gcs_heartbeat(conn)
    return conn


def send_gcs_heartbeat(conn) -> None:
    conn.mav.heartbeat_send(
        mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, mavlink.MAV_STATE_ACTIVE
    )


def command_long(conn, target_system, command, params=(0,) * 7, target_component=0, confirmation=0):
    p = list(params) + [0.0] * (7 - len(params))
    conn.mav.command_long_send(target_system, target_component, command, confirmation, *p)


def command_ack(conn, vehicle: Vehicle, command: int, timeout_s: float = 2.0):
    return wait_for(
        conn,
        "COMMAND_ACK",
        timeout_s,
        predicate=lambda m: m.command == command,
        src_system=vehicle.sysid,
        what=f"ack of command {command}",
    )


def set_message_rate(conn, vehicle: Vehicle, msg_id: int, sim_hz: float) -> None:
    """SET_MESSAGE_INTERVAL on this link (rate in simulated time); no ack awaited here, so it can
    be sent while a BackgroundRecorder owns the socket."""
    command_long(conn, vehicle.sysid, mavlink.MAV_CMD_SET_MESSAGE_INTERVAL,
                 (float(msg_id), 1e6 / sim_hz))


def capture(conn, msg_type: str) -> list:
    """Every `msg_type` message the connection parses from now on, whoever reads it (a pymavlink
    message hook: helpers that wait for other types no longer lose it)."""
    got: list = []

    def hook(_conn, m):
        if m.get_type() == msg_type:
            got.append(m)

    conn.message_hooks.append(hook)
    return got
