#!/usr/bin/env python3
"""Writes tests/data/signing_vectors.json: MAVLink 2 frames signed by pymavlink.

Run once from the repository root (after `make venv`):

    tests_py/.venv/bin/python tests/data/make_signing_vectors.py

Each vector holds one frame packed twice by pymavlink with the same sequence number: unsigned,
and signed after `mavfile.setup_signing(key, sign_outgoing=True, initial_timestamp=T,
link_id=L)`. tests/signing.rs checks that hexpilot verifies the signed bytes and produces them
exactly by signing the unsigned ones. The script also checks that pymavlink accepts its own
signed frames and refuses them with another key, so a vector is never a frame pymavlink itself
would reject.
"""

import hashlib
import json
import pathlib
import types

import pymavlink
from pymavlink import mavutil
from pymavlink.dialects.v20 import common as mavlink2

OUT = pathlib.Path(__file__).with_name("signing_vectors.json")

# The passphrase rule of MAVProxy's `signing key` and QGroundControl: SHA-256 of the text.
PASSPHRASE = "hexpilot signing test"
PASSPHRASE_KEY = hashlib.sha256(PASSPHRASE.encode("ascii")).digest()
HEX_KEY = bytes(range(0x20, 0x40))
OTHER_KEY = hashlib.sha256(b"not the key").digest()


def packer(src_system, src_component, seq, key=None, link_id=0, timestamp=0):
    """A pymavlink MAVLink object, signing through mavfile.setup_signing when a key is given."""
    mav = mavlink2.MAVLink(None, srcSystem=src_system, srcComponent=src_component)
    mav.seq = seq
    if key is not None:
        holder = types.SimpleNamespace(mav=mav)
        mavutil.mavfile.setup_signing(
            holder, key, sign_outgoing=True, initial_timestamp=timestamp, link_id=link_id
        )
    return mav


def messages():
    """(name, src system, src component, message builder) of each vector."""
    return [
        (
            "heartbeat_gcs",
            255,
            190,
            lambda m: m.heartbeat_encode(
                mavlink2.MAV_TYPE_GCS, mavlink2.MAV_AUTOPILOT_INVALID, 0, 0, mavlink2.MAV_STATE_ACTIVE
            ),
        ),
        (
            "command_long_arm",
            255,
            190,
            lambda m: m.command_long_encode(
                1, 1, mavlink2.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0
            ),
        ),
        (
            "mission_item_int",
            255,
            190,
            lambda m: m.mission_item_int_encode(
                1, 1, 3, mavlink2.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, mavlink2.MAV_CMD_NAV_WAYPOINT,
                0, 1, 0.0, 2.0, 0.0, float("nan"), 473_977_420, 85_455_970, 30.0,
                mavlink2.MAV_MISSION_TYPE_MISSION,
            ),
        ),
        (
            "heartbeat_vehicle",
            1,
            1,
            lambda m: m.heartbeat_encode(
                mavlink2.MAV_TYPE_HELICOPTER, mavlink2.MAV_AUTOPILOT_PX4, 0x01, 0, mavlink2.MAV_STATE_STANDBY
            ),
        ),
    ]


def accepted_by_pymavlink(frame, key):
    """Whether a pymavlink receiver with `key` that refuses unsigned frames accepts `frame`."""
    rx = mavlink2.MAVLink(None, srcSystem=2, srcComponent=2)
    rx.robust_parsing = True
    rx.signing.secret_key = key
    rx.signing.allow_unsigned_callback = lambda _mav, _msgid: False
    msgs = rx.parse_buffer(frame) or []
    return any(m.get_type() != "BAD_DATA" for m in msgs)


def main():
    cases = [
        ("passphrase", PASSPHRASE, PASSPHRASE_KEY, 0, 1),
        ("hex", None, HEX_KEY, 7, 300_000_000_000),
    ]
    vectors = []
    for key_name, passphrase, key, link_id, timestamp in cases:
        for seq, (name, sysid, compid, build) in enumerate(messages()):
            ts = timestamp + seq
            plain = build(packer(sysid, compid, seq)).pack(packer(sysid, compid, seq))
            tx = packer(sysid, compid, seq, key, link_id, ts)
            signed = build(tx).pack(tx)
            assert tx.signing.timestamp == ts + 1, "pymavlink increments after signing"
            assert accepted_by_pymavlink(signed, key), name
            assert not accepted_by_pymavlink(signed, OTHER_KEY), name
            vectors.append(
                {
                    "name": f"{name}_{key_name}",
                    "passphrase": passphrase,
                    "key_hex": key.hex(),
                    "link_id": link_id,
                    "timestamp": ts,
                    "unsigned_hex": bytes(plain).hex(),
                    "signed_hex": bytes(signed).hex(),
                }
            )
    doc = {
        "generator": "tests/data/make_signing_vectors.py",
        "pymavlink": pymavlink.__version__ if hasattr(pymavlink, "__version__") else "2.4.50",
        "other_key_hex": OTHER_KEY.hex(),
        "vectors": vectors,
    }
    OUT.write_text(json.dumps(doc, indent=1) + "\n")
    print(f"wrote {len(vectors)} vectors to {OUT}")


if __name__ == "__main__":
    main()
