"""The controller stage: the control law (paper eq. 22-29, 33), its start and restarts, the
t_b in force, and the feed-forward of a move to a new set point.

A new depth or heading target under SMC-FT (an operator's target, a profile leg) restarts
the time-base generator on the new error; the stage then adds the demand of the sliding
surface's motion on the axis' plant (:class:`gcs.control.feedforward.SurfaceMove`) to the
law's output, within the axis' ``tau_limit``, until t_b. The law stays the paper's: it
corrects what the plant model misses, instead of meeting the whole move through the error
it leaves behind the (10 Hz, filtered) depth.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

from gcs.control import Controller, ControlOutput
from gcs.control.feasibility import AxisModel
from gcs.control.feedforward import SurfaceMove

if TYPE_CHECKING:  # (targets builds on the stages)
    from gcs.runtime.stages import Tracking
    from gcs.runtime.targets import Restart

__all__ = ["ControllerStage"]


class ControllerStage:
    """The control law, its start and restarts; owns the current t_b (s) and t0 (mission s).

    Parameters
    ----------
    controller : Controller
    tb_s : float or None
        SMC-FT's convergence time after t0 (s); None for the others.
    models : mapping of axis index to AxisModel, optional
        The plant per axis whose moves to a new set point are fed forward (none: no
        feed-forward). The mission may replace one with the vehicle's measured fit.
    limits : six floats, optional
        ``controller.tau_limit`` (N, N·m): the law's output plus the feed-forward stays inside.
    alpha0, delta : float
        The TBG's constants (eq. 29), as the law's.
    """

    def __init__(self, controller: Controller, tb_s: float | None, models: Mapping[int, AxisModel] | None = None,
                 limits: Sequence[float] = (float("inf"),) * 6, alpha0: float = 1.005, delta: float = 0.001) -> None:
        self.controller = controller
        self.tb_s = tb_s  #: current SMC-FT convergence time after t0 (s); None for the others
        self.t0_s = 0.0  #: mission time of the last (re)start
        self.models = dict(models or {})
        self.limits = [float(v) for v in limits]
        self.alpha0, self.delta = alpha0, delta
        self._moves: dict[int, SurfaceMove] = {}

    def start(self, t_s: float, trk: Tracking) -> None:
        self.controller.start(t_s, trk.e, trk.e_dot, self.tb_s)
        self.t0_s = t_s
        self._moves = {}

    def restart(self, t_s: float, trk: Tracking, cmd: Restart) -> str:
        """Apply ``cmd`` (bumpless, see :class:`gcs.control.Controller`); returns the note to show.
        New set points under SMC-FT (``cmd.targets`` with a t_b) get their move fed forward."""
        self.controller.start(t_s, trk.e, trk.e_dot, cmd.tb_s)
        if cmd.tb_s is not None:
            self.tb_s = cmd.tb_s
        self.t0_s = t_s
        self._moves = {i: SurfaceMove(t_s, cmd.tb_s, float(trk.e[i]), self.alpha0, self.delta)
                       for i, _ in cmd.targets if cmd.tb_s is not None and i in self.models}
        fed = " (its move fed forward)" if self._moves else ""
        return (f"convergence restarted at t = {t_s:.2f} s" + (f" with t_b = {cmd.tb_s:g} s" if cmd.tb_s else "")
                + fed)

    def recapture(self, t_s: float, trk: Tracking, axis: int, tau0: float) -> None:
        """The hold takes ``axis`` back from the pilot at ``t_s`` (s): a restart from ``trk``
        (the t_b in force) whose first output is ``tau0`` (N, N·m) on that axis and the last
        output on the others (:meth:`gcs.control.Controller.start`'s ``tau0``); that axis'
        move, if any, is no longer fed forward (the pilot moved it)."""
        tau = self.controller.output().tau_eta.copy()
        tau[axis] = tau0
        self.controller.start(t_s, trk.e, trk.e_dot, None, tau0=tau)
        self.t0_s = t_s
        self._moves.pop(axis, None)

    def update(self, t_s: float, trk: Tracking, saturated: bool) -> list[float]:
        """The demand tau_eta (N, N·m, six floats): the law's plus the feed-forward of a move,
        within ``limits``; ``saturated``: the allocator scaled the previous demand down
        (anti-windup). The law's own output is then :meth:`output`."""
        tau = self.controller.update(t_s, trk.e, trk.e_dot, saturated=saturated)
        if not self._moves:
            return tau
        tau = list(tau)  # the law's list is its own: its output() and a restart's bumpless start read it
        for i, move in self._moves.items():
            lim = self.limits[i]
            tau[i] = min(max(tau[i] + move.demand(t_s, self.models[i]), -lim), lim)
        return tau

    def output(self) -> ControlOutput:
        """The last update's output with its diagnostics (for the step record: asked for
        after the command is written, its arrays are built then)."""
        return self.controller.output()
