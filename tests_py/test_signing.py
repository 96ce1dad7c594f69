"""MAVLink 2 message signing over real UDP (docs/protocol.md, "Message signing"): a vehicle
started with `--signing-key` answers only key holders. A pymavlink ground station with the key
verifies the vehicle's heartbeats and flies a mission; unsigned, wrong-key and replayed commands
change nothing; MAVProxy's `signing` module reads parameters; `--unsigned-link api` keeps MAVSDK
working on the API link while the GCS link stays protected; the key survives a restart; an
unsigned SETUP_SIGNING cannot replace it; a key file readable by others is refused."""

from __future__ import annotations

import hashlib
import os
import selectors
import subprocess
import sys
import time
from pathlib import Path

import pytest

from hexpilot_test import (
    FLIGHT_SPEEDUP,
    AutopilotTester,
    bounded,
    collect,
    command_long,
    flight_budget_s,
    is_armed,
    mavlink,
    mavsdk_udpin_url,
    mission_ne_alt,
    sample_mission,
    udpout_connection,
    wait_for,
    wait_until,
)

# No spaces: MAVProxy splits its command line on them.
PASSPHRASE = "correct-horse-battery-staple"
KEY = hashlib.sha256(PASSPHRASE.encode()).digest()
OTHER_KEY = hashlib.sha256(b"not the vehicle's key").digest()
ARM = mavlink.MAV_CMD_COMPONENT_ARM_DISARM
# Wall seconds a dropped command is given to show an effect (an ACK is one UDP round trip).
SILENCE_S = 1.5


def key_file(tmp_path: Path, text: str = PASSPHRASE, mode: int = 0o600) -> Path:
    p = tmp_path / "signing-key.txt"
    p.write_text(text + "\n")
    p.chmod(mode)
    return p


def signed_vehicle(vehicle_factory, tmp_path, speedup=1.0, extra=()):
    """A vehicle with --signing-key whose GCS socket (vehicle.gcs) signs with the key and
    accepts only frames signed with it (no unsigned callback)."""
    v = vehicle_factory(speedup=speedup, extra_args=["--signing-key", str(key_file(tmp_path)), *extra])
    v.gcs.setup_signing(KEY, sign_outgoing=True)
    return v


def signed_heartbeat(conn, vehicle, what="signed vehicle heartbeat"):
    hb = wait_for(conn, "HEARTBEAT", 5.0, src_system=vehicle.sysid, what=what)
    assert hb._signed, "the vehicle's HEARTBEAT is not signed"
    return hb


def armed_now(vehicle) -> bool:
    return is_armed(signed_heartbeat(vehicle.gcs, vehicle))


def attacker(vehicle, sysid: int, key: bytes | None = None):
    """A udpout peer on the GCS link; signs with `key` if given."""
    conn = udpout_connection(vehicle.gcs_bind_port, source_system=sysid, source_component=190)
    if key is not None:
        conn.setup_signing(key, sign_outgoing=True, allow_unsigned_callback=lambda *_: True)
        conn.mav.heartbeat_send(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)
    return conn


def assert_no_ack(conn, command: int):
    acks = [m for m in collect(conn, "COMMAND_ACK", SILENCE_S) if m.command == command]
    assert not acks, f"a dropped command was answered: {[a.to_dict() for a in acks]}"


def mission_count(vehicle) -> int:
    vehicle.gcs.mav.mission_request_list_send(vehicle.sysid, 1, 0)
    return wait_for(vehicle.gcs, "MISSION_COUNT", 3.0, src_system=vehicle.sysid).count


def test_signed_pymavlink_gcs_verifies_heartbeats_uploads_arms_and_flies(vehicle_factory, tmp_path):
    v = signed_vehicle(vehicle_factory, tmp_path, speedup=FLIGHT_SPEEDUP)
    hb = signed_heartbeat(v.gcs, v)
    assert hb._link_id == 1, f"GCS link id in the signature is {hb._link_id}, expected 1"
    t = AutopilotTester(v)
    home = t.home()
    items = sample_mission(home, alt_m=20.0)
    t.upload(items)
    rec = t.record()
    t.arm()
    t.start_mission(0, len(items) - 1)
    t.wait_mission_active(5.0)
    budget = flight_budget_s(mission_ne_alt(home, items), 5.0, extra_s=240.0)
    last = len(items) - 1
    t.wait("MISSION_ITEM_REACHED", budget, lambda m: m.seq == last, "last item reached")
    t.wait_landed_disarmed(30.0, 10.0, "after NAV_LAND")
    unsigned = [m.get_type() for m in rec.all("HEARTBEAT") if not m._signed]
    assert not unsigned, f"unsigned frames reached a signing client: {unsigned}"


def test_unsigned_wrong_key_and_replayed_commands_change_nothing(vehicle_factory, tmp_path):
    v = signed_vehicle(vehicle_factory, tmp_path)
    signed_heartbeat(v.gcs, v)
    assert mission_count(v) == 0
    # Capture a signed ARM, send it once (it arms), disarm, then replay the captured bytes.
    arm = v.gcs.mav.command_long_encode(v.sysid, 1, ARM, 0, 1, 0, 0, 0, 0, 0, 0)
    captured = arm.pack(v.gcs.mav)
    v.gcs.write(captured)
    ack = wait_for(v.gcs, "COMMAND_ACK", 3.0, lambda m: m.command == ARM, v.sysid, what="arm ack")
    assert ack.result == mavlink.MAV_RESULT_ACCEPTED, ack.to_dict()
    command_long(v.gcs, v.sysid, ARM, (0.0,))
    wait_for(v.gcs, "COMMAND_ACK", 3.0, lambda m: m.command == ARM, v.sysid, what="disarm ack")
    wait_until(lambda: not armed_now(v), 5.0, "disarmed")
    v.gcs.write(captured)
    assert_no_ack(v.gcs, ARM)
    assert not armed_now(v), "the replayed signed ARM armed the vehicle"

    items = sample_mission((0, 0, 0), alt_m=20.0)
    for name, conn in [("unsigned", attacker(v, 250)), ("wrong key", attacker(v, 251, OTHER_KEY))]:
        command_long(conn, v.sysid, ARM, (1.0,))
        conn.mav.mission_count_send(v.sysid, 1, len(items), 0)
        conn.mav.mission_clear_all_send(v.sysid, 1, 0)
        assert_no_ack(conn, ARM)
        got = collect(conn, ["MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"], 0.5)
        assert not got, f"{name}: the mission service answered: {[m.to_dict() for m in got]}"
        assert not armed_now(v), f"{name}: an ARM armed the vehicle"
        assert mission_count(v) == 0, f"{name}: the mission changed"
        conn.close()
    assert "dropped a frame" in v.stderr_text(), "drops are not logged"


def test_mavproxy_signing_module_reads_params(vehicle_factory, tmp_path):
    v = signed_vehicle(vehicle_factory, tmp_path)
    mavproxy = Path(sys.executable).parent / "mavproxy.py"
    assert mavproxy.exists(), f"{mavproxy} missing: MAVProxy is in tests_py/requirements.txt"
    workdir = tmp_path / "mavproxy"
    workdir.mkdir()
    argv = [
        sys.executable, str(mavproxy), "--master", f"udpout:127.0.0.1:{v.gcs_bind_port}",
        "--non-interactive", "--default-modules", "signing,param", "--state-basedir", str(workdir),
        "--cmd", f"signing key {PASSPHRASE}; param fetch",
    ]
    proc = subprocess.Popen(argv, cwd=workdir, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)
    lines: list[str] = []
    try:
        sel = selectors.DefaultSelector()
        sel.register(proc.stdout, selectors.EVENT_READ)
        deadline = time.monotonic() + 60.0  # wall: MAVProxy start-up on a loaded machine
        received = None
        while time.monotonic() < deadline and received is None:
            if not sel.select(timeout=0.5):
                continue
            line = proc.stdout.readline()
            if not line:
                break
            lines.append(line.rstrip())
            if line.startswith("Received ") and "parameters" in line:
                received = int(line.split()[1])
        assert received is not None, "MAVProxy read no parameters; output:\n" + "\n".join(lines[-30:])
        assert received > 50, f"MAVProxy received only {received} parameters"
        assert "Setup signing key" in "\n".join(lines)
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=5)


def test_unsigned_api_link_serves_mavsdk_while_the_gcs_link_stays_enforced(
        vehicle_factory, tmp_path, mavsdk_factory):
    from mavsdk.plugins.action import Action
    from mavsdk.plugins.telemetry import Telemetry

    v = signed_vehicle(vehicle_factory, tmp_path, speedup=FLIGHT_SPEEDUP,
                       extra=["--unsigned-link", "api"])
    bad = attacker(v, 250)
    command_long(bad, v.sysid, ARM, (1.0,))
    assert_no_ack(bad, ARM)
    assert not armed_now(v), "an unsigned ARM on the GCS link armed the vehicle"
    bad.close()

    system = mavsdk_factory(mavsdk_udpin_url(v)).first_autopilot(timeout_s=10.0)
    telemetry, action = Telemetry(system), Action(system)
    wait_until(telemetry.health_all_ok, 10.0, "MAVSDK health_all_ok")
    bounded(action.set_takeoff_altitude, 10.0, timeout_s=10, what="set_takeoff_altitude")
    bounded(action.arm, timeout_s=10, what="arm")
    bounded(action.takeoff, timeout_s=10, what="takeoff")
    wait_until(lambda: telemetry.position().relative_altitude_m > 8.0, v.wall_s(60.0),
               "MAVSDK sees the climb to 10 m")
    bounded(action.land, timeout_s=10, what="land")
    wait_until(lambda: not telemetry.armed(), v.wall_s(90.0), "landed and disarmed")


def test_the_stored_key_is_enforced_after_a_restart_and_replays_stay_refused(
        vehicle_factory, tmp_path):
    v = signed_vehicle(vehicle_factory, tmp_path)
    signed_heartbeat(v.gcs, v)
    stored = v.state_dir / "signing.key"
    assert stored.stat().st_mode & 0o777 == 0o600
    arm = v.gcs.mav.command_long_encode(v.sysid, 1, ARM, 0, 1, 0, 0, 0, 0, 0, 0)
    captured = arm.pack(v.gcs.mav)
    v.gcs.write(captured)
    wait_for(v.gcs, "COMMAND_ACK", 3.0, lambda m: m.command == ARM, v.sysid, what="arm ack")
    command_long(v.gcs, v.sysid, ARM, (0.0,))
    wait_until(lambda: not armed_now(v), 5.0, "disarmed")

    v.stop_clean()
    v.extra_args = []  # no --signing-key: the stored key applies
    v.start(wait_heartbeat=False)
    signed_heartbeat(v.gcs, v, "signed heartbeat after the restart")
    assert "signing on" in v.stderr_text()
    v.gcs.write(captured)
    assert_no_ack(v.gcs, ARM)
    bad = attacker(v, 250)
    command_long(bad, v.sysid, ARM, (1.0,))
    assert_no_ack(bad, ARM)
    assert not armed_now(v), "after the restart an unsigned or replayed ARM armed the vehicle"
    bad.close()


def test_unsigned_setup_signing_on_the_gcs_link_does_not_change_the_key(vehicle_factory, tmp_path):
    v = signed_vehicle(vehicle_factory, tmp_path)
    stored = (v.state_dir / "signing.key").read_text()
    bad = attacker(v, 250)
    bad.mav.setup_signing_send(v.sysid, 1, OTHER_KEY, 0)
    # A peer holding the key it tried to set still gets nothing.
    bad.setup_signing(OTHER_KEY, sign_outgoing=True)
    command_long(bad, v.sysid, ARM, (1.0,))
    assert_no_ack(bad, ARM)
    assert (v.state_dir / "signing.key").read_text() == stored
    assert not armed_now(v)
    bad.close()
    # The real key still commands the vehicle.
    command_long(v.gcs, v.sysid, ARM, (1.0,))
    ack = wait_for(v.gcs, "COMMAND_ACK", 3.0, lambda m: m.command == ARM, v.sysid, what="arm ack")
    assert ack.result == mavlink.MAV_RESULT_ACCEPTED


def test_a_key_file_readable_by_others_is_refused_in_one_line(vehicle_factory, tmp_path):
    path = key_file(tmp_path, mode=0o644)
    v = vehicle_factory(extra_args=["--signing-key", str(path)], start=False)
    v.start(wait_heartbeat=False)
    rc = v.proc.wait(timeout=10)
    err = v.stderr_text().strip().splitlines()
    assert rc != 0
    assert err and "0644" in err[-1] and "chmod 600" in err[-1], err[-3:]


def test_a_first_key_by_setup_signing_on_the_api_link_is_enforced_and_never_logged(
        vehicle_factory, tmp_path):
    tlog = tmp_path / "run.tlog"
    v = vehicle_factory(extra_args=["--tlog", str(tlog)])
    api = udpout_connection(v.api_bind_port, source_system=240, source_component=190)
    api.mav.setup_signing_send(v.sysid, 1, KEY, 0)
    wait_until(lambda: (v.state_dir / "signing.key").exists(), 5.0, "key stored")
    assert (v.state_dir / "signing.key").stat().st_mode & 0o777 == 0o600
    v.gcs.setup_signing(KEY, sign_outgoing=True)
    signed_heartbeat(v.gcs, v, "signed heartbeat once the key is set")
    bad = attacker(v, 250)
    command_long(bad, v.sysid, ARM, (1.0,))
    assert_no_ack(bad, ARM)
    bad.close()
    api.close()
    v.stop_clean()
    assert KEY not in tlog.read_bytes(), "the tlog recorded the key (SETUP_SIGNING)"
    assert tlog.stat().st_size > 0
