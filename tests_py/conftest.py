"""Fixtures for hexpilot's end-to-end tests: every test starts its own vehicle process.

- `vehicle_factory(speedup=1.0, extra_args=(), start=True)` -> Vehicle on a fresh --instance
  (ports 18570+N, 14580+N, 14540+N all free, N locked against concurrent runs), its own
  --state-dir and a --gcs-remote pointing at a pymavlink udpin socket (`vehicle.gcs`).
  At teardown every vehicle still running gets SIGTERM and must exit 0 without a panic.
- `vehicle`: one such vehicle at speedup 1, already heartbeating.
- `mavsdk_factory(url)` -> hexpilot_test.MavsdkClient, destroyed at teardown.

The support code (process, pymavlink, missions, MAVSDK, the AutopilotTester façade) is the
`hexpilot_test` package beside this file.
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

import hexpilot_test as ht  # noqa: E402
from hexpilot_test import mavsdk_udpin_url  # noqa: E402


@pytest.fixture
def vehicle_factory(tmp_path):
    made: list[tuple[ht.Vehicle, ht.InstanceLease]] = []

    def make(speedup: float = 1.0, extra_args=(), start: bool = True) -> ht.Vehicle:
        lease = ht.InstanceLease()
        idx = len(made)
        state_dir = tmp_path / f"state{idx}"
        state_dir.mkdir()
        v = ht.Vehicle(
            instance=lease.n,
            state_dir=state_dir,
            log_dir=tmp_path,
            gcs=ht.gcs_udpin(),
            speedup=speedup,
            extra_args=list(extra_args),
        )
        made.append((v, lease))
        if start:
            v.start()
        return v

    yield make

    problems = []
    for v, lease in made:
        try:
            if v.running():
                v.stop_clean()
        except AssertionError as e:
            problems.append(f"vehicle instance {v.instance}: {e}")
        finally:
            v.gcs.close()
            lease.release()
    if problems:
        pytest.fail("teardown: " + "\n".join(problems), pytrace=False)


@pytest.fixture
def vehicle(vehicle_factory) -> ht.Vehicle:
    return vehicle_factory()


@pytest.fixture
def mavsdk_factory():
    clients: list[ht.MavsdkClient] = []
    ht.quiet_mavsdk_logs()

    def make(url: str) -> ht.MavsdkClient:
        c = ht.MavsdkClient(url)
        clients.append(c)
        return c

    yield make
    for c in clients:
        c.close()




@pytest.fixture
def drone(vehicle, mavsdk_factory):
    """A MAVSDK System for `vehicle`, connected with udpin on its API remote port."""
    client = mavsdk_factory(mavsdk_udpin_url(vehicle))
    return client.first_autopilot(timeout_s=10.0)


@pytest.fixture
def flight_vehicle(vehicle_factory) -> ht.Vehicle:
    """For flying tests: a vehicle at --speedup hexpilot_test.FLIGHT_SPEEDUP (env
    HEXPILOT_TEST_SPEEDUP, default 20); scale simulated-time waits with vehicle.wall_s()."""
    return vehicle_factory(speedup=ht.FLIGHT_SPEEDUP)


@pytest.fixture
def flight_drone(flight_vehicle, mavsdk_factory):
    """A MAVSDK System for `flight_vehicle` (udpin on its API remote port), health_all_ok."""
    from mavsdk.plugins.telemetry import Telemetry

    system = mavsdk_factory(mavsdk_udpin_url(flight_vehicle)).first_autopilot(timeout_s=10.0)
    telemetry = Telemetry(system)
    ht.wait_until(telemetry.health_all_ok, 10.0, "MAVSDK health_all_ok")
    return system
