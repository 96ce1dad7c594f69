"""Recorders that keep every message from one system while a test waits (for "never inside the
zone" checks), on the test thread or on their own; STATUSTEXT joining and a timeline dump."""

from __future__ import annotations

import math
import threading
import time
from typing import Callable, Optional

from .waits import wait_until


class Recorder:
    """Reads a pymavlink connection and keeps every message from one system, by type, with its
    arrival time (`m._wall`), so a test can wait for an event and still check every position
    sample seen on the way (e.g. "never inside the zone")."""

    def __init__(self, conn, sysid: int):
        self.conn, self.sysid = conn, sysid
        self.by_type: dict[str, list] = {}

    def pump(self, timeout_s: float = 0.2):
        m = self.conn.recv_match(blocking=True, timeout=timeout_s)
        if m is None or m.get_type() == "BAD_DATA" or m.get_srcSystem() != self.sysid:
            return None
        m._wall = time.monotonic()
        self.by_type.setdefault(m.get_type(), []).append(m)
        return m

    def wait_for(self, msg_type, timeout_s: float, predicate: Optional[Callable] = None,
                 what: str = ""):
        types = {msg_type} if isinstance(msg_type, str) else set(msg_type)
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            m = self.pump(min(0.2, max(0.0, deadline - time.monotonic())))
            if m is not None and m.get_type() in types and (predicate is None or predicate(m)):
                return m
        last = {t: self.by_type.get(t, [None])[-1] for t in types}
        raise AssertionError(
            f"no {'/'.join(sorted(types))} {what} within {timeout_s:.1f} s; last seen: "
            f"{ {t: (m.to_dict() if m else None) for t, m in last.items()} }"
        )

    def run_for(self, duration_s: float) -> None:
        deadline = time.monotonic() + duration_s
        while time.monotonic() < deadline:
            self.pump(min(0.2, max(0.0, deadline - time.monotonic())))

    def all(self, msg_type: str) -> list:
        return self.by_type.get(msg_type, [])

    def positions(self) -> list[tuple[int, float, float, float]]:
        """(time_boot_ms, lat_deg, lon_deg, relative_alt_m) of every GLOBAL_POSITION_INT."""
        return [(m.time_boot_ms, m.lat / 1e7, m.lon / 1e7, m.relative_alt / 1e3)
                for m in self.all("GLOBAL_POSITION_INT")]


class BackgroundRecorder(Recorder):
    """A Recorder pumped by its own thread, so nothing is lost while the test thread blocks in
    MAVSDK calls. The test thread must not read `conn` itself meanwhile (sending is fine)."""

    def __init__(self, conn, sysid: int):
        super().__init__(conn, sysid)
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="recorder", daemon=True)
        self._thread.start()

    def _run(self) -> None:
        while not self._stop.is_set():
            m = self.conn.recv_match(blocking=True, timeout=0.1)
            if m is None or m.get_type() == "BAD_DATA" or m.get_srcSystem() != self.sysid:
                continue
            m._wall = time.monotonic()
            with self._lock:
                self.by_type.setdefault(m.get_type(), []).append(m)

    def all(self, msg_type: str) -> list:
        with self._lock:
            return list(self.by_type.get(msg_type, []))

    def last(self, msg_type: str):
        with self._lock:
            got = self.by_type.get(msg_type)
            return got[-1] if got else None

    def wait_until(self, pred: Callable[["BackgroundRecorder"], bool], timeout_s: float,
                   what: str) -> None:
        wait_until(lambda: pred(self), timeout_s, what)

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(timeout=2.0)


def statustexts(rec: Recorder) -> list[str]:
    """STATUSTEXT texts in order; MAVLink 2 chunks (same non-zero id) joined."""
    out: list[str] = []
    chunks: dict[int, list[str]] = {}
    for m in rec.all("STATUSTEXT"):
        if m.id == 0:
            out.append(m.text)
        elif m.id in chunks:
            chunks[m.id].append(m.text)
        else:
            chunks[m.id] = [m.text]
            out.append(chunks[m.id])  # type: ignore[arg-type]
    return ["".join(t) if isinstance(t, list) else t for t in out]


def dump_timeline(rec: Recorder, home, path: str) -> None:
    """Debugging aid (HEXPILOT_TEST_DUMP=file): mission events and positions in arrival order,
    positions as north/east/up metres from home."""
    lat0, lon0, _ = home
    events = []
    for t in ("MISSION_ITEM_REACHED", "MISSION_CURRENT", "STATUSTEXT", "COMMAND_ACK",
              "HEARTBEAT", "EXTENDED_SYS_STATE", "GLOBAL_POSITION_INT"):
        events += rec.all(t)
    events.sort(key=lambda m: m._wall)
    k = math.cos(math.radians(lat0)) * 111_320.0
    with open(path, "w") as f:
        last = {}
        for m in events:
            ty = m.get_type()
            if ty == "GLOBAL_POSITION_INT":
                line = (f"{m.time_boot_ms / 1e3:9.2f} POS n {(m.lat / 1e7 - lat0) * 111_320:8.2f}"
                        f" e {(m.lon / 1e7 - lon0) * k:8.2f} up {m.relative_alt / 1e3:6.2f}"
                        f" v {math.hypot(m.vx, m.vy) / 100:5.2f}")
            else:
                d = {k2: v for k2, v in m.to_dict().items() if k2 != "mavpackettype"}
                line = f"          {ty} {d}"
                if last.get(ty) == line:
                    continue
                last[ty] = line
            f.write(line + "\n")
