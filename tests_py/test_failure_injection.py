"""Failure injection and wind over real UDP (docs/protocol.md, "Failure injection and wind").

MAVSDK's failure plugin: refused while SYS_FAILURE_EN is 0 (MAVSDK reads the parameter); enabled over MAVSDK's param plugin,
GPS off injected in flight turns MAVSDK's global-position health off, the vehicle lands without
position control (flight mode LAND) and disarms on the ground; FAILURE_TYPE_OK makes the health
good again. `hexpilot fly --wind SPD,DIR` flies a mission in the given wind and refuses a bad
value with a readable line."""

import json
import subprocess
from pathlib import Path

import pytest

from hexpilot_test import (
    bounded,
    hexpilot_bin,
    mavsdk_udpin_url,
    wait_landed_disarmed,
    wait_until,
)

ROOT = Path(__file__).resolve().parent.parent


def test_mavsdk_gps_off_in_flight_lands_and_ok_restores(flight_vehicle, mavsdk_factory):
    from mavsdk.plugins.action import Action
    from mavsdk.plugins.failure import Failure, FailureError, FailureResult, FailureType, FailureUnit
    from mavsdk.plugins.param import Param
    from mavsdk.plugins.telemetry import FlightMode, Telemetry

    vehicle = flight_vehicle
    system = mavsdk_factory(mavsdk_udpin_url(vehicle)).first_autopilot(timeout_s=10.0)
    telemetry, action, failure, param = Telemetry(system), Action(system), Failure(system), \
        Param(system)
    wait_until(telemetry.health_all_ok, 10.0, "MAVSDK health_all_ok")

    with pytest.raises(FailureError) as refused:
        bounded(failure.inject, FailureUnit.SENSOR_GPS, FailureType.OFF, 0, timeout_s=10,
                what="inject while disabled")
    # MAVSDK reads SYS_FAILURE_EN itself and answers DISABLED without sending; a client that
    # sends anyway gets DENIED (tests/it/failure_injection.rs).
    assert refused.value.result in (FailureResult.DISABLED, FailureResult.DENIED), \
        str(refused.value)

    bounded(param.set_param_int, "SYS_FAILURE_EN", 1, timeout_s=10, what="set SYS_FAILURE_EN")
    # MAVSDK's failure plugin reads SYS_FAILURE_EN when it starts: a new one sees the 1.
    failure.destroy()
    failure = Failure(system)
    bounded(action.set_takeoff_altitude, 12.0, timeout_s=10, what="set_takeoff_altitude")
    bounded(action.arm, timeout_s=10, what="arm")
    bounded(action.takeoff, timeout_s=10, what="takeoff")
    wait_until(lambda: telemetry.position().relative_altitude_m > 10.0,
               vehicle.wall_s(60.0), "climbing above 10 m")

    bounded(failure.inject, FailureUnit.SENSOR_GPS, FailureType.OFF, 0, timeout_s=10,
            what="inject GPS off")
    wait_until(lambda: not telemetry.health().is_global_position_ok, vehicle.wall_s(5.0),
               "MAVSDK health: global position not ok after GPS off")
    assert not telemetry.health().is_armable, "no position: not armable"
    wait_until(lambda: telemetry.flight_mode() == FlightMode.LAND, vehicle.wall_s(5.0),
               "flight mode LAND (position lost failsafe)")
    wait_landed_disarmed(telemetry, vehicle.wall_s(120.0), "landed and disarmed without GPS")

    bounded(failure.inject, FailureUnit.SENSOR_GPS, FailureType.OK, 0, timeout_s=10,
            what="inject GPS ok")
    wait_until(lambda: telemetry.health().is_global_position_ok, vehicle.wall_s(5.0),
               "MAVSDK health: global position ok again after FAILURE_TYPE_OK")
    wait_until(telemetry.health_all_ok, vehicle.wall_s(5.0), "health_all_ok after restore")


def run_cli(*args, timeout=300):
    return subprocess.run([str(hexpilot_bin()), *map(str, args)], capture_output=True, text=True,
                          timeout=timeout, cwd=ROOT)


def test_fly_with_wind_completes_and_bad_wind_is_refused(tmp_path):
    report = tmp_path / "report.json"
    r = run_cli("fly", ROOT / "examples" / "short_hop.plan", "--wind", "8,90", "--report", report)
    assert r.returncode == 0, f"{r.stdout}\n{r.stderr}"
    assert json.loads(report.read_text())["completed"] is True

    bad = run_cli("fly", ROOT / "examples" / "short_hop.plan", "--wind", "fast")
    assert bad.returncode != 0
    assert "--wind" in bad.stderr and "SPEED,DIR" in bad.stderr, bad.stderr
    too_strong = run_cli("fly", ROOT / "examples" / "short_hop.plan", "--wind", "80,90")
    assert too_strong.returncode != 0
    assert "SIM_WIND_SPD" in too_strong.stderr or "80" in too_strong.stderr, too_strong.stderr
