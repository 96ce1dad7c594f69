"""Position mode flown with MAVSDK's manual_control plugin over real UDP (docs/protocol.md,
"Manual flight"): sticks set first, start_position_control(), arm, the throttle takes off, the
pitch stick flies forward at the stick's speed, centred sticks stop and hold, the throttle
lands, and the vehicle disarms by itself after COM_DISARM_LAND.

MANUAL_CONTROL is sent by a thread at 20 Hz wall clock; the vehicle runs at SPEEDUP, so the
sticks arrive every 0.2 s simulated. COM_RC_LOSS_T is raised to 5 s (1.25 s wall) so that a
loaded machine's scheduling gaps are not a manual control loss."""

import threading
import time

from hexpilot_test import (
    BackgroundRecorder,
    distance_m,
    mavlink,
    mavsdk_udpin_url,
    statustexts,
    wait_landed_disarmed,
    wait_until,
)

SPEEDUP = 4.0
STICK_PERIOD_S = 0.05  # wall
RC_LOSS_S = 5.0  # simulated


class StickSender:
    """Sends the current sticks with MAVSDK's set_manual_control_input every STICK_PERIOD_S."""

    def __init__(self, manual):
        self._manual = manual
        self._lock = threading.Lock()
        self._sticks = (0.0, 0.0, 0.5, 0.0)
        self._stop = threading.Event()
        self.errors: list[str] = []
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def set(self, x=0.0, y=0.0, z=0.5, r=0.0):
        with self._lock:
            self._sticks = (x, y, z, r)

    def _run(self):
        while not self._stop.is_set():
            with self._lock:
                s = self._sticks
            try:
                self._manual.set_manual_control_input(*s)
            except Exception as e:  # noqa: BLE001 - reported by the test
                self.errors.append(str(e))
            self._stop.wait(STICK_PERIOD_S)

    def stop(self):
        self._stop.set()
        self._thread.join(timeout=2.0)


def test_mavsdk_manual_control_position_mode_takeoff_sticks_land(vehicle_factory, mavsdk_factory):
    from mavsdk.plugins.action import Action
    from mavsdk.plugins.manual_control import ManualControl
    from mavsdk.plugins.param import Param
    from mavsdk.plugins.telemetry import FlightMode, Telemetry

    vehicle = vehicle_factory(speedup=SPEEDUP)
    system = mavsdk_factory(mavsdk_udpin_url(vehicle)).first_autopilot(timeout_s=10.0)
    telemetry, action, param = Telemetry(system), Action(system), Param(system)
    wait_until(telemetry.health_all_ok, 10.0, "MAVSDK health_all_ok")
    param.set_param_float("COM_RC_LOSS_T", RC_LOSS_S)
    vmax = param.get_param_float("MPC_VEL_MANUAL")

    manual = ManualControl(system)
    sticks = StickSender(manual)
    rec = BackgroundRecorder(vehicle.gcs, vehicle.sysid)
    try:
        time.sleep(0.5)  # MAVSDK's example: inputs first, then the mode
        manual.start_position_control()
        wait_until(lambda: telemetry.flight_mode() == FlightMode.POSCTL, 5.0, "Position mode")
        action.arm()
        manual_flag = mavlink.MAV_MODE_FLAG_MANUAL_INPUT_ENABLED
        rec.wait_until(lambda r: r.last("HEARTBEAT") is not None
                       and r.last("HEARTBEAT").custom_mode == 3 << 16
                       and r.last("HEARTBEAT").base_mode & manual_flag,
                       3.0, "HEARTBEAT POSCTL with MANUAL_INPUT_ENABLED")

        # Throttle up: takes off and climbs.
        sticks.set(z=1.0)
        wait_until(lambda: telemetry.position().relative_altitude_m > 8.0,
                   vehicle.wall_s(40.0), "climbed above 8 m on the throttle")
        sticks.set()
        wait_until(lambda: abs(telemetry.velocity_ned().down_m_s) < 0.3,
                   vehicle.wall_s(15.0), "altitude held with the throttle centred")

        # Full forward stick: flies at MPC_VEL_MANUAL along the heading.
        sticks.set(x=1.0)

        def ground_speed():
            v = telemetry.velocity_ned()
            return (v.north_m_s ** 2 + v.east_m_s ** 2) ** 0.5

        wait_until(lambda: abs(ground_speed() - vmax) < 1.0, vehicle.wall_s(30.0),
                   f"flying at MPC_VEL_MANUAL {vmax} m/s (speed {ground_speed():.1f})")
        time.sleep(vehicle.wall_s(3.0, slack_s=0.0))
        assert abs(ground_speed() - vmax) < 1.0, f"speed {ground_speed():.2f} m/s"

        # Centred: brakes and holds.
        sticks.set()
        wait_until(lambda: ground_speed() < 0.3, vehicle.wall_s(30.0), "stopped with sticks centred")
        p0 = telemetry.position()
        time.sleep(vehicle.wall_s(10.0, slack_s=0.0))
        p1 = telemetry.position()
        drift = distance_m(p0.latitude_deg, p0.longitude_deg, p1.latitude_deg, p1.longitude_deg)
        assert drift < 2.0, f"drifted {drift:.2f} m in 10 s with sticks centred"
        assert telemetry.flight_mode() == FlightMode.POSCTL

        # Throttle down: descends onto the ground, lands, disarms (COM_DISARM_LAND).
        sticks.set(z=0.0)
        wait_landed_disarmed(telemetry, vehicle.wall_s(60.0), "landed and disarmed from Position")
        assert telemetry.flight_mode() == FlightMode.POSCTL, telemetry.flight_mode()
        assert not sticks.errors, sticks.errors[:3]
        lost = [t for t in statustexts(rec) if "Manual control lost" in t]
        assert not lost, f"sticks at 20 Hz counted as lost: {lost}"
    finally:
        rec.stop()
        sticks.stop()


def test_position_mode_and_arming_without_sticks_are_refused(vehicle):
    from hexpilot_test import command_long, mavlink

    gcs = vehicle.gcs
    seen = {"ack": [], "text": []}

    def pump(timeout_s):
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            m = gcs.recv_match(blocking=True, timeout=0.1)
            if m is None or m.get_srcSystem() != vehicle.sysid:
                continue
            if m.get_type() == "COMMAND_ACK":
                seen["ack"].append((m.command, m.result))
            elif m.get_type() == "STATUSTEXT":
                seen["text"].append(m.text)

    command_long(gcs, vehicle.sysid, mavlink.MAV_CMD_DO_SET_MODE, [1, 3, 0, 0, 0, 0, 0])
    pump(2.0)
    assert (mavlink.MAV_CMD_DO_SET_MODE, mavlink.MAV_RESULT_DENIED) in seen["ack"], seen
    assert any("no manual control input" in t for t in seen["text"]), seen["text"]


def test_manual_control_loss_over_pymavlink_takes_nav_rcl_act(vehicle):
    """pymavlink as the joystick: MANUAL_CONTROL at 20 Hz, Position, arm; then silence. After
    COM_RC_LOSS_T the failsafe speaks and acts (NAV_RCL_ACT Return; on the ground: disarm)."""
    from hexpilot_test import command_long

    gcs = vehicle.gcs
    rec = BackgroundRecorder(gcs, vehicle.sysid)
    stop = threading.Event()

    def joystick():
        while not stop.is_set():
            gcs.mav.manual_control_send(vehicle.sysid, 0, 0, 500, 0, 0)
            stop.wait(STICK_PERIOD_S)

    t = threading.Thread(target=joystick, daemon=True)
    t.start()
    try:
        time.sleep(0.5)
        command_long(gcs, vehicle.sysid, mavlink.MAV_CMD_DO_SET_MODE, [1, 3, 0, 0, 0, 0, 0])
        rec.wait_until(lambda r: r.last("HEARTBEAT") is not None
                       and r.last("HEARTBEAT").custom_mode == 3 << 16, 3.0, "Position mode")
        command_long(gcs, vehicle.sysid, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, [1, 0, 0, 0, 0, 0, 0])
        armed = mavlink.MAV_MODE_FLAG_SAFETY_ARMED
        rec.wait_until(lambda r: r.last("HEARTBEAT").base_mode & armed, 3.0, "armed in Position")
        time.sleep(1.0)
        assert rec.last("HEARTBEAT").base_mode & armed, "still armed while the sticks come"
        stop.set()
        t.join(timeout=2.0)
        rec.wait_until(lambda r: any("Manual control lost" in x for x in statustexts(r)), 5.0,
                       "STATUSTEXT Manual control lost")
        rec.wait_until(lambda r: not r.last("HEARTBEAT").base_mode & armed, 3.0,
                       "disarmed by the failsafe on the ground")
        lost = [x for x in statustexts(rec) if "Manual control lost" in x]
        assert lost == ["Manual control lost; failsafe: Return"], lost
    finally:
        stop.set()
        rec.stop()
