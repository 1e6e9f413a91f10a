"""The paper's published numbers and gains, for labelling and comparison (NOTES.md).

Pure data and pure functions: no I/O.

The headline table is the pool experiment at a 10 Hz loop (NOTES "Headline results"):
depth RMSE (cm) and heading RMSE (deg) after the RMSE window of NOTES 7, and u_rms of
eq. (40) over all six thrusters (NOTES 8). The gains are eq. (34) (PID) and eq. (37)
(asymptotic SMC; SMC-FT adds the time-base generator of eq. 27-29).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING

from gcs.control import ROLL, YAW, Z

if TYPE_CHECKING:  # annotations only: the report reads parsed profiles, it does not load them here
    from gcs.profile import ControllerConfig

__all__ = ["PAPER_TABLE", "PAPER_TB_S", "PAPER_RATE_HZ", "LABEL_PAPER", "LABEL_TUNED", "paper_row",
           "uses_paper_gains", "gain_label", "gains_text"]

#: The paper's results (mean of runs), keyed by our controller type.
PAPER_TABLE: dict[str, dict[str, float]] = {
    "pid": {"depth_rmse_cm": 4.07, "yaw_rmse_deg": 6.29, "u_rms": 0.155},
    "asmc": {"depth_rmse_cm": 1.68, "yaw_rmse_deg": 4.58, "u_rms": 0.206},
    "smcft": {"depth_rmse_cm": 1.03, "yaw_rmse_deg": 2.72, "u_rms": 0.101},
}
#: The t_b of the paper's SMC-FT headline row, s.
PAPER_TB_S = 5.0
#: The paper's control-loop rate, Hz.
PAPER_RATE_HZ = 10.0

LABEL_PAPER = "paper gains, read as SI"
LABEL_TUNED = "tuned in the simulator"

# Driven axes z, roll, yaw (of the DOF order x, y, z, roll, pitch, yaw).
_DRIVEN = (Z, ROLL, YAW)
# eq. (34): kp = diag[0,0,100,100,0,100], ki = diag[0,0,1,1,0,1], kd = diag[0,0,80,10,0,80]
_PID = {"kp": (100.0, 100.0, 100.0), "ki": (1.0, 1.0, 1.0), "kd": (80.0, 10.0, 80.0)}
# eq. (37): K_i = diag[0,0,0.05,0.005,0,0.001], K_d = diag[0,0,100,0.1,0,0.1], alpha = 10, kappa = 5
_SMC = {"ki": (0.05, 0.005, 0.001), "kd": (100.0, 0.1, 0.1)}
_ASMC_ALPHA = 10.0
_KAPPA = 5.0
# section 4: alpha_c = 10 (depth), 5 (heading), alpha0 = 1.005, delta = 0.001
_TBG_ALPHA_C = {Z: 10.0, YAW: 5.0}
_TBG_ALPHA0 = 1.005
_TBG_DELTA = 0.001


def _same(a: float, b: float) -> bool:
    return math.isclose(float(a), float(b), rel_tol=1e-9, abs_tol=1e-12)


def _driven(vec: Sequence[float]) -> tuple[float, ...]:
    return tuple(float(vec[i]) for i in _DRIVEN)


def uses_paper_gains(controller: ControllerConfig) -> bool:
    """True if a profile's ``controller`` section holds the paper's gains on z, roll, yaw.

    Parameters
    ----------
    controller : gcs.profile.ControllerConfig
        The parsed ``controller:`` section. t_b and the loop rate do not matter here (they
        are conditions, stated separately); only the gains of eq. (34) / (37) do.
    """
    ctype = controller.type
    if ctype == "pid":
        pid = controller.pid
        return pid is not None and all(
            all(_same(x, y) for x, y in zip(_driven(getattr(pid, k)), v, strict=True)) for k, v in _PID.items())
    g = controller.smc
    if g is None:
        return False
    ok = all(all(_same(x, y) for x, y in zip(_driven(getattr(g, k)), v, strict=True)) for k, v in _SMC.items())
    ok = ok and all(_same(k, _KAPPA) for k in _driven(g.kappa))
    if ctype == "asmc":
        return ok and g.alpha is not None and all(_same(a, _ASMC_ALPHA) for a in _driven(g.alpha))
    if ctype == "smcft":
        t = controller.tbg
        return (ok and _same(t.alpha0, _TBG_ALPHA0) and _same(t.delta, _TBG_DELTA)
                and all(_same(t.alpha_c[i], v) for i, v in _TBG_ALPHA_C.items()))
    return False


def gain_label(controller: ControllerConfig) -> str:
    """``"paper gains, read as SI"`` for the paper's gains, else ``"tuned in the simulator"``."""
    return LABEL_PAPER if uses_paper_gains(controller) else LABEL_TUNED


def paper_row(controller_type: str, t_b_s: float | None, paper_gains: bool) -> dict[str, float] | None:
    """The paper's published figures to print beside a row, or None when there are none.

    Only rows with the paper's gains get them; for SMC-FT only at the paper's t_b = 5 s.
    """
    if not paper_gains or controller_type not in PAPER_TABLE:
        return None
    if controller_type == "smcft" and (t_b_s is None or not _same(t_b_s, PAPER_TB_S)):
        return None
    return dict(PAPER_TABLE[controller_type])


def _fmt_axes(vec: Sequence[float]) -> str:
    names = ("z", "roll", "yaw")
    return "{" + ", ".join(f"{n}: {float(vec[i]):g}" for n, i in zip(names, _DRIVEN, strict=True)) + "}"


def gains_text(controller: ControllerConfig) -> str:
    """One line with a controller's gains on z, roll, yaw as read from its profile (SI)."""
    c = controller
    if c.type == "pid" and c.pid is not None:
        pid = c.pid
        return f"kp {_fmt_axes(pid.kp)}, ki {_fmt_axes(pid.ki)}, kd {_fmt_axes(pid.kd)}"
    g = c.smc
    if g is None:
        return "(no gains)"
    parts = []
    if c.type == "asmc" and g.alpha is not None:
        parts.append(f"alpha {_fmt_axes(g.alpha)} 1/s")
    parts += [f"kappa {_fmt_axes(g.kappa)} 1/s", f"K_i {_fmt_axes(g.ki)}", f"K_d {_fmt_axes(g.kd)}",
              f"switching {g.switching}"]
    if c.type == "smcft":
        t = c.tbg
        parts.append(f"alpha_c {_fmt_axes(t.alpha_c)} 1/s, alpha0 {t.alpha0:g}, delta {t.delta:g}")
    return ", ".join(parts)
