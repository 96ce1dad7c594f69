"""A mission at 15 m, flown over real UDP with MAVSDK (docs/planner.md, level placement): the
legs are cruised at the altitude the items give (15 ± 2 m), and level flight between waypoints
stays near the 10 m/s cruise (never below 8 m/s away from the waypoints), as a helicopter pilot
would fly it; MAVSDK's mission progress reaches total/total.

Every GLOBAL_POSITION_INT on the GCS link is recorded at 25 Hz simulated over the mission; the
checks use the samples more than CORNER_M from every waypoint and from home, while the mission
runs (between the first waypoint reached and the last)."""

import math
import threading

from hexpilot_test import (
    BackgroundRecorder,
    Wp,
    bounded,
    distance_m,
    flight_budget_s,
    home_of,
    mavlink,
    mavsdk_mission_items,
    mavsdk_udpin_url,
    set_message_rate,
    wait_until,
)

ALT_M = 15.0
CRUISE_MPS = 10.0
# A square of 400 m sides at 15 m, flown through at 10 m/s.
WAYPOINTS = [
    Wp(400, 0, ALT_M, speed_m_s=CRUISE_MPS, fly_through=True, radius_m=5.0),
    Wp(400, 400, ALT_M, speed_m_s=CRUISE_MPS, fly_through=True, radius_m=5.0),
    Wp(0, 400, ALT_M, speed_m_s=CRUISE_MPS, fly_through=True, radius_m=5.0),
    Wp(0, 0, ALT_M, speed_m_s=CRUISE_MPS, fly_through=False, radius_m=3.0),
]
CORNER_M = 60.0  # braking into and accelerating out of a waypoint, horizontal
ALT_TOLERANCE_M = 2.0
MIN_SPEED_MPS = 8.0
POSITION_RATE_HZ = 25.0


def test_15m_mission_is_cruised_at_15m_without_slowing_down(flight_vehicle, mavsdk_factory):
    from mavsdk.plugins.action import Action
    from mavsdk.plugins.mission import Mission, MissionPlan
    from mavsdk.plugins.telemetry import Telemetry

    vehicle = flight_vehicle
    home = home_of(vehicle)
    system = mavsdk_factory(mavsdk_udpin_url(vehicle)).first_autopilot(timeout_s=10.0)
    telemetry, action, mission = Telemetry(system), Action(system), Mission(system)
    wait_until(telemetry.health_all_ok, 10.0, "MAVSDK health_all_ok")
    rec = BackgroundRecorder(vehicle.gcs, vehicle.sysid)
    progress, lock = [], threading.Lock()

    def on_progress(p, _ud=None):
        with lock:
            progress.append((p.current, p.total))

    try:
        set_message_rate(vehicle.gcs, vehicle, mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT,
                         POSITION_RATE_HZ)
        mission.subscribe_mission_progress(on_progress)
        mission.set_return_to_launch_after_mission(False)
        items = mavsdk_mission_items(home, WAYPOINTS)
        bounded(mission.upload_mission, MissionPlan(items), timeout_s=30, what="upload_mission")
        bounded(action.arm, timeout_s=30, what="arm")
        bounded(mission.start_mission, timeout_s=30, what="start_mission")
        budget = flight_budget_s([(w.north_m, w.east_m, w.rel_alt_m) for w in WAYPOINTS], 5.0)
        wait_until(mission.is_mission_finished, vehicle.wall_s(budget),
                   f"is_mission_finished ({budget:.0f} s sim); progress {progress[-3:]}")
        bounded(action.land, timeout_s=10, what="land")
    finally:
        rec.stop()

    with lock:
        seen = list(progress)
    assert seen and seen[-1] == (len(items), len(items)), f"mission progress {seen[-3:]}"

    reached = {}
    for m in rec.all("MISSION_ITEM_REACHED"):
        reached.setdefault(m.seq, m._wall)
    seqs = sorted(reached)
    assert len(seqs) >= len(WAYPOINTS), f"MISSION_ITEM_REACHED {seqs}"
    t0, t1 = reached[seqs[0]], reached[seqs[-1]]
    corners = [w.latlon(home) for w in WAYPOINTS] + [(home[0], home[1])]
    level = [m for m in rec.all("GLOBAL_POSITION_INT")
             if t0 < m._wall < t1
             and min(distance_m(m.lat / 1e7, m.lon / 1e7, la, lo) for la, lo in corners) > CORNER_M]
    assert len(level) > 200, f"only {len(level)} samples of level flight between the waypoints"
    alts = [m.relative_alt / 1e3 for m in level]
    speeds = [math.hypot(m.vx, m.vy) / 100.0 for m in level]
    worst_alt = max(alts, key=lambda a: abs(a - ALT_M))
    assert abs(worst_alt - ALT_M) <= ALT_TOLERANCE_M, \
        f"cruised at {min(alts):.1f}..{max(alts):.1f} m, items at {ALT_M} m"
    assert min(speeds) >= MIN_SPEED_MPS, \
        f"slowed to {min(speeds):.1f} m/s between waypoints (cruise {CRUISE_MPS} m/s)"
