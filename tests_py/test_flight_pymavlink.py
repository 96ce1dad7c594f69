"""A pymavlink script flying a mission (docs/protocol.md, "Missions, fences, rally"): legacy
MISSION_ITEM upload (the vehicle's MISSION_REQUEST_INT is NACKed with MAV_MISSION_UNSUPPORTED, so it
falls back to MISSION_REQUEST), arm, MISSION_START, a MISSION_ITEM_REACHED for every item, and at
the end of the NAV_LAND item: on the ground (EXTENDED_SYS_STATE) and disarmed."""

import pytest

from hexpilot_test import (
    AutopilotTester,
    distance_m,
    far_when_reached,
    flight_budget_s,
    mavlink,
    mission_ne_alt,
    sample_mission,
    set_message_rate,
    statustexts,
)


# 20 m: below the lowest flight level (HEX_ALT_MIN_M 30 m), reached by descending at the end of
# a leg; 35 m: between flight levels.
@pytest.mark.parametrize("alt_m", [20.0, 35.0])
def test_pymavlink_legacy_upload_mission_start_to_landing(flight_vehicle, alt_m):
    vehicle = flight_vehicle
    t = AutopilotTester(vehicle)
    home = t.home()
    items = sample_mission(home, alt_m=alt_m)

    requests = t.upload(items, legacy=True, nack_int=True)
    kinds = [k for k, _, _ in requests]
    assert "MISSION_REQUEST" in kinds, f"no legacy MISSION_REQUEST after the NACK: {requests}"
    served = sorted({seq for k, seq, _ in requests if k == "MISSION_REQUEST"})
    assert served == list(range(len(items))), f"legacy requests for seqs {served}"

    rec = t.record()
    set_message_rate(t.conn, vehicle, mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, 25.0)
    t.arm()
    t.start_mission(0, len(items) - 1)
    t.wait_mission_active(5.0)

    budget = flight_budget_s(mission_ne_alt(home, items), 5.0, extra_s=240.0)
    last_seq = len(items) - 1
    t.wait("MISSION_ITEM_REACHED", budget, lambda m: m.seq == last_seq,
           f"MISSION_ITEM_REACHED for the last item (seq {last_seq}) within {budget:.0f} s "
           f"sim; reached so far {sorted({m.seq for m in rec.all('MISSION_ITEM_REACHED')})}"
           f"; STATUSTEXT {statustexts(rec)}")
    t.wait_mission_complete(5.0)
    t.wait_landed_disarmed(30.0, 10.0, "after NAV_LAND")

    first_reached = []
    for m in rec.all("MISSION_ITEM_REACHED"):
        if m.seq not in first_reached:
            first_reached.append(m.seq)
    assert first_reached == list(range(len(items))), \
        f"MISSION_ITEM_REACHED order {first_reached}, expected every seq 0..{last_seq} in order"
    samples = [(m._wall, m.lat / 1e7, m.lon / 1e7, m.relative_alt / 1e3)
               for m in rec.all("GLOBAL_POSITION_INT")]
    wps = [(seq, it.lat_deg, it.lon_deg, it.z, it.params[1]) for seq, it in enumerate(items)
           if it.command == mavlink.MAV_CMD_NAV_WAYPOINT]
    far = far_when_reached(samples, rec, wps)
    assert not far, "MISSION_ITEM_REACHED away from the waypoint: " + "; ".join(far)
    landed = rec.all("GLOBAL_POSITION_INT")[-1]
    d = distance_m(landed.lat / 1e7, landed.lon / 1e7, items[-1].lat_deg, items[-1].lon_deg)
    assert d <= 3.0, f"landed {d:.1f} m from the NAV_LAND position"
    top = max(m.relative_alt / 1e3 for m in rec.all("GLOBAL_POSITION_INT"))
    assert top >= 20.0, f"highest relative altitude {top:.1f} m: the mission was not flown"
