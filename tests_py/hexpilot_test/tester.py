"""`AutopilotTester`: one vehicle driven from a pymavlink ground station, step by step as a
client drives it (connect, upload, arm, start, wait for the states a flight goes through), like
PX4's MAVSDK-based AutopilotTester. Each step fails with what it waited for and what it saw."""

from __future__ import annotations

from typing import Callable, Optional

from .link import command_long, mavlink, wait_for
from .missions import Item, download_mission, upload_mission
from .process import START_TIMEOUT_S, Vehicle
from .recording import Recorder, statustexts
from .state import MISSION_STATE_ACTIVE, MISSION_STATE_COMPLETE, home_of, is_armed

ACK_TIMEOUT_S = 2.0  # wall clock: a COMMAND_ACK is one UDP round trip


class AutopilotTester:
    """Steps on `vehicle` over `conn` (default: the vehicle's GCS socket).

    Waits named `sim_s` are simulated seconds, scaled by the vehicle's --speedup. After
    `record()` every message from the vehicle is kept in `self.rec`, so a test can check the
    whole flight afterwards; the steps that wait read through the recorder then."""

    def __init__(self, vehicle: Vehicle, conn=None):
        self.vehicle = vehicle
        self.conn = conn if conn is not None else vehicle.gcs
        self.rec: Optional[Recorder] = None

    def connect(self, timeout_s: float = START_TIMEOUT_S):
        """The next HEARTBEAT from the vehicle (wall clock)."""
        return wait_for(self.conn, "HEARTBEAT", timeout_s, src_system=self.vehicle.sysid,
                        what="vehicle heartbeat")

    def home(self) -> tuple[float, float, float]:
        """(lat_deg, lon_deg, alt_amsl_m) of HOME_POSITION."""
        return home_of(self.vehicle, self.conn)

    def upload(self, items: list[Item], mission_type: int = 0, **kwargs) -> list:
        """Upload (see missions.upload_mission for legacy / nack_int) and require ACCEPTED;
        returns the requests the vehicle sent."""
        ack, requests = upload_mission(self.conn, self.vehicle, items, mission_type, **kwargs)
        assert ack.type == mavlink.MAV_MISSION_ACCEPTED, ack.to_dict()
        return requests

    def download(self, mission_type: int = 0, legacy: bool = False):
        """(MISSION_COUNT, item messages) as a client downloads them."""
        return download_mission(self.conn, self.vehicle, mission_type, legacy)

    def record(self) -> Recorder:
        """Keep every message from the vehicle from now on (in `self.rec`)."""
        self.rec = Recorder(self.conn, self.vehicle.sysid)
        return self.rec

    def _recorder(self) -> Recorder:
        assert self.rec is not None, "call record() before the steps that wait on the recorder"
        return self.rec

    def command(self, command: int, params=(), what: str = ""):
        """COMMAND_LONG to the vehicle and its final COMMAND_ACK (IN_PROGRESS, sent while the
        vehicle plans, is skipped), which must be ACCEPTED (the failure shows the ACK and every
        STATUSTEXT so far)."""
        rec = self._recorder()
        command_long(self.conn, self.vehicle.sysid, command, params)
        what = what or f"command {command}"
        ack = rec.wait_for("COMMAND_ACK", ACK_TIMEOUT_S,
                           lambda m: m.command == command
                           and m.result != mavlink.MAV_RESULT_IN_PROGRESS,
                           f"{what} ack")
        if ack.result != mavlink.MAV_RESULT_ACCEPTED:
            rec.run_for(self.vehicle.wall_s(0.5, slack_s=0.1))  # the STATUSTEXT with the reason
            raise AssertionError(f"{what}: {ack.to_dict()}; STATUSTEXT {statustexts(rec)}")
        return ack

    def arm(self):
        return self.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, (1.0,), "arm")

    def start_mission(self, first: int, last: int):
        """pymavlink's set_mode_auto(): MISSION_START with p1 = first item, p2 = last item."""
        return self.command(mavlink.MAV_CMD_MISSION_START, (float(first), float(last)),
                            "MISSION_START")

    def wait(self, msg_type: str, sim_s: float, predicate: Optional[Callable] = None,
             what: str = ""):
        """The next `msg_type` from the vehicle satisfying `predicate`, within `sim_s`."""
        return self._recorder().wait_for(msg_type, self.vehicle.wall_s(sim_s), predicate, what)

    def wait_mission_active(self, sim_s: float, what: str = "mission ACTIVE"):
        return self.wait("MISSION_CURRENT", sim_s,
                         lambda m: m.mission_state == MISSION_STATE_ACTIVE, what)

    def wait_mission_complete(self, sim_s: float, what: str = "mission COMPLETE"):
        return self.wait("MISSION_CURRENT", sim_s,
                         lambda m: m.mission_state == MISSION_STATE_COMPLETE, what)

    def wait_landed_disarmed(self, ground_sim_s: float, disarm_sim_s: float = 10.0,
                             what: str = "after landing") -> None:
        """On the ground (EXTENDED_SYS_STATE) within `ground_sim_s`, then disarmed (HEARTBEAT)
        within `disarm_sim_s`."""
        self.wait("EXTENDED_SYS_STATE", ground_sim_s,
                  lambda m: m.landed_state == mavlink.MAV_LANDED_STATE_ON_GROUND, "on ground")
        self.wait("HEARTBEAT", disarm_sim_s, lambda m: not is_armed(m), f"disarmed {what}")
