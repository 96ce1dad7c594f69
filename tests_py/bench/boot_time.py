"""Boot-time benchmark for hexpilot (run by `make bench`; NOT a test, asserts nothing).

Measures, over real UDP on 127.0.0.1:
  1. wall time from process start (just before Popen) to the first HEARTBEAT received on a udpin
     socket bound to the vehicle's --gcs-remote port (target: under 100 ms), N runs;
  2. wall time from process start to MAVSDK's health_all_ok() turning true, MAVSDK listening with
     udpin on the vehicle's API remote port before the start (target: under 0.5 s), M runs.
Prints a markdown snippet for docs/benchmarks.md with the machine and date.

Usage: HEXPILOT_BIN=target/release/hexpilot tests_py/.venv/bin/python tests_py/bench/boot_time.py
       [--runs 20] [--mavsdk-runs 5]
"""

from __future__ import annotations

import argparse
import datetime
import math
import os
import platform
import select
import signal
import socket
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import hexpilot_test as ht  # noqa: E402
from hexpilot_test import mavlink, mavutil  # noqa: E402

HEARTBEAT_TIMEOUT_S = 10.0
HEALTH_TIMEOUT_S = 15.0


def _argv(lease_n: int, gcs_port: int, state_dir: str) -> list[str]:
    return [str(ht.hexpilot_bin()), "run", "--instance", str(lease_n), "--gcs-remote",
            f"127.0.0.1:{gcs_port}", "--state-dir", state_dir]


def _popen(argv: list[str]) -> subprocess.Popen:
    return subprocess.Popen(argv, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, cwd=ht.REPO_ROOT,
                            preexec_fn=ht.die_with_parent)


def _stop(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        proc.send_signal(signal.SIGTERM)
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    if proc.stderr:
        proc.stderr.close()


def _is_heartbeat(parser, data: bytes, sysid: int) -> bool:
    try:
        msgs = parser.parse_buffer(data) or []
    except Exception:
        return False
    return any(m.get_type() == "HEARTBEAT" and m.get_srcSystem() == sysid for m in msgs)


def time_to_heartbeat() -> float:
    """One run: seconds from just before Popen to the first HEARTBEAT datagram."""
    lease = ht.InstanceLease()
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", 0))
    parser = mavlink.MAVLink(None)
    parser.robust_parsing = True
    try:
        with tempfile.TemporaryDirectory(prefix="hexpilot-bench-") as state:
            argv = _argv(lease.n, sock.getsockname()[1], state)
            t0 = time.perf_counter()
            proc = _popen(argv)
            try:
                deadline = t0 + HEARTBEAT_TIMEOUT_S
                while True:
                    remaining = deadline - time.perf_counter()
                    if remaining <= 0:
                        raise RuntimeError(f"no HEARTBEAT within {HEARTBEAT_TIMEOUT_S} s")
                    r, _, _ = select.select([sock], [], [], remaining)
                    if not r:
                        continue
                    data, _ = sock.recvfrom(65535)
                    t1 = time.perf_counter()
                    if _is_heartbeat(parser, data, 1 + lease.n):
                        return t1 - t0
                    if proc.poll() is not None:
                        raise RuntimeError(f"vehicle exited {proc.returncode}")
            finally:
                _stop(proc)
    finally:
        sock.close()
        lease.release()


def time_to_health_all_ok() -> float:
    """One run: seconds from just before Popen to MAVSDK health_all_ok() (MAVSDK already bound)."""
    from mavsdk import ComponentType, Configuration, Mavsdk
    from mavsdk.plugins.telemetry import Telemetry

    lease = ht.InstanceLease()
    gcs = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    gcs.bind(("127.0.0.1", 0))
    sdk = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
    try:
        sdk.add_any_connection(f"udpin://127.0.0.1:{ht.API_REMOTE_BASE + lease.n}")
        with tempfile.TemporaryDirectory(prefix="hexpilot-bench-") as state:
            argv = _argv(lease.n, gcs.getsockname()[1], state)
            t0 = time.perf_counter()
            proc = _popen(argv)
            try:
                deadline = t0 + HEALTH_TIMEOUT_S
                telemetry = None
                while time.perf_counter() < deadline:
                    if telemetry is None:
                        systems = [s for s in sdk.get_systems() if s.has_autopilot()]
                        if systems:
                            telemetry = Telemetry(systems[0])
                    if telemetry is not None and telemetry.health_all_ok():
                        return time.perf_counter() - t0
                    time.sleep(0.002)
                raise RuntimeError(f"health_all_ok not true within {HEALTH_TIMEOUT_S} s")
            finally:
                _stop(proc)
    finally:
        sdk.destroy()
        gcs.close()
        lease.release()


def _summary(values_s: list[float]) -> dict:
    ms = sorted(v * 1000 for v in values_s)
    p90 = ms[max(0, math.ceil(0.9 * len(ms)) - 1)]
    return {"n": len(ms), "median": statistics.median(ms), "p90": p90, "min": ms[0], "max": ms[-1]}


def _cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def _commit() -> str:
    try:
        return subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ht.REPO_ROOT,
                              capture_output=True, text=True, timeout=5).stdout.strip() or "?"
    except OSError:
        return "?"


def _load() -> str:
    try:
        return " ".join(f"{x:.2f}" for x in os.getloadavg())
    except OSError:
        return "?"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=20, help="heartbeat runs (default 20)")
    ap.add_argument("--mavsdk-runs", type=int, default=5, help="health_all_ok runs (default 5; 0 skips)")
    args = ap.parse_args()

    ht.hexpilot_bin()  # fail early with a clear message
    hb = [time_to_heartbeat() for _ in range(args.runs)]
    health = []
    if args.mavsdk_runs > 0:
        ht.quiet_mavsdk_logs("ERROR")
        for _ in range(args.mavsdk_runs):
            try:
                health.append(time_to_health_all_ok())
            except RuntimeError as e:
                print(f"health_all_ok run failed: {e}", file=sys.stderr)

    now = datetime.datetime.now().astimezone().strftime("%Y-%m-%d %H:%M %Z")
    print("## Boot time (`tests_py/bench/boot_time.py`, run by `make bench`)\n")
    print(f"- Date: {now}; commit {_commit()}")
    print(f"- Machine: {len(os.sched_getaffinity(0))} CPUs (nproc), {_cpu_model()}; "
          f"load average at start {_load()}; {platform.system()} {platform.release()}")
    print(f"- Binary: `{ht.hexpilot_bin()}`, default parameters, speedup 1, 127.0.0.1 UDP\n")
    print("| measure | runs | median | p90 | min | max | target |")
    print("|---|---|---|---|---|---|---|")
    s = _summary(hb)
    print(f"| process start → first HEARTBEAT on the --gcs-remote socket | {s['n']} | "
          f"{s['median']:.1f} ms | {s['p90']:.1f} ms | {s['min']:.1f} ms | {s['max']:.1f} ms | < 100 ms |")
    if health:
        s = _summary(health)
        print(f"| process start → MAVSDK `health_all_ok` (udpin on 14540+N) | {s['n']} | "
              f"{s['median']:.1f} ms | {s['p90']:.1f} ms | {s['min']:.1f} ms | {s['max']:.1f} ms | < 500 ms |")
    elif args.mavsdk_runs > 0:
        print("| process start → MAVSDK `health_all_ok` | 0 | (never became true) | | | | < 500 ms |")
    print("\nRe-run: `make bench` (or the command in this script's docstring). Numbers are noisy "
          "on a shared machine; compare medians.")
    return 0


if __name__ == "__main__":
    sys.exit(main())
