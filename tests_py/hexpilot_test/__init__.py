"""hexpilot's end-to-end test support: start a real vehicle process, talk to it over real UDP
with pymavlink and MAVSDK, wait for messages with timeouts that never hang.

Modules, one concern each:
- `link`: pymavlink connections and waits (wait_for, drain, command_long, capture)
- `process`: the vehicle process (Vehicle, InstanceLease, start/stop, clean exit)
- `waits`: wait_until and bounded (blocking calls with a backstop)
- `params`: parameters over pymavlink and their metadata ranges
- `missions`: mission upload/download as clients do it, Item, sample_mission
- `geometry`: distances, polygons, waypoint passes, flight budgets
- `recording`: Recorder / BackgroundRecorder, STATUSTEXT joining, timeline dump
- `state`: PX4 modes, armed, mission state, home, FLIGHT_SPEEDUP
- `mavsdk_client`: MAVSDK client, positions, mission items, landed-and-disarmed wait
- `tester`: AutopilotTester, the façade: connect, upload, arm, start, wait for a state

Tests import from the package: `from hexpilot_test import Vehicle, wait_for, ...`.
"""

from __future__ import annotations

from .link import (  # noqa: F401
    capture,
    collect,
    command_ack,
    command_long,
    drain,
    mavlink,
    mavutil,
    send_gcs_heartbeat,
    set_message_rate,
    udpout_connection,
    wait_for,
)
from .process import (  # noqa: F401
    API_BIND_BASE,
    API_REMOTE_BASE,
    check_clean_exit,
    die_with_parent,
    GCS_BIND_BASE,
    gcs_udpin,
    hexpilot_bin,
    instance_ports,
    INSTANCE_RANGE,
    InstanceLease,
    iter_lines,
    LOCK_DIR,
    REPO_ROOT,
    START_TIMEOUT_S,
    STOP_TIMEOUT_S,
    udp_port_free,
    udp_port_of,
    Vehicle,
)
from .waits import (  # noqa: F401
    bounded,
    wait_until,
)
from .params import (  # noqa: F401
    encode_param_id,
    fetch_all_params,
    out_of_range_value,
    param_id_str,
    param_range,
    read_param,
)
from .missions import (  # noqa: F401
    assert_items_equal,
    download_mission,
    f32,
    Item,
    mission_ne_alt,
    sample_mission,
    send_item,
    upload_mission,
)
from .geometry import (  # noqa: F401
    approach_report,
    closest_approach_3d_m,
    closest_approach_m,
    dist3d_m,
    distance_m,
    far_when_reached,
    flight_budget_s,
    inside_polygon,
    offset_deg,
    passes_in_order,
    REACHED_SLACK_M,
)
from .recording import (  # noqa: F401
    BackgroundRecorder,
    dump_timeline,
    Recorder,
    statustexts,
)
from .state import (  # noqa: F401
    FLIGHT_SPEEDUP,
    home_of,
    is_armed,
    MISSION_STATE_ACTIVE,
    MISSION_STATE_COMPLETE,
    px4_custom_mode_of,
    PX4_HOLD_MODE,
    PX4_MISSION_MODE,
    px4_mode,
    PX4_MODES,
)
from .mavsdk_client import (  # noqa: F401
    mavsdk_mission_items,
    mavsdk_udpin_url,
    mavsdk_udpout_url,
    MavsdkClient,
    MavsdkPositions,
    quiet_mavsdk_logs,
    wait_landed_disarmed,
    Wp,
)
from .tester import (  # noqa: F401
    ACK_TIMEOUT_S,
    AutopilotTester,
)

__all__ = [
    "ACK_TIMEOUT_S",
    "API_BIND_BASE",
    "API_REMOTE_BASE",
    "approach_report",
    "assert_items_equal",
    "AutopilotTester",
    "BackgroundRecorder",
    "bounded",
    "capture",
    "check_clean_exit",
    "closest_approach_3d_m",
    "closest_approach_m",
    "collect",
    "command_ack",
    "command_long",
    "die_with_parent",
    "dist3d_m",
    "distance_m",
    "download_mission",
    "drain",
    "dump_timeline",
    "encode_param_id",
    "f32",
    "far_when_reached",
    "fetch_all_params",
    "flight_budget_s",
    "FLIGHT_SPEEDUP",
    "GCS_BIND_BASE",
    "gcs_udpin",
    "hexpilot_bin",
    "home_of",
    "inside_polygon",
    "instance_ports",
    "INSTANCE_RANGE",
    "InstanceLease",
    "is_armed",
    "Item",
    "iter_lines",
    "LOCK_DIR",
    "mavlink",
    "mavsdk_mission_items",
    "mavsdk_udpin_url",
    "mavsdk_udpout_url",
    "MavsdkClient",
    "MavsdkPositions",
    "mavutil",
    "mission_ne_alt",
    "MISSION_STATE_ACTIVE",
    "MISSION_STATE_COMPLETE",
    "offset_deg",
    "out_of_range_value",
    "param_id_str",
    "param_range",
    "passes_in_order",
    "px4_custom_mode_of",
    "PX4_HOLD_MODE",
    "PX4_MISSION_MODE",
    "px4_mode",
    "PX4_MODES",
    "quiet_mavsdk_logs",
    "REACHED_SLACK_M",
    "read_param",
    "Recorder",
    "REPO_ROOT",
    "sample_mission",
    "send_gcs_heartbeat",
    "send_item",
    "set_message_rate",
    "START_TIMEOUT_S",
    "statustexts",
    "STOP_TIMEOUT_S",
    "udp_port_free",
    "udp_port_of",
    "udpout_connection",
    "upload_mission",
    "Vehicle",
    "wait_for",
    "wait_landed_disarmed",
    "wait_until",
    "Wp",
]
