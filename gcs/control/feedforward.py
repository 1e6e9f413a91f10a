"""The demand of a move to a new set point along SMC-FT's sliding surface, fed forward.

When the operator or a profile leg gives a new depth or heading, SMC-FT restarts its
time-base generator on the new error e0 and the set point is a constant (issue 22): on the
sliding surface the error then follows the closed form of eq. 27-29 (NOTES 1-2,
:func:`gcs.control.feasibility.surface_error`), so the vehicle's own motion on the axis is
``w = e_dot``, ``w_dot = e_ddot``. Without help the controller meets that motion only
through the error it leaves: measured through a 10 Hz barometer and a filter, that lag
makes a 0.3 m move in 2 s overshoot ~0.9 cm and rebound outside its 2 cm band after t_b.
:class:`SurfaceMove` is the force (N) or moment (N·m) the nominal plant needs for that
motion, ``M e_ddot + D_l e_dot + D_q |e_dot| e_dot`` (the hold's constant ``g`` left out:
the controller's integral has it), zero outside [t0, t0 + t_b]. Pure: time is an argument.
"""

from __future__ import annotations

from dataclasses import dataclass

from gcs.control.feasibility import AxisModel, surface_error

__all__ = ["SurfaceMove"]


@dataclass(frozen=True, slots=True)
class SurfaceMove:
    """The surface's motion from error ``e0`` (m or rad) at ``t0`` (s), converging by
    ``t0 + t_b_s``, with the TBG's ``alpha0`` and ``delta`` (eq. 29)."""

    t0: float
    t_b_s: float
    e0: float
    alpha0: float
    delta: float

    def rates(self, t: float) -> tuple[float, float]:
        """(e_dot, e_ddot) at ``t`` (s): the axis' velocity and acceleration on the surface."""
        _, e_dot, e_ddot = surface_error(t, self.e0, self.t0, self.t_b_s, alpha0=self.alpha0, delta=self.delta)
        return e_dot, e_ddot

    def demand(self, t: float, model: AxisModel) -> float:
        """The demand (N or N·m) of the surface's motion at ``t`` (s) on ``model``; 0 outside the move."""
        if not self.t0 <= t <= self.t0 + self.t_b_s:
            return 0.0
        w, w_dot = self.rates(t)
        return model.inertia * w_dot + model.linear_damping * w + model.quadratic_damping * abs(w) * w
