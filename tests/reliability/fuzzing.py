"""Random MAVLink frames with hostile field values (NaN, inf, huge numbers, wrong sysids),
built with the project's codec. Shared by the fig. 4 tests and benchmarks/fuzz_link.py."""

from __future__ import annotations

import math
import random

from gcs.link.codec import Codec, mavlink

_INT_RANGES = {
    "int8_t": (-128, 127), "uint8_t": (0, 255), "int16_t": (-32768, 32767), "uint16_t": (0, 65535),
    "int32_t": (-2**31, 2**31 - 1), "uint32_t": (0, 2**32 - 1), "int64_t": (-2**63, 2**63 - 1),
    "uint64_t": (0, 2**64 - 1),
}
HOSTILE_FLOATS = (math.nan, math.inf, -math.inf, 3.4e38, -3.4e38, 1e30, -1e30, 0.0, 1e-45)

#: What the vehicle sends and the app reads (vehicle.py's dispatch table).
TELEMETRY = ("HEARTBEAT", "ATTITUDE", "SCALED_PRESSURE", "SCALED_PRESSURE2", "GLOBAL_POSITION_INT", "VFR_HUD",
             "LOCAL_POSITION_NED", "SERVO_OUTPUT_RAW", "SYS_STATUS", "NAMED_VALUE_FLOAT", "STATUSTEXT",
             "COMMAND_ACK", "PARAM_VALUE", "SYSTEM_TIME", "MANUAL_CONTROL", "RC_CHANNELS_OVERRIDE")
#: What a ground station sends and the simulator acts on. Not SETUP_SIGNING: a random key
#: accepted while disarmed turns signing on, and every later unsigned frame is (rightly)
#: rejected, which would leave the rest of the fuzz unexercised.
COMMANDS = ("MANUAL_CONTROL", "RC_CHANNELS_OVERRIDE", "COMMAND_LONG", "COMMAND_INT", "SET_MODE", "PARAM_SET",
            "PARAM_REQUEST_READ", "PARAM_REQUEST_LIST", "REQUEST_DATA_STREAM", "SET_POSITION_TARGET_GLOBAL_INT",
            "SET_ATTITUDE_TARGET", "HEARTBEAT")


def _classes():
    by_name = {}
    for cls in mavlink.mavlink_map.values():
        by_name[cls.msgname] = cls
    return by_name


CLASSES = _classes()


class FrameFuzzer:
    """Valid frames (good CRC) whose fields are random and often hostile.

    Parameters
    ----------
    seed : int
    sysids : sequence of int
        Senders to use; ``p_sysid`` of the frames come from ``sysids[0]``, the rest from a
        random sysid (wrong sender).
    names : sequence of str
        Message names drawn with probability ``p_named``; otherwise any message of the dialect.
    """

    def __init__(self, seed: int, sysids=(1,), names=TELEMETRY, p_sysid=0.8, p_named=0.9,
                 p_hostile=0.3) -> None:
        self.rng = random.Random(seed)
        self.sysids = tuple(sysids)
        self.p_sysid = p_sysid
        self.names = [n for n in names if n in CLASSES]
        self.all = sorted(n for n in CLASSES if n != "SETUP_SIGNING" or n in self.names)
        self.p_named = p_named
        self.p_hostile = p_hostile
        self._codecs: dict[int, Codec] = {}
        self.counts = {"frames": 0, "wrong_sysid": 0, "hostile_floats": 0}

    def _codec(self, sysid: int) -> Codec:
        if sysid not in self._codecs:
            self._codecs[sysid] = Codec(sysid, 1)
        return self._codecs[sysid]

    def _float(self) -> float:
        r = self.rng
        if r.random() < self.p_hostile:
            self.counts["hostile_floats"] += 1
            return r.choice(HOSTILE_FLOATS)
        return r.gauss(0.0, 10.0 ** r.randint(-2, 5))

    def _int(self, t: str) -> int:
        lo, hi = _INT_RANGES[t]
        r = self.rng
        if r.random() < self.p_hostile:
            return r.choice((lo, hi, 0))
        return r.randint(lo, hi) if r.random() < 0.5 else max(lo, min(hi, r.randint(-1000, 1000)))

    def _value(self, t: str, n: int):
        if t == "char":
            k = self.rng.randint(0, n or 1)
            return bytes(self.rng.randint(32, 126) for _ in range(k))
        one = self._float if t in ("float", "double") else (lambda: self._int(t))
        return [one() for _ in range(n)] if n else one()

    def message(self, name: str | None = None):
        r = self.rng
        if name is None:
            name = r.choice(self.names) if r.random() < self.p_named else r.choice(self.all)
        cls = CLASSES[name]
        args = []
        for fname in cls.fieldnames:
            i = cls.ordered_fieldnames.index(fname)
            t = cls.fieldtypes[cls.fieldnames.index(fname)]
            n = cls.array_lengths[i]
            args.append(self._value(t, n))
        return cls(*args)

    def frame(self, name: str | None = None) -> bytes:
        r = self.rng
        sysid = self.sysids[0] if r.random() < self.p_sysid else r.randint(0, 255)
        if sysid != self.sysids[0]:
            self.counts["wrong_sysid"] += 1
        for _ in range(20):
            msg = self.message(name)
            try:
                data = self._codec(sysid).encode(msg)
            except (OverflowError, ValueError, TypeError, Exception):
                continue
            self.counts["frames"] += 1
            return data
        raise RuntimeError(f"could not build a {name} frame")


def random_bytes(n: int, seed: int) -> bytes:
    return random.Random(seed).randbytes(n)
