#!/usr/bin/env python3
"""The MAVSDK mission example against hexpilot: connect, wait for health, upload four
waypoints with speeds, arm, fly the mission, return to launch and wait until landed.

    make run &                      # or: target/release/hexpilot run --speedup 10
    tests_py/.venv/bin/python examples/mavsdk_mission.py [udpin://127.0.0.1:14540]

Uses the synchronous API of the `mavsdk` 4.x native binding (pinned in tests_py/requirements.txt).
"""
import math
import sys
import time

from mavsdk import ComponentType, Configuration, Mavsdk
from mavsdk.plugins.action import Action
from mavsdk.plugins.mission import Mission, MissionItem, MissionPlan
from mavsdk.plugins.telemetry import Telemetry

URL = sys.argv[1] if len(sys.argv) > 1 else "udpin://127.0.0.1:14540"


def offset(lat, lon, north_m, east_m):
    """A point north_m / east_m from (lat, lon)."""
    return (lat + north_m / 111_320.0, lon + east_m / (111_320.0 * math.cos(math.radians(lat))))


def waypoint(lat, lon, alt_m, speed, fly_through=True):
    return MissionItem(latitude_deg=lat, longitude_deg=lon, relative_altitude_m=alt_m,
                       speed_m_s=speed, is_fly_through=fly_through, acceptance_radius_m=3.0,
                       gimbal_pitch_deg=math.nan, gimbal_yaw_deg=math.nan,
                       camera_action=MissionItem.CameraAction.NONE, loiter_time_s=math.nan,
                       camera_photo_interval_s=math.nan, yaw_deg=math.nan,
                       camera_photo_distance_m=math.nan,
                       vehicle_action=MissionItem.VehicleAction.NONE)


def main():
    sdk = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
    sdk.add_any_connection(URL)
    system = sdk.first_autopilot(10.0)
    if system is None:
        sys.exit(f"no autopilot on {URL}; is `make run` running?")
    telemetry, action, mission = Telemetry(system), Action(system), Mission(system)
    while not telemetry.health_all_ok():
        print("waiting for health_all_ok ...")
        time.sleep(1)
    home = telemetry.home()
    lat, lon = home.latitude_deg, home.longitude_deg
    square = [(150, 0), (150, 150), (0, 150), (0, 0)]
    items = [waypoint(*offset(lat, lon, n, e), 40.0, speed) for (n, e), speed in zip(square, (8, 10, 10, 6))]
    mission.set_return_to_launch_after_mission(False)
    mission.upload_mission(MissionPlan(items))
    print(f"uploaded {len(items)} waypoints; arming")
    action.arm()
    mission.start_mission()
    while not mission.is_mission_finished():
        p = mission.mission_progress()
        pos = telemetry.position()
        print(f"item {p.current}/{p.total}  alt {pos.relative_altitude_m:5.1f} m")
        time.sleep(1)
    print("mission finished; returning to launch")
    action.return_to_launch()
    while telemetry.in_air() or telemetry.armed():
        time.sleep(1)
    print("landed and disarmed")
    sdk.destroy()


if __name__ == "__main__":
    main()
