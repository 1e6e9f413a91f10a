"""Can the SMC-FT bring an initial error to zero by t_b within its torque limit?

On the sliding surface the predefined-time SMC (paper eq. 22, 29 with NOTES 1-2) makes the
error follow the time-base generator exactly (see :mod:`.tbg`)::

    e(t) = e0 * r(s) ** alpha0,   r = (1 - xi(s) + delta) / (1 + delta),   s = (t - t0) / t_b

with xi the quintic of eq. 27. Its rate and acceleration are closed forms in xi and its
derivatives (eq. 28), scaling as ``e0 / t_b`` and ``e0 / t_b**2``::

    e_dot  = e0 * alpha0 * r**(alpha0-1) * r' / t_b
    e_ddot = e0 * alpha0 * ((alpha0-1) * r**(alpha0-2) * r'**2 + r**(alpha0-1) * r'') / t_b**2
    r' = -xi'(s) / (1 + delta),  r'' = -xi''(s) / (1 + delta)    (derivatives in s)

The vehicle must then produce, on one decoupled axis (level vehicle: heading rate = body yaw
rate, heave = body z), with the reference eta_d moving at |eta_d_dot| <= v, |eta_d_ddot| <= a::

    tau(t) = M (e_ddot + eta_d_ddot) + h(e_dot + eta_d_dot) + g,   h(w) = D_l w + D_q |w| w

(M: rigid-body + added inertia, D_l / D_q: linear / quadratic damping, g: the force that
holds the axis at rest, net buoyancy on z). h is increasing, so the worst reference at each
instant is (+v, +a) or (-v, -a): :func:`peak_demand` is the exact peak of |tau| over
[t0, t0 + t_b] for that bound. The model-free controller needs no M or D; this only tells
whether its clamp ``tau_limit`` leaves room for the TBG's motion. Assumed: the vehicle
starts at rest relative to the reference (e_dot(t0) = 0, as the TBG), the thrusters deliver
the commanded tau, no coupling between axes.

Nominal plant: Wu (2018) for the standard 6-thruster BlueROV2 (:data:`WU2018_YAW`,
:data:`WU2018_HEAVE`). Real vehicles differ by tens of per cent (payload, tether, ballast);
the demand is linear in (M, D_l, D_q, g) together, so ``margin = 0.8`` (use 80 % of
``tau_limit``) covers those four being up to 25 % larger than nominal.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from typing import TypeVar

import numpy as np

from .base import FloatArray
from .trajectory import Trajectory

__all__ = ["AxisModel", "ReferenceBound", "Feasibility", "WU2018_YAW", "WU2018_HEAVE", "PAPER_YAW_REFERENCE",
           "PAPER_DEPTH_REFERENCE", "DEFAULT_MARGIN", "surface_error", "peak_demand", "max_reachable_error",
           "min_feasible_tb", "check_initial_error"]


@dataclass(frozen=True, slots=True)
class AxisModel:
    """Nominal one-axis plant ``tau = M w_dot + D_l w + D_q |w| w + g`` (SI).

    Parameters
    ----------
    name : str
        What an operator calls the axis ("heading", "depth").
    inertia : float
        M, rigid body plus added mass (kg on z; kg m^2 on yaw), > 0.
    linear_damping : float
        D_l >= 0 (N s/m; N·m s/rad).
    quadratic_damping : float
        D_q >= 0 (N s^2/m^2; N·m s^2/rad^2).
    hold : float
        g, the constant force the thrusters supply to hold the axis at rest (N; N·m),
        positive along +axis (z down): B - W on z for a buoyant vehicle.
    unit : str
        Unit of tau on the axis, for messages ("N", "N·m").
    """

    name: str
    inertia: float
    linear_damping: float
    quadratic_damping: float
    hold: float = 0.0
    unit: str = "N"

    def __post_init__(self) -> None:
        for what, v, ok in (("inertia", self.inertia, self.inertia > 0), ("hold", self.hold, True),
                            ("linear_damping", self.linear_damping, self.linear_damping >= 0),
                            ("quadratic_damping", self.quadratic_damping, self.quadratic_damping >= 0)):
            if not (ok and math.isfinite(v)):
                raise ValueError(f"{what} must be finite{' and > 0' if what == 'inertia' else ''}"
                                 f"{' and >= 0' if 'damping' in what else ''}, got {v}")


#: Yaw of the standard BlueROV2, Wu (2018), "6-DoF Modelling and Control of a Remotely
#: Operated Vehicle", MSc thesis, Flinders University (the set also used by
#: OsloMet-OceanLab/BlueROV2): Izz = 0.16 kg m^2, N_rdot = -0.12 kg m^2, N_r = -0.07 N·m s/rad,
#: N_r|r| = -1.55 N·m s^2/rad^2. Nominal: other identifications differ by ~+-30 % and more
#: (von Benzon et al. 2022 give Izz 0.37, N_rdot -0.222, N_r|r| -1.5 for the Heavy).
WU2018_YAW = AxisModel("heading", inertia=0.16 + 0.12, linear_damping=0.07, quadratic_damping=1.55,
                       hold=0.0, unit="N·m")
#: Heave of the standard BlueROV2, Wu (2018) as above: m = 11.5 kg, Z_wdot = -14.57 kg,
#: Z_w = -5.18 N s/m, Z_w|w| = -36.99 N s^2/m^2, W = 112.8 N, B = 114.8 N (2 N positively
#: buoyant: holding depth takes 2 N downwards). Nominal, as above.
WU2018_HEAVE = AxisModel("depth", inertia=11.5 + 14.57, linear_damping=5.18, quadratic_damping=36.99,
                         hold=114.8 - 112.8, unit="N")

_F = TypeVar("_F", float, FloatArray)
#: Share of ``tau_limit`` the check lets the TBG's motion use (see the module notes).
DEFAULT_MARGIN = 0.8
_ALPHA0, _DELTA = 1.005, 0.001  # the paper's TBG constants (section 3.4.3): alpha0 = 1 + eps, delta
#: Samples of s in [0, 1] for the peak search before refining (the peaks are smooth).
_GRID = 801


@dataclass(frozen=True, slots=True)
class ReferenceBound:
    """Bound on the reference's own motion on the axis: |eta_d_dot| <= velocity (m/s or
    rad/s), |eta_d_ddot| <= acceleration (m/s^2 or rad/s^2). Zero: a fixed set point."""

    velocity: float = 0.0
    acceleration: float = 0.0

    def __post_init__(self) -> None:
        for what, v in (("velocity", self.velocity), ("acceleration", self.acceleration)):
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"reference {what} bound must be a finite number >= 0, got {v}")

    @classmethod
    def sinusoid(cls, amplitude: float, period_s: float) -> ReferenceBound:
        """Bound of ``A sin(2 pi t / P)``: velocity A w, acceleration A w^2, w = 2 pi / P (paper eq. 31-32)."""
        if not (period_s > 0 and math.isfinite(period_s)):
            raise ValueError(f"period_s must be a finite number > 0, got {period_s}")
        w = 2.0 * math.pi / period_s
        return cls(abs(amplitude) * w, abs(amplitude) * w * w)


    @classmethod
    def over(cls, trajectory: Trajectory, t0: float, t1: float, samples: int = 2001) -> ReferenceBound:
        """max |velocity| and |acceleration| of ``trajectory`` (e.g. ``Reference6[YAW]``)
        sampled over [t0, t1] (s): the reference's motion during one TBG phase."""
        if not (math.isfinite(t0) and math.isfinite(t1) and t1 >= t0 and samples >= 2):
            raise ValueError(f"need finite t0 <= t1 and samples >= 2, got {t0}, {t1}, {samples}")
        va = [trajectory.sample(float(t))[1:] for t in np.linspace(t0, t1, samples)]
        return cls(max(abs(v) for v, _ in va), max(abs(a) for _, a in va))


#: The paper's heading reference (eq. 32): 30 deg amplitude, 20 s period.
PAPER_YAW_REFERENCE = ReferenceBound.sinusoid(math.radians(30.0), 20.0)
#: The paper's depth reference (eq. 31): 0.25 m amplitude, 20 s period.
PAPER_DEPTH_REFERENCE = ReferenceBound.sinusoid(0.25, 20.0)


def _check_tbg(alpha0: float, delta: float, t_b_s: float) -> None:
    if not (math.isfinite(t_b_s) and t_b_s > 0):
        raise ValueError(f"t_b_s must be a finite duration > 0, got {t_b_s}")
    if not (math.isfinite(alpha0) and alpha0 > 0):
        raise ValueError(f"alpha0 must be a finite number > 0, got {alpha0}")
    if not (0 < delta < 1):
        raise ValueError(f"delta must be in (0, 1), got {delta}")


def _shape(s: _F, alpha0: float, delta: float) -> tuple[_F, _F, _F]:
    """(g0, g1, g2)(s): e = e0 g0, e_dot = e0 g1 / t_b, e_ddot = e0 g2 / t_b^2 (module notes)."""
    c = 1.0 / (1.0 + delta)
    xi = s * s * s * (10.0 + s * (-15.0 + 6.0 * s))
    u = s * (1.0 - s)
    r = (1.0 - xi + delta) * c
    r1 = -30.0 * u * u * c
    r2 = -60.0 * u * (1.0 - 2.0 * s) * c
    g0 = r ** alpha0
    g1 = alpha0 * r ** (alpha0 - 1.0) * r1
    g2 = alpha0 * ((alpha0 - 1.0) * r ** (alpha0 - 2.0) * r1 * r1 + r ** (alpha0 - 1.0) * r2)
    return g0, g1, g2


def surface_error(t: float, e0: float, t0: float, t_b_s: float, *, alpha0: float = _ALPHA0,
                  delta: float = _DELTA) -> tuple[float, float, float]:
    """(e, e_dot, e_ddot) at ``t`` (s) on the SMC-FT's sliding surface started at ``t0``
    from ``e0`` with convergence time ``t_b_s`` (paper eq. 27-29, NOTES 1-2; module notes).

    Units follow ``e0`` (m or rad; per s, per s^2). Before t0: (e0, 0, 0); after t0 + t_b_s
    the TBG phase is over and the residual e0 (delta / (1 + delta)) ** alpha0 is returned
    with zero rates (the constant alpha_c takes over there).
    """
    _check_tbg(alpha0, delta, t_b_s)
    g0, g1, g2 = _shape(min(max((t - t0) / t_b_s, 0.0), 1.0), alpha0, delta)  # g1 = g2 = 0 at both ends
    return e0 * g0, e0 * g1 / t_b_s, e0 * g2 / (t_b_s * t_b_s)


@lru_cache(maxsize=16)
def _grid(alpha0: float, delta: float) -> tuple[FloatArray, FloatArray, FloatArray]:
    s = np.linspace(0.0, 1.0, _GRID)
    _, g1, g2 = _shape(s, alpha0, delta)
    for a in (s, g1, g2):
        a.flags.writeable = False
    return s, g1, g2


def _h(model: AxisModel, w: FloatArray | float) -> FloatArray | float:
    return model.linear_damping * w + model.quadratic_damping * np.abs(w) * w


def _refine_max(f: _Branch, s: FloatArray, v: FloatArray, i: int) -> float:
    """Max of f near the grid maximum v[i] = f(s[i]): f at the vertex of the parabola through
    the neighbours (error ~ f'' h^4 for the grid step h, ~1e-12 relative here)."""
    if i == 0 or i == len(s) - 1:
        return float(v[i])
    den = v[i - 1] - 2.0 * v[i] + v[i + 1]
    if den >= 0.0:  # flat or not a maximum: the sample is the best there is
        return float(v[i])
    return max(float(v[i]), f(float(s[i] + 0.5 * (s[1] - s[0]) * (v[i - 1] - v[i + 1]) / den)))


@dataclass(frozen=True, slots=True)
class _Branch:
    """sign * tau(s) for the worst reference of that sign (tau_hi for +1, -tau_lo for -1)."""

    e0: float
    t_b_s: float
    model: AxisModel
    ref: ReferenceBound
    sign: float
    alpha0: float
    delta: float

    def values(self, g1: FloatArray | float, g2: FloatArray | float) -> FloatArray | float:
        m, sg, T = self.model, self.sign, self.t_b_s
        w = self.e0 * g1 / T + sg * self.ref.velocity
        return sg * (m.inertia * (self.e0 * g2 / (T * T) + sg * self.ref.acceleration) + _h(m, w) + m.hold)

    def __call__(self, s: float) -> float:
        _, g1, g2 = _shape(s, self.alpha0, self.delta)
        return float(self.values(g1, g2))


def peak_demand(e0: float, t_b_s: float, model: AxisModel, *, reference: ReferenceBound = ReferenceBound(),
                alpha0: float = _ALPHA0, delta: float = _DELTA) -> float:
    """Peak |tau| (N or N·m) over [t0, t0 + t_b_s] to follow the TBG from ``e0`` (module notes).

    Parameters
    ----------
    e0 : float
        Initial error eta - eta_d (m on z; rad on yaw, wrapped, see
        :func:`gcs.control.angle_error`). Its sign matters only with ``model.hold`` != 0.
    t_b_s : float
        Convergence time after t0 (s), > 0.
    model : AxisModel
        The axis' plant (:data:`WU2018_YAW`, :data:`WU2018_HEAVE`).
    reference : ReferenceBound
        Bound on the reference's own velocity and acceleration; default a set point.
    alpha0, delta : float
        TBG constants (eq. 29; the paper: 1.005, 0.001).
    """
    _check_tbg(alpha0, delta, t_b_s)
    if not math.isfinite(e0):
        raise ValueError(f"e0 must be finite, got {e0}")
    s, g1, g2 = _grid(alpha0, delta)
    peak = 0.0
    for sign in (1.0, -1.0):
        br = _Branch(e0, t_b_s, model, reference, sign, alpha0, delta)
        v = np.asarray(br.values(g1, g2))
        i = int(np.argmax(v))
        peak = max(peak, _refine_max(br, s, v, i))
    return peak


def _bisect(f_ok: _Fits, good: float, bad: float) -> float:
    """The point between ``good`` (f_ok true) and ``bad`` (false) where f_ok changes, to a
    relative 1e-12, on the ``good`` side (either order)."""
    for _ in range(200):
        if abs(good - bad) <= 1e-12 * max(abs(good), abs(bad)):
            break
        mid = 0.5 * (good + bad)
        if f_ok(mid):
            good = mid
        else:
            bad = mid
    return good


@dataclass(frozen=True, slots=True)
class _Fits:
    """Does the demand fit the limit at e0 = sign * x (``over_e0``) or t_b = x?"""

    limit: float
    model: AxisModel
    reference: ReferenceBound
    alpha0: float
    delta: float
    over_e0: bool
    fixed: float  # t_b_s when scanning e0, e0 when scanning t_b
    sign: float = 1.0

    def __call__(self, x: float) -> bool:
        e0, tb = (self.sign * x, self.fixed) if self.over_e0 else (self.fixed, x)
        return peak_demand(e0, tb, self.model, reference=self.reference, alpha0=self.alpha0,
                           delta=self.delta) <= self.limit


def max_reachable_error(t_b_s: float, limit: float, model: AxisModel, *, reference: ReferenceBound = ReferenceBound(),
                        sign: float | None = None, alpha0: float = _ALPHA0, delta: float = _DELTA) -> float:
    """Largest |e0| (m or rad) whose :func:`peak_demand` at ``t_b_s`` stays within ``limit``.

    ``limit`` is the usable tau (N or N·m), e.g. ``margin * tau_limit``. ``sign`` (+1 or -1)
    asks for errors of that sign only; None (default) for both (the smaller of the two).
    0.0 if the reference's motion alone needs more than ``limit``; inf if ``limit`` is inf.
    """
    if sign is None:
        return min(max_reachable_error(t_b_s, limit, model, reference=reference, sign=sg, alpha0=alpha0,
                                       delta=delta) for sg in (1.0, -1.0))
    if sign not in (1.0, -1.0):
        raise ValueError(f"sign must be +1, -1 or None, got {sign}")
    if math.isinf(limit):
        return math.inf
    fits = _Fits(limit, model, reference, alpha0, delta, True, t_b_s, sign)
    if not fits(0.0):
        return 0.0
    hi = 1.0
    for _ in range(200):  # demand grows at least linearly in |e0| (M > 0)
        if not fits(hi):
            break
        hi *= 2.0
    return _bisect(fits, 0.0, hi)


def min_feasible_tb(e0: float, limit: float, model: AxisModel, *, reference: ReferenceBound = ReferenceBound(),
                    alpha0: float = _ALPHA0, delta: float = _DELTA) -> float:
    """Smallest t_b (s) whose :func:`peak_demand` from ``e0`` stays within ``limit``.

    0.0 if ``e0`` is 0 and the reference fits (any t_b) or ``limit`` is inf; inf if the
    reference's motion alone needs more than ``limit`` (no t_b helps). The demand falls
    as 1/t_b (damping) to 1/t_b^2 (inertia) towards the reference's own demand.
    """
    if math.isinf(limit):
        return 0.0
    if peak_demand(0.0, 1.0, model, reference=reference, alpha0=alpha0, delta=delta) > limit:
        return math.inf
    if e0 == 0.0:
        return 0.0
    fits = _Fits(limit, model, reference, alpha0, delta, False, e0)
    hi = 1.0
    for _ in range(200):  # the demand falls towards the reference's, which fits
        if fits(hi):
            break
        hi *= 2.0
    else:
        return math.inf  # the reference's demand is the limit itself
    lo = hi / 2.0
    while fits(lo):  # terminates: the demand grows without bound as t_b -> 0 (M > 0)
        hi, lo = lo, lo / 2.0
    return _bisect(fits, hi, lo)


#: Axis names :func:`check_initial_error` accepts -> (plant, profile key of tau_limit, what else helps).
_TURN, _MOVE = "turn towards the reference first", "move towards the target depth first"
_AXES: dict[str, tuple[AxisModel, str, str]] = {
    "yaw": (WU2018_YAW, "yaw", _TURN), "heading": (WU2018_YAW, "yaw", _TURN),
    "z": (WU2018_HEAVE, "z", _MOVE), "depth": (WU2018_HEAVE, "z", _MOVE)}


@dataclass(frozen=True, slots=True)
class Feasibility:
    """Outcome of :func:`check_initial_error` (SI: m or rad, s, N or N·m).

    ``feasible``: the TBG's motion from ``e0`` by ``t_b_s`` needs at most ``limit`` (=
    margin * tau_limit) on the nominal plant. ``peak_demand``: that motion's peak |tau|.
    ``max_reachable_e0``: the largest |e0| (same sign) feasible at ``t_b_s``.
    ``min_feasible_tb_s``: the smallest feasible t_b for ``e0`` (inf: none). ``message``:
    one line for the operator.
    """

    axis: str
    e0: float
    t_b_s: float
    tau_limit: float
    feasible: bool
    peak_demand: float
    limit: float
    max_reachable_e0: float
    min_feasible_tb_s: float
    message: str


def _round(x: float, step: float, up: bool) -> float:
    """x rounded to ``step`` away from the risky side: up for a needed t_b, down for a reach."""
    return (math.ceil(x / step - 1e-9) if up else math.floor(x / step + 1e-9)) * step


def _error_text(model: AxisModel, e: float, *, down: bool = False) -> str:
    """|e| for an operator: whole degrees on heading, cm-resolution metres on depth."""
    if model.unit == "N·m":  # a moment: an angle axis
        deg = math.degrees(abs(e))
        return f"{_round(deg, 1.0, False) if down else round(deg):.0f}°"
    return f"{_round(abs(e), 0.01, False) if down else abs(e):.2f} m"


def check_initial_error(axis: str, e0: float, t_b_s: float, tau_limit: float, *, margin: float = DEFAULT_MARGIN,
                        model: AxisModel | None = None, reference: ReferenceBound = ReferenceBound(),
                        alpha0: float = _ALPHA0, delta: float = _DELTA) -> Feasibility:
    """Is the chosen ``t_b_s`` feasible from the measured initial error ``e0``?

    Parameters
    ----------
    axis : {"yaw", "heading", "z", "depth"}
        The axis (DOF name or its operator name).
    e0 : float
        Initial error eta - eta_d at the start: rad on yaw (wrapped to [-pi, pi], as
        :func:`gcs.control.angle_error` gives it), m on z (positive: deeper than wanted).
    t_b_s : float
        The SMC-FT convergence time after the start (s), > 0 (eq. 27-29).
    tau_limit : float
        The controller's clamp on the axis (``controller.tau_limit``; N·m yaw, N z), > 0, may
        be inf.
    margin : float
        Share of ``tau_limit`` in (0, 1] the motion may use (default 0.8: nominal M, D, g
        may be 25 % low).
    model : AxisModel, optional
        The plant; default Wu (2018)'s BlueROV2 (:data:`WU2018_YAW`, :data:`WU2018_HEAVE`).
    reference : ReferenceBound
        The reference's own motion (e.g. :data:`PAPER_YAW_REFERENCE`); default a set point.
    alpha0, delta : float
        TBG constants (``controller.tbg``; the paper: 1.005, 0.001).
    """
    key = axis.lower()
    if key not in _AXES:
        raise ValueError(f"axis must be one of {', '.join(_AXES)}, got {axis!r}")
    default_model, tau_key, hint = _AXES[key]
    m = default_model if model is None else model
    if not (tau_limit > 0):
        raise ValueError(f"tau_limit must be > 0, got {tau_limit}")
    if not (0 < margin <= 1):
        raise ValueError(f"margin must be in (0, 1], got {margin}")
    limit = margin * tau_limit
    peak = peak_demand(e0, t_b_s, m, reference=reference, alpha0=alpha0, delta=delta)
    sign = -1.0 if e0 < 0 else 1.0
    reach = max_reachable_error(t_b_s, limit, m, reference=reference, sign=sign, alpha0=alpha0, delta=delta)
    tb_min = min_feasible_tb(e0, limit, m, reference=reference, alpha0=alpha0, delta=delta)
    feasible = peak <= limit
    what = f"{m.name} error {_error_text(m, e0)}"
    lim_text = f"{tau_key} tau_limit {tau_limit:g} {m.unit}" + ("" if margin == 1 else f", {margin:.0%} usable")
    if math.isinf(limit):
        msg = f"{what} reachable by t_b = {t_b_s:g} s: {tau_key} tau_limit is unlimited"
    elif feasible:
        msg = f"{what} reachable by t_b = {t_b_s:g} s: needs {peak:.3g} {m.unit} of {limit:.3g} ({lim_text})"
    elif math.isinf(tb_min):
        ref_need = peak_demand(0.0, t_b_s, m, reference=reference, alpha0=alpha0, delta=delta)
        msg = f"the {m.name} reference alone needs {ref_need:.3g} {m.unit} ({lim_text}): no t_b is feasible"
    else:
        msg = (f"{what} needs t_b >= {_round(tb_min, 0.1, True):.1f} s ({lim_text}); t_b = {t_b_s:g} s is infeasible "
               f"(it reaches {_error_text(m, reach, down=True)} at most): choose a larger t_b or {hint}")
    return Feasibility(axis=key, e0=e0, t_b_s=t_b_s, tau_limit=tau_limit, feasible=feasible, peak_demand=peak,
                       limit=limit, max_reachable_e0=reach, min_feasible_tb_s=tb_min, message=msg)
