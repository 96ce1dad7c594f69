"""The vehicle process: pick a free --instance, start `hexpilot run` with its own state dir and
GCS socket, wait for its first HEARTBEAT, stop it and check the clean-exit contract.

Time: waits on *simulated* time (a protocol timeout, a flight) go through `Vehicle.wall_s()`,
which divides by the vehicle's --speedup (PX4's adjust_to_lockstep_speed idea). Waits bound by
the wall clock (process start, a UDP round trip) are never scaled.
"""

from __future__ import annotations

import ctypes
import fcntl
import os
import signal
import socket
import subprocess
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterable, Optional

from .link import drain, mavutil

REPO_ROOT = Path(__file__).resolve().parents[2]

# PX4 SITL port conventions (docs/protocol.md, "Links and ports"): instance N binds GCS 18570+N,
# API 14580+N and sends API traffic to 14540+N.
GCS_BIND_BASE = 18570
API_BIND_BASE = 14580
API_REMOTE_BASE = 14540
INSTANCE_RANGE = range(1, 101)  # 0 is left to a developer's `make run`

# Wall-clock bounds (not scaled by speedup).
START_TIMEOUT_S = 10.0  # process start to first HEARTBEAT, with margin on a loaded 2-core box
STOP_TIMEOUT_S = 10.0
LOCK_DIR = Path(os.environ.get("HEXPILOT_TEST_LOCK_DIR", "/tmp/hexpilot-test-locks"))


def hexpilot_bin() -> Path:
    """The vehicle binary under test: $HEXPILOT_BIN or target/release/hexpilot."""
    env = os.environ.get("HEXPILOT_BIN")
    path = Path(env) if env else REPO_ROOT / "target" / "release" / "hexpilot"
    if not path.is_file() or not os.access(path, os.X_OK):
        raise AssertionError(
            f"vehicle binary not found or not executable: {path} "
            "(build it with `cargo build --release`, or set HEXPILOT_BIN; `make test-py` does both)"
        )
    return path


def udp_port_free(port: int, host: str = "127.0.0.1") -> bool:
    """True if nobody holds UDP host:port (we can bind it ourselves, without SO_REUSEADDR)."""
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        s.bind((host, port))
        return True
    except OSError:
        return False
    finally:
        s.close()


def instance_ports(n: int) -> tuple[int, int, int]:
    """(GCS bound, API bound, API remote) ports of instance n."""
    return GCS_BIND_BASE + n, API_BIND_BASE + n, API_REMOTE_BASE + n


class InstanceLease:
    """An --instance number whose three ports are free, held with a file lock so that concurrent
    pytest sessions (and repeated runs) never pick the same one while it is in use."""

    def __init__(self) -> None:
        LOCK_DIR.mkdir(parents=True, exist_ok=True)
        self.n: Optional[int] = None
        self._fd: Optional[int] = None
        for n in INSTANCE_RANGE:
            fd = os.open(LOCK_DIR / f"instance-{n}.lock", os.O_CREAT | os.O_RDWR, 0o666)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                os.close(fd)
                continue
            if all(udp_port_free(p) for p in instance_ports(n)):
                self.n, self._fd = n, fd
                return
            fcntl.flock(fd, fcntl.LOCK_UN)
            os.close(fd)
        raise AssertionError(
            f"no free hexpilot instance in {INSTANCE_RANGE.start}..{INSTANCE_RANGE.stop - 1}: "
            "every one has a busy port or is locked by another test run"
        )

    def release(self) -> None:
        if self._fd is not None:
            fcntl.flock(self._fd, fcntl.LOCK_UN)
            os.close(self._fd)
            self._fd = None


def die_with_parent() -> None:
    """preexec_fn: the vehicle gets SIGTERM if the test process dies (no orphan vehicles)."""
    try:
        libc = ctypes.CDLL("libc.so.6", use_errno=True)
        PR_SET_PDEATHSIG = 1
        libc.prctl(PR_SET_PDEATHSIG, signal.SIGTERM)
    except OSError:
        pass


def gcs_udpin() -> mavutil.mavudp:
    """A pymavlink `udpin` socket on an ephemeral port, to pass as the vehicle's --gcs-remote.

    Bound before the vehicle starts, so no race for the port and no shared 14550. pymavlink's
    defaults are kept (source_system 255, source_component 0), like a typical script.
    """
    conn = mavutil.mavlink_connection("udpin:127.0.0.1:0", dialect="common")
    return conn


def udp_port_of(conn: mavutil.mavudp) -> int:
    return conn.port.getsockname()[1]


@dataclass
class Vehicle:
    """One hexpilot process on its own --instance and --state-dir."""

    instance: int
    state_dir: Path
    log_dir: Path
    gcs: mavutil.mavudp  # pymavlink udpin bound to the --gcs-remote port
    speedup: float = 1.0
    extra_args: list[str] = field(default_factory=list)
    proc: Optional[subprocess.Popen] = None
    exit_codes: list[int] = field(default_factory=list)
    _runs: int = 0

    @property
    def sysid(self) -> int:
        return 1 + self.instance

    @property
    def gcs_bind_port(self) -> int:
        return GCS_BIND_BASE + self.instance

    @property
    def api_bind_port(self) -> int:
        return API_BIND_BASE + self.instance

    @property
    def api_remote_port(self) -> int:
        return API_REMOTE_BASE + self.instance

    @property
    def gcs_remote_port(self) -> int:
        return udp_port_of(self.gcs)

    def wall_s(self, sim_s: float, slack_s: float = 1.0) -> float:
        """Wall-clock timeout for a wait of `sim_s` simulated seconds (plus wall slack)."""
        return sim_s / self.speedup + slack_s

    def argv(self) -> list[str]:
        return [
            str(hexpilot_bin()),
            "run",
            "--instance",
            str(self.instance),
            "--gcs-remote",
            f"127.0.0.1:{self.gcs_remote_port}",
            "--state-dir",
            str(self.state_dir),
            "--speedup",
            f"{self.speedup:g}",
            *self.extra_args,
        ]

    @property
    def stderr_path(self) -> Path:
        return self.log_dir / f"vehicle-{self.instance}-run{self._runs}.stderr"

    @property
    def stdout_path(self) -> Path:
        return self.log_dir / f"vehicle-{self.instance}-run{self._runs}.stdout"

    def stderr_text(self) -> str:
        try:
            return self.stderr_path.read_text(errors="replace")
        except FileNotFoundError:
            return ""

    def start(self, wait_heartbeat: bool = True) -> None:
        """Start the process; by default wait (wall clock) for its first HEARTBEAT on the GCS link."""
        assert self.proc is None or self.proc.poll() is not None, "vehicle already running"
        self._runs += 1
        drain(self.gcs)  # nothing from a previous run may answer this run's requests
        with open(self.stdout_path, "wb") as out, open(self.stderr_path, "wb") as err:
            self.proc = subprocess.Popen(
                self.argv(),
                stdin=subprocess.DEVNULL,
                stdout=out,
                stderr=err,
                cwd=REPO_ROOT,
                preexec_fn=die_with_parent,
            )
        if wait_heartbeat:
            self.wait_first_heartbeat()

    def wait_first_heartbeat(self, timeout_s: float = START_TIMEOUT_S):
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            rc = self.proc.poll()
            if rc is not None:
                raise AssertionError(
                    f"vehicle exited with code {rc} before its first HEARTBEAT; "
                    f"argv: {' '.join(self.argv())}\nstderr:\n{self.stderr_text()[-3000:]}"
                )
            m = self.gcs.recv_match(type="HEARTBEAT", blocking=True, timeout=0.2)
            if m is not None and m.get_srcSystem() == self.sysid:
                return m
        raise AssertionError(
            f"no HEARTBEAT from sysid {self.sysid} on udpin 127.0.0.1:{self.gcs_remote_port} "
            f"within {timeout_s:.0f} s of start (vehicle given --gcs-remote "
            f"127.0.0.1:{self.gcs_remote_port}); stderr:\n{self.stderr_text()[-3000:]}"
        )

    def running(self) -> bool:
        return self.proc is not None and self.proc.poll() is None

    def stop(self, sig: int = signal.SIGTERM, timeout_s: float = STOP_TIMEOUT_S) -> int:
        """Signal the process and wait for it; returns the exit code (kills it if it hangs)."""
        if self.proc is None:
            return 0
        if self.proc.poll() is None:
            self.proc.send_signal(sig)
            try:
                self.proc.wait(timeout=timeout_s)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(timeout=5)
                rc = self.proc.returncode
                self.exit_codes.append(rc)
                raise AssertionError(
                    f"vehicle did not exit within {timeout_s:.0f} s of "
                    f"{signal.Signals(sig).name}; killed it"
                )
        rc = self.proc.returncode
        self.exit_codes.append(rc)
        return rc

    def stop_clean(self, sig: int = signal.SIGTERM) -> None:
        """Stop and assert the clean-exit contract: exit code 0 and no panic on stderr."""
        rc = self.stop(sig)
        check_clean_exit(rc, self.stderr_text(), signal.Signals(sig).name)

    def restart(self) -> None:
        """Stop cleanly and start again on the same instance, state dir and GCS socket."""
        self.stop_clean()
        self.start()


def check_clean_exit(rc: int, stderr: str, how: str) -> None:
    assert "panicked" not in stderr, f"vehicle panicked:\n{stderr[-3000:]}"
    assert rc == 0, f"vehicle exited with code {rc} after {how} (expected 0); stderr:\n{stderr[-2000:]}"


def iter_lines(text: str) -> Iterable[str]:
    return [ln for ln in text.splitlines() if ln.strip()]
