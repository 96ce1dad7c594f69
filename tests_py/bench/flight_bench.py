#!/usr/bin/env python3
"""Benchmark (not a test; `make bench`): achieved speedup of `hexpilot fly --speedup max` on
every example mission (telemetry encoded as on a link), with the default disturbances and with
every failure model turned up (STORMY: 10 m/s wind, GPS glitches 60/h, all sensor noise and
actuator bias/delay on); a mission with a `<stem>.events.toml` beside it is also flown with its
scripted events (wind, ADS-B traffic, a fence upload). Also the CPU one vehicle uses at
`--speedup 1` with the default streams. Prints a markdown snippet for docs/benchmarks.md."""
import datetime
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
BIN = Path(os.environ.get("HEXPILOT_BIN", ROOT / "target" / "release" / "hexpilot"))
RUNS = 5
# Every disturbance model on, turned up: the wind over the command line, the rest by file.
STORMY_ARGS = ["--wind", "10,270"]
STORMY_PARAMS = "1\t1\tHSIM_GLITCH_PH\t60\t9\n1\t1\tHSIM_DIST_ON\t1\t6\n"


def machine() -> str:
    model = "unknown CPU"
    for line in Path("/proc/cpuinfo").read_text().splitlines():
        if line.startswith("model name"):
            model = line.split(":", 1)[1].strip()
            break
    return f"{os.cpu_count()} CPUs, {model}, load {os.getloadavg()[0]:.1f}"


def fly_speedups(mission: Path, stormy: bool = False, events: Path | None = None
                 ) -> tuple[float, float, float, float]:
    """(median wall speedup, min wall speedup, simulated s, best CPU-time speedup): the
    CPU-time figure (simulated time over the process's user+system time) is what the code
    costs whatever else the machine runs."""
    speeds, cpu_speeds, sim_s = [], [], 0.0
    with tempfile.TemporaryDirectory() as d:
        rep = Path(d) / "r.json"
        extra = []
        if stormy:
            (Path(d) / "stormy.params").write_text(STORMY_PARAMS)
            extra = STORMY_ARGS + ["--params", str(Path(d) / "stormy.params")]
        if events is not None:
            extra += ["--events", str(events)]
        for _ in range(RUNS):
            r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
            subprocess.run([BIN, "fly", mission, "--report", rep, *extra], check=True,
                           capture_output=True, cwd=ROOT)
            r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
            cpu_s = (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
            r = json.loads(rep.read_text())
            speeds.append(r["speedup"])
            sim_s = r["sim_s"]
            cpu_speeds.append(sim_s / max(cpu_s, 1e-6))
    speeds.sort()
    return speeds[len(speeds) // 2], speeds[0], sim_s, max(cpu_speeds)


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
    print("| mission | simulated | median | min | CPU-time | stormy simulated | stormy median "
          "| stormy min | stormy CPU-time |")
    print("|---|---|---|---|---|---|---|---|---|")
    for m in missions:
        med, lo, sim_s, cpu = fly_speedups(m)
        smed, slo, ssim_s, scpu = fly_speedups(m, stormy=True)
        print(f"| `{m.name}` | {sim_s:.0f} s | {med:,.0f}× | {lo:,.0f}× | {cpu:,.0f}× "
              f"| {ssim_s:.0f} s | {smed:,.0f}× | {slo:,.0f}× | {scpu:,.0f}× |")
        events = m.with_name(m.stem + ".events.toml")
        if events.exists():
            med, lo, sim_s, cpu = fly_speedups(m, events=events)
            print(f"| `{m.name} --events {events.name}` | {sim_s:.0f} s | {med:,.0f}× | {lo:,.0f}× "
                  f"| {cpu:,.0f}× | | | | |")
    cpu = idle_cpu_percent()
    print(f"\nOne vehicle at `--speedup 1`, default streams on both links, 30 s: **{cpu:.2f} % of a core**.")
    sys.stdout.flush()


if __name__ == "__main__":
    main()
