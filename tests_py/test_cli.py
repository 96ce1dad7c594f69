"""The command-line contract: help text, a port already in use, signals."""

import re
import signal
import socket
import subprocess
import time

import pytest

from hexpilot_test import check_clean_exit, drain, hexpilot_bin, iter_lines, wait_for

RUN_FLAGS = ["--instance", "--bind", "--gcs-remote", "--api-remote", "--home", "--params",
             "--state-dir", "--speedup", "--tlog"]
# Flags with a default that the help must state (--tlog is off unless given).
FLAGS_WITH_DEFAULT = ["--instance", "--bind", "--gcs-remote", "--api-remote", "--home",
                      "--params", "--state-dir", "--speedup"]


def _help(*args) -> str:
    r = subprocess.run([str(hexpilot_bin()), *args], capture_output=True, text=True, timeout=10)
    assert r.returncode == 0, f"{' '.join(args)} exited {r.returncode}: {r.stderr}"
    return r.stdout + r.stderr


def _flag_paragraph(text: str, flag: str) -> str:
    """The help text from `flag` up to the next flag's line."""
    lines = text.splitlines()
    for i, ln in enumerate(lines):
        if re.search(rf"(^|[\s,]){re.escape(flag)}([\s=<\[,]|$)", ln):
            j = i + 1
            while j < len(lines) and not re.match(r"^\s*(-\w,\s*)?--[a-z]", lines[j]):
                j += 1
            return "\n".join(lines[i:j])
    return ""


def test_top_level_help_mentions_run_and_every_flag():
    text = _help("--help")
    assert "run" in text
    missing = [f for f in RUN_FLAGS if f not in text]
    assert not missing, f"`hexpilot --help` does not mention {missing}:\n{text}"


def test_run_help_documents_every_flag_with_default():
    text = _help("run", "--help")
    missing = [f for f in RUN_FLAGS if f not in text]
    assert not missing, f"`hexpilot run --help` does not mention {missing}:\n{text}"
    no_default = [f for f in FLAGS_WITH_DEFAULT if "default" not in _flag_paragraph(text, f).lower()]
    assert not no_default, f"`hexpilot run --help` states no default for {no_default}:\n{text}"


def _wait_exit(proc, timeout_s=5.0):
    try:
        return proc.wait(timeout=timeout_s)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()
        raise AssertionError(f"process still running {timeout_s:.0f} s after start; expected it to fail")


def test_second_vehicle_on_same_instance_fails_with_one_line(vehicle, tmp_path):
    second = subprocess.Popen(
        [str(hexpilot_bin()), "run", "--instance", str(vehicle.instance),
         "--gcs-remote", f"127.0.0.1:{vehicle.gcs_remote_port}",
         "--state-dir", str(tmp_path / "second")],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )
    rc = _wait_exit(second)
    err = second.stderr.read()
    second.stdout.close()
    second.stderr.close()
    assert rc != 0, "second vehicle on a busy instance exited 0"
    lines = iter_lines(err)
    assert len(lines) == 1, f"expected one readable line on stderr, got {len(lines)}:\n{err}"
    ports = {str(vehicle.gcs_bind_port), str(vehicle.api_bind_port)}
    assert any(p in lines[0] for p in ports), f"error does not name port {ports}: {lines[0]!r}"
    assert "--instance" in lines[0], f"error does not name --instance: {lines[0]!r}"
    assert "panicked" not in err
    # The first vehicle is undisturbed.
    wait_for(vehicle.gcs, "HEARTBEAT", 3.0, src_system=vehicle.sysid)


def test_api_port_in_use_is_named(vehicle_factory):
    v = vehicle_factory(start=False)
    blocker = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    blocker.bind(("127.0.0.1", v.api_bind_port))
    try:
        v.start(wait_heartbeat=False)
        rc = _wait_exit(v.proc)
    finally:
        blocker.close()
    err = v.stderr_text()
    assert rc != 0
    lines = iter_lines(err)
    assert len(lines) == 1, f"expected one line on stderr, got:\n{err}"
    assert str(v.api_bind_port) in lines[0], lines[0]
    assert "--instance" in lines[0] or "--bind" in lines[0], lines[0]


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_signal_exits_zero(vehicle, sig):
    t0 = time.monotonic()
    rc = vehicle.stop(sig)
    elapsed = time.monotonic() - t0
    check_clean_exit(rc, vehicle.stderr_text(), signal.Signals(sig).name)
    assert elapsed < 3.0, f"took {elapsed:.1f} s to exit after {signal.Signals(sig).name}"


def test_home_flag_sets_home(vehicle_factory):
    lat, lon, alt = 46.5191, 6.5668, 402.0
    v = vehicle_factory(extra_args=["--home", f"{lat},{lon},{alt}"])
    from hexpilot_test import home_of

    hlat, hlon, halt = home_of(v)
    assert (hlat, hlon) == pytest.approx((lat, lon), abs=1e-6)
    assert halt == pytest.approx(alt, abs=0.5)
    gp = wait_for(v.gcs, "GLOBAL_POSITION_INT", 3.0, src_system=v.sysid)
    assert (gp.lat / 1e7, gp.lon / 1e7) == pytest.approx((lat, lon), abs=1e-5)
    assert gp.alt / 1e3 == pytest.approx(alt, abs=1.0)
    assert abs(gp.relative_alt) < 1000


def test_speedup_runs_simulated_time_faster(vehicle_factory):
    """--speedup 10: the vehicle's boot clock (time_boot_ms) runs ~10x faster than wall time."""
    v = vehicle_factory(speedup=10)
    first = wait_for(v.gcs, "GLOBAL_POSITION_INT", 3.0, src_system=v.sysid)
    t0 = time.monotonic()
    time.sleep(2.0)
    drain(v.gcs)
    last = wait_for(v.gcs, "GLOBAL_POSITION_INT", 3.0, src_system=v.sysid)
    wall = time.monotonic() - t0
    ratio = (last.time_boot_ms - first.time_boot_ms) / 1000.0 / wall
    assert 7.0 <= ratio <= 13.0, f"simulated/wall time ratio {ratio:.2f} at --speedup 10"
