"""MAVSDK (native 4.x binding, synchronous API): a ground-station client, quiet logs, position
samples, mission items from metre offsets, and the landed-and-disarmed wait."""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass

from .geometry import offset_deg
from .waits import bounded, wait_until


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


def quiet_mavsdk_logs(min_level_name: str = "WARN") -> None:
    """Keep MAVSDK's console logging to warnings and above."""
    from mavsdk import LogLevel, log_subscribe

    min_level = LogLevel[min_level_name]

    def handler(level, message, file, line):
        return level < min_level  # True suppresses the default print

    log_subscribe(handler)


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



def mavsdk_udpin_url(v) -> str:
    """MAVSDK binds the vehicle's API remote port; the vehicle sends first."""
    return f"udpin://127.0.0.1:{v.api_remote_port}"


def mavsdk_udpout_url(v) -> str:
    """MAVSDK sends to the vehicle's bound API port; MAVSDK heartbeats first."""
    return f"udpout://127.0.0.1:{v.api_bind_port}"
