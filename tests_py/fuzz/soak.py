#!/usr/bin/env python3
"""Soak and fuzz a real hexpilot process over UDP.

Starts `$HEXPILOT_BIN run` on its own --instance with a temporary --state-dir, uploads a known
mission and fence, reads every parameter, then sends --count datagrams (default 10**6) from
--sources source ports to both links: random bytes, MAVLink 1 frames and CRC-valid MAVLink 2
frames of every handled message with absurd fields (see frames.py, which also states the rule
that keeps stored state unchanged). Meanwhile it measures the longest gap between the vehicle's
HEARTBEATs on each link (kernel receive timestamps, wall seconds) and samples VmRSS. Afterwards
it waits for abandoned transfers to time out, checks that mission, fence and parameters are
exactly as before, then sends SIGTERM while a peer floods 1 us SET_MESSAGE_INTERVALs and
REQUEST_DATA_STREAM at 65535 Hz, and times the exit.

Prints one summary line; exits 1 if a bound is broken (--max-gap-s, --max-rss-mb,
--max-exit-s) or the state changed. Usage:

    HEXPILOT_BIN=target/release/hexpilot tests_py/.venv/bin/python tests_py/fuzz/soak.py \
        [--count N] [--rate DATAGRAMS_PER_S] [--sources 4] [--speedup 1] [--seed 1]
"""

from __future__ import annotations

import argparse
import random
import signal
import socket
import struct
import sys
import tempfile
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
sys.path.insert(0, str(HERE))

import frames  # noqa: E402

try:  # the test support package, or the single module it was split from
    import hexpilot_test as helpers  # noqa: E402
except ImportError:
    import helpers  # noqa: E402
mavlink = helpers.mavlink
from pymavlink.dialects.v20 import common as mav2  # noqa: E402

SO_TIMESTAMPNS = getattr(socket, "SO_TIMESTAMPNS", 35)
FENCE = 1


class HeartbeatWatch(threading.Thread):
    """Reads one socket and keeps the longest gap between the vehicle's HEARTBEATs, using the
    kernel's receive time so a busy Python process does not invent gaps."""

    def __init__(self, sock: socket.socket, sysid: int, name: str):
        super().__init__(name=f"hb-{name}", daemon=True)
        self.sock, self.sysid, self.name = sock, sysid, name
        self.sock.setsockopt(socket.SOL_SOCKET, SO_TIMESTAMPNS, 1)
        self.sock.settimeout(0.1)
        self.stop_flag = threading.Event()
        self.started_at = time.time()
        self.last: float | None = None
        self.max_gap_s = 0.0
        self.heartbeats = 0
        self.datagrams = 0

    def _is_heartbeat(self, d: bytes) -> bool:
        if len(d) >= 10 and d[0] == 0xFD:
            return d[5] == self.sysid and d[6] == 1 and d[7] == 0 and d[8] == 0 and d[9] == 0
        if len(d) >= 6 and d[0] == 0xFE:
            return d[3] == self.sysid and d[4] == 1 and d[5] == 0
        return False

    def run(self) -> None:
        self.started_at = time.time()
        while not self.stop_flag.is_set():
            try:
                data, anc, _flags, _addr = self.sock.recvmsg(4096, 64)
            except (socket.timeout, BlockingIOError):
                continue
            except OSError:
                break
            self.datagrams += 1
            if not self._is_heartbeat(data):
                continue
            t = time.time()
            for level, kind, payload in anc:
                if level == socket.SOL_SOCKET and kind == SO_TIMESTAMPNS and len(payload) >= 16:
                    sec, nsec = struct.unpack("qq", payload[:16])
                    t = sec + nsec * 1e-9
            prev = self.last if self.last is not None else self.started_at
            self.max_gap_s = max(self.max_gap_s, t - prev)
            self.last, self.heartbeats = t, self.heartbeats + 1

    def stop(self) -> None:
        self.stop_flag.set()
        self.join(timeout=2)
        self.sock.setblocking(False)  # as pymavlink keeps its socket
        end = time.time()
        self.max_gap_s = max(self.max_gap_s, end - (self.last or self.started_at))


class RssSampler(threading.Thread):
    def __init__(self, pid: int):
        super().__init__(name="rss", daemon=True)
        self.pid, self.peak_kb = pid, 0
        self.stop_flag = threading.Event()

    def sample(self) -> None:
        try:
            for line in Path(f"/proc/{self.pid}/status").read_text().splitlines():
                if line.startswith("VmRSS:"):
                    self.peak_kb = max(self.peak_kb, int(line.split()[1]))
        except (OSError, ValueError):
            pass

    def run(self) -> None:
        while not self.stop_flag.wait(0.2):
            self.sample()

    def stop(self) -> None:
        self.stop_flag.set()
        self.join(timeout=2)
        self.sample()


@dataclass
class Result:
    datagrams: int = 0
    seconds: float = 0.0
    gap_gcs_s: float = 0.0
    gap_api_s: float = 0.0
    peak_rss_mb: float = 0.0
    sigterm_exit_s: float = float("nan")
    exit_code: int | None = None
    state: str = "unchecked"
    problems: list[str] = field(default_factory=list)

    def line(self) -> str:
        return (f"soak: datagrams={self.datagrams} seconds={self.seconds:.1f} "
                f"hb_max_gap_s gcs={self.gap_gcs_s:.2f} api={self.gap_api_s:.2f} "
                f"peak_rss_mb={self.peak_rss_mb:.1f} sigterm_exit_s={self.sigterm_exit_s:.3f} "
                f"exit_code={self.exit_code} state={self.state}"
                + (f" PROBLEMS: {'; '.join(self.problems)}" if self.problems else ""))


def known_fence(home) -> list[helpers.Item]:
    lat0, lon0, _ = home
    corners = [helpers.offset_deg(lat0, lon0, n, e)
               for n, e in ((300, 300), (300, 400), (400, 400), (400, 300))]
    items = [helpers.Item(mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION,
                          mavlink.MAV_FRAME_GLOBAL, (4.0, 0.0, 0.0, 0.0), lat, lon, 0.0)
             for lat, lon in corners]
    items.append(helpers.Item(mavlink.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION, mavlink.MAV_FRAME_GLOBAL,
                              (2000.0, 0.0, 0.0, 0.0), lat0, lon0, 0.0))
    return items


def snapshot(vehicle: helpers.Vehicle) -> dict:
    """Mission, fence (downloaded item fields) and every parameter (name -> raw bits, type)."""
    conn = vehicle.gcs
    helpers.drain(conn)
    out = {}
    for name, mtype in (("mission", 0), ("fence", FENCE)):
        _, items = helpers.download_mission(conn, vehicle, mission_type=mtype)
        out[name] = [(m.seq, m.frame, m.command, m.x, m.y, struct.pack("<5f", m.param1, m.param2,
                      m.param3, m.param4, m.z)) for m in items]
    got = helpers.fetch_all_params(conn, vehicle, timeout_s=20)
    out["params"] = {helpers.param_id_str(m): (struct.pack("<f", m.param_value), m.param_type)
                     for m in got["by_index"].values()}
    out["param_count"] = got["counts_seen"]
    return out


def describe_change(before: dict, after: dict) -> str:
    changed = []
    for k in ("mission", "fence"):
        if before[k] != after[k]:
            changed.append(f"{k} {len(before[k])} -> {len(after[k])} items or fields differ")
    if before["param_count"] != after["param_count"] or len(after["params"]) != len(before["params"]):
        changed.append(f"param count {before['param_count']} -> {after['param_count']}, "
                       f"{len(before['params'])} -> {len(after['params'])} received")
    diff = [n for n, v in before["params"].items() if after["params"].get(n, v) != v]
    if diff:
        changed.append(f"params changed: {', '.join(sorted(diff)[:8])}")
    return "; ".join(changed)


def send_fuzz(vehicle, count: int, rate: float, sources: int, seed: int) -> int:
    rng = random.Random(seed)
    socks = [socket.socket(socket.AF_INET, socket.SOCK_DGRAM) for _ in range(sources)]
    for s in socks:
        s.bind(("127.0.0.1", 0))
    targets = [("127.0.0.1", vehicle.gcs_bind_port), ("127.0.0.1", vehicle.api_bind_port)]
    pool: list[bytes] = []
    start = time.monotonic()
    sent = 0
    try:
        for i in range(count):
            if i % 200_000 == 0:
                pool = frames.valid_pool(rng, vehicle.sysid, 20_000)
            d = frames.datagram(rng, pool, i)
            try:
                socks[i % sources].sendto(d, targets[(i // sources) % 2])
                sent += 1
            except OSError:
                pass  # ENOBUFS, or ICMP unreachable if the vehicle died (checked below)
            if i % 500 == 499:
                if not vehicle.running():
                    break
                ahead = (i + 1) / rate - (time.monotonic() - start)
                if ahead > 0:
                    time.sleep(ahead)
    finally:
        for s in socks:
            s.close()
    return sent


def interval_flood(vehicle, stop: threading.Event) -> None:
    """A peer asking for 1 us intervals and 65535 Hz streams on both links, 2,000 a second."""
    m = mav2.MAVLink(None, srcSystem=200, srcComponent=1)
    msgs = [mav2.MAVLink_command_long_message(vehicle.sysid, 1, 511, 0, float(i), 1.0, 0, 0, 0,
                                              0, 0).pack(m) for i in frames.STREAM_IDS]
    msgs.append(mav2.MAVLink_request_data_stream_message(vehicle.sysid, 1, 0, 65535, 1).pack(m))
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    targets = [("127.0.0.1", vehicle.gcs_bind_port), ("127.0.0.1", vehicle.api_bind_port)]
    i = 0
    while not stop.is_set():
        try:
            s.sendto(msgs[i % len(msgs)], targets[i % 2])
        except OSError:
            pass
        i += 1
        if i % 20 == 0:
            time.sleep(0.01)
    s.close()


def soak(count: int = 1_000_000, rate: float = 20_000.0, sources: int = 4, speedup: float = 1.0,
         seed: int = 1, max_gap_s: float = 1.2, max_rss_mb: float = 50.0,
         max_exit_s: float = 3.0, log=print) -> Result:
    r = Result()
    lease = helpers.InstanceLease()
    tmp = tempfile.TemporaryDirectory(prefix="hexpilot-soak-")
    state_dir = Path(tmp.name) / "state"
    state_dir.mkdir()
    vehicle = helpers.Vehicle(instance=lease.n, state_dir=state_dir, log_dir=Path(tmp.name),
                              gcs=helpers.gcs_udpin(), speedup=speedup)
    api = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        api.bind(("127.0.0.1", vehicle.api_remote_port))
        vehicle.start()
        home = helpers.home_of(vehicle)
        for items, mtype in ((helpers.sample_mission(home), 0), (known_fence(home), FENCE)):
            ack, _ = helpers.upload_mission(vehicle.gcs, vehicle, items, mission_type=mtype)
            if ack.type != mavlink.MAV_MISSION_ACCEPTED:
                raise AssertionError(f"setup upload of type {mtype} refused: {ack.type}")
        before = snapshot(vehicle)
        log(f"soak: instance {vehicle.instance}, pid {vehicle.proc.pid}; "
            f"{len(before['mission'])} mission items, {len(before['fence'])} fence items, "
            f"{len(before['params'])} params; sending {count} datagrams")

        watches = [HeartbeatWatch(vehicle.gcs.port, vehicle.sysid, "gcs"),
                   HeartbeatWatch(api, vehicle.sysid, "api")]
        rss = RssSampler(vehicle.proc.pid)
        for t in (*watches, rss):
            t.start()
        t0 = time.monotonic()
        r.datagrams = send_fuzz(vehicle, count, rate, sources, seed)
        r.seconds = time.monotonic() - t0
        # Transfers the fuzz started time out after 5 s of simulated time.
        time.sleep(vehicle.wall_s(6.0, slack_s=0.5))
        for w in watches:
            w.stop()
        r.gap_gcs_s, r.gap_api_s = watches[0].max_gap_s, watches[1].max_gap_s

        if not vehicle.running():
            r.problems.append(f"vehicle died: {vehicle.stderr_text()[-1500:]}")
            rss.stop()
            return r
        try:
            change = describe_change(before, snapshot(vehicle))
            r.state = "intact" if not change else "CHANGED"
        except AssertionError as e:  # the vehicle did not answer: report, then still SIGTERM
            change = f"state not readable after the fuzz: {str(e).splitlines()[0]}"
            r.state = "UNREADABLE"
        if change:
            r.problems.append(change)

        stop = threading.Event()
        flood = threading.Thread(target=interval_flood, args=(vehicle, stop), daemon=True)
        flood.start()
        time.sleep(1.0)
        t1 = time.monotonic()
        vehicle.proc.send_signal(signal.SIGTERM)
        try:
            vehicle.proc.wait(timeout=max_exit_s + 7)
        except Exception:  # noqa: BLE001 - reported below, then killed
            pass
        r.sigterm_exit_s = time.monotonic() - t1
        r.exit_code = vehicle.proc.poll()
        stop.set()
        flood.join(timeout=2)
        rss.stop()
        r.peak_rss_mb = rss.peak_kb / 1024
    finally:
        if vehicle.proc is not None and vehicle.proc.poll() is None:
            vehicle.proc.kill()
            vehicle.proc.wait(timeout=5)
        stderr = vehicle.stderr_text()
        api.close()
        vehicle.gcs.close()
        lease.release()
        tmp.cleanup()
    if r.gap_gcs_s > max_gap_s or r.gap_api_s > max_gap_s:
        r.problems.append(f"heartbeat gap above {max_gap_s} s")
    if r.peak_rss_mb > max_rss_mb:
        r.problems.append(f"peak RSS above {max_rss_mb} MB")
    if not r.sigterm_exit_s <= max_exit_s or r.exit_code != 0:
        r.problems.append(f"SIGTERM: exit code {r.exit_code} after {r.sigterm_exit_s:.2f} s "
                          f"(want 0 within {max_exit_s} s)")
    if "panicked" in stderr:
        r.problems.append("vehicle panicked: " + stderr[stderr.find("panicked"):][:300])
    return r


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--count", type=int, default=1_000_000, help="datagrams to send")
    ap.add_argument("--rate", type=float, default=20_000.0, help="datagrams per wall second")
    ap.add_argument("--sources", type=int, default=4, help="source ports to send from")
    ap.add_argument("--speedup", type=float, default=1.0, help="the vehicle's --speedup")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--max-gap-s", type=float, default=1.2, help="heartbeat gap bound, wall s")
    ap.add_argument("--max-rss-mb", type=float, default=50.0)
    ap.add_argument("--max-exit-s", type=float, default=3.0)
    a = ap.parse_args()
    r = soak(a.count, a.rate, a.sources, a.speedup, a.seed, a.max_gap_s, a.max_rss_mb,
             a.max_exit_s)
    print(r.line(), flush=True)
    return 1 if r.problems else 0


if __name__ == "__main__":
    sys.exit(main())
