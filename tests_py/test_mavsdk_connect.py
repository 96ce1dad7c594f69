"""MAVSDK (native 4.x binding) finds the vehicle as an autopilot and reports it healthy
(HEARTBEAT from compid 1, SYS_STATUS sensor bits), over both UDP directions on the API link."""

import math
import time

import pytest

from hexpilot_test import bounded, mavsdk_udpin_url, mavsdk_udpout_url, wait_until


def _health_text(telemetry) -> str:
    return str(telemetry.health())


@pytest.mark.parametrize("mode", ["udpin", "udpout"])
def test_first_autopilot_and_health_all_ok(vehicle, mavsdk_factory, mode):
    from mavsdk import Autopilot
    from mavsdk.plugins.telemetry import FlightMode, Telemetry

    url = mavsdk_udpin_url(vehicle) if mode == "udpin" else mavsdk_udpout_url(vehicle)
    client = mavsdk_factory(url)
    system = client.first_autopilot(timeout_s=10.0)
    assert system.has_autopilot()
    assert system.is_connected()
    assert system.get_system_id() == vehicle.sysid
    assert system.autopilot_type() == Autopilot.PX4, system.autopilot_type()

    telemetry = Telemetry(system)
    deadline = time.monotonic() + 10.0
    while time.monotonic() < deadline and not telemetry.health_all_ok():
        time.sleep(0.1)
    assert telemetry.health_all_ok(), f"health_all_ok false after 10 s: {_health_text(telemetry)}"
    assert not telemetry.armed()
    assert telemetry.flight_mode() != FlightMode.UNKNOWN, telemetry.flight_mode()


def test_info_reports_version(drone):
    from mavsdk.plugins.info import Info, InfoError

    info = Info(drone)
    version = None

    def got_version():
        nonlocal version
        try:
            version = info.get_version()
            return True
        except InfoError:
            return False

    wait_until(got_version, 6.0, "MAVSDK Info.get_version() (needs AUTOPILOT_VERSION)")
    assert (version.flight_sw_major, version.flight_sw_minor) >= (1, 0), str(version)


def test_telemetry_position_and_home(drone):
    """The streams MAVSDK scripts wait on: position (GLOBAL_POSITION_INT) and home."""
    from mavsdk.plugins.telemetry import Telemetry

    telemetry = Telemetry(drone)
    wait_until(lambda: telemetry.health().is_home_position_ok, 6.0, "is_home_position_ok")
    home = telemetry.home()
    wait_until(lambda: math.isfinite(telemetry.position().latitude_deg), 3.0, "a position fix")
    pos = telemetry.position()
    # Standing on the ground at home.
    assert abs(pos.latitude_deg - home.latitude_deg) < 1e-5, (str(pos), str(home))
    assert abs(pos.longitude_deg - home.longitude_deg) < 1e-5, (str(pos), str(home))
    assert abs(pos.relative_altitude_m) < 1.0, str(pos)
    assert bounded(telemetry.in_air, timeout_s=2, what="in_air") is False
