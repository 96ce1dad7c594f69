"""Parameters over pymavlink (PARAM_REQUEST_READ, fetch-all) and their ranges from the repo's
params/*.toml metadata."""

from __future__ import annotations

import time
from typing import TYPE_CHECKING, Optional

from .link import wait_for
from .process import REPO_ROOT

if TYPE_CHECKING:
    from .process import Vehicle


def encode_param_id(name: str) -> bytes:
    return name.encode("ascii")


def param_id_str(m) -> str:
    pid = m.param_id
    if isinstance(pid, bytes):
        pid = pid.decode("ascii", errors="replace")
    return pid.rstrip("\x00")


def read_param(conn, vehicle: Vehicle, name: str, timeout_s: float = 2.0):
    """PARAM_REQUEST_READ by name; returns the PARAM_VALUE (retries once, like a client)."""
    last_err = None
    for _ in range(2):
        conn.mav.param_request_read_send(vehicle.sysid, 0, encode_param_id(name), -1)
        try:
            return wait_for(
                conn,
                "PARAM_VALUE",
                timeout_s / 2,
                predicate=lambda m: param_id_str(m) == name,
                src_system=vehicle.sysid,
                what=f"PARAM_VALUE {name}",
            )
        except AssertionError as e:
            last_err = e
    raise last_err


def fetch_all_params(conn, vehicle: Vehicle, timeout_s: float = 10.0) -> dict:
    """pymavlink param_fetch_all(); collect PARAM_VALUEs until every index 0..count-1 arrived.
    Returns {'count': n, 'by_index': {i: msg}, 'counts_seen': set()}."""
    conn.target_system, conn.target_component = vehicle.sysid, 0
    conn.param_fetch_start = 0
    conn.param_fetch_all()
    by_index: dict[int, object] = {}
    counts_seen: set[int] = set()
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        m = conn.recv_match(type="PARAM_VALUE", blocking=True, timeout=0.5)
        if m is None or m.get_srcSystem() != vehicle.sysid:
            continue
        counts_seen.add(m.param_count)
        if m.param_index != 65535:
            by_index[m.param_index] = m
        if len(counts_seen) == 1 and len(by_index) == m.param_count:
            break
    return {"by_index": by_index, "counts_seen": counts_seen}


def param_range(name: str) -> Optional[tuple[float, float]]:
    """(min, max) of a parameter from the repo's params/*.toml metadata, if it is there."""
    import tomllib

    for path in sorted((REPO_ROOT / "params").glob("*.toml")):
        with open(path, "rb") as f:
            doc = tomllib.load(f)
        for p in doc.get("param", []):
            if p.get("name") == name and "min" in p and "max" in p:
                return float(p["min"]), float(p["max"])
    return None


def out_of_range_value(name: str) -> float:
    """A value above the parameter's max (absurd if the metadata is not found)."""
    rng = param_range(name)
    return rng[1] * 10 + 1000.0 if rng else 1e9
