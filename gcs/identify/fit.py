"""Fit a BlueROV2's heave and yaw from a flight (:class:`~gcs.identify.data.FlightData`).

Each axis is the decoupled equation of motion (Fossen, eq. 6.3 on one degree of freedom,
vehicle level)::

    (m + m_A) v_dot + D_l v + D_q |v| v = s F(t - d) + g_net

with ``F`` the force (N; N·m on yaw) the thrusters give on the measured T200 curve at the
reported voltage, ``s`` their thrust scale, ``d`` the dead time from PWM to motion (motor
lag, sensor age). It is fitted per unit of thrust, ``F = M' v_dot + D_l' v + D_q' |v| v + g'``
(:func:`gcs.control.authority.fit_axis`: the integral method of least squares, NumPy's
``lstsq`` on a problem linear in the parameters, so exact in one step with standard errors
from its normal equations; the dead time from a grid). The equation is homogeneous in
(m + m_A, D, g_net, s): **data alone give the four per-thrust numbers, never the thrust
scale and the added mass apart.** The dry mass (weighed) does not split them; a thrust scale
the user knows (``thrust_scale``, e.g. from a bollard test) does, and without one the
measured curve is taken as it is (s = 1) and the report says so. The same holds in yaw for
the rigid-body inertia I_z (not weighed: the model's unless given) and N_rdot.

The held-out check simulates each axis on the fitted numbers from the measured force, in
chunks restarted from the measured state, and reports R² of depth and heading.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from gcs.control.authority import AxisFit, NotExcited, fit_axis
from gcs.control.base import FloatArray
from gcs.identify.data import FlightData

__all__ = ["AxisResult", "Identified", "Param", "identify", "predict_axis", "heldout_r2", "G_MPS2", "MIN_DEPTH_M"]

G_MPS2 = 9.80665
#: steps shallower than this (m) are left out: the ~0.25-m frame loses buoyancy as it
#: breaks the surface, a force the heave equation does not have
MIN_DEPTH_M = 0.3
#: the held-out prediction restarts from the measured state this often (s): the span of one
#: controller move (a t_b of 1.5-5 s), which is what the tuning needs the model to predict.
#: Open loop, position errors grow with the horizon (hidden plants, the paper's sinusoids:
#: heading R² 0.98 at 5 s, 0.84 at 10 s, 0.21 at 20 s; benchmarks/identify_hidden.py prints 10 s too)
CHUNK_S = 5.0
#: an axis whose held-out prediction explains less than this is reported as a poor model
MIN_R2_HELDOUT = 0.95
#: a drag term that carries less than this share of the axis' force (RMS over the dive) is
#: not pinned by it: its value is the fit's, not a measurement (the yaw's linear drag on a
#: T200 vehicle: it matters only under ~3 deg/s, inside the thrusters' dead band)
MIN_SHARE = 0.05

_AXES = {"heave": ("depth", "N", 2), "yaw": ("heading", "N·m", 5)}


@dataclass(frozen=True)
class Param:
    """One identified number (SI) with its 95 % interval half-width; ``note`` when it rests
    on an assumption rather than on the data."""

    name: str
    value: float
    ci95: float
    unit: str
    note: str = ""


@dataclass(frozen=True)
class AxisResult:
    """One axis: the per-thrust fit (None when not identified, ``problem`` says why) and the
    held-out R² of its position (depth m, heading rad)."""

    axis: str
    fit: AxisFit | None
    problem: str | None = None
    r2_heldout: float | None = None
    heldout_s: float = 0.0
    #: the RMS share of the axis' force carried by the linear and the quadratic drag
    shares: tuple[float, float] = (math.nan, math.nan)


@dataclass(frozen=True)
class Identified:
    """What a flight identified: per axis, and the physical parameters at the given dry mass
    (kg), thrust scale and I_z (``*_given``: the user's, else assumed)."""

    source: str
    mass_kg: float
    thrust_scale: float
    thrust_scale_given: bool
    izz_kg_m2: float
    izz_given: bool
    axes: dict[str, AxisResult]
    params: tuple[Param, ...] = field(default=())
    rate_source: str = ""
    train_s: tuple[float, float] = (0.0, 0.0)

    def param(self, name: str) -> Param | None:
        return next((p for p in self.params if p.name == name), None)

    @property
    def problems(self) -> list[str]:
        return [r.problem for r in self.axes.values() if r.problem]


def predict_axis(fit: AxisFit, t: FloatArray, force: FloatArray, rate0: float) -> FloatArray:
    """The rate (m/s or rad/s) the fitted axis gives from ``rate0`` under the measured
    per-thrust ``force`` (held between steps, delayed by the fit's dead time); semi-implicit
    Euler on the steps' times."""
    m = fit.model
    shifted = np.interp(t - fit.delay_s, t, force, left=force[0])
    v = np.empty_like(t)
    v[0] = rate0
    for k in range(1, t.size):
        dt = t[k] - t[k - 1]
        f = shifted[k - 1] - m.hold
        # implicit in the damping (stable at any step), explicit in the force
        damp = m.linear_damping + m.quadratic_damping * abs(v[k - 1])
        v[k] = (m.inertia * v[k - 1] + dt * f) / (m.inertia + dt * damp)
    return v


def heldout_r2(fit: AxisFit, d: FlightData, axis: str, chunk_s: float = CHUNK_S) -> tuple[float, float]:
    """R² of the position (depth m, heading rad) over the valid steps of ``d``, simulated
    from the measured state every ``chunk_s`` (s); and the seconds it covered."""
    _, _, j = _AXES[axis]
    pos = d.depth_m if axis == "heave" else d.yaw_rad
    rate = d.heave_rate_mps if axis == "heave" else d.yaw_rate_rps
    t = d.t_s
    pred = np.full(t.shape, np.nan)
    # contiguous valid runs, cut into chunks
    starts = np.flatnonzero(d.valid & ~np.concatenate([[False], d.valid[:-1]]))
    for s0 in starts.tolist():
        e = s0
        while e < t.size and d.valid[e]:
            e += 1
        k = s0
        while k < e - 5:
            k1 = min(e, int(np.searchsorted(t, t[k] + chunk_s)))
            tt = t[k:k1]
            v = predict_axis(fit, tt, d.wrench[k:k1, j], float(rate[k]))
            inc = np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * np.diff(tt))])
            pred[k:k1] = pos[k] + inc
            k = k1
    ok = np.isfinite(pred)
    if ok.sum() < 20:
        return math.nan, 0.0
    y = pos[ok]
    ss = float(np.sum((y - y.mean()) ** 2))
    r2 = 1.0 - float(np.sum((y - pred[ok]) ** 2)) / ss if ss > 0 else math.nan
    dt = float(np.median(np.diff(t))) if t.size > 1 else 0.0
    return r2, float(ok.sum() * dt)


def identify(data: FlightData, mass_kg: float, *, thrust_scale: float | None = None,
             izz_kg_m2: float | None = None, nominal_izz_kg_m2: float = 0.16,
             train_fraction: float = 0.7, heldout: FlightData | None = None) -> Identified:
    """Fit heave and yaw (module notes). ``mass_kg``: the dry mass, weighed (kg > 0);
    ``thrust_scale``: the thrusters against the measured curve, if known (else 1, said);
    ``izz_kg_m2``: the rigid-body yaw inertia if known (else ``nominal_izz_kg_m2``, said).
    The fit uses the first ``train_fraction`` of the valid steps (by time), the rest is held
    out, unless ``heldout`` (another flight) is given: then all of ``data`` trains."""
    if not (mass_kg > 0 and math.isfinite(mass_kg)):
        raise ValueError(f"the dry mass must be a positive number of kg, got {mass_kg}")
    if thrust_scale is not None and not (thrust_scale > 0 and math.isfinite(thrust_scale)):
        raise ValueError(f"the thrust scale must be > 0, got {thrust_scale}")
    if not 0.3 <= train_fraction <= 0.9:
        raise ValueError(f"train_fraction must be in [0.3, 0.9], got {train_fraction}")
    data = data.only(data.depth_m > MIN_DEPTH_M)
    t_ok = data.t_s[data.valid]
    if t_ok.size < 50:
        raise NotExcited(f"{data.source}: {t_ok.size} steps flown below {MIN_DEPTH_M:g} m: nothing to identify")
    if heldout is None:
        cut = t_ok[0] + train_fraction * (t_ok[-1] - t_ok[0])
        train, test = data.only(data.t_s <= cut), data.only(data.t_s > cut)
        span = (float(t_ok[0]), float(cut))
    else:
        train, test = data, heldout.only(heldout.depth_m > MIN_DEPTH_M)
        span = (float(t_ok[0]), float(t_ok[-1]))
    results: dict[str, AxisResult] = {}
    for axis, (name, unit, j) in _AXES.items():
        rate = train.heave_rate_mps if axis == "heave" else train.yaw_rate_rps
        try:
            f = fit_axis(train.t_s, train.wrench[:, j], rate, name=name, unit=unit, valid=train.valid,
                         window_s=0.2)
        except NotExcited as exc:
            why = str(exc).replace(f"cannot fit the {name}: ", "")
            results[axis] = AxisResult(axis, None, f"cannot identify {axis}: not excited ({why})")
            continue
        r2, held_s = heldout_r2(f, test, axis)
        ok = train.valid
        rms_f = float(np.sqrt(np.mean(train.wrench[ok, j] ** 2))) or math.inf
        lin = float(np.sqrt(np.mean((f.model.linear_damping * rate[ok]) ** 2))) / rms_f
        quad = float(np.sqrt(np.mean((f.model.quadratic_damping * np.abs(rate[ok]) * rate[ok]) ** 2))) / rms_f
        problem = None
        if math.isfinite(r2) and r2 < MIN_R2_HELDOUT:
            problem = (f"{axis}: the model predicts the held-out {name} with R² {r2:.3f} "
                       f"(under {MIN_R2_HELDOUT}): the axis does more than this equation has")
        results[axis] = AxisResult(axis, f, problem, r2 if math.isfinite(r2) else None, held_s, (lin, quad))
    s = 1.0 if thrust_scale is None else float(thrust_scale)
    h = results["heave"].fit
    s_floor = False
    if thrust_scale is None and h is not None and h.model.inertia < mass_kg:
        # the added mass is >= 0, so the data bound the thrust scale from below: at 1 the
        # weighed mass would be over the inertia; taken at the bound (zero added mass)
        s, s_floor = mass_kg / h.model.inertia, True
    izz = nominal_izz_kg_m2 if izz_kg_m2 is None else float(izz_kg_m2)
    y = results["yaw"].fit
    if izz_kg_m2 is None and y is not None and s * y.model.inertia < izz:
        izz = s * y.model.inertia  # the model's I_z is over what the turns show: none of it added
    params = _physical(results, mass_kg, s, thrust_scale is not None, izz, izz_kg_m2 is not None, s_floor)
    return Identified(data.source, float(mass_kg), s, thrust_scale is not None, izz, izz_kg_m2 is not None,
                      results, params, data.rate_source, span)


def _physical(axes: dict[str, AxisResult], m: float, s: float, s_given: bool, izz: float,
              izz_given: bool, s_floor: bool = False) -> tuple[Param, ...]:
    """The per-thrust fits as Fossen's parameters (sign convention: added mass and damping
    derivatives negative) at thrust scale ``s``."""
    out: list[Param] = []
    assumed_s = "" if s_given else "at thrust scale 1 (assumed: the data give it only with the added mass)"
    if s_floor:
        assumed_s = (f"at thrust scale {s:.3g}, the least the dry mass allows (the heave inertia per thrust is "
                     "under it), with no added mass")

    def pinned(r: AxisResult, k: int, note: str) -> str:
        share = r.shares[k]
        if share < MIN_SHARE:
            why = f"not pinned: it carries {share:.1%} of the force in this dive"
            return f"{why}; {note}" if note else why
        return note
    h = axes["heave"].fit
    if h is not None:
        mm, se = h.model, h.stderr
        total = s * mm.inertia
        out.append(Param("heave inertia per thrust", mm.inertia, 1.96 * se[0], "kg"))
        under = (f"over zero, impossible: the dry mass is over the inertia, so the thrust scale is over "
                 f"{m / mm.inertia:.3g}" if total < m else "")
        z_note = "; ".join(x for x in (assumed_s, under) if x)
        out.append(Param("Z_wdot", m - total + 0.0, 1.96 * s * se[0], "kg", z_note))
        hr = axes["heave"]
        out.append(Param("Z_w", -s * mm.linear_damping, 1.96 * s * se[1], "N s/m", pinned(hr, 0, assumed_s)))
        out.append(Param("Z_w|w|", -s * mm.quadratic_damping, 1.96 * s * se[2], "N s^2/m^2", pinned(hr, 1, assumed_s)))
        out.append(Param("net buoyancy", s * mm.hold, 1.96 * s * se[3], "N", assumed_s))
        out.append(Param("heave dead time", h.delay_s, 0.01, "s"))
    y = axes["yaw"].fit
    if y is not None:
        mm, se = y.model, y.stderr
        izz_note = ("" if izz_given else
                    f"with the model's I_z {izz:g} kg m^2 (not weighed: the data give I_z + |N_rdot|)")
        out.append(Param("yaw inertia per thrust", mm.inertia, 1.96 * se[0], "kg m^2"))
        out.append(Param("N_rdot", izz - s * mm.inertia + 0.0, 1.96 * s * se[0], "kg m^2",
                         "; ".join(x for x in (assumed_s, izz_note) if x)))
        yr = axes["yaw"]
        out.append(Param("N_r", -s * mm.linear_damping, 1.96 * s * se[1], "N m s/rad", pinned(yr, 0, assumed_s)))
        out.append(Param("N_r|r|", -s * mm.quadratic_damping, 1.96 * s * se[2], "N m s^2/rad^2",
                         pinned(yr, 1, assumed_s)))
        out.append(Param("yaw dead time", y.delay_s, 0.01, "s"))
    return tuple(out)
