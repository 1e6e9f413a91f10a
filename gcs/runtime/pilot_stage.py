"""The pilot stage (issue 22 item 3): between the reference and the controller.

    ... reference -> **pilot** -> controller -> supervisor -> allocator (+ pass-through) -> output

Each step it reads the pilot source once and:

- moves a held target (heave, yaw) at the stick's rate (:class:`gcs.pilot.axes.Jog`): the
  tracking's set point and rate on that axis are the moving target's, and once the stick
  is back and the target stopped, the reference holds that value. While it moves, the
  demand the target's motion takes on the axis' model, ``M a + D_l v + D_q |v| v`` (the
  vehicle's measured fit, :mod:`gcs.measured`, else Wu 2018's BlueROV2), is added to the
  controller's (a feed-forward): without it the controller's integral learns the drag of
  the turn and, the stick released, carries the vehicle past where the target stopped
  (measured on the embedded simulator, full yaw stick for 2 s: 4.0 deg past, inside
  0.5 deg only after 1.9 s);
- a held axis' stick past its takeover threshold gives the pilot that axis outright: its
  demand is stick x the axis' limit, the set point follows the measurement (error 0: the
  controller's state is rebuilt at the recapture anyway); released, the hold recaptures it:
  a target braking from the measured value and rate, the controller restarted from there
  with the axis' first output between 0 and the pilot's last demand (so the demand moves
  by no more than that), the others' continuing (bumpless);
- surge and sway (roll, pitch where not held) pass through as body-frame forces (N) and
  moments (N·m), each slewing to the stick's at most full / ``pilot.ramp_s`` per s: a full
  stick stepped on at once rocks the vehicle in pitch (its thrust acts 2 cm above the CG,
  and the pitch damping is light) and the pitched vehicle's forward speed moves its depth
  (embedded simulator, full surge: depth 1.12 cm off with no ramp, 0.88-0.97 cm with 1 s,
  0.45-0.47 cm with 2 s, the default, 0.28 cm with 3 s); a heave or yaw stick on an axis the profile does not fly passes
  through as an earth-frame demand.

Units: SI; stick values in [-1, 1] (:mod:`gcs.pilot`).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from gcs.control import YAW, Constant, Reference6, X, Y, Z, angle_error
from gcs.control.feasibility import AxisModel
from gcs.control.kinematics import J1
from gcs.pilot import PilotInput, PilotSource, Sticks
from gcs.pilot.axes import PASS_THROUGH, STICK_DOF, Jog, JogState, jog, owners, shape
from gcs.profile.pilot import PilotConfig
from gcs.runtime.control_stage import ControllerStage
from gcs.runtime.stages import ANGLES, Estimate, ReferenceStage, Tracking

__all__ = ["PilotStep", "PilotStage", "TAKEOVER_HYSTERESIS"]

#: a takeover ends when the stick is back below its threshold by this much (travel fraction):
#: a stick resting on the threshold does not flip the axis every step
TAKEOVER_HYSTERESIS = 0.05
#: s from a recapture to the hold's full braking (its controller's lag, measured on the
#: embedded simulator: a full-stick dive recaptured at 0.6 m/s stopped 3 cm past its braking distance)
REACTION_S = 0.2


@dataclass(frozen=True, slots=True)
class PilotStep:
    """What the pilot did this step (six values per axis in DOF order unless said)."""

    raw: Sticks  #: the source's sticks and vehicle buttons as read
    shaped: tuple[float, ...]  #: after deadband and expo, :data:`gcs.pilot.STICK_AXES` order
    #: the pass-through demands as earth-frame ones (N, N·m; the surge and sway forces rotated by
    #: J1, so the allocator's body wrench is them), added to the supervised demand
    pass_through: list[float]
    #: earth-frame demand replacing the controller's (N, N·m), None: the controller's
    takeover: tuple[float | None, ...]
    owners: tuple[str, ...]  #: HOLD, PILOT, SCRIPT or "" (:func:`gcs.pilot.axes.owners`)
    feedforward: tuple[float, ...] = (0.0,) * 6  #: earth-frame demand the moving targets' motion takes (N, N·m)
    actions: tuple[str, ...] = ()  #: the source's app actions this step
    events: tuple[str, ...] = ()  #: takeovers and recaptures, for events.log

    def with_pass_through(self, tau: Sequence[float]) -> list[float]:
        """``tau`` (N, N·m, earth frame) plus the pilot's pass-through demands."""
        return [t + x for t, x in zip(tau, self.pass_through, strict=True)]

    def demand(self, tau: Sequence[float]) -> list[float]:
        """The controller's demand ``tau`` (N, N·m) plus the feed-forward, the pilot's where the
        pilot has the axis."""
        return [t + f if p is None else p for t, p, f in zip(tau, self.takeover, self.feedforward, strict=True)]


class PilotStage:
    """The pilot's input applied to the held loop (module docstring).

    Parameters
    ----------
    source : PilotSource
    config : PilotConfig
    axis_mask : sequence of 6 bools
        The axes the profile flies (held).
    limits : sequence of 6 floats
        Per axis, the demand (N, N·m) at full stick: the frame's capacity on a
        pass-through axis, min(tau_limit, capacity) on a heave or yaw takeover.
    depth_range_m : (float, float)
        The envelope: a target driven by the heave stick stops at its bounds.
    models : mapping of axis (Z, YAW) to AxisModel
        The plant the feed-forward is computed on.
    period_s : float
        The control period (s): the feed-forward is for the target's motion over the next one.
    """

    def __init__(self, source: PilotSource, config: PilotConfig, axis_mask: Sequence[bool],
                 limits: Sequence[float], depth_range_m: tuple[float, float], models: Mapping[int, AxisModel],
                 period_s: float) -> None:
        self.models = dict(models)
        self.period_s = period_s
        self.source = source
        self.config = config
        self.flown = [bool(v) for v in axis_mask]
        self.limits = [float(v) for v in limits]
        self.depth_range_m = depth_range_m
        c = config
        g = c.gain
        self._gain = {0: g.surge, 1: g.sway, 3: g.roll, 4: g.pitch}
        self._rate = {Z: c.heave_rate_mps, YAW: c.yaw_rate_rad}
        self._accel = {Z: c.heave_accel_mps2, YAW: c.yaw_accel_rad}
        self._threshold = {Z: c.heave_takeover, YAW: c.yaw_takeover}
        self._jogs: dict[int, Jog] = {}
        self._pass = [0.0] * 6
        self._taken: dict[int, float] = {}  # axis -> the pilot's last demand (N, N·m)
        self._trim: dict[int, float] = {}  # axis -> the hold's demand when the pilot took it
        #: hold off (the pilot's hold button): the pilot has every held heave and yaw axis
        self.manual = False

    def toggle_hold(self) -> str:
        """Hold off (the sticks fly heave and yaw directly) or back on (recaptured from the
        measured state at the next step); returns the line to show."""
        self.manual = not self.manual
        return ("hold off: the sticks fly depth and heading directly" if self.manual
                else "hold on: depth and heading held from where they are")

    def apply(self, t_s: float, inp: PilotInput, est: Estimate, trk: Tracking, ref: ReferenceStage,
              ctl: ControllerStage) -> tuple[PilotStep, Tracking]:
        """The pilot's step at mission time ``t_s`` (s) on this step's tracking ``trk``: returns
        the step and the tracking the controller is to see. Settled targets become the
        reference's (``ref.retarget``), a recapture restarts ``ctl``."""
        c = self.config
        raw = inp.sticks.axes()
        shaped = tuple(shape(v, c.deadband, c.expo) for v in raw)
        d, d_dot, e, e_dot = list(trk.eta_d), list(trk.eta_d_dot), list(trk.e), list(trk.e_dot)
        wrench = [0.0] * 6
        takeover: list[float | None] = [None] * 6
        events: list[str] = []
        piloted = [False] * 6
        recaptured: list[tuple[int, float]] = []
        ff = [0.0] * 6
        for k, i in enumerate(STICK_DOF):
            s = shaped[k]
            if i in PASS_THROUGH:
                if not self.flown[i]:
                    full = self._gain[i] * self.limits[i]
                    want, was = s * full, self._pass[i]
                    slew = full * self.period_s / c.ramp_s if c.ramp_s > 0 else math.inf
                    wrench[i] = self._pass[i] = min(max(want, was - slew), was + slew)
                    piloted[i] = self._gain[i] > 0.0
                continue
            if not self.flown[i]:  # heave or yaw not held: the stick drives it
                takeover[i], piloted[i] = s * self.limits[i], True
                continue
            thr = self._threshold[i]
            held = i in self._taken
            wants = self.manual or (thr is not None and abs(raw[k]) >= (thr - TAKEOVER_HYSTERESIS if held else thr))
            if wants and i == Z and self._at_bound(est.eta[Z], est.eta_dot[Z], s):
                wants = False  # the hold brakes at the envelope's bound instead
                if held:
                    events.append("depth envelope: the hold takes depth back before its bound")
            if wants:
                if not held:
                    self._trim[i] = float(ctl.controller.output().tau_eta[i]) if t_s > ctl.t0_s else 0.0
                    self._jogs.pop(i, None)
                    events.append(f"pilot takes {_NAME[i]}" + ("" if self.manual else f" (stick {raw[k]:+.2f})"))
                takeover[i] = self._taken[i] = s * self.limits[i]
                d[i], d_dot[i] = est.eta[i], est.eta_dot[i]  # the set point follows the vehicle
                e[i] = e_dot[i] = 0.0
                continue
            if held:  # recapture: brake from the measured value and rate
                last = self._taken.pop(i)
                # (no feed-forward on this braking: the demand moves from the pilot's by no more
                # than the pilot's own, the hold's controller does the braking)
                self._jogs[i] = self._jog(i, t_s, est.eta[i], est.eta_dot[i], feedforward=False)
                tau0 = min(max(self._trim.pop(i, 0.0), min(0.0, last)), max(0.0, last))
                recaptured.append((i, tau0))
                events.append(f"hold recaptures {_NAME[i]} at {_show(i, est.eta[i])} (pilot's last demand "
                              f"{last:+.1f}, the hold's first {tau0:+.1f} {'N·m' if i == YAW else 'N'})")
            v_cmd = s * self._rate[i]
            jg = self._jogs.get(i)
            if jg is None and v_cmd != 0.0:
                jg = self._jogs[i] = self._jog(i, t_s, d[i], d_dot[i])
            if jg is not None:
                st = jg.advance(t_s, v_cmd)
                nxt = jog(st, t_s + self.period_s, v_cmd, jg.a_max)
                if jg.feedforward:
                    ff[i] = self._feedforward(i, (nxt.v - st.v) / self.period_s, 0.5 * (st.v + nxt.v))
                d[i], d_dot[i] = st.p, st.v
                e[i] = angle_error(est.eta[i], st.p) if i in ANGLES else est.eta[i] - st.p
                e_dot[i] = est.eta_dot[i] - st.v
                if jg.done:
                    del self._jogs[i]
                    ref.retarget(est, functools.partial(_hold_at, axis=i, value=st.p))
        out = Tracking(d, d_dot, e, e_dot)
        for i, tau0 in recaptured:  # (on the tracking the controller is to see: 0 error on the axis)
            ctl.recapture(t_s, out, i, tau0)
        holding = ref.holding(t_s)
        for i in self._jogs:
            holding[i] = True
        taken = [i in self._taken for i in range(6)]
        # the body-frame surge and sway forces as the earth-frame demand the allocator turns back
        # into them (eq. 17: its body wrench of J1 f is f)
        wrench[X], wrench[Y], wrench[Z] = earth_force(est.eta, wrench[X], wrench[Y])
        step = PilotStep(inp.sticks, shaped, wrench, tuple(takeover), owners(self.flown, taken, holding, piloted),
                         tuple(ff), inp.actions, tuple(events))
        return step, out

    def _feedforward(self, i: int, accel: float, rate: float) -> float:
        """The demand (N, N·m) of moving axis ``i`` at ``accel`` and ``rate`` on its model (hold excluded:
        the controller's integral has it)."""
        m = self.models.get(i)
        if m is None:
            return 0.0
        return m.inertia * accel + m.linear_damping * rate + m.quadratic_damping * abs(rate) * rate

    def _at_bound(self, depth_m: float, rate_mps: float, stick: float) -> bool:
        """A heave takeover pushing toward an envelope bound it would cross before it could
        stop at ``heave_accel_mps2`` (the hold, which brakes at the bound, keeps the axis)."""
        lo, hi = self.depth_range_m
        # the braking distance, and the way covered while the hold takes over (REACTION_S)
        stop = rate_mps * abs(rate_mps) / (2.0 * self.config.heave_accel_mps2) + rate_mps * REACTION_S
        return (stick > 0.0 and depth_m + max(stop, 0.0) >= hi) or (stick < 0.0 and depth_m + min(stop, 0.0) <= lo)

    def _jog(self, i: int, t_s: float, p: float, v: float, feedforward: bool = True) -> Jog:
        lo, hi = self.depth_range_m if i == Z else (-math.inf, math.inf)
        return Jog(JogState(t_s, p, v), self._accel[i], lo, hi, feedforward)



_NAME = {Z: "depth", YAW: "heading"}


def earth_force(eta: Sequence[float], fwd_n: float, lat_n: float) -> tuple[float, float, float]:
    """The NED force (N) of body-frame ``fwd_n`` (x) and ``lat_n`` (y) at pose ``eta``: J1 f (eq. 9)."""
    x, y, z = (J1(eta) @ (fwd_n, lat_n, 0.0)).tolist()
    return x, y, z


def _hold_at(ref: Reference6, axis: int, value: float) -> Reference6:
    return ref.with_trajectory(axis, Constant(value))


def _show(i: int, v: float) -> str:
    return f"{math.degrees(v) % 360:.1f}°" if i == YAW else f"{v:.2f} m"
