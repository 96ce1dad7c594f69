"""Helpers for hexpilot's end-to-end tests: start a real vehicle process, talk to it over real
UDP with pymavlink and MAVSDK, wait for messages with timeouts that never hang.

Time: waits on *simulated* time (a protocol timeout, a flight) go through `Vehicle.wall_s()`,
which divides by the vehicle's --speedup (PX4's adjust_to_lockstep_speed idea). Waits bound by
the wall clock (process start, a UDP round trip) are never scaled.
"""

from __future__ import annotations

import ctypes
import fcntl
import math
import os
import signal
import socket
import subprocess
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Iterable, Optional

# pymavlink picks its wire version at import time: MAVLink 2 like the vehicle.
os.environ.setdefault("MAVLINK20", "1")
from pymavlink import mavutil  # noqa: E402

mavutil.set_dialect("common")
mavlink = mavutil.mavlink

REPO_ROOT = Path(__file__).resolve().parent.parent

# PX4 SITL port conventions (reference §7): instance N binds GCS 18570+N, API 14580+N and
# sends API traffic to 14540+N.
GCS_BIND_BASE = 18570
API_BIND_BASE = 14580
API_REMOTE_BASE = 14540
INSTANCE_RANGE = range(1, 101)  # 0 is left to a developer's `make run`

# Wall-clock bounds (not scaled by speedup).
START_TIMEOUT_S = 10.0  # process start to first HEARTBEAT, with margin on a loaded 2-core box
STOP_TIMEOUT_S = 10.0
LOCK_DIR = Path(os.environ.get("HEXPILOT_TEST_LOCK_DIR", "/tmp/hexpilot-test-locks"))

# PX4 custom_mode table (reference §2.3): main mode -> allowed sub modes.
PX4_MODES = {
    1: {0},  # Manual
    2: {0},  # Altctl
    3: {0},  # Posctl
    4: {1, 2, 3, 4, 5, 6, 7, 8, 9},  # Auto.*
    5: {0},  # Acro
    6: {0},  # Offboard
    7: {0},  # Stabilized
    8: {0},  # Rattitude
}


def px4_mode(custom_mode: int) -> tuple[int, int]:
    """Split a PX4 custom_mode into (main_mode, sub_mode)."""
    return (custom_mode >> 16) & 0xFF, (custom_mode >> 24) & 0xFF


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


def _die_with_parent() -> None:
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
                preexec_fn=_die_with_parent,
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


# ---------------------------------------------------------------------------------------------
# pymavlink helpers
# ---------------------------------------------------------------------------------------------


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
    heartbeat first (reference §7), then the vehicle answers this socket."""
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


def encode_param_id(name: str) -> bytes:
    return name.encode("ascii")


def param_id_str(m) -> str:
    pid = m.param_id
    if isinstance(pid, bytes):
        pid = pid.decode("ascii", errors="replace")
    return pid.rstrip("\x00")


def read_param(conn, vehicle: Vehicle, name: str, timeout_s: float = 2.0):
    """PARAM_REQUEST_READ by name; returns the PARAM_VALUE (retries once, like a client)."""
    last_err = None
    for _ in range(2):
        conn.mav.param_request_read_send(vehicle.sysid, 0, encode_param_id(name), -1)
        try:
            return wait_for(
                conn,
                "PARAM_VALUE",
                timeout_s / 2,
                predicate=lambda m: param_id_str(m) == name,
                src_system=vehicle.sysid,
                what=f"PARAM_VALUE {name}",
            )
        except AssertionError as e:
            last_err = e
    raise last_err


def fetch_all_params(conn, vehicle: Vehicle, timeout_s: float = 10.0) -> dict:
    """pymavlink param_fetch_all(); collect PARAM_VALUEs until every index 0..count-1 arrived.
    Returns {'count': n, 'by_index': {i: msg}, 'counts_seen': set()}."""
    conn.target_system, conn.target_component = vehicle.sysid, 0
    conn.param_fetch_start = 0
    conn.param_fetch_all()
    by_index: dict[int, object] = {}
    counts_seen: set[int] = set()
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        m = conn.recv_match(type="PARAM_VALUE", blocking=True, timeout=0.5)
        if m is None or m.get_srcSystem() != vehicle.sysid:
            continue
        counts_seen.add(m.param_count)
        if m.param_index != 65535:
            by_index[m.param_index] = m
        if len(counts_seen) == 1 and len(by_index) == m.param_count:
            break
    return {"by_index": by_index, "counts_seen": counts_seen}


# ---------------------------------------------------------------------------------------------
# Missions over pymavlink
# ---------------------------------------------------------------------------------------------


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


# ---------------------------------------------------------------------------------------------
# MAVSDK (native 4.x binding, synchronous API)
# ---------------------------------------------------------------------------------------------


def bounded(fn: Callable, *args, timeout_s: float, what: str):
    """Run a blocking MAVSDK call in a worker thread; fail clearly if it does not return in
    `timeout_s` wall seconds (MAVSDK's own timeouts should fire first; this is the backstop)."""
    result: dict = {}

    def run():
        try:
            result["value"] = fn(*args)
        except BaseException as e:  # re-raised in the test thread
            result["error"] = e

    t = threading.Thread(target=run, name=f"mavsdk:{what}", daemon=True)
    t.start()
    t.join(timeout_s)
    if t.is_alive():
        raise AssertionError(f"MAVSDK {what} did not return within {timeout_s:.0f} s")
    if "error" in result:
        raise result["error"]
    return result.get("value")


class MavsdkClient:
    """A MAVSDK ground station (sysid 245, compid 190) on one UDP URL.

    Works with the native binding's synchronous API: `Mavsdk(Configuration...)`,
    `add_any_connection(url)`, `first_autopilot(timeout_s)`, then plugins constructed from the
    System (`Telemetry(system)`, `Mission(system)`, ...), whose calls block and raise
    `<Plugin>Error` on failure."""

    def __init__(self, url: str):
        from mavsdk import ComponentType, Configuration, ConnectionResult, Mavsdk

        self.url = url
        self._mavsdk = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
        res = self._mavsdk.add_any_connection(url)
        if res != ConnectionResult.SUCCESS:
            self._mavsdk.destroy()
            raise AssertionError(f"MAVSDK add_any_connection({url!r}) failed: {res.name}")
        self.system = None

    def first_autopilot(self, timeout_s: float = 10.0):
        system = bounded(
            self._mavsdk.first_autopilot, timeout_s, timeout_s=timeout_s + 5, what="first_autopilot"
        )
        if system is None:
            raise AssertionError(
                f"MAVSDK found no autopilot on {self.url} within {timeout_s:.0f} s "
                "(needs a HEARTBEAT from compid 1 with a non-zero sysid)"
            )
        self.system = system
        return system

    def close(self) -> None:
        self._mavsdk.destroy()


def wait_until(pred: Callable[[], bool], timeout_s: float, what: str, poll_s: float = 0.1):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if pred():
            return
        time.sleep(poll_s)
    raise AssertionError(f"{what} not true within {timeout_s:.1f} s")


def quiet_mavsdk_logs(min_level_name: str = "WARN") -> None:
    """Keep MAVSDK's console logging to warnings and above."""
    from mavsdk import LogLevel, log_subscribe

    min_level = LogLevel[min_level_name]

    def handler(level, message, file, line):
        return level < min_level  # True suppresses the default print

    log_subscribe(handler)


def iter_lines(text: str) -> Iterable[str]:
    return [ln for ln in text.splitlines() if ln.strip()]


def param_range(name: str) -> Optional[tuple[float, float]]:
    """(min, max) of a parameter from the repo's params/*.toml metadata, if it is there."""
    import tomllib

    for path in sorted((REPO_ROOT / "params").glob("*.toml")):
        with open(path, "rb") as f:
            doc = tomllib.load(f)
        for p in doc.get("param", []):
            if p.get("name") == name and "min" in p and "max" in p:
                return float(p["min"]), float(p["max"])
    return None


def out_of_range_value(name: str) -> float:
    """A value above the parameter's max (absurd if the metadata is not found)."""
    rng = param_range(name)
    return rng[1] * 10 + 1000.0 if rng else 1e9


def home_of(vehicle: Vehicle, conn=None, timeout_s: float = 3.0) -> tuple[float, float, float]:
    """(lat_deg, lon_deg, alt_amsl_m) of the vehicle's HOME_POSITION, asked for with
    REQUEST_MESSAGE(242) on the GCS link."""
    conn = conn or vehicle.gcs
    command_long(conn, vehicle.sysid, mavlink.MAV_CMD_REQUEST_MESSAGE,
                 (mavlink.MAVLINK_MSG_ID_HOME_POSITION,))
    m = wait_for(conn, "HOME_POSITION", timeout_s, src_system=vehicle.sysid, what="HOME_POSITION")
    return m.latitude / 1e7, m.longitude / 1e7, m.altitude / 1e3


def offset_deg(lat_deg: float, lon_deg: float, north_m: float, east_m: float) -> tuple[float, float]:
    """A point north_m/east_m metres from (lat, lon) (flat-earth, fine for a few km)."""
    dlat = north_m / 111_320.0
    dlon = east_m / (111_320.0 * math.cos(math.radians(lat_deg)))
    return lat_deg + dlat, lon_deg + dlon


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


# ---------------------------------------------------------------------------------------------
# For flying tests (issue 5): recorders that keep every sample while a test waits, geometry.
# ---------------------------------------------------------------------------------------------

# Flight tests run at this --speedup unless HEXPILOT_TEST_SPEEDUP says otherwise (>= 10).
FLIGHT_SPEEDUP = float(os.environ.get("HEXPILOT_TEST_SPEEDUP", "20"))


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


class MavsdkPositions:
    """Every MAVSDK position sample (telemetry.subscribe_position), thread-safe."""

    def __init__(self, telemetry):
        self._lock = threading.Lock()
        self.samples: list[tuple[float, float, float, float]] = []
        self._telemetry = telemetry
        self._handle = telemetry.subscribe_position(self._on_position)

    def _on_position(self, pos, _user_data=None):
        with self._lock:
            self.samples.append((time.monotonic(), pos.latitude_deg, pos.longitude_deg,
                                 pos.relative_altitude_m))

    def snapshot(self) -> list[tuple[float, float, float, float]]:
        with self._lock:
            return list(self.samples)

    def close(self) -> None:
        self._telemetry.unsubscribe_position(self._handle)


def distance_m(lat1: float, lon1: float, lat2: float, lon2: float) -> float:
    """Great-circle distance (haversine), metres."""
    r = 6_371_000.0
    p1, p2 = math.radians(lat1), math.radians(lat2)
    dp, dl = p2 - p1, math.radians(lon2 - lon1)
    a = math.sin(dp / 2) ** 2 + math.cos(p1) * math.cos(p2) * math.sin(dl / 2) ** 2
    return 2 * r * math.asin(min(1.0, math.sqrt(a)))


def inside_polygon(lat: float, lon: float, vertices: list[tuple[float, float]]) -> bool:
    """Ray casting in lat/lon (fine for small polygons away from the poles)."""
    inside = False
    j = len(vertices) - 1
    for i in range(len(vertices)):
        (yi, xi), (yj, xj) = vertices[i], vertices[j]
        if (yi > lat) != (yj > lat) and lon < (xj - xi) * (lat - yi) / (yj - yi) + xi:
            inside = not inside
        j = i
    return inside


def closest_approach_m(samples: Iterable[tuple], lat: float, lon: float) -> float:
    """Smallest horizontal distance from any (_, lat, lon, ...) sample to (lat, lon)."""
    return min((distance_m(s[1], s[2], lat, lon) for s in samples), default=math.inf)


# ---------------------------------------------------------------------------------------------
# Flight tests (issue 5): a recorder thread, telemetry rates, mission geometry and budgets.
# ---------------------------------------------------------------------------------------------

MISSION_STATE_ACTIVE = 3
MISSION_STATE_COMPLETE = 5
PX4_MISSION_MODE = 0x04040000
PX4_HOLD_MODE = 0x03040000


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


def set_message_rate(conn, vehicle: Vehicle, msg_id: int, sim_hz: float) -> None:
    """SET_MESSAGE_INTERVAL on this link (rate in simulated time); no ack awaited here, so it can
    be sent while a BackgroundRecorder owns the socket."""
    command_long(conn, vehicle.sysid, mavlink.MAV_CMD_SET_MESSAGE_INTERVAL,
                 (float(msg_id), 1e6 / sim_hz))


def dist3d_m(sample: tuple, lat: float, lon: float, rel_alt_m: float) -> float:
    """3-D distance from a (_, lat, lon, rel_alt) sample to a point with a relative altitude."""
    return math.hypot(distance_m(sample[1], sample[2], lat, lon), sample[3] - rel_alt_m)


def closest_approach_3d_m(samples: Iterable[tuple], lat: float, lon: float,
                          rel_alt_m: float) -> float:
    return min((dist3d_m(s, lat, lon, rel_alt_m) for s in samples), default=math.inf)


def passes_in_order(samples: list[tuple], points: list[tuple[float, float, float, float]]):
    """For each (lat, lon, rel_alt, radius) in order, the index of the first sample within
    radius (3-D) after the previous point's; None where a point was never passed so.
    Also returns each point's closest approach over all samples (for messages)."""
    first: list[Optional[int]] = []
    start = 0
    for lat, lon, alt, radius in points:
        hit = next((i for i in range(start, len(samples))
                    if dist3d_m(samples[i], lat, lon, alt) <= radius), None)
        first.append(hit)
        if hit is not None:
            start = hit
    closest = [closest_approach_3d_m(samples, lat, lon, alt) for lat, lon, alt, _ in points]
    return first, closest


def approach_report(samples: list[tuple], points: list[tuple[float, float, float, float]],
                    reached_wall: dict[int, float], seqs: list[int]) -> list[str]:
    """One line per point: closest 3-D approach (horizontal, vertical there) and the distance
    when the vehicle sent MISSION_ITEM_REACHED for its seq (from `reached_wall`: seq -> time)."""
    lines = []
    for i, ((lat, lon, alt, radius), seq) in enumerate(zip(points, seqs)):
        best = min(samples, key=lambda s: dist3d_m(s, lat, lon, alt))
        h, v = distance_m(best[1], best[2], lat, lon), best[3] - alt
        line = (f"wp{i} (seq {seq}): radius {radius} m, closest {dist3d_m(best, lat, lon, alt):.2f}"
                f" m (horizontal {h:.2f}, vertical {v:+.2f})")
        t = reached_wall.get(seq)
        if t is not None:
            at = min(samples, key=lambda s: abs(s[0] - t))
            line += (f"; at MISSION_ITEM_REACHED: {dist3d_m(at, lat, lon, alt):.2f} m "
                     f"(alt {at[3]:.1f} m)")
        else:
            line += "; no MISSION_ITEM_REACHED"
        lines.append(line)
    return lines


def flight_budget_s(points_ne_alt: list[tuple[float, float, float]], speed_mps: float,
                    factor: float = 2.5, extra_s: float = 120.0) -> float:
    """A generous simulated-time budget for flying home -> points -> (home): straight legs at
    `speed_mps` times `factor` (detours around zones, climbs to flight levels) plus `extra_s`
    for takeoff, landing and accelerations."""
    legs = 0.0
    prev = (0.0, 0.0, 0.0)
    for p in list(points_ne_alt) + [(0.0, 0.0, 0.0)]:
        legs += math.dist(prev, p)
        prev = p
    return legs / speed_mps * factor + extra_s


def px4_custom_mode_of(hb) -> int:
    return int(hb.custom_mode)


def is_armed(hb) -> bool:
    return bool(hb.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)


@dataclass
class Wp:
    """A waypoint for a MAVSDK MissionItem, in metres from home."""

    north_m: float
    east_m: float
    rel_alt_m: float
    speed_m_s: float = float("nan")
    fly_through: bool = False
    radius_m: float = 3.0

    def latlon(self, home) -> tuple[float, float]:
        return offset_deg(home[0], home[1], self.north_m, self.east_m)


def mavsdk_mission_items(home, wps: list[Wp]):
    """MAVSDK MissionItems for the waypoints (no camera, gimbal, loiter or vehicle action)."""
    from mavsdk.plugins.mission import MissionItem

    items = []
    for w in wps:
        lat, lon = w.latlon(home)
        items.append(MissionItem(
            latitude_deg=lat, longitude_deg=lon, relative_altitude_m=w.rel_alt_m,
            speed_m_s=w.speed_m_s, is_fly_through=w.fly_through, acceptance_radius_m=w.radius_m,
            camera_action=MissionItem.CameraAction.NONE,
            vehicle_action=MissionItem.VehicleAction.NONE,
        ))
    return items


def wait_landed_disarmed(telemetry, timeout_s: float, what: str = "landed and disarmed") -> None:
    """MAVSDK: landed_state ON_GROUND, in_air False and armed False, within timeout_s wall."""
    from mavsdk.plugins.telemetry import LandedState

    def done():
        return (telemetry.landed_state() == LandedState.ON_GROUND and not telemetry.in_air()
                and not telemetry.armed())

    try:
        wait_until(done, timeout_s, what)
    except AssertionError as e:
        raise AssertionError(
            f"{e}: landed_state {telemetry.landed_state().name}, in_air {telemetry.in_air()}, "
            f"armed {telemetry.armed()}, flight_mode {telemetry.flight_mode().name}, "
            f"position {telemetry.position()}"
        ) from None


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


def capture(conn, msg_type: str) -> list:
    """Every `msg_type` message the connection parses from now on, whoever reads it (a pymavlink
    message hook: helpers that wait for other types no longer lose it)."""
    got: list = []

    def hook(_conn, m):
        if m.get_type() == msg_type:
            got.append(m)

    conn.message_hooks.append(hook)
    return got


def mission_ne_alt(home, items: list[Item]) -> list[tuple[float, float, float]]:
    """(north, east, z) metres from home of the positional items (for flight_budget_s)."""
    k = 111_320.0 * math.cos(math.radians(home[0]))
    return [((it.lat_deg - home[0]) * 111_320.0, (it.lon_deg - home[1]) * k, it.z)
            for it in items if it.lat_deg or it.lon_deg]


REACHED_SLACK_M = 1.0  # sample timing around the MISSION_ITEM_REACHED instant


def far_when_reached(samples: list[tuple], rec: Recorder,
                     targets: list[tuple[int, float, float, float, float]]) -> list[str]:
    """For (seq, lat, lon, rel_alt, radius) targets: a line for each whose first
    MISSION_ITEM_REACHED arrived while the nearest-in-time position sample was farther than
    radius + REACHED_SLACK_M (3-D), or that was never reported reached."""
    first: dict[int, float] = {}
    for m in rec.all("MISSION_ITEM_REACHED"):
        first.setdefault(m.seq, m._wall)
    bad = []
    for seq, lat, lon, alt, radius in targets:
        t = first.get(seq)
        if t is None:
            bad.append(f"seq {seq}: never reported reached")
            continue
        at = min(samples, key=lambda s: abs(s[0] - t))
        d = dist3d_m(at, lat, lon, alt)
        if d > radius + REACHED_SLACK_M:
            bad.append(f"seq {seq}: reported reached {d:.1f} m away (radius {radius} m)")
    return bad
