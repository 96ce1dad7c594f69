"""The MAVSDK mission example, flown end to end over real UDP (docs/protocol.md, "Missions, fences,
rally" and "Flying"): connect, health_all_ok, upload waypoints with speeds, arm, start_mission,
follow mission_progress to the end, is_mission_finished, return_to_launch, landed and disarmed.

Every GLOBAL_POSITION_INT on the GCS link is recorded (25 Hz simulated) over the whole flight: each
waypoint must be passed, in order, within its acceptance radius (3-D, relative altitude), and the
return must end on the ground at home."""

import math
import os
import threading
import time

from hexpilot_test import (
    BackgroundRecorder,
    MISSION_STATE_COMPLETE,
    Wp,
    approach_report,
    bounded,
    distance_m,
    dump_timeline,
    far_when_reached,
    flight_budget_s,
    home_of,
    mavlink,
    mavsdk_mission_items,
    mavsdk_udpin_url,
    passes_in_order,
    set_message_rate,
    wait_landed_disarmed,
    wait_until,
)

# (north, east, relative alt, speed after it, fly-through, acceptance radius), within ~300 m.
WAYPOINTS = [
    Wp(80, 0, 30, speed_m_s=8.0, fly_through=False, radius_m=2.0),
    Wp(160, 120, 45, speed_m_s=10.0, fly_through=True, radius_m=4.0),
    Wp(60, 240, 30, speed_m_s=6.0, fly_through=True, radius_m=3.0),
    Wp(-60, 160, 35, speed_m_s=10.0, fly_through=False, radius_m=2.5),
    Wp(-40, 40, 30, speed_m_s=5.0, fly_through=False, radius_m=2.0),
]
POSITION_RATE_HZ = 25.0  # simulated; 0.4 m between samples at 10 m/s
HOME_TOLERANCE_M = 3.0  # horizontal, where the return must end
SPEED_TOLERANCE_MPS = 1.0


def test_mavsdk_mission_example(flight_vehicle, mavsdk_factory):
    from mavsdk.plugins.action import Action
    from mavsdk.plugins.mission import Mission, MissionPlan
    from mavsdk.plugins.telemetry import Telemetry

    vehicle = flight_vehicle
    home = home_of(vehicle)
    system = mavsdk_factory(mavsdk_udpin_url(vehicle)).first_autopilot(timeout_s=10.0)
    telemetry, action, mission = Telemetry(system), Action(system), Mission(system)
    wait_until(telemetry.health_all_ok, 10.0, "MAVSDK health_all_ok")

    rec = BackgroundRecorder(vehicle.gcs, vehicle.sysid)
    try:
        set_message_rate(vehicle.gcs, vehicle, mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT,
                         POSITION_RATE_HZ)
        progress, lock = [], threading.Lock()

        def on_progress(p, _ud=None):
            with lock:
                progress.append((p.current, p.total))

        mission.subscribe_mission_progress(on_progress)
        mission.set_return_to_launch_after_mission(False)
        items = mavsdk_mission_items(home, WAYPOINTS)
        bounded(mission.upload_mission, MissionPlan(items), timeout_s=30, what="upload_mission")
        bounded(action.arm, timeout_s=10, what="arm")
        t_start = time.monotonic()
        bounded(mission.start_mission, timeout_s=10, what="start_mission")

        budget = flight_budget_s([(w.north_m, w.east_m, w.rel_alt_m) for w in WAYPOINTS], 5.0)
        wait_until(mission.is_mission_finished, vehicle.wall_s(budget),
                   f"is_mission_finished (mission of {len(items)} items, {budget:.0f} s sim); "
                   f"progress so far {progress[-3:]}")
        t_finished = time.monotonic()
        assert telemetry.in_air(), "mission finished on the ground (it has no land item)"

        bounded(action.return_to_launch, timeout_s=10, what="return_to_launch")
        rtl_budget = flight_budget_s([], 5.0, extra_s=300.0) + 300.0
        wait_landed_disarmed(telemetry, vehicle.wall_s(rtl_budget), "landed and disarmed after RTL")
        time.sleep(vehicle.wall_s(1.0, slack_s=0.2))  # a few more samples on the ground
    finally:
        rec.stop()

    if os.environ.get("HEXPILOT_TEST_DUMP"):
        dump_timeline(rec, home, os.environ["HEXPILOT_TEST_DUMP"])

    # Progress: MAVSDK mapped MISSION_CURRENT to MissionItem indices up to total.
    with lock:
        seen = list(progress)
    assert seen, "no mission_progress update at all"
    assert all(t == len(items) for _, t in seen), f"progress totals {sorted({t for _, t in seen})}"
    currents = [c for c, _ in seen]
    assert currents == sorted(currents), f"mission_progress went backwards: {currents}"
    assert currents[-1] == len(items), f"last mission_progress {seen[-1]}, expected current=total"
    assert mission.is_mission_finished()

    # The vehicle's own view: every waypoint item reached, state COMPLETE at the end.
    reached = {m.seq for m in rec.all("MISSION_ITEM_REACHED")}
    wp_seqs = [2 * i for i in range(len(WAYPOINTS))]  # NAV_WAYPOINT, DO_CHANGE_SPEED per item
    assert set(wp_seqs) <= reached, f"MISSION_ITEM_REACHED seqs {sorted(reached)}, need {wp_seqs}"
    states = [m.mission_state for m in rec.all("MISSION_CURRENT")]
    assert MISSION_STATE_COMPLETE in states, f"no mission_state COMPLETE; states {sorted(set(states))}"

    # Position telemetry: each waypoint passed, in order, within its acceptance radius.
    samples = [(m._wall, m.lat / 1e7, m.lon / 1e7, m.relative_alt / 1e3)
               for m in rec.all("GLOBAL_POSITION_INT")]
    flight = [s for s in samples if t_start <= s[0] <= t_finished]
    assert len(flight) > 100, f"only {len(flight)} position samples during the mission"
    points = [(*w.latlon(home), w.rel_alt_m, w.radius_m) for w in WAYPOINTS]
    first, closest = passes_in_order(flight, points)
    reached_wall = {}
    for m in rec.all("MISSION_ITEM_REACHED"):
        reached_wall.setdefault(m.seq, m._wall)
    report = approach_report(samples, points, reached_wall, wp_seqs)
    assert all(f is not None for f in first), "waypoint not passed in order within its " \
        "acceptance radius:\n" + "\n".join(report)

    far = far_when_reached(samples, rec, [(seq, *pt) for seq, pt in zip(wp_seqs, points)])
    assert not far, "MISSION_ITEM_REACHED away from the waypoint: " + "; ".join(far)

    # The return ended on the ground at home.
    last = samples[-1]
    d_home = distance_m(last[1], last[2], home[0], home[1])
    assert d_home <= HOME_TOLERANCE_M, f"landed {d_home:.1f} m from home (allowed {HOME_TOLERANCE_M})"
    assert abs(last[3]) <= 2.0, f"final relative altitude {last[3]:.2f} m"

    # DO_CHANGE_SPEED: the leg after waypoint i is flown no faster than item i's speed.
    by_wall = rec.all("GLOBAL_POSITION_INT")
    legs = []
    for i in range(len(WAYPOINTS) - 1):
        t0, t1 = flight[first[i]][0], flight[first[i + 1]][0]
        speeds = [math.hypot(m.vx, m.vy) / 100.0 for m in by_wall if t0 < m._wall < t1]
        legs.append((i, WAYPOINTS[i].speed_m_s, max(speeds, default=0.0)))
    too_fast = [f"wp{i}->wp{i + 1}: max {v:.1f} m/s, item speed {s} m/s"
                for i, s, v in legs if v > s + SPEED_TOLERANCE_MPS]
    assert not too_fast, "legs flown faster than DO_CHANGE_SPEED allows: " + "; ".join(too_fast)
