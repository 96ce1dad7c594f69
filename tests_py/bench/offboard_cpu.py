#!/usr/bin/env python3
"""Benchmark (not a test; `make bench`): CPU per vehicle in Offboard at `--speedup 1` with a
50 Hz SET_POSITION_TARGET_LOCAL_NED stream (velocity form, a slow circle), for 1 and 3
vehicles side by side. Each vehicle takes off (NAV_TAKEOFF + arm), gets a second of setpoints,
switches to Offboard (DO_SET_MODE 6) and is measured for 20 s from /proc. Prints a markdown
snippet for docs/benchmarks.md."""
import datetime
import math
import os
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

from pymavlink import mavutil

ROOT = Path(__file__).resolve().parents[2]
BIN = Path(os.environ.get("HEXPILOT_BIN", ROOT / "target" / "release" / "hexpilot"))
MEASURE_S = 20.0
RATE_HZ = 50.0


def machine() -> str:
    model = "unknown CPU"
    for line in Path("/proc/cpuinfo").read_text().splitlines():
        if line.startswith("model name"):
            model = line.split(":", 1)[1].strip()
            break
    return f"{os.cpu_count()} CPUs, {model}, load {os.getloadavg()[0]:.1f}"


def cpu_ticks(pid: int) -> int:
    return sum(map(int, Path(f"/proc/{pid}/stat").read_text().split()[13:15]))


class Flyer:
    """One vehicle process, its pymavlink GCS link and its setpoint stream."""

    def __init__(self, instance: int, state_dir: str):
        self.conn = mavutil.mavlink_connection("udpin:127.0.0.1:0", dialect="common")
        port = self.conn.port.getsockname()[1]
        self.proc = subprocess.Popen(
            [BIN, "run", "--instance", str(instance), "--state-dir", state_dir,
             "--gcs-remote", f"127.0.0.1:{port}"], stderr=subprocess.DEVNULL, cwd=ROOT)
        self.sysid = 1 + instance
        self.stop = threading.Event()
        self.sent = 0

    def wait(self, msg_type: str, timeout_s: float, pred=lambda m: True):
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            m = self.conn.recv_match(type=msg_type, blocking=True, timeout=0.5)
            if m is not None and m.get_srcSystem() == self.sysid and pred(m):
                return m
        raise SystemExit(f"vehicle {self.sysid}: no {msg_type} within {timeout_s} s")

    def command(self, cmd: int, *p: float) -> None:
        params = list(p) + [0.0] * (7 - len(p))
        self.conn.mav.command_long_send(self.sysid, 1, cmd, 0, *params)

    def stream(self) -> None:
        t0 = time.monotonic()
        period = 1.0 / RATE_HZ
        nxt = t0
        while not self.stop.is_set():
            t = time.monotonic() - t0
            self.conn.mav.set_position_target_local_ned_send(
                0, self.sysid, 1, mavutil.mavlink.MAV_FRAME_LOCAL_NED, 0x09C7, 0, 0, 0,
                3.0 * math.cos(0.1 * t), 3.0 * math.sin(0.1 * t), 0, 0, 0, 0, 0, 0)
            self.sent += 1
            nxt += period
            time.sleep(max(0.0, nxt - time.monotonic()))

    def start_offboard(self) -> None:
        self.wait("HEARTBEAT", 10.0)
        home = self.wait("HOME_POSITION", 10.0)
        self.command(mavutil.mavlink.MAV_CMD_NAV_TAKEOFF, *([math.nan] * 6), home.altitude / 1e3 + 20.0)
        self.command(mavutil.mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1.0)
        self.wait("GLOBAL_POSITION_INT", 60.0, lambda m: m.relative_alt > 18_000)
        threading.Thread(target=self.stream, daemon=True).start()
        time.sleep(1.2)
        self.command(mavutil.mavlink.MAV_CMD_DO_SET_MODE, 1.0, 6.0, 0.0)
        self.wait("HEARTBEAT", 5.0, lambda m: (m.custom_mode >> 16) & 0xFF == 6)

    def close(self) -> None:
        self.stop.set()
        self.proc.terminate()
        self.proc.wait()
        self.conn.close()


def measure(n: int) -> tuple[float, float]:
    """Mean CPU % of a core per vehicle, and the setpoint rate achieved, for n vehicles."""
    tick = os.sysconf("SC_CLK_TCK")
    with tempfile.TemporaryDirectory() as d:
        flyers = []
        try:
            for i in range(n):
                sd = Path(d) / f"s{i}"
                sd.mkdir()
                flyers.append(Flyer(91 + i, str(sd)))
            for f in flyers:
                f.start_offboard()
            a = [cpu_ticks(f.proc.pid) for f in flyers]
            sent0 = [f.sent for f in flyers]
            t0 = time.monotonic()
            time.sleep(MEASURE_S)
            b = [cpu_ticks(f.proc.pid) for f in flyers]
            dt = time.monotonic() - t0
            rate = sum(f.sent - s for f, s in zip(flyers, sent0)) / dt / n
        finally:
            for f in flyers:
                f.close()
    per = [100.0 * (y - x) / tick / dt for x, y in zip(a, b)]
    return sum(per) / n, rate


def main() -> None:
    print(f"### Offboard CPU — {datetime.date.today()} — {machine()}\n")
    print("| vehicles | CPU per vehicle (% of a core) | setpoints per vehicle |")
    print("|---|---|---|")
    for n in (1, 3):
        cpu, rate = measure(n)
        print(f"| {n} | {cpu:.2f} % | {rate:.1f} Hz |")
    sys.stdout.flush()


if __name__ == "__main__":
    main()
