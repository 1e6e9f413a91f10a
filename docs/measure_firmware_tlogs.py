"""Print the figures docs/sensor-models.md quotes from real-firmware tlogs.

Usage (from the project root, with the evidence runs somewhere on disk)::

    python docs/measure_firmware_tlogs.py PATH/firmware-json-2026-12-16/*/mission.tlog

For each tlog: the boot's STATUSTEXTs and their times after boot (time_boot_ms), the
EKF_STATUS_REPORT flags over time, SYS_STATUS health over time, the largest heading jumps
in ATTITUDE, the yaw/roll scatter per phase, and relative_alt (the EKF's depth) against the
barometer (SCALED_PRESSURE, the one the firmware's EKF uses in ArduPilot's SITL): the lag
that fits best, the white residual, the EKF depth's own high-frequency noise.
"""

from __future__ import annotations

import math
import sys
from typing import Any

import numpy as np

from gcs.link import codec


def load(path: str) -> dict[str, Any]:
    codec.use_mavlink2()
    from pymavlink import mavutil

    conn = mavutil.mavlink_connection(path)
    rows: dict[str, list[tuple[float, ...]]] = {"ATT": [], "GPI": [], "SP": [], "EKF": [], "SYS": []}
    texts: list[tuple[float, str]] = []
    gnd: dict[str, float] = {}
    off: float | None = None  # time_boot_ms - tlog time, from the first stamped frame
    while (msg := conn.recv_match()) is not None:
        if msg.get_srcSystem() != 1:
            continue
        t, kind = msg._timestamp, msg.get_type()
        if off is None and hasattr(msg, "time_boot_ms"):
            off = msg.time_boot_ms / 1e3 - t
        boot_s = t  # tlog time; shifted to time after boot below
        if kind == "ATTITUDE":
            rows["ATT"].append((msg.time_boot_ms / 1e3, msg.roll, msg.yaw))
        elif kind == "GLOBAL_POSITION_INT":
            rows["GPI"].append((msg.time_boot_ms / 1e3, -msg.relative_alt / 1e3))
        elif kind == "SCALED_PRESSURE":
            rows["SP"].append((msg.time_boot_ms / 1e3, msg.press_abs * 100.0))
        elif kind == "EKF_STATUS_REPORT":
            rows["EKF"].append((boot_s, msg.flags))
        elif kind == "SYS_STATUS":
            rows["SYS"].append((boot_s, msg.onboard_control_sensors_health))
        elif kind == "STATUSTEXT":
            texts.append((boot_s, msg.text))
        elif kind == "PARAM_VALUE" and msg.param_id.endswith("GND_PRESS"):
            gnd[msg.param_id] = msg.param_value
    shift = off or 0.0
    rows["EKF"] = [(t + shift, f) for t, f in rows["EKF"]]
    rows["SYS"] = [(t + shift, h) for t, h in rows["SYS"]]
    texts = [(t + shift, x) for t, x in texts]
    return {"rows": {k: np.array(v) for k, v in rows.items()}, "texts": texts, "gnd": gnd}


def _changes(a: np.ndarray) -> list[str]:
    out, last = [], None
    for t, v in a:
        if v != last:
            out.append(f"{t:.2f}s:{int(v):#x}")
            last = v
    return out


def report(path: str) -> None:
    d = load(path)
    r = d["rows"]
    print(f"== {path}")
    seen: set[str] = set()
    for t, text in d["texts"]:
        if "in-flight" in text and text in seen:
            continue
        seen.add(text)
        print(f"   {t:7.3f} s  {text}")
    burst = [t for t, x in d["texts"] if "in-flight" in x]
    if burst:
        print(f"   in-flight yaw alignment: {len(burst)} messages, {burst[0]:.2f}-{burst[-1]:.2f} s")
    print("   EKF flags:", " ".join(_changes(r["EKF"])))
    print("   SYS_STATUS health:", " ".join(_changes(r["SYS"])))
    att = r["ATT"]
    yaw = np.degrees(np.unwrap(att[:, 2]))
    steps = np.diff(yaw)
    jumps = sorted(np.argsort(-np.abs(steps))[:3])
    print("   largest heading steps:", ", ".join(f"{att[i + 1, 0]:.3f}s {steps[i]:+.2f}deg" for i in jumps))
    t0 = att[0, 0]
    for a, b in ((t0, t0 + 1.5), (t0 + 10.0, t0 + 20.0)):
        sel = (att[:, 0] >= a) & (att[:, 0] < b)
        if sel.sum() > 5:
            print(f"   {a:.1f}-{b:.1f} s: yaw scatter {np.std(np.diff(yaw[sel])) / math.sqrt(2):.3f} deg/sample, "
                  f"roll {np.std(np.diff(np.degrees(att[sel, 1]))) / math.sqrt(2):.4f} deg/sample")
    gpi, sp = r["GPI"], r["SP"]
    if len(sp) > 10 and "BARO1_GND_PRESS" in d["gnd"]:
        m = sp[:, 0] > t0 + 3.0
        baro = (sp[m, 1] - d["gnd"]["BARO1_GND_PRESS"]) / 9800.0
        fits = []
        for lag in np.arange(-0.5, 1.0, 0.01):  # relative_alt(t - lag) against the baro at t
            e = np.interp(sp[m, 0] - lag, gpi[:, 0], gpi[:, 1]) - baro
            fits.append((float(np.std(e)), float(lag), float(np.mean(e))))
        s, lag, mean = min(fits)
        e = gpi[gpi[:, 0] > t0 + 3.0, 1]
        hp = e[2:-2] - np.convolve(e, np.ones(5) / 5, mode="valid")
        print(f"   relative_alt vs baro: the baro lags relative_alt by {lag:+.2f} s, "
              f"residual {100 * s:.2f} cm (mean {100 * mean:+.2f} cm); relative_alt high-pass noise "
              f"{1000 * np.std(hp):.2f} mm at {1 / np.median(np.diff(gpi[:, 0])):.0f} Hz")


if __name__ == "__main__":
    for p in sys.argv[1:]:
        report(p)
