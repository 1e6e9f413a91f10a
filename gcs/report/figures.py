"""The report's PNG figures, after the paper's fig. 8-18 (matplotlib, Agg backend, headless).

matplotlib is the optional extra ``report``; :func:`available` says whether it imports.
Each ``fig_*`` function takes the report's groups (:class:`gcs.report.build.Group`) and a
file path, draws one figure and returns its caption, or None when the runs carry no data
for it (e.g. xi(t) from a tlog-only run).
"""

from __future__ import annotations

import importlib
from pathlib import Path
from types import ModuleType
from typing import TYPE_CHECKING

import numpy as np

from gcs.report import paper
from gcs.report.metrics import euler_rate, heading_error_deg

if TYPE_CHECKING:  # annotations only: build imports this module when it draws
    from matplotlib.figure import Figure

    from gcs.report.build import Group

__all__ = ["available", "draw_all", "fig_sweep", "fig_convergence"]

_NAMES = {"pid": "PID", "asmc": "asymptotic SMC", "smcft": "SMC-FT"}
_DPI = 110


def available() -> bool:
    """True if matplotlib can be imported."""
    try:
        importlib.import_module("matplotlib")
    except ImportError:
        return False
    return True


def _plt() -> ModuleType:
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    return plt


def _title(g: Group) -> str:
    tb = "" if g.t_b_s is None else f", t_b = {g.t_b_s:g} s"
    return f"{_NAMES.get(g.controller, g.controller)} ({g.profile_name}{tb}, seed {g.representative.seed})"


def _per_profile(groups: list[Group]) -> list[Group]:
    """One group per profile: for SMC-FT the paper's t_b = 5 s if swept, else its first t_b."""
    by: dict[str, list[Group]] = {}
    for g in groups:
        by.setdefault(g.profile_name, []).append(g)
    out = []
    for gs in by.values():
        pick = next((g for g in gs if g.t_b_s is not None and abs(g.t_b_s - paper.PAPER_TB_S) < 1e-9), gs[0])
        out.append(pick)
    return out


def _save(fig: Figure, path: Path) -> None:
    fig.tight_layout()
    fig.savefig(path, dpi=_DPI)
    _plt().close(fig)


def fig_tracking(groups: list[Group], path: Path) -> str | None:
    """Desired vs measured depth and heading per controller (paper fig. 8, 10, 11)."""
    sel = _per_profile(groups)
    if not sel:
        return None
    plt = _plt()
    fig, axes = plt.subplots(len(sel), 2, figsize=(11, 2.8 * len(sel)), squeeze=False)
    for row, g in zip(axes, sel, strict=True):
        s = g.representative.series
        t = s["t_s"]
        row[0].plot(t, s["depth_d_m"], "k--", lw=1, label="desired")
        row[0].plot(t, s["depth_m"], "C0", lw=1.2, label="measured")
        row[0].invert_yaxis()
        row[0].set_ylabel("depth z (m, down)")
        row[0].set_title(_title(g), fontsize=9)
        row[1].plot(t, s["yaw_d_deg"], "k--", lw=1, label="desired")
        row[1].plot(t, s["yaw_deg"], "C1", lw=1.2, label="measured")
        row[1].set_ylabel("heading psi (deg)")
        for ax in row:
            if g.t_b_s is not None:
                ax.axvline(g.runs[0].t0_controller_s + g.t_b_s, color="0.5", lw=0.8, ls=":")
            ax.grid(alpha=0.3)
            ax.legend(fontsize=8, loc="best")
    for ax in axes[-1]:
        ax.set_xlabel("t (s)")
    _save(fig, path)
    return "Desired vs measured depth and heading per controller (paper fig. 8, 10, 11)"


def fig_errors(groups: list[Group], path: Path) -> str | None:
    """Depth and heading tracking errors (paper fig. 12)."""
    sel = _per_profile(groups)
    if not sel:
        return None
    plt = _plt()
    fig, (a, b) = plt.subplots(2, 1, figsize=(10, 6), sharex=True)
    for k, g in enumerate(sel):
        s = g.representative.series
        t = s["t_s"]
        lab = _title(g)
        a.plot(t, (s["depth_m"] - s["depth_d_m"]) * 100.0, f"C{k}", lw=1, label=lab)
        b.plot(t, heading_error_deg(s["yaw_deg"], s["yaw_d_deg"]), f"C{k}", lw=1, label=lab)
        if g.t_b_s is not None:
            for ax in (a, b):
                ax.axvline(g.runs[0].t0_controller_s + g.t_b_s, color=f"C{k}", lw=0.8, ls=":")
    a.set_ylabel("depth error z - z_d (cm)")
    b.set_ylabel("heading error psi - psi_d (deg)")
    b.set_xlabel("t (s)")
    for ax in (a, b):
        ax.axhline(0, color="k", lw=0.5)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    _save(fig, path)
    return "Tracking errors for depth and heading (paper fig. 12); dotted: t_b"


def fig_tbg(groups: list[Group], path: Path) -> str | None:
    """xi(t) and alpha(t) of the SMC-FT runs (paper fig. 13-14)."""
    sel = [g for g in _per_profile(groups) if g.controller == "smcft"
           and np.isfinite(g.representative.series.get("xi", np.array([np.nan]))).any()]
    if not sel:
        return None
    plt = _plt()
    fig, (a, b) = plt.subplots(2, 1, figsize=(10, 6), sharex=True)
    for k, g in enumerate(sel):
        s = g.representative.series
        t = s["t_s"]
        a.plot(t, s["xi"], f"C{k}", lw=1.2, label=_title(g))
        b.plot(t, s["alpha_depth"], f"C{k}", lw=1.2, label=f"alpha depth, {g.profile_name}")
        b.plot(t, s["alpha_yaw"], f"C{k}", lw=1.0, ls="--", label=f"alpha heading, {g.profile_name}")
    a.set_ylabel("xi(t) (eq. 27-28)")
    b.set_ylabel("alpha(t) (1/s, eq. 29)")
    b.set_xlabel("t (s)")
    for ax in (a, b):
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    _save(fig, path)
    return "Time-base generator xi(t) and time-varying gain alpha(t) (paper fig. 13-14)"


def fig_tb_sweep(groups: list[Group], path: Path) -> str | None:
    """Depth and heading of the SMC-FT runs for every t_b (paper fig. 15)."""
    ft = [g for g in groups if g.controller == "smcft"]
    if not ft:
        return None
    plt = _plt()
    fig, (a, b) = plt.subplots(1, 2, figsize=(12, 4.2))
    s0 = ft[0].representative.series
    a.plot(s0["t_s"], s0["depth_d_m"], "k--", lw=1, label="desired")
    b.plot(s0["t_s"], s0["yaw_d_deg"], "k--", lw=1, label="desired")
    for k, g in enumerate(ft):
        s = g.representative.series
        lab = f"t_b = {g.t_b_s:g} s ({g.profile_name})"
        a.plot(s["t_s"], s["depth_m"], f"C{k}", lw=1, label=lab)
        b.plot(s["t_s"], s["yaw_deg"], f"C{k}", lw=1, label=lab)
        if g.t_b_s is not None:  # always, for SMC-FT groups
            for ax in (a, b):
                ax.axvline(g.runs[0].t0_controller_s + g.t_b_s, color=f"C{k}", lw=0.8, ls=":")
    a.invert_yaxis()
    a.set_ylabel("depth z (m, down)")
    b.set_ylabel("heading psi (deg)")
    for ax in (a, b):
        ax.set_xlabel("t (s)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    _save(fig, path)
    return "SMC-FT trajectories for each t_b (paper fig. 15); dotted: each t_b"


def fig_velocity(groups: list[Group], path: Path) -> str | None:
    """Euler (from the logged depth and heading samples) vs the logged differentiator rates (fig. 16)."""
    cands = [g for g in _per_profile(groups)
             if np.isfinite(g.representative.series.get("depth_rate_mps", np.array([np.nan]))).any()]
    if not cands:
        return None
    g = next((c for c in cands if c.controller == "smcft"), cands[0])
    r = g.representative
    s = r.series
    t = s["t_s"]
    kind = r.profile.differentiator.type
    plt = _plt()
    fig, (a, b) = plt.subplots(2, 1, figsize=(10, 6), sharex=True)
    yaw_unwrapped = np.degrees(np.unwrap(np.radians(s["yaw_deg"])))
    a.plot(t, euler_rate(t, s["depth_m"]), "0.6", lw=1, label="Euler (backward difference of the depth samples)")
    a.plot(t, s["depth_rate_mps"], "C0", lw=1.2, label=f"{kind} (logged depth_rate_mps)")
    b.plot(t, euler_rate(t, yaw_unwrapped), "0.6", lw=1, label="Euler (backward difference of the heading samples)")
    b.plot(t, s["yaw_rate_dps"], "C1", lw=1.2, label=f"{kind} (logged yaw_rate_dps)")
    a.set_ylabel("z_dot (m/s)")
    b.set_ylabel("psi_dot (deg/s)")
    b.set_xlabel("t (s)")
    a.set_title(_title(g), fontsize=9)
    for ax in (a, b):
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    _save(fig, path)
    return f"Velocity estimates: Euler vs {kind} differentiator (paper fig. 16)"


def fig_rmse_bars(groups: list[Group], path: Path) -> str | None:
    """RMSE bars, ours (mean ± std) beside the paper's (fig. 17)."""
    if not groups:
        return None
    plt = _plt()
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.5))
    labels = [g.key.replace(" @", "\n@") for g in groups]
    x = np.arange(len(groups))
    for ax, key, unit in ((axes[0], "depth_rmse_cm", "depth RMSE (cm)"), (axes[1], "yaw_rmse_deg", "yaw RMSE (deg)")):
        st = [g.stat(key) for g in groups]
        mean = [np.nan if s["mean"] is None else s["mean"] for s in st]
        err = [0.0 if s["std"] is None else s["std"] for s in st]
        ax.bar(x - 0.2, mean, 0.4, yerr=err, capsize=3, color="C0", label="this simulator (mean ± std)")
        pv = []
        for g in groups:
            row = paper.paper_row(g.controller, g.t_b_s, g.paper_gains)
            pv.append(np.nan if row is None else row[key])
        ax.bar(x + 0.2, pv, 0.4, color="C3", label="paper")
        ax.set_xticks(x)
        ax.set_xticklabels(labels, fontsize=7, rotation=30, ha="right")
        ax.set_ylabel(unit)
        ax.grid(alpha=0.3, axis="y")
        ax.legend(fontsize=8)
    _save(fig, path)
    return "RMSE comparison, depth and heading (paper fig. 17)"


def fig_thrusters(groups: list[Group], path: Path) -> str | None:
    """Thruster coefficients u1..u6 per controller (fig. 18)."""
    sel = [g for g in _per_profile(groups) if g.representative.u.shape[0]]
    if not sel:
        return None
    plt = _plt()
    fig, axes = plt.subplots(len(sel), 1, figsize=(10, 2.6 * len(sel)), squeeze=False, sharex=True)
    for ax, g in zip(axes[:, 0], sel, strict=True):
        r = g.representative
        for i in range(6):
            ax.plot(r.u_t_s, r.u[:, i], f"C{i}", lw=0.8, label=f"u{i + 1}")
        ax.set_ylim(-1.05, 1.05)
        ax.set_ylabel("coefficient")
        ax.set_title(f"{_title(g)} [{r.source}]", fontsize=9)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, ncol=6, loc="upper right")
    axes[-1, 0].set_xlabel("t (s)")
    _save(fig, path)
    return "Control coefficients on the six thrusters (paper fig. 18)"


_FIGURES = (
    ("fig08-10-11_tracking.png", fig_tracking),
    ("fig12_errors.png", fig_errors),
    ("fig13-14_tbg.png", fig_tbg),
    ("fig15_tb_sweep.png", fig_tb_sweep),
    ("fig16_velocity.png", fig_velocity),
    ("fig17_rmse_bars.png", fig_rmse_bars),
    ("fig18_thrusters.png", fig_thrusters),
)


def draw_all(groups: list[Group], fig_dir: str | Path) -> list[tuple[str, str]]:
    """Every figure the runs have data for, as ``[(path, caption)]`` in paper order."""
    d = Path(fig_dir)
    d.mkdir(parents=True, exist_ok=True)
    out = []
    for name, fn in _FIGURES:
        cap = fn(groups, d / name)
        if cap is not None:
            out.append((str(d / name), cap))
    return out


def fig_sweep(labels: list[str], groups: list[dict], path: Path) -> bool:
    """``gcs sweep``: depth RMSE (cm), heading RMSE (deg) and u_rms per combination, mean with
    +-1 sd bars over seeds (``groups`` as :func:`gcs.study.sweep.group_rows` makes them)."""
    if not groups:
        return False
    plt = _plt()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig, axes = plt.subplots(3, 1, figsize=(max(6.0, 0.5 * len(groups) + 3), 8), sharex=True)
    x = np.arange(len(groups))
    for ax, (key, name, scale) in zip(axes, (("depth_rmse_m", "depth RMSE (cm)", 100.0),
                                             ("yaw_rmse_deg", "heading RMSE (deg)", 1.0),
                                             ("u_rms", "u_rms", 1.0)), strict=True):
        mean = [np.nan if g[key]["mean"] is None else g[key]["mean"] * scale for g in groups]
        sd = [0.0 if g[key]["std"] is None else g[key]["std"] * scale for g in groups]
        ax.bar(x, mean, yerr=sd, color="C0", capsize=3)
        ax.set_ylabel(name)
        ax.grid(True, axis="y", alpha=0.3)
    axes[-1].set_xticks(x, labels, rotation=30, ha="right", fontsize=7)
    _save(fig, path)
    return True


def fig_convergence(values: list[float | None], worst: float, path: Path, title: str) -> bool:
    """``gcs tune``: each trial's objective (dots; hollow red: scored worst, i.e. >= ``worst``)
    and the best so far (line), against the trial number, on a log axis."""
    if not values:
        return False
    plt = _plt()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(figsize=(7, 3.6))
    n = np.arange(len(values))
    v = np.array([np.nan if x is None else x for x in values], dtype=float)
    bad = np.isfinite(v) & (v >= worst)
    ok = np.isfinite(v) & ~bad
    ax.plot(n[ok], v[ok], "o", ms=4, color="C0", label="trial")
    if bad.any():
        ax.plot(n[bad], v[bad], "o", ms=4, mfc="none", color="C3", label="scored worst (safety, limit cycle, failed)")
    best = np.fmin.accumulate(np.where(np.isfinite(v), v, np.inf))
    fin = np.isfinite(best)
    ax.step(n[fin], best[fin], where="post", color="k", lw=1.2, label="best so far")
    ax.set_yscale("log")
    ax.set_xlabel("trial")
    ax.set_ylabel("objective (log)")
    ax.set_title(title, fontsize=9)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    _save(fig, path)
    return True
