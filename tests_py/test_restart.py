"""Changed parameters, the mission and the fence survive a restart on the same --state-dir."""

import pytest

from hexpilot_test import (
    Item,
    assert_items_equal,
    download_mission,
    home_of,
    mavlink,
    offset_deg,
    param_id_str,
    param_range,
    read_param,
    sample_mission,
    upload_mission,
    wait_for,
)


def test_restart_keeps_params_mission_and_fence(vehicle):
    conn = vehicle.gcs
    home = home_of(vehicle)
    default = read_param(conn, vehicle, "RTL_RETURN_ALT").param_value
    rng = param_range("RTL_RETURN_ALT")
    new = 57.0 if default != 57.0 else 58.0
    if rng:
        assert rng[0] <= new <= rng[1]
    conn.mav.param_set_send(vehicle.sysid, 0, b"RTL_RETURN_ALT", new, mavlink.MAV_PARAM_TYPE_REAL32)
    echo = wait_for(conn, "PARAM_VALUE", 2.0, predicate=lambda m: param_id_str(m) == "RTL_RETURN_ALT",
                    src_system=vehicle.sysid)
    assert echo.param_value == pytest.approx(new)

    mission = sample_mission(home)
    ack, _ = upload_mission(conn, vehicle, mission)
    assert ack.type == mavlink.MAV_MISSION_ACCEPTED
    lat0, lon0, _ = home
    circle = [Item(mavlink.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION, mavlink.MAV_FRAME_GLOBAL,
                   (30.0, 0, 0, 0), *offset_deg(lat0, lon0, 150, 150), 0.0, autocontinue=0)]
    ack, _ = upload_mission(conn, vehicle, circle, mission_type=mavlink.MAV_MISSION_TYPE_FENCE)
    assert ack.type == mavlink.MAV_MISSION_ACCEPTED

    files_before = sorted(p.name for p in vehicle.state_dir.iterdir())
    assert files_before, "nothing written to --state-dir"

    vehicle.restart()  # SIGTERM, exit 0, start again on the same instance and state dir

    after = read_param(conn, vehicle, "RTL_RETURN_ALT")
    assert after.param_value == pytest.approx(new), f"RTL_RETURN_ALT {after.param_value} after restart"
    assert after.param_count == echo.param_count
    _, got = download_mission(conn, vehicle)
    assert_items_equal(mission, got, legacy=False)
    _, fence = download_mission(conn, vehicle, mission_type=mavlink.MAV_MISSION_TYPE_FENCE)
    assert_items_equal(circle, fence, legacy=False)
    # No temporary files left behind by the atomic writes.
    leftovers = [p.name for p in vehicle.state_dir.iterdir() if "tmp" in p.name.lower()]
    assert not leftovers, f"temporary files left in state dir: {leftovers}"


def test_fresh_state_dir_has_defaults(vehicle_factory):
    """A change in one vehicle's state dir does not leak into another's."""
    a = vehicle_factory()
    before = read_param(a.gcs, a, "RTL_RETURN_ALT").param_value
    a.gcs.mav.param_set_send(a.sysid, 0, b"RTL_RETURN_ALT", before + 1.0,
                             mavlink.MAV_PARAM_TYPE_REAL32)
    wait_for(a.gcs, "PARAM_VALUE", 2.0, predicate=lambda m: param_id_str(m) == "RTL_RETURN_ALT",
             src_system=a.sysid)
    b = vehicle_factory()
    assert read_param(b.gcs, b, "RTL_RETURN_ALT").param_value == pytest.approx(before)
