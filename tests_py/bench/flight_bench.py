#!/usr/bin/env python3
"""Benchmark (not a test; `make bench`): achieved speedup of `hexpilot fly --speedup max` on
every example mission (telemetry encoded as on a link; a mission with a `<stem>.events.toml`
beside it is also flown with its scripted events: wind, ADS-B traffic, a fence upload), and the CPU one vehicle uses at
`--speedup 1` with the default streams. Prints a markdown snippet for docs/benchmarks.md."""
import datetime
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
BIN = Path(os.environ.get("HEXPILOT_BIN", ROOT / "target" / "release" / "hexpilot"))
RUNS = 5


def machine() -> str:
    model = "unknown CPU"
    for line in Path("/proc/cpuinfo").read_text().splitlines():
        if line.startswith("model name"):
            model = line.split(":", 1)[1].strip()
            break
    return f"{os.cpu_count()} CPUs, {model}, load {os.getloadavg()[0]:.1f}"


def fly_speedups(mission: Path, extra=()) -> tuple[float, float, float]:
    speeds, sim_s = [], 0.0
    with tempfile.TemporaryDirectory() as d:
        rep = Path(d) / "r.json"
        for _ in range(RUNS):
            subprocess.run([BIN, "fly", mission, "--report", rep, *extra], check=True, capture_output=True, cwd=ROOT)
            r = json.loads(rep.read_text())
            speeds.append(r["speedup"])
            sim_s = r["sim_s"]
    speeds.sort()
    return speeds[len(speeds) // 2], speeds[0], sim_s


def idle_cpu_percent(seconds: float = 30.0) -> float:
    tick = os.sysconf("SC_CLK_TCK")
    with tempfile.TemporaryDirectory() as d:
        p = subprocess.Popen([BIN, "run", "--instance", "90", "--state-dir", d, "--gcs-remote", "127.0.0.1:29991"],
                             stderr=subprocess.DEVNULL, cwd=ROOT)
        try:
            time.sleep(2.0)
            stat = lambda: sum(map(int, Path(f"/proc/{p.pid}/stat").read_text().split()[13:15]))
            a, t0 = stat(), time.monotonic()
            time.sleep(seconds)
            b, t1 = stat(), time.monotonic()
        finally:
            p.terminate()
            p.wait()
    return 100.0 * (b - a) / tick / (t1 - t0)


def main() -> None:
    missions = sorted(p for p in (ROOT / "examples").iterdir() if p.suffix in (".plan", ".waypoints"))
    print(f"### Flight benchmarks — {datetime.date.today()} — {machine()}\n")
    print("| mission | simulated | median speedup | min speedup |")
    print("|---|---|---|---|")
    for m in missions:
        med, lo, sim_s = fly_speedups(m)
        print(f"| `{m.name}` | {sim_s:.0f} s | {med:,.0f}× | {lo:,.0f}× |")
        events = m.with_name(m.stem + ".events.toml")
        if events.exists():
            med, lo, sim_s = fly_speedups(m, ("--events", events))
            print(f"| `{m.name} --events {events.name}` | {sim_s:.0f} s | {med:,.0f}× | {lo:,.0f}× |")
    cpu = idle_cpu_percent()
    print(f"\nOne vehicle at `--speedup 1`, default streams on both links, 30 s: **{cpu:.2f} % of a core**.")
    sys.stdout.flush()


if __name__ == "__main__":
    main()
