"""What the app has measured of each vehicle it flew, kept between runs (an I/O edge).

After a live run the heading's authority is fitted from the run's ``telemetry.csv``
(:func:`gcs.control.authority.fit_axis`: the demand the app sent against the rate it
measured) and, when the run turned enough to fit it, kept for that vehicle; the pre-dive
check then predicts the SMC-FT's convergence on the measured plant instead of the nominal
one (:mod:`gcs.control.predict`, :func:`gcs.preflight.settings.start_heading`). The latest
good fit wins: a vehicle that changed (a payload, another battery) is re-measured by its
next turn. ``gcs vehicle show`` / ``gcs vehicle forget`` read and drop it.

One JSON file per vehicle under :func:`state_dir` (``$BLUEROV_GCS_STATE_DIR``, else
``$XDG_STATE_HOME/bluerov-gcs``, else ``~/.local/state/bluerov-gcs``). A vehicle is known by
its autopilot's hardware id (AUTOPILOT_VERSION uid2 or uid, unique per flight controller);
one that reports none (the embedded simulator) by its MAVLink system id, which every
vehicle with that id then shares: the check says so.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import re
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from gcs.control.authority import AxisFit, NotExcited, fit_axis
from gcs.control.feasibility import AxisModel
from gcs.errors import ReportError

if TYPE_CHECKING:  # the preflight imports this module (its Observation keeps a Measured)
    from gcs.preflight.checks import Observation

__all__ = ["STATE_ENV", "Measured", "state_dir", "vehicle_key", "key_of", "load", "keys", "remember", "forget",
           "fit_run", "remember_run", "after_run"]

STATE_ENV = "BLUEROV_GCS_STATE_DIR"
_FORMAT = 1


def state_dir() -> Path:
    """Where the measurements live (see the module notes)."""
    env = os.environ.get(STATE_ENV)
    if env:
        return Path(env)
    xdg = os.environ.get("XDG_STATE_HOME")
    return (Path(xdg) if xdg else Path.home() / ".local" / "state") / "bluerov-gcs"


def vehicle_key(hardware_uid: str | None, sysid: int | None) -> str:
    """``uid-<hex>`` for a vehicle with a hardware id, else ``sysid-<n>``."""
    if hardware_uid:
        return f"uid-{hardware_uid}"
    return f"sysid-{sysid if sysid is not None else 0}"


def key_of(obs: Observation) -> str:
    """The key of the vehicle a pre-dive check saw (:func:`vehicle_key` of its hardware id and sysid)."""
    return vehicle_key(obs.hardware_uid, obs.vehicle_sysid)


@dataclass(frozen=True, slots=True)
class Measured:
    """One axis' measurement of a vehicle: the fit, the run it came from, when (UTC)."""

    key: str
    fit: AxisFit
    run_dir: str
    measured_utc: str

    def source(self) -> str:
        """``run DIR, 2026-12-22 04:46 UTC`` for a check's line."""
        return f"run {self.run_dir}, {self.measured_utc[:16].replace('T', ' ')} UTC"


def _path(key: str) -> Path:
    if not re.fullmatch(r"[A-Za-z0-9_-]+", key):
        raise ValueError(f"vehicle key {key!r}: letters, digits, - and _ only")
    return state_dir() / "vehicles" / f"{key}.json"


def _fit_json(f: AxisFit) -> dict[str, object]:
    m = f.model
    return {"name": m.name, "unit": m.unit, "inertia": m.inertia, "linear_damping": m.linear_damping,
            "quadratic_damping": m.quadratic_damping, "hold": m.hold, "stderr": list(f.stderr),
            "delay_s": f.delay_s, "r2": f.r2, "windows": f.windows, "peak_rate": f.peak_rate}


def _fit_of(d: dict[str, object]) -> AxisFit:
    def num(k: str) -> float:
        v = d[k]
        if not isinstance(v, (int, float)) or not math.isfinite(v):
            raise ValueError(f"{k}: a finite number expected, got {v!r}")
        return float(v)

    se = d["stderr"]
    if not (isinstance(se, list) and len(se) == 4):
        raise ValueError(f"stderr: four numbers expected, got {se!r}")
    model = AxisModel(str(d["name"]), inertia=num("inertia"), linear_damping=num("linear_damping"),
                      quadratic_damping=num("quadratic_damping"), hold=num("hold"), unit=str(d["unit"]))
    return AxisFit(model, (float(se[0]), float(se[1]), float(se[2]), float(se[3])), num("delay_s"), num("r2"),
                   int(num("windows")), num("peak_rate"))


def load(key: str) -> tuple[dict[str, Measured], str | None]:
    """The axes measured for ``key`` (by operator name, "heading"), and a one-line problem
    when the file exists but cannot be used (then nothing is taken from it)."""
    p = _path(key)
    if not p.is_file():
        return {}, None
    try:
        doc = json.loads(p.read_text(encoding="utf-8"))
        if doc.get("format") != _FORMAT:
            raise ValueError(f"format {doc.get('format')!r}, {_FORMAT} expected")
        out = {}
        for axis, entry in doc["axes"].items():
            out[axis] = Measured(key, _fit_of(entry["fit"]), str(entry["run_dir"]), str(entry["measured_utc"]))
        return out, None
    except (OSError, ValueError, KeyError, TypeError, AttributeError) as exc:
        return {}, f"{p}: unreadable, ignored ({exc}); gcs vehicle forget drops it"


def remember(key: str, fit: AxisFit, run_dir: str | Path, when: datetime | None = None) -> Path:
    """Keep ``fit`` as the vehicle's measurement of its axis (replacing an older one)."""
    p = _path(key)
    old, problem = load(key)
    stamp = (when or datetime.now(UTC)).astimezone(UTC).isoformat(timespec="seconds")
    kept = {} if problem else old
    kept[fit.model.name] = Measured(key, fit, str(run_dir), stamp)
    axes = {a: {"fit": _fit_json(m.fit), "run_dir": m.run_dir, "measured_utc": m.measured_utc}
            for a, m in kept.items()}
    p.parent.mkdir(parents=True, exist_ok=True)
    tmp = p.with_suffix(".tmp")
    tmp.write_text(json.dumps({"format": _FORMAT, "key": key, "axes": axes}, indent=2) + "\n", encoding="utf-8")
    tmp.replace(p)  # a crash mid-write leaves the old file, not half a new one
    return p


def keys() -> list[str]:
    """Every vehicle with a measurement, sorted."""
    d = state_dir() / "vehicles"
    return sorted(p.stem for p in d.glob("*.json")) if d.is_dir() else []


def forget(key: str) -> bool:
    """Drop everything measured for ``key``; False if there was nothing."""
    p = _path(key)
    if not p.is_file():
        return False
    p.unlink()
    return True


def fit_run(run_dir: str | Path) -> AxisFit:
    """The heading's authority fitted from a run directory's ``telemetry.csv`` (steps that
    ran with the supervisor ok and the allocator unsaturated). Raises NotExcited, or
    ReportError for an unreadable run."""
    from gcs.report.runs import read_csv

    s, _ = read_csv(Path(run_dir) / "telemetry.csv")
    for need in ("tau_yaw_nm", "yaw_rate_dps", "saturated", "safety"):
        if need not in s:
            raise NotExcited(f"cannot fit the heading: telemetry.csv has no {need} column")
    valid = (s["saturated"] == 0) & (s["safety"] == "ok")
    if "phase" in s:
        valid &= s["phase"] == "running"
    return fit_axis(s["t_s"], s["tau_yaw_nm"], np.radians(s["yaw_rate_dps"]), name="heading", unit="N·m",
                    valid=valid)


def remember_run(key: str, run_dir: str | Path) -> str:
    """Fit a finished run, keep it for the vehicle and write ``authority.json`` beside the
    run's logs (the fit, or why there is none); the line to tell the operator."""
    doc: dict[str, object] = {"axis": "heading", "vehicle": key}
    try:
        fit = fit_run(run_dir)
    except (NotExcited, ReportError) as exc:
        line = f"heading authority not measured: {exc}"
        doc["fit"], doc["why_not"] = None, str(exc)
    else:
        p = remember(key, fit, run_dir)
        line = f"heading authority measured: {fit.describe()}; kept for the next pre-dive check ({p})"
        doc["fit"], doc["kept_in"] = _fit_json(fit), str(p)
    with contextlib.suppress(OSError):  # the run's own logs are written; this is extra
        (Path(run_dir) / "authority.json").write_text(json.dumps(doc, indent=2) + "\n", encoding="utf-8")
    return line


def after_run(obs: Observation | None, run_dir: str | Path | None) -> str | None:
    """:func:`remember_run` for a live run whose pre-dive check saw the vehicle (``obs``:
    who it is); None when there is nothing to fit or nobody to keep it for."""
    if obs is None or not obs.heard_vehicle or run_dir is None:
        return None
    return remember_run(key_of(obs), run_dir)
