"""The parameter service (docs/protocol.md, "Parameters"): MAVSDK download and set, pymavlink
fetch-all, refusals."""

import math
import struct

import pytest

from hexpilot_test import (
    bounded,
    collect,
    drain,
    f32,
    fetch_all_params,
    mavlink,
    out_of_range_value,
    param_id_str,
    param_range,
    read_param,
    wait_for,
)

REQUIRED_REAL32 = ("MIS_TAKEOFF_ALT", "RTL_RETURN_ALT", "MPC_XY_CRUISE")


def _in_range_value(name: str, preferred: float) -> float:
    rng = param_range(name)
    if rng is None or rng[0] <= preferred <= rng[1]:
        return preferred
    return f32((rng[0] + rng[1]) / 2)


def test_mavsdk_get_all_params(vehicle, drone):
    from mavsdk.plugins.param import Param

    count = read_param(vehicle.gcs, vehicle, "MIS_TAKEOFF_ALT").param_count
    allp = bounded(Param(drone).get_all_params, timeout_s=30, what="get_all_params")
    names = [p.name for p in allp.int_params + allp.float_params + allp.custom_params]
    assert len(names) == count, f"MAVSDK got {len(names)} params, vehicle says param_count {count}"
    assert len(set(names)) == len(names), "duplicate parameter names"
    floats = {p.name: p.value for p in allp.float_params}
    for name in REQUIRED_REAL32:
        assert name in floats, f"{name} missing from MAVSDK's float params"
    rng = param_range("MIS_TAKEOFF_ALT")
    if rng:
        assert rng[0] <= floats["MIS_TAKEOFF_ALT"] <= rng[1]


def test_mavsdk_set_param_float_and_takeoff_altitude(vehicle, drone):
    from mavsdk.plugins.action import Action
    from mavsdk.plugins.param import Param

    param = Param(drone)
    v1 = _in_range_value("RTL_RETURN_ALT", 42.5)
    bounded(param.set_param_float, "RTL_RETURN_ALT", v1, timeout_s=15, what="set_param_float")
    got = bounded(param.get_param_float, "RTL_RETURN_ALT", timeout_s=15, what="get_param_float")
    assert got == pytest.approx(v1), f"RTL_RETURN_ALT read back {got}, set {v1}"

    action = Action(drone)
    v2 = _in_range_value("MIS_TAKEOFF_ALT", 7.5)
    bounded(action.set_takeoff_altitude, v2, timeout_s=15, what="set_takeoff_altitude")
    got = bounded(action.get_takeoff_altitude, timeout_s=15, what="get_takeoff_altitude")
    assert got == pytest.approx(v2), f"takeoff altitude read back {got}, set {v2}"
    # The vehicle's store changed, as seen by another client on the other link.
    pv = read_param(vehicle.gcs, vehicle, "MIS_TAKEOFF_ALT")
    assert pv.param_value == pytest.approx(v2)
    assert pv.param_type == mavlink.MAV_PARAM_TYPE_REAL32


def test_pymavlink_param_fetch_all(vehicle):
    got = fetch_all_params(vehicle.gcs, vehicle, timeout_s=10.0)
    by_index, counts = got["by_index"], got["counts_seen"]
    assert counts, "no PARAM_VALUE at all within 10 s of PARAM_REQUEST_LIST"
    assert len(counts) == 1, f"param_count not constant: {sorted(counts)}"
    (count,) = counts
    assert count > 0
    assert sorted(by_index) == list(range(count)), (
        f"indices received {len(by_index)} of {count}; missing "
        f"{sorted(set(range(count)) - set(by_index))[:20]}"
    )
    names = {param_id_str(m): m for m in by_index.values()}
    assert len(names) == count, "names not unique"
    for name in REQUIRED_REAL32:
        assert name in names, f"{name} not in PARAM_REQUEST_LIST answer"
        assert names[name].param_type == mavlink.MAV_PARAM_TYPE_REAL32, f"{name} type"
    # Reading by index returns the same name and index.
    idx = names["MIS_TAKEOFF_ALT"].param_index
    vehicle.gcs.mav.param_request_read_send(vehicle.sysid, 0, b"", idx)
    m = wait_for(vehicle.gcs, "PARAM_VALUE", 2.0, predicate=lambda m: m.param_index == idx,
                 src_system=vehicle.sysid)
    assert param_id_str(m) == "MIS_TAKEOFF_ALT"


def test_pymavlink_param_set_echo(vehicle):
    conn = vehicle.gcs
    value = _in_range_value("MPC_XY_CRUISE", 6.25)
    before = read_param(conn, vehicle, "MPC_XY_CRUISE")
    conn.mav.param_set_send(vehicle.sysid, 0, b"MPC_XY_CRUISE", value,
                            mavlink.MAV_PARAM_TYPE_REAL32)
    echo = wait_for(conn, "PARAM_VALUE", 2.0, predicate=lambda m: param_id_str(m) == "MPC_XY_CRUISE",
                    src_system=vehicle.sysid, what="PARAM_SET echo")
    assert echo.param_value == pytest.approx(value)
    assert echo.param_index == before.param_index
    assert echo.param_count == before.param_count
    assert echo.param_type == mavlink.MAV_PARAM_TYPE_REAL32


def _bad_values():
    return [
        ("above_max", out_of_range_value("MIS_TAKEOFF_ALT"), mavlink.MAV_PARAM_TYPE_REAL32),
        ("nan", float("nan"), mavlink.MAV_PARAM_TYPE_REAL32),
        ("infinity", float("inf"), mavlink.MAV_PARAM_TYPE_REAL32),
        # An INT32 sent for a REAL32 parameter (byte-wise encoded 5).
        ("wrong_type", struct.unpack("<f", struct.pack("<i", 5))[0], mavlink.MAV_PARAM_TYPE_INT32),
    ]


@pytest.mark.parametrize("label,value,ptype", _bad_values(), ids=[b[0] for b in _bad_values()])
def test_pymavlink_bad_param_set_refused(vehicle, label, value, ptype):
    conn = vehicle.gcs
    before = read_param(conn, vehicle, "MIS_TAKEOFF_ALT")
    drain(conn)
    conn.mav.param_set_send(vehicle.sysid, 0, b"MIS_TAKEOFF_ALT", value, ptype)
    # Refusal = echo of the unchanged value (PARAM_ERROR may come as well).
    echo = wait_for(conn, "PARAM_VALUE", 2.0,
                    predicate=lambda m: param_id_str(m) == "MIS_TAKEOFF_ALT",
                    src_system=vehicle.sysid, what=f"echo of refused set ({label})")
    assert not math.isnan(echo.param_value)
    assert echo.param_value == before.param_value, (
        f"{label}: echo {echo.param_value}, value before {before.param_value}"
    )
    assert echo.param_type == mavlink.MAV_PARAM_TYPE_REAL32
    after = read_param(conn, vehicle, "MIS_TAKEOFF_ALT")
    assert after.param_value == before.param_value, f"{label}: stored {after.param_value}"


def test_unknown_param_set_creates_nothing(vehicle):
    conn = vehicle.gcs
    before = read_param(conn, vehicle, "MIS_TAKEOFF_ALT")
    drain(conn)
    conn.mav.param_set_send(vehicle.sysid, 0, b"NO_SUCH_PARAM", 1.0, mavlink.MAV_PARAM_TYPE_REAL32)
    echoes = [m for m in collect(conn, "PARAM_VALUE", 1.0) if param_id_str(m) == "NO_SUCH_PARAM"]
    assert not echoes, f"vehicle echoed an unknown parameter: {echoes[0].to_dict()}"
    after = read_param(conn, vehicle, "MIS_TAKEOFF_ALT")
    assert after.param_count == before.param_count
