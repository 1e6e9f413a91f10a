"""A flight as the identification needs it: time, depth, heading, rates, and the force the
thrusters made, from a run directory's ``telemetry.csv`` or from a dive's tlog.

The force is the measured T200 curve (:mod:`gcs.control.t200`) at the battery voltage the
vehicle reported, applied to each thruster's PWM as the vehicle output it (SERVO_OUTPUT_RAW,
not the app's demand: whatever ArduSub's mixing, limits or another pilot did is in it), on
the standard frame's geometry (:data:`gcs.control.allocation.B_ARDUSUB`). What the real
thrusters give beyond that curve is the fit's thrust scale.

The heave rate is an estimator's that fuses the IMU's vertical acceleration with the depth
(the app's Kalman filter, telemetry.csv ``depth_rate_est_mps``; in a tlog the EKF's
GLOBAL_POSITION_INT.vz or VFR_HUD.climb): measured on the simulator with a hidden plant it
gives the heave inertia within 2 % and the drag within 7 %, where the depth's own derivative
(a Savitzky-Golay filter over the Bar30's 10 new values a second, SciPy's: zero-phase, the
fallback when no fused rate was logged) gives +13 % and +50 % (the 10 Hz depth cannot show
the accelerations of a 1.5-s move). The yaw rate is the gyro's (ATTITUDE.yawspeed).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from gcs.control.allocation import B_ARDUSUB
from gcs.control.base import FloatArray
from gcs.control.t200 import PWM_NEUTRAL_US, PWM_SPAN_US, curve_on_grid
from gcs.errors import ReportError

__all__ = ["FlightData", "from_run_dir", "from_tlog", "load_flight", "thruster_wrench"]

#: the Savitzky-Golay window on depth (s): a few Bar30 values (10 a second), well under the
#: heave's time constant (~1 s)
RATE_WINDOW_S = 0.5


@dataclass(frozen=True)
class FlightData:
    """One flight on the control steps' times (SI, NED).

    ``t_s`` (N,) s; ``depth_m`` (N,) m, positive down; ``heave_rate_mps`` (N,) its smoothed
    derivative; ``yaw_rad`` (N,) unwrapped; ``yaw_rate_rps`` (N,) the gyro's; ``wrench``
    (N, 6) the thrusters' body wrench on the nominal curve (N, N·m); ``volts`` (N,) the
    reported battery; ``valid`` (N,) bool: armed, flying, every value present; ``source``:
    where it came from."""

    t_s: FloatArray
    depth_m: FloatArray
    heave_rate_mps: FloatArray
    yaw_rad: FloatArray
    yaw_rate_rps: FloatArray
    wrench: FloatArray
    volts: FloatArray
    valid: np.ndarray
    source: str
    rate_source: str = "depth derivative"

    def only(self, keep: np.ndarray) -> FlightData:
        """The same flight with only the steps where ``keep`` (bool, N) also holds valid."""
        return dataclasses.replace(self, valid=self.valid & keep)


def thruster_wrench(pwm_us: FloatArray, volts: FloatArray) -> FloatArray:
    """Body wrench (N, 6) of six T200s at ``pwm_us`` (N, 6; us) and battery ``volts`` (N,)."""
    out = np.zeros((pwm_us.shape[0], 6))
    coef = np.clip((pwm_us - PWM_NEUTRAL_US) / PWM_SPAN_US, -1.0, 1.0)
    for i in range(pwm_us.shape[0]):
        if not np.isfinite(coef[i]).all():
            out[i] = np.nan
            continue
        curve = curve_on_grid(volts[i] if math.isfinite(volts[i]) else 14.8)
        out[i] = B_ARDUSUB @ np.array([curve.thrust_n(c) for c in coef[i]])
    return out


def _rate_of(t: FloatArray, z: FloatArray) -> FloatArray:
    """d z / dt on the times ``t`` from the new values of ``z`` (a sensor repeated between
    updates), zero-phase (see the module notes); NaN where there is no depth."""
    from scipy.signal import savgol_filter

    ok = np.isfinite(z)
    out = np.full(t.shape, np.nan)
    if ok.sum() < 8:
        return out
    tk, zk = t[ok], z[ok]
    new = np.concatenate([[True], np.diff(zk) != 0.0])  # a repeated value is the same reading
    tn, zn = tk[new], zk[new]
    if tn.size < 8:
        return out
    dt = float(np.median(np.diff(t)))
    grid = np.arange(tn[0], tn[-1] + 0.5 * dt, dt)
    zg = np.interp(grid, tn, zn)
    win = max(5, int(round(RATE_WINDOW_S / dt)) | 1)
    if win >= grid.size:
        return out
    rate = savgol_filter(zg, win, 2, deriv=1, delta=dt)
    out[ok] = np.interp(tk, grid, rate)
    return out


def _arrays(t: FloatArray, depth: FloatArray, yaw: FloatArray, yaw_rate: FloatArray, pwm: FloatArray,
            volts: FloatArray, valid: np.ndarray, source: str, fused_rate: FloatArray | None = None,
            fused_name: str = "") -> FlightData:
    if t.size < 2 or np.any(np.diff(t) <= 0):
        raise ReportError(f"{source}: the steps' times are not increasing ({t.size} steps)")
    volts = np.where(np.isfinite(volts) & (volts > 0), volts, np.nan)
    if np.isfinite(volts).any():  # a missing report holds the last one (SYS_STATUS is ~1 Hz)
        idx = np.where(np.isfinite(volts), np.arange(volts.size), 0)
        np.maximum.accumulate(idx, out=idx)
        volts = volts[idx]
        volts[~np.isfinite(volts)] = volts[np.isfinite(volts)][0]
    wrench = thruster_wrench(pwm, volts)
    yaw_u = yaw.copy()
    ok_yaw = np.isfinite(yaw)
    yaw_u[ok_yaw] = np.unwrap(yaw[ok_yaw])
    # the fused rate where most steps have it (see the module notes), else the derivative
    use_fused = fused_rate is not None and np.isfinite(fused_rate).mean() > 0.9
    rate = fused_rate if use_fused and fused_rate is not None else _rate_of(t, depth)
    ok = valid & np.isfinite(depth) & np.isfinite(rate) & ok_yaw & np.isfinite(yaw_rate) & np.isfinite(wrench).all(1)
    return FlightData(t, depth, rate, yaw_u, yaw_rate, wrench, volts, ok, source,
                      fused_name if use_fused else "depth derivative")


def from_run_dir(run_dir: str | Path) -> FlightData:
    """A run directory's ``telemetry.csv``: the steps of the running phase (supervisor ok)."""
    from gcs.report.runs import read_csv

    path = Path(run_dir) / "telemetry.csv"
    if not path.is_file():
        raise ReportError(f"{run_dir}: no telemetry.csv (not a run directory)")
    s, _ = read_csv(path)
    for need in ("yaw_rate_dps", "pwm1", "battery_v", "phase", "safety"):
        if need not in s:
            raise ReportError(f"{path}: no {need} column (written by an older gcs?)")
    valid = (s["phase"] == "running") & (s["safety"] == "ok")
    # the PWMs the app commanded each step (its coefficients, ArduSub's 1500 + 400 u): the
    # vehicle's own SERVO_OUTPUT_RAW comes at 10 Hz at most (asked so: gcs.runtime.build), too
    # coarse for a 1.5-s move (measured: a heave inertia 9 % low on it); the dead time fitted
    # covers the way from the command to the thrusters
    pwm = PWM_NEUTRAL_US + PWM_SPAN_US * np.column_stack([s[f"u{i}"] for i in range(1, 7)])
    return _arrays(s["t_s"], s["depth_m"], np.radians(s["yaw_deg"]), np.radians(s["yaw_rate_dps"]), pwm,
                   s["battery_v"], np.asarray(valid, bool), str(run_dir), s.get("depth_rate_est_mps"),
                   "the app's depth filter")


def from_tlog(path: str | Path) -> FlightData:
    """A dive's tlog (any station's: QGroundControl, MAVProxy, ours), on its ATTITUDE times:
    depth from SCALED_PRESSURE2 (the Bar30, against its first reading, taken at the surface)
    when present, else VFR_HUD's altitude (the EKF's, negated); PWMs from SERVO_OUTPUT_RAW;
    voltage from SYS_STATUS; valid while the HEARTBEAT says armed."""
    from pymavlink import mavutil

    p = Path(path)
    if not p.is_file():
        raise ReportError(f"{path}: no such tlog")
    mlog = mavutil.mavlink_connection(str(p), dialect="ardupilotmega", robust_parsing=True)
    att_t: list[float] = []
    yaw: list[float] = []
    yaw_rate: list[float] = []
    series: dict[str, tuple[list[float], list[object]]] = {
        k: ([], []) for k in ("depth", "alt", "vz", "pwm", "volts", "armed")}
    while True:
        m = mlog.recv_match(type=["ATTITUDE", "SCALED_PRESSURE2", "VFR_HUD", "SERVO_OUTPUT_RAW", "SYS_STATUS",
                                  "HEARTBEAT", "GLOBAL_POSITION_INT"])
        if m is None:
            break
        t_rx = float(getattr(m, "_timestamp", 0.0))
        kind = m.get_type()
        if kind == "ATTITUDE":
            att_t.append(t_rx)
            yaw.append(float(m.yaw))
            yaw_rate.append(float(m.yawspeed))
        elif kind == "SCALED_PRESSURE2":
            series["depth"][0].append(t_rx)
            series["depth"][1].append(float(m.press_abs) * 100.0)  # hPa -> Pa
        elif kind == "VFR_HUD":
            series["alt"][0].append(t_rx)
            series["alt"][1].append(-float(m.alt))
        elif kind == "GLOBAL_POSITION_INT":  # the EKF's: vz cm/s, NED (down positive)
            series["vz"][0].append(t_rx)
            series["vz"][1].append(float(m.vz) / 100.0)
        elif kind == "SERVO_OUTPUT_RAW":
            series["pwm"][0].append(t_rx)
            series["pwm"][1].append([float(getattr(m, f"servo{i}_raw")) for i in range(1, 7)])
        elif kind == "SYS_STATUS":
            series["volts"][0].append(t_rx)
            series["volts"][1].append(float(m.voltage_battery) / 1000.0)
        elif kind == "HEARTBEAT" and m.get_srcComponent() == 1 and m.type == mavutil.mavlink.MAV_TYPE_SUBMARINE:
            series["armed"][0].append(t_rx)
            series["armed"][1].append(bool(m.base_mode & mavutil.mavlink.MAV_MODE_FLAG_SAFETY_ARMED))
    if len(att_t) < 50 or not series["pwm"][0]:
        raise ReportError(f"{path}: {len(att_t)} ATTITUDE and {len(series['pwm'][0])} SERVO_OUTPUT_RAW messages: "
                          "not a dive's tlog (both are needed)")
    t = np.array(att_t)
    keep = np.concatenate([[True], np.diff(t) > 0])
    t = t[keep]

    def held(name: str, width: int = 1) -> FloatArray:
        ts, vs = series[name]
        if not ts:
            return np.full((t.size, width) if width > 1 else t.size, np.nan)
        j = np.searchsorted(np.array(ts), t, side="right") - 1
        v = np.array(vs, dtype=float)
        out = v[np.clip(j, 0, None)]
        out[j < 0] = np.nan
        return out

    if series["depth"][0]:
        press = held("depth")
        # ArduSub's Bar30 depth: (p - p_surface) / (rho g), rho g = 9800 Pa/m (BARO_SPEC_GRAV 1);
        # the surface pressure is the first reading (the vehicle powered on at the surface)
        depth = (press - float(str(series["depth"][1][0]))) / 9800.0
    else:
        depth = held("alt")
    armed = held("armed").astype(float) if series["armed"][0] else np.ones(t.size)
    return _arrays(t - t[0], depth, np.array(yaw)[keep], np.array(yaw_rate)[keep], held("pwm", 6), held("volts"),
                   armed == 1.0, str(path), _interp_if_fast(t, series["vz"]), "the EKF's (GLOBAL_POSITION_INT.vz)")


def _interp_if_fast(t: FloatArray, ts_vs: tuple[list[float], list[object]]) -> FloatArray | None:
    """A series interpolated onto ``t`` when it came at 10 Hz or more (the EKF's rate at the
    stream rate gcs asks; unasked, ArduSub sends GLOBAL_POSITION_INT at 3 Hz, too slow for a
    1.5-s move: then None, and the depth's derivative is used)."""
    ts, vs = ts_vs
    if len(ts) < 20 or float(np.median(np.diff(ts))) > 0.1:
        return None
    return np.interp(t, np.asarray(ts), np.asarray(vs, dtype=float))


def load_flight(source: str | Path) -> FlightData:
    """A run directory or a ``.tlog`` file."""
    p = Path(source)
    if p.is_dir():
        return from_run_dir(p)
    if p.suffix.lower() == ".tlog":
        return from_tlog(p)
    raise ReportError(f"{source}: neither a run directory nor a .tlog file")
