"""MAVProxy end to end, driven as a user types it: its stdin gets the commands, its stdout is
read line by line. `param fetch` completes quickly (FTP is refused at once, so MAVProxy falls
back to PARAM_REQUEST_LIST without waiting for a timeout), `wp load` of the QGC WPL example
(home line uploaded as item 0), mission mode with `long DO_SET_MODE 1 4 4` (MAVProxy's `mode`
cannot set PX4 modes), `arm throttle`: the mission finishes and the vehicle disarms. MAVProxy
never reports a fence breach."""
import queue
import re
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

import hexpilot_test as ht

ROOT = Path(__file__).resolve().parent.parent
MAVPROXY = Path(sys.executable).parent / "mavproxy.py"
MODULES = "param,wp,fence,rally,arm,cmdlong,mode,misc,ftp,link,signing"
# Telemetry is paced in simulated time: at the suite's usual 20x MAVProxy (Python, one thread)
# falls behind the streams and loses datagrams, as it would behind a real vehicle sending 20x
# its rates. 5x keeps the flight short and MAVProxy within its means.
SPEEDUP = min(ht.FLIGHT_SPEEDUP, 5.0)


class MavProxy:
    """A MAVProxy process: `type(line)` writes a command, `expect(regex)` waits for output."""

    def __init__(self, port: int, workdir: Path):
        self.lines: "queue.Queue[str]" = queue.Queue()
        self.seen: list[str] = []
        self.proc = subprocess.Popen(
            # -u: MAVProxy's prints reach the pipe as they happen, not when a buffer fills.
            [sys.executable, "-u", str(MAVPROXY), f"--master=udpout:127.0.0.1:{port}",
             "--source-system=255", "--source-component=190", f"--default-modules={MODULES}",
             f"--state-basedir={workdir}", "--nowait"],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
            text=True, bufsize=1, cwd=workdir, preexec_fn=ht.die_with_parent)
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self):
        for line in self.proc.stdout:
            self.lines.put(line.rstrip("\n"))

    def type(self, line: str):
        self.proc.stdin.write(line + "\n")
        self.proc.stdin.flush()

    def expect(self, pattern: str, timeout_s: float) -> str:
        """Waits (wall clock) for a line matching `pattern` after everything already read."""
        deadline = time.monotonic() + timeout_s
        rx = re.compile(pattern)
        while time.monotonic() < deadline:
            try:
                line = self.lines.get(timeout=0.1)
            except queue.Empty:
                continue
            self.seen.append(line)
            if rx.search(line):
                return line
        tail = "\n".join(self.seen[-40:])
        raise AssertionError(f"MAVProxy never printed /{pattern}/ within {timeout_s:.0f} s:\n{tail}")

    def close(self):
        if self.proc.poll() is None:
            try:
                self.type("exit")
                self.proc.wait(timeout=1)
            except (BrokenPipeError, subprocess.TimeoutExpired):
                # MAVProxy's exit waits for its module threads; nothing is left to check.
                self.proc.terminate()
                try:
                    self.proc.wait(timeout=2)
                except subprocess.TimeoutExpired:
                    self.proc.kill()
                    self.proc.wait(timeout=5)


@pytest.fixture
def mavproxy_factory(tmp_path):
    made = []

    def make(port: int) -> MavProxy:
        m = MavProxy(port, tmp_path)
        made.append(m)
        return m

    yield make
    for m in made:
        m.close()


def test_mavproxy_param_fetch_completes_in_under_2_s(vehicle_factory, mavproxy_factory):
    v = vehicle_factory()
    mp = mavproxy_factory(v.gcs_bind_port)
    # Connecting fetches the parameters once by itself (FTP first, refused at once).
    mp.expect(r"Received \d+ parameters", 30.0)
    # pymavlink's param_fetch_all() drops a request within 2 s of the previous one (MAVProxy
    # then retries from its 1 s idle check): type `param fetch` as a user would, later.
    time.sleep(2.5)
    t0 = time.monotonic()
    mp.type("param fetch")
    mp.expect(r"Received \d+ parameters", 10.0)
    fetch_s = time.monotonic() - t0
    assert fetch_s < 2.0, f"param fetch took {fetch_s:.1f} s of wall time"
    assert not any("fence breach" in line for line in mp.seen), mp.seen


@pytest.mark.timeout(420)
def test_mavproxy_wp_load_mission_mode_arm_flies_to_mission_finished(vehicle_factory,
                                                                     mavproxy_factory):
    v = vehicle_factory(speedup=SPEEDUP)
    mp = mavproxy_factory(v.gcs_bind_port)
    mp.expect(r"Received \d+ parameters", 30.0)
    mp.type(f"wp load {ROOT / 'examples' / 'home_square.waypoints'}")
    mp.expect(r"Sent all 7 waypoints|Loaded 7 waypoints in", 20.0)
    mp.type("long DO_SET_MODE 1 4 4")
    mp.type("arm throttle")
    mp.expect(r"Mission finished", v.wall_s(900.0, slack_s=30.0))
    mp.expect(r"DISARMED|Landed; disarmed", v.wall_s(60.0, slack_s=10.0))
    breaches = [line for line in mp.seen if "fence breach" in line]
    assert not breaches, breaches
