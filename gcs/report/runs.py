"""Read one run directory into arrays: from ``telemetry.csv``, or from ``mission.tlog`` alone.

A run directory (written by ``gcs dry-run``, ``gcs run`` or ``gcs compare``) holds
``profile.yaml`` (the profile as flown) and ``telemetry.csv`` and/or ``mission.tlog``.
``metrics.json`` is never read here: the report recomputes everything from the samples.

From the CSV, every column of :data:`gcs.runlog.CSV_COLUMNS` is available. From the tlog
alone (a real dive whose CSV was lost, or a log from another tool), the samples are
rebuilt at our MANUAL_CONTROL messages (one per control step, from the GCS system id of
the profile):

* mission time 0 is the first MANUAL_CONTROL after the vehicle accepted the arm command
  and then reported itself armed (the neutral input streamed while the app waits for that
  HEARTBEAT is not the mission's; the first MANUAL_CONTROL at all if the log has no
  arming), and the run ends ``duration_s`` later
  or at our disarm command, whichever comes first;
* heading is the vehicle's latest ATTITUDE.yaw before each step, depth the latest value of
  the profile's ``mission.depth_source`` message (SCALED_PRESSURE2/SCALED_PRESSURE
  ``press_abs`` against BARO<n>_GND_PRESS from the log's PARAM_VALUEs, else the first
  sample, at 9800 Pa/m times BARO_SPEC_GRAV as ArduSub does; GLOBAL_POSITION_INT
  ``-relative_alt``; VFR_HUD ``-alt``; LOCAL_POSITION_NED ``z``);
* the desired depth and heading come from the profile's trajectory at those times;
* thruster coefficients are SERVO_OUTPUT_RAW ``(pwm - 1500) / 400`` (every message in the
  run's window, on the vehicle's own time), power from the profile's T200 curve.

Columns a tlog cannot give (xi, alpha, the differentiator's rates, tau) are NaN.
"""

from __future__ import annotations

import csv
import math
import re
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from gcs.control.base import ROLL, YAW, Z
from gcs.errors import ReportError

if TYPE_CHECKING:  # annotations only: the profile module is loaded when a run is read
    from gcs.profile import Profile

__all__ = ["RunData", "is_run_dir", "find_run_dirs", "load_run", "read_csv", "read_tlog"]

Array = NDArray[Any]  # float columns, and the object columns safety / phase

#: ArduSub's pressure-to-depth factor, Pa per metre of fresh water (times BARO_SPEC_GRAV).
PA_PER_M_FRESH = 9800.0

_NUMERIC_CSV = ("t_s", "depth_m", "depth_d_m", "yaw_deg", "yaw_d_deg", "roll_deg", "roll_d_deg",
                "depth_rate_mps", "yaw_rate_dps", "roll_rate_dps", "xi", "alpha_depth", "alpha_yaw",
                "s_r_depth", "s_r_yaw", "tau_z_n", "tau_roll_nm", "tau_yaw_nm", "power_w", "battery_v", "model_v",
                "depth_est_m", "depth_rate_est_mps", "pilot_surge", "pilot_sway", "pilot_heave", "pilot_yaw")

_RESTART = re.compile(r"convergence restarted at t = ([-+0-9.eE]+) s(?: with t_b = ([-+0-9.eE]+) s)?")


@dataclass
class RunData:
    """The samples of one run, as arrays over control steps (SI, degrees where named).

    Attributes
    ----------
    run_dir : Path
    source : str
        ``"telemetry.csv"`` or ``"mission.tlog"``: where the samples came from.
    profile : gcs.profile.Profile
        The profile as flown (``profile.yaml``).
    series : dict of str -> ndarray (N,)
        ``t_s`` (mission time, s), ``depth_m``, ``depth_d_m``, ``yaw_deg``, ``yaw_d_deg``
        (0-360), ... as in :data:`gcs.runlog.CSV_COLUMNS`; NaN where unknown.
    u : ndarray (N, 6)
        Thruster coefficients in [-1, 1] per step (CSV), or per SERVO_OUTPUT_RAW (tlog).
    u_t_s : ndarray (N,)
        Times of the rows of ``u`` (s, mission time).
    power_w : ndarray
        Electrical power of the six thrusters (W) at the rows of ``u``.
    t0_controller_s : float
        Mission time the controller (last) started, s (0 unless restarted by the operator).
    t_b_s : float or None
        The SMC-FT t_b in force after that start, s.
    """

    run_dir: Path
    source: str
    profile: Profile
    series: dict[str, np.ndarray]
    u: np.ndarray
    u_t_s: np.ndarray
    power_w: np.ndarray
    t0_controller_s: float = 0.0
    t_b_s: float | None = None
    notes: list[str] = field(default_factory=list)

    @property
    def controller(self) -> str:
        return self.profile.controller.type

    @property
    def seed(self) -> int:
        return int(self.profile.sim.seed)

    @property
    def rate_hz(self) -> float:
        return float(self.profile.loop.rate_hz)


def is_run_dir(path: str | Path) -> bool:
    """True if ``path`` has ``profile.yaml`` and ``telemetry.csv`` or ``mission.tlog``."""
    p = Path(path)
    return (p / "profile.yaml").is_file() and ((p / "telemetry.csv").is_file() or (p / "mission.tlog").is_file())


def find_run_dirs(paths: Iterable[str | Path]) -> list[Path]:
    """Run directories named by ``paths``: each a run directory, or a directory holding run
    directories (one level down, or under its ``runs/``, as ``gcs compare`` writes them).

    Raises
    ------
    ReportError
        For a path that is neither.
    """
    out: list[Path] = []
    for raw in paths:
        p = Path(raw)
        if not p.exists():
            raise ReportError(f"{raw}: no such directory")
        if not p.is_dir():
            raise ReportError(f"{raw}: not a run directory (a run directory holds profile.yaml and "
                             "telemetry.csv or mission.tlog)")
        if is_run_dir(p):
            out.append(p)
            continue
        inner = [d for base in (p, p / "runs") if base.is_dir() for d in sorted(base.iterdir())
                 if d.is_dir() and is_run_dir(d)]
        if not inner:
            raise ReportError(f"{raw}: not a run directory (no profile.yaml with telemetry.csv or "
                             "mission.tlog, here or in its subdirectories)")
        out.extend(inner)
    seen: set[Path] = set()
    unique = []
    for d in out:
        r = d.resolve()
        if r not in seen:
            seen.add(r)
            unique.append(d)
    return unique


def _float(text: str) -> float:
    if text == "":
        return math.nan
    try:
        return float(text)
    except ValueError:
        return math.nan


def _restart_from_events(run_dir: Path, t_b_s: float | None) -> tuple[float, float | None]:
    """(t0_controller, t_b) after the last operator restart noted in events.log."""
    t0 = 0.0
    path = run_dir / "events.log"
    if not path.is_file():
        return t0, t_b_s
    for line in path.read_text(encoding="utf-8", errors="replace").splitlines():
        m = _RESTART.search(line)
        if m:
            t0 = float(m.group(1))
            if m.group(2) is not None:
                t_b_s = float(m.group(2))
    return t0, t_b_s


def read_csv(path: str | Path) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """``telemetry.csv`` as (numeric columns by name, u of shape (N, 6)); blank cells NaN."""
    with open(path, newline="", encoding="utf-8") as fh:
        rows = list(csv.reader(fh))
    if not rows:
        raise ReportError(f"{path}: empty file")
    header = rows[0]
    need = ["t_s", "depth_m", "depth_d_m", "yaw_deg", "yaw_d_deg"] + [f"u{i}" for i in range(1, 7)]
    missing = [c for c in need if c not in header]
    if missing:
        raise ReportError(f"{path}: not a telemetry.csv (missing columns {', '.join(missing)})")
    body = [r for r in rows[1:] if len(r) == len(header)]  # a run killed mid-row: drop the torn row
    col = {name: i for i, name in enumerate(header)}
    series: dict[str, np.ndarray] = {}
    for name in list(_NUMERIC_CSV) + [f"u{i}" for i in range(1, 7)] + [f"pwm{i}" for i in range(1, 7)] + ["saturated"]:
        if name in col:
            j = col[name]
            series[name] = np.array([_float(r[j]) for r in body], dtype=float)
    for name in ("safety", "phase", "owner_x", "owner_y", "owner_z", "owner_yaw"):
        if name in col:
            series[name] = np.array([r[col[name]] for r in body], dtype=object)
    u = np.column_stack([series[f"u{i}"] for i in range(1, 7)]) if body else np.zeros((0, 6))
    return series, u


def _load_profile(run_dir: Path) -> Profile:
    from gcs.profile import ProfileError, load_profile

    try:
        return load_profile(run_dir / "profile.yaml")
    except ProfileError as exc:
        raise ReportError(f"{run_dir}: its profile.yaml does not load: {exc}") from None


def load_run(run_dir: str | Path, prefer: str = "csv") -> RunData:
    """One run's samples from ``telemetry.csv`` (``prefer="csv"``, the default, when the file
    exists) or from ``mission.tlog`` (``prefer="tlog"``, or when the CSV is missing).

    Raises
    ------
    ReportError
        Missing ``profile.yaml`` or both data files, or unreadable data.
    """
    d = Path(run_dir)
    if not is_run_dir(d):
        raise ReportError(f"{d}: not a run directory (needs profile.yaml and telemetry.csv or mission.tlog)")
    profile = _load_profile(d)
    tb = profile.controller.t_b_s if profile.controller.type == "smcft" else None
    t0, tb = _restart_from_events(d, tb)
    csv_path, tlog_path = d / "telemetry.csv", d / "mission.tlog"
    use_csv = csv_path.is_file() and (prefer == "csv" or not tlog_path.is_file())
    if use_csv:
        series, u = read_csv(csv_path)
        if series["t_s"].size == 0:
            raise ReportError(f"{csv_path}: no samples")
        power = series.get("power_w", np.full(series["t_s"].shape, np.nan))
        return RunData(d, "telemetry.csv", profile, series, u, series["t_s"].copy(), power, t0, tb)
    series, u, u_t, notes = read_tlog(tlog_path, profile)
    from gcs.control.t200 import T200Curve

    # as the mission computed power_w: the curve at the voltage its model used (replayed, read_tlog)
    step_v = series["model_v"]
    at = np.clip(np.searchsorted(series["t_s"], u_t, side="right") - 1, 0, max(0, step_v.size - 1))
    volts = step_v[at] if step_v.size else np.full(u_t.shape, profile.output.battery_v)
    power = np.zeros(u.shape[0])
    for v in np.unique(volts):
        rows = volts == v
        pw = T200Curve.at_voltage(float(v)).power_w
        power[rows] = [sum(pw(c) for c in row) for row in u[rows].tolist()]  # the mission's sum
    return RunData(d, "mission.tlog", profile, series, u, u_t, power, t0, tb, notes)


def read_tlog(path: str | Path, profile: Profile) -> tuple[dict[str, Array], Array, Array, list[str]]:
    """Rebuild the per-step samples of a run from its tlog (see the module docstring).

    Returns
    -------
    series : dict of str -> ndarray (N,)
        ``t_s``, ``depth_m``, ``depth_d_m``, ``yaw_deg``, ``yaw_d_deg``, ``roll_deg``,
        ``roll_d_deg``, ``cmd_x``/``cmd_y``/``cmd_z``/``cmd_r`` (MANUAL_CONTROL, in [-1, 1]);
        the other CSV columns NaN.
    u : ndarray (M, 6)
        SERVO_OUTPUT_RAW coefficients in the run's window.
    u_t_s : ndarray (M,)
        Their mission times (s).
    notes : list of str
        What the reconstruction assumed.
    """
    from gcs.link.codec import use_mavlink2

    # A library function may run without our entry points (a notebook, a script): mavutil
    # must parse our MAVLink 2 ardupilotmega frames, so this reader pins that itself, first.
    use_mavlink2()
    from pymavlink import mavutil

    from gcs.runtime.build import build_reference
    from gcs.runtime.thrust_voltage import replay_model_v

    gcs_sysid = profile.connection.gcs_sysid
    source = profile.mission.depth_source
    duration = profile.mission.duration_s
    half_period = 0.5 / profile.loop.rate_hz
    params: dict[str, float] = {}
    first_pa: dict[str, float] = {}
    att = depth = None
    arm_t = disarm_t = None
    last_arm_cmd = None
    arming = False  # an arm accepted, its armed HEARTBEAT not seen yet
    steps: list[tuple] = []  # (t, (roll_rad, yaw_rad) or None, depth_m or None, (x, y, z, r))
    servo: list[tuple[float, tuple]] = []
    reports: list[tuple[float, float]] = []  # SYS_STATUS: (t, V)
    conn = mavutil.mavlink_connection(str(path), robust_parsing=True)
    try:
        while True:
            msg = conn.recv_msg()
            if msg is None:
                break
            mtype = msg.get_type()
            if mtype == "BAD_DATA":
                continue
            t = float(getattr(msg, "_timestamp", math.nan))
            src = msg.get_srcSystem()
            if src == gcs_sysid:
                if mtype == "MANUAL_CONTROL":
                    if disarm_t is None:
                        steps.append((t, att, depth, (msg.x, msg.y, msg.z, msg.r)))
                elif mtype == "COMMAND_LONG" and msg.command == 400:  # MAV_CMD_COMPONENT_ARM_DISARM
                    last_arm_cmd = msg.param1
                    if msg.param1 == 0 and arm_t is not None and disarm_t is None:
                        disarm_t = t
                continue
            if mtype == "HEARTBEAT":
                if arming and msg.base_mode & 128:  # MAV_MODE_FLAG_SAFETY_ARMED: the mission starts
                    arming = False
                    steps.clear()  # the neutral frames streamed while the app waited for this
                    servo.clear()
            elif mtype == "ATTITUDE":
                att = (msg.roll, msg.yaw)
            elif mtype == "PARAM_VALUE":
                params[msg.param_id.rstrip("\x00")] = float(msg.param_value)
            elif mtype == "COMMAND_ACK" and msg.command == 400 and msg.result == 0 and last_arm_cmd == 1:
                if arm_t is None or disarm_t is not None:
                    arm_t, disarm_t, arming = t, None, True
                    steps.clear()
                    servo.clear()
                last_arm_cmd = None
            elif mtype == "SYS_STATUS":
                reports.append((t, msg.voltage_battery / 1000.0))  # mV
            elif mtype == "SERVO_OUTPUT_RAW":
                servo.append((t, tuple(getattr(msg, f"servo{i}_raw") for i in range(1, 7))))
            else:
                v = _depth_of(msg, mtype, source, params, first_pa)
                if v is not None:
                    depth = v
    finally:
        conn.close()
    notes = []
    if arm_t is None:
        notes.append("no accepted arm command in the tlog: mission time 0 is the first MANUAL_CONTROL")
    if not steps:
        raise ReportError(f"{path}: no MANUAL_CONTROL from system {gcs_sysid} (the GCS of the profile)")
    t_start = steps[0][0]
    rows = [s for s in steps if s[0] - t_start <= duration + half_period]
    # the shutdown sends neutral commands in a burst: keep one step per time stamp
    dedup = [rows[0]] + [b for a, b in zip(rows, rows[1:], strict=False) if b[0] - a[0] > 1e-4]
    t_s = np.array([s[0] - t_start for s in dedup])
    yaw = np.array([math.nan if s[1] is None else math.degrees(s[1][1]) % 360.0 for s in dedup])
    roll = np.array([math.nan if s[1] is None else math.degrees(s[1][0]) for s in dedup])
    dep = np.array([math.nan if s[2] is None else s[2] for s in dedup])
    cmd = np.array([s[3] for s in dedup], dtype=float)
    # anchored at the first measurement, as the mission's own reference (a `move` starts there)
    eta0 = np.zeros(6)
    if dedup[0][2] is not None:
        eta0[Z] = dedup[0][2]
    if dedup[0][1] is not None:
        eta0[ROLL], eta0[YAW] = dedup[0][1]
    reference = build_reference(profile, eta0)
    eta_d = np.array([reference.sample(float(t))[0] for t in t_s])
    nan = np.full(t_s.shape, np.nan)
    series: dict[str, np.ndarray] = {name: nan.copy() for name in _NUMERIC_CSV}
    series.update({
        "t_s": t_s, "depth_m": dep, "depth_d_m": eta_d[:, Z],
        "yaw_deg": yaw, "yaw_d_deg": np.degrees(eta_d[:, YAW]) % 360.0,
        "roll_deg": roll, "roll_d_deg": np.degrees(eta_d[:, ROLL]),
        "cmd_x": cmd[:, 0] / 1000.0, "cmd_y": cmd[:, 1] / 1000.0,
        "cmd_z": (cmd[:, 2] - 500.0) / 500.0, "cmd_r": cmd[:, 3] / 1000.0,
        # the battery voltage the thrust model used, replayed from SYS_STATUS as the mission did
        "model_v": np.array(replay_model_v(profile.output.battery_v, profile.output.thrust_voltage == "reported",
                                           reports, [s[0] for s in dedup])),
    })
    t_end = t_start + float(t_s[-1])
    # servo outputs answer the step before them: take those after the first step up to one
    # period after the last one
    sv = [(t, pwm) for t, pwm in servo if t_start < t <= t_end + 2 * half_period]
    u_t = np.array([t - t_start for t, _ in sv])
    u = (np.array([pwm for _, pwm in sv], dtype=float) - 1500.0) / 400.0 if sv else np.zeros((0, 6))
    u = np.clip(u, -1.0, 1.0)
    if source in ("scaled_pressure2", "scaled_pressure"):
        name = "BARO2_GND_PRESS" if source == "scaled_pressure2" else "BARO1_GND_PRESS"
        notes.append(f"depth from {source.upper()} against {name}" if params.get(name, 0) > 0
                     else f"depth from {source.upper()} against its first sample (no {name} in the log)")
    else:
        notes.append(f"depth from {source.upper()}")
    return series, u, u_t, notes


def _depth_of(msg: Any, mtype: str, source: str, params: dict[str, float], first_pa: dict[str, float]) -> float | None:
    """Depth (m, positive down) carried by ``msg`` if it is the profile's depth source."""
    if mtype.lower() != source:
        return None
    if mtype in ("SCALED_PRESSURE", "SCALED_PRESSURE2"):
        p_pa = float(msg.press_abs) * 100.0
        if not (math.isfinite(p_pa) and p_pa > 0):
            return None
        name = "BARO2_GND_PRESS" if mtype == "SCALED_PRESSURE2" else "BARO1_GND_PRESS"
        p0 = params.get(name, 0.0)
        if not p0 > 0:
            p0 = first_pa.setdefault(mtype, p_pa)
        sg = params.get("BARO_SPEC_GRAV", 1.0) or 1.0
        return (p_pa - p0) / (PA_PER_M_FRESH * sg)
    if mtype == "GLOBAL_POSITION_INT":
        return -float(msg.relative_alt) / 1000.0
    if mtype == "VFR_HUD":
        return -float(msg.alt)
    if mtype == "LOCAL_POSITION_NED":
        return float(msg.z)
    return None
