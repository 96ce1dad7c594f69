"""Datagrams for the soak: random bytes, MAVLink 1 frames, and CRC-valid MAVLink 2 frames of
every message hexpilot handles, with absurd fields (NaN/inf, huge counts, out-of-range enums,
tiny intervals).

State rule (so the soak can demand that mission, fence and parameters are *exactly* as before):
frames addressed to the vehicle (its system id, or 0 = broadcast) that could change stored state
carry values the vehicle must refuse (PARAM_SET NaN/inf/out of range/wrong type/unknown name,
MISSION_COUNT above MIS_ITEMS_MAX or of an unknown type, ARM with param1 not 1, MISSION_CLEAR_ALL
never). The same messages with random, possibly valid, content go to system id OTHER_SYSID,
which the vehicle must ignore. Requests that only read or tune streams (PARAM_REQUEST_*,
MISSION_REQUEST_*, REQUEST_MESSAGE, SET_MESSAGE_INTERVAL at 1 us, REQUEST_DATA_STREAM at
65535 Hz, ...) go to the vehicle with any values.
"""

from __future__ import annotations

import random
import struct

from pymavlink.dialects.v10 import common as mav1
from pymavlink.dialects.v20 import common as mav2

OTHER_SYSID = 250
NAN = float("nan")
INF = float("inf")

# Every MAV_CMD hexpilot handles (src/sim/commands.rs), plus unknown ones.
COMMANDS = [20, 21, 22, 176, 178, 192, 224, 246, 300, 400, 410, 510, 511, 512, 519, 520]
UNKNOWN_COMMANDS = [0, 1, 999, 31000, 42424, 65535]
# Commands whose effect is not stored state (mission, fence, params): any values are fine.
STATELESS = {410, 510, 511, 512, 519, 520, 246}
# Commands that could change the current mission item: only to OTHER_SYSID with random values.
MISSION_CURRENT_CMDS = {224}
STREAM_IDS = [0, 1, 24, 30, 31, 32, 33, 42, 74, 147, 242, 245, 148, 300, 9999, 65535]
PARAM_NAMES = [b"MIS_TAKEOFF_ALT", b"MIS_ITEMS_MAX", b"HEX_EXP_MAX", b"COM_ARM_CHK",
               b"MPC_XY_CRUISE", b"HEX_CELL_M", b"MIS_DIST_1WP", b"BAT1_CAPACITY"]


def absurd_float(rng: random.Random) -> float:
    return rng.choice([NAN, INF, -INF, 0.0, -1.0, 1.0, 1e-45, 1e38, -1e38, 3.4e38, 65535.0,
                       2.0**31, -(2.0**31), 21196.0, rng.uniform(-1e9, 1e9)])


def absurd_int(rng: random.Random, bits: int, signed: bool = False) -> int:
    if signed:
        lo, hi = -(2 ** (bits - 1)), 2 ** (bits - 1) - 1
    else:
        lo, hi = 0, 2**bits - 1
    return rng.choice([lo, hi, 0, 1, hi - 1, rng.randint(lo, hi)])


def refused_param_value(rng: random.Random) -> float:
    """A PARAM_SET value every hexpilot parameter refuses, as REAL32 (NaN, inf, far out of
    range) and as INT32 sent byte-wise (these bit patterns are negative or above 2.1e9)."""
    return rng.choice([NAN, INF, -INF, -1e30, 3e38])


class Builder:
    """Packs messages as MAVLink 2 (CRC-valid) or MAVLink 1 from rotating source ids."""

    def __init__(self, rng: random.Random):
        self.rng = rng
        self.v2 = [mav2.MAVLink(None, srcSystem=s, srcComponent=c) for s, c in
                   ((200, 1), (255, 0), (245, 190), (1, 1), (0, 0))]
        self.v1 = [mav1.MAVLink(None, srcSystem=s, srcComponent=c) for s, c in
                   ((201, 1), (255, 190))]

    def pack2(self, msg) -> bytes:
        return msg.pack(self.rng.choice(self.v2))

    def pack1(self, msg) -> bytes:
        return msg.pack(self.rng.choice(self.v1))


def command_frames(b: Builder, sysid: int) -> list:
    rng = b.rng
    out = []
    for cmd in COMMANDS + UNKNOWN_COMMANDS:
        target = sysid if (cmd in STATELESS or cmd not in MISSION_CURRENT_CMDS) else OTHER_SYSID
        p = [absurd_float(rng) for _ in range(7)]
        if cmd == 400 and target == sysid:
            p[0] = rng.choice([NAN, 2.0, -1e30, 0.5, INF])  # never a valid arm (1.0)
        if cmd == 511:  # SET_MESSAGE_INTERVAL: tiny, zero, off, absurd, heartbeat included
            p[0] = float(rng.choice(STREAM_IDS))
            p[1] = rng.choice([1.0, 0.0, -1.0, 5.0, 1e9, NAN, -5.0])
        if cmd == 512:
            p[0] = float(rng.choice(STREAM_IDS))
        out.append(mav2.MAVLink_command_long_message(target, rng.choice([0, 1, 99]), cmd,
                                                     absurd_int(rng, 8), *p))
        out.append(mav2.MAVLink_command_int_message(
            target, rng.choice([0, 1]), absurd_int(rng, 8), cmd, absurd_int(rng, 8),
            absurd_int(rng, 8), *p[:4], absurd_int(rng, 32, True), absurd_int(rng, 32, True),
            p[6]))
    # The same commands with random content, to a system that is not the vehicle.
    for cmd in COMMANDS:
        p = [absurd_float(rng) for _ in range(7)]
        out.append(mav2.MAVLink_command_long_message(OTHER_SYSID, 1, cmd, 0, *p))
    return out


def mission_frames(b: Builder, sysid: int) -> list:
    rng = b.rng
    mtype = lambda: rng.choice([0, 1, 2, 255, 77])  # noqa: E731
    return [
        # To the vehicle: counts it must refuse (above MIS_ITEMS_MAX) or of unknown types.
        mav2.MAVLink_mission_count_message(sysid, 1, rng.choice([10001, 40000, 65535]), mtype()),
        mav2.MAVLink_mission_count_message(sysid, 1, rng.randint(1, 65535), rng.choice([77, 200])),
        # Items and requests nobody asked for, with absurd fields.
        mav2.MAVLink_mission_item_int_message(
            sysid, 1, absurd_int(rng, 16), absurd_int(rng, 8), absurd_int(rng, 16),
            absurd_int(rng, 8), absurd_int(rng, 8), *[absurd_float(rng) for _ in range(4)],
            absurd_int(rng, 32, True), absurd_int(rng, 32, True), absurd_float(rng), mtype()),
        mav2.MAVLink_mission_item_message(
            sysid, 1, absurd_int(rng, 16), absurd_int(rng, 8), absurd_int(rng, 16),
            absurd_int(rng, 8), absurd_int(rng, 8), *[absurd_float(rng) for _ in range(7)],
            mtype()),
        mav2.MAVLink_mission_request_int_message(sysid, 1, absurd_int(rng, 16), mtype()),
        mav2.MAVLink_mission_request_message(sysid, 1, absurd_int(rng, 16), mtype()),
        mav2.MAVLink_mission_request_list_message(sysid, rng.choice([0, 1]), mtype()),
        mav2.MAVLink_mission_ack_message(sysid, 1, absurd_int(rng, 8), mtype()),
        mav2.MAVLink_mission_set_current_message(sysid, 1, rng.choice([10001, 40000, 65535])),
        # Anything, to another system: must be ignored.
        mav2.MAVLink_mission_count_message(OTHER_SYSID, 1, rng.randint(0, 20), rng.choice([0, 1])),
        mav2.MAVLink_mission_clear_all_message(OTHER_SYSID, 1, mtype()),
        mav2.MAVLink_mission_set_current_message(OTHER_SYSID, 1, rng.randint(0, 5)),
        mav2.MAVLink_mission_item_int_message(
            OTHER_SYSID, 1, rng.randint(0, 3), 3, 16, 0, 1, 0, 0, 0, 0, 473977420, 85455940, 20.0,
            0),
    ]


def param_frames(b: Builder, sysid: int) -> list:
    rng = b.rng
    name = rng.choice(PARAM_NAMES + [b"", b"\xff" * 16, b"NO_SUCH_PARAM", rng.randbytes(16)])
    return [
        mav2.MAVLink_param_request_list_message(sysid, rng.choice([0, 1])),
        mav2.MAVLink_param_request_read_message(sysid, 1, name, absurd_int(rng, 16, True)),
        # To the vehicle: a value or type it must refuse.
        mav2.MAVLink_param_set_message(sysid, rng.choice([0, 1]), rng.choice(PARAM_NAMES),
                                       refused_param_value(rng), rng.choice([6, 9])),
        mav2.MAVLink_param_set_message(sysid, 1, rng.choice(PARAM_NAMES), 1.0,
                                       rng.choice([0, 1, 2, 3, 4, 5, 7, 8, 10, 11, 200])),
        mav2.MAVLink_param_set_message(sysid, 1, b"NO_SUCH_PARAM", absurd_float(rng), 9),
        # Possibly valid values, to another system.
        mav2.MAVLink_param_set_message(OTHER_SYSID, 1, rng.choice(PARAM_NAMES),
                                       absurd_float(rng), rng.choice([6, 9])),
    ]


def other_frames(b: Builder, sysid: int) -> list:
    rng = b.rng
    return [
        mav2.MAVLink_heartbeat_message(absurd_int(rng, 8), absurd_int(rng, 8), absurd_int(rng, 8),
                                       absurd_int(rng, 32), absurd_int(rng, 8), absurd_int(rng, 8)),
        mav2.MAVLink_set_mode_message(rng.choice([sysid, OTHER_SYSID]), absurd_int(rng, 8),
                                      absurd_int(rng, 32)),
        mav2.MAVLink_request_data_stream_message(sysid, rng.choice([0, 1]), absurd_int(rng, 8),
                                                 rng.choice([65535, 0, 1, 50000]),
                                                 rng.choice([0, 1, 7])),
        mav2.MAVLink_ping_message(absurd_int(rng, 64), absurd_int(rng, 32), rng.choice([0, 1]), 0),
    ]


def valid_pool(rng: random.Random, sysid: int, size: int) -> list[bytes]:
    """`size` CRC-valid frames (MAVLink 2, some MAVLink 1) of every handled message."""
    b = Builder(rng)
    pool: list[bytes] = []
    while len(pool) < size:
        msgs = (command_frames(b, sysid) + mission_frames(b, sysid) + param_frames(b, sysid)
                + other_frames(b, sysid))
        for m in msgs:
            pool.append(b.pack2(m))
            if rng.random() < 0.15:
                try:
                    pool.append(b.pack1(mav1_twin(m)))
                except (AttributeError, struct.error, TypeError):
                    pass  # messages MAVLink 1 cannot carry
    rng.shuffle(pool)
    return pool[:size]


def mav1_twin(m2):
    """The same message built with the MAVLink 1 dialect (extensions dropped)."""
    cls = getattr(mav1, type(m2).__name__)
    names = [n for n in cls.fieldnames]
    return cls(*[getattr(m2, n) for n in names])


def datagram(rng: random.Random, pool: list[bytes], i: int) -> bytes:
    """The i-th fuzz datagram: a mix of valid frames, mutated frames and random bytes."""
    kind = i % 8
    if kind == 0:
        return rng.randbytes(rng.randint(1, 300))
    if kind == 1:  # truncated
        f = rng.choice(pool)
        return f[: rng.randint(1, max(1, len(f) - 1))]
    if kind == 2:  # bad CRC
        f = bytearray(rng.choice(pool))
        f[-1] ^= 0x5A
        return bytes(f)
    if kind == 3:  # unknown message id with a v2 header
        payload = rng.randbytes(rng.randint(0, 255))
        msgid = rng.choice([0xFFFFFF, 0xABCDE, 60000, 12000, 299])
        hdr = struct.pack("<BBBBBBBHB", 0xFD, len(payload), rng.choice([0, 1, 0xFF]), 0, i & 0xFF,
                          200, 1, msgid & 0xFFFF, msgid >> 16)
        return hdr + payload + rng.randbytes(2)
    if kind == 4:  # several frames in one datagram
        return b"".join(rng.choice(pool) for _ in range(rng.randint(2, 6)))
    return rng.choice(pool)  # CRC-valid frames: 3 in 8
